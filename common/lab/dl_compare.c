/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_compare.h"
#include "dl_gamma_band.h"
#include "dl_observe.h"

#include <gsl/gsl_cdf.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <omp.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sndfile.h>

#include "dl_mctest.h"
#include "dl_model.h"
#include "dl_table.h"
#include "dl_sampler.h"
#include "dl_sim.h"

void dl_compare_config_default(dl_compare_config *c)
{
    memset(c, 0, sizeof *c);
    c->n_sims = 100;
    c->pool_sims = 25;
    c->boot = 999;
    c->transient_s = 2.0;
    c->seed = 1;
    c->alpha = 0.05;
}

const char *dl_compare_verdict_name(dl_compare_verdict v)
{
    switch (v) {
    case DL_COMPARE_CONSISTENT: return "consistent";
    case DL_COMPARE_INCONSISTENT: return "inconsistent";
    default: return "too little data";
    }
}

void dl_compare_recording_free(dl_compare_recording *s)
{
    free(s->v_cm_s);
    memset(s, 0, sizeof *s);
}

void dl_compare_free(dl_compare_result *r)
{
    dl_compare_recording_free(&r->obs);
    free(r->pool_v);
    memset(r, 0, sizeof *r);
}

/* ---- two-sample KS -------------------------------------------------------- */

double dl_compare_ks_distance(const double *a, size_t na, const double *b, size_t nb)
{
    size_t i = 0, j = 0;
    double d = 0;
    while (i < na && j < nb) {
        double x = a[i] < b[j] ? a[i] : b[j];
        while (i < na && a[i] <= x)
            i++;
        while (j < nb && b[j] <= x)
            j++;
        double g = fabs((double)i / (double)na - (double)j / (double)nb);
        d = g > d ? g : d;
    }
    return d;
}

double dl_compare_ks_pvalue(double D, double ne)
{
    double sq = sqrt(ne);
    double lam = (sq + 0.12 + 0.11 / sq) * D;
    /* Q_KS(lam) = 2 sum (-1)^(k-1) exp(-2 k^2 lam^2); below lam = 0.3 it is
     * 1 to 1e-6 and the alternating series converges slowly. */
    if (lam < 0.3)
        return 1.0;
    double sum = 0, sign = 1;
    for (int k = 1; k <= 100; k++) {
        double term = exp(-2.0 * k * k * lam * lam);
        sum += sign * term;
        if (term < 1e-14)
            break;
        sign = -sign;
    }
    double q = 2 * sum;
    return q < 0 ? 0 : q > 1 ? 1 : q;
}

/* ---- statistics of one recording ---------------------------------------- */

dl_status dl_compare_recording_compute(const double *x_mm, const unsigned char *marked,
                                       size_t n_frames, double frame_dt_s, const dl_params *p,
                                       dl_compare_recording *s, dl_err *err)
{
    memset(s, 0, sizeof *s);
    s->D = NAN;
    s->n_frames = n_frames;
    s->frame_dt_s = frame_dt_s;
    if (n_frames < 10 || !(frame_dt_s > 0))
        return dl_fail(err, DL_EINVAL, "%zu frames: too few for any statistic (at least 10)",
                       n_frames);
    for (size_t i = 0; i < n_frames; i++)
        s->n_marked += marked[i] != 0;

    /* velocities between consecutive marked frames, mm/s -> cm/s */
    s->v_cm_s = malloc(n_frames * sizeof *s->v_cm_s);
    double *xf = malloc(n_frames * sizeof *xf);
    unsigned char *ok = malloc(n_frames);
    if (!s->v_cm_s || !xf || !ok) {
        free(xf);
        free(ok);
        dl_compare_recording_free(s);
        return dl_fail(err, DL_ENOMEM, "out of memory");
    }
    dl_moments vm;
    dl_moments_init(&vm);
    for (size_t i = 0; i + 1 < n_frames; i++)
        if (marked[i] && marked[i + 1]) {
            double v = (x_mm[i + 1] - x_mm[i]) / frame_dt_s / 10.0;
            s->v_cm_s[s->n_v++] = v;
            dl_moments_add(&vm, v);
        }
    dl_moments_summary(&vm, &s->vel);
    /* Integrated autocorrelation time (frames) of the velocity series,
     * truncated at the first negative autocorrelation: the factor by which
     * correlation shrinks the effective number of velocities. */
    s->vel_tau = dl_autocorr_time(s->v_cm_s, s->n_v);
    gsl_sort(s->v_cm_s, 1, s->n_v);

    /* positions with holes of up to 3 frames bridged, in wavelengths */
    for (size_t i = 0; i < n_frames; i++) {
        ok[i] = marked[i] != 0;
        xf[i] = ok[i] ? x_mm[i] / p->wavelength_mm : 0;
    }
    for (size_t i = 0; i < n_frames;) {
        if (ok[i]) {
            i++;
            continue;
        }
        size_t j = i;
        while (j < n_frames && !ok[j])
            j++;
        if (i > 0 && j < n_frames && j - i <= 3) {
            for (size_t k = i; k < j; k++) {
                double w = (double)(k - i + 1) / (double)(j - i + 1);
                xf[k] = (1 - w) * xf[i - 1] + w * xf[j];
                ok[k] = 1;
            }
        }
        i = j;
    }

    /* lags up to a tenth of the recording: >= 10 independent windows */
    size_t max_lag = n_frames / 10;
    size_t K = max_lag < DL_COMPARE_MAX_LAGS ? max_lag : DL_COMPARE_MAX_LAGS;
    size_t lag[DL_COMPARE_MAX_LAGS];
    double T[DL_COMPARE_MAX_LAGS];
    size_t k2 = 0;
    for (size_t k = 0; k < K; k++) {
        size_t l = (size_t)llround((double)(k + 1) * (double)max_lag / (double)K);
        if (l == 0 || (k2 > 0 && l <= lag[k2 - 1]))
            continue;
        lag[k2] = l;
        s->lag_s[k2] = (double)l * frame_dt_s;
        T[k2] = dl_s_to_T(p, s->lag_s[k2]);
        k2++;
    }
    s->K = K = k2;
    dl_status st = DL_OK;
    if (K >= 2) {
        dl_diffusion d;
        if ((st = dl_diffusion_init(&d, K, T, err)) == DL_OK) {
            double disp[DL_COMPARE_MAX_LAGS];
            for (size_t i = 0; i + lag[K - 1] < n_frames; i++) {
                if (!ok[i])
                    continue;
                int all = 1;
                for (size_t k = 0; k < K && all; k++) {
                    all = ok[i + lag[k]];
                    disp[k] = xf[i + lag[k]] - xf[i];
                }
                if (!all)
                    continue;
                dl_diffusion_add(&d, disp, NULL);
                s->windows++;
            }
            for (size_t k = 0; k < K; k++)
                s->d[k] = dl_diffusion_d(&d, DL_DCONV_PAPER, k);
            if (s->windows >= 2)
                s->D = dl_diffusion_D(&d, DL_DCONV_PAPER, K / 2 > 0 ? K / 2 : 1);
            dl_diffusion_free(&d);
        }
    }
    free(xf);
    free(ok);
    if (st != DL_OK)
        dl_compare_recording_free(s);
    return st;
}

dl_status dl_compare_frames(const double *t_s, const double *x_mm, size_t n, double fps,
                            double t_round_s, double **x_grid, unsigned char **marked,
                            size_t *n_frames, double *dt_s, dl_err *err)
{
    if (n < 2)
        return dl_fail(err, DL_EINVAL, "%zu frames: too few", n);
    long *fr = malloc(n * sizeof *fr);
    if (!fr)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    double dt;
    dl_status st = dl_frame_grid(t_s, n, fps, t_round_s, fr, &dt, err);
    if (st != DL_OK) {
        free(fr);
        dl_err_prefix(err, "the comparison needs a fixed frame rate: ");
        return st;
    }
    size_t nf = (size_t)fr[n - 1] + 1;
    double *x = calloc(nf, sizeof *x);
    unsigned char *m = calloc(nf, 1);
    if (!x || !m) {
        free(x);
        free(m);
        free(fr);
        return dl_fail(err, DL_ENOMEM, "out of memory");
    }
    for (size_t i = 0; i < n; i++) {
        x[fr[i]] = x_mm[i];
        m[fr[i]] = 1;
    }
    free(fr);
    *x_grid = x;
    *marked = m;
    *n_frames = nf;
    *dt_s = dt;
    return DL_OK;
}

/* ---- the comparison --------------------------------------------------------- */

typedef struct sample_ctx {
    double *x;
    size_t n;
    const dl_params *p;
    gsl_rng *r;
    double noise;
} sample_ctx;

static void on_sample(void *user, long k, dl_time T, double x)
{
    sample_ctx *c = user;
    (void)T;
    if (k >= 0 && (size_t)k < c->n)
        c->x[k] = dl_x_to_mm(c->p, x) + (c->noise > 0 ? gsl_ran_gaussian(c->r, c->noise) : 0);
}

dl_status dl_compare_record(const dl_model *m, const dl_solver *solver, double x0,
                            double transient_s, double dt_s, double noise_mm, gsl_rng *r,
                            double *x_mm, size_t n_frames, dl_err *err)
{
    const dl_params *p = &m->params;
    dl_sim s;
    dl_sim_start(&s, m, solver ? solver : &dl_solver_paper, x0, dl_time_make(0.0));
    dl_sampler smp;
    dl_sampler_init(&smp, dl_time_make(dl_s_to_T(p, transient_s)), dl_s_to_T(p, dt_s), &s.cur);
    sample_ctx ctx = {x_mm, n_frames, p, r, noise_mm};
    dl_event ev;
    while ((size_t)smp.k < n_frames) {
        dl_status st = dl_sim_next(&s, &ev, err);
        if (st != DL_OK)
            return st;
        dl_sampler_event(&smp, &ev.state, on_sample, &ctx);
    }
    return DL_OK;
}

/* ---- session parameters ---------------------------------------------------- */

static dl_status session_sound(const char *path, dl_params *p, dl_err *err)
{
    SF_INFO info;
    memset(&info, 0, sizeof info);
    SNDFILE *sf = sf_open(path, SFM_READ, &info);
    if (!sf)
        return dl_fail(err, DL_EINVAL, "%s: not a readable sound file: %s", path,
                       sf_strerror(NULL));
    const char *c = sf_get_string(sf, SF_STR_COMMENT);
    char text[2048];
    snprintf(text, sizeof text, "%s", c ? c : "");
    sf_close(sf);
    static const struct { const char *key, *section, *field; } map[] = {
        {"gamma_ratio", "bath", "gamma_ratio"},
        {"frequency_hz", "bath", "frequency_hz"},
        {"threshold_g", "bath", "threshold_g"},
    };
    int have_gamma = 0;
    dl_params work = *p;
    char *save = NULL;
    for (char *tok = strtok_r(text, " \t\n", &save); tok; tok = strtok_r(NULL, " \t\n", &save)) {
        char *eq = strchr(tok, '=');
        if (!eq)
            continue;
        *eq = '\0';
        for (size_t k = 0; k < sizeof map / sizeof map[0]; k++) {
            if (strcmp(tok, map[k].key) != 0)
                continue;
            char where[300];
            snprintf(where, sizeof where, "%s (comment, %s): ", path, tok);
            dl_status st = dl_params_set(&work, map[k].section, map[k].field, eq + 1, where, err);
            if (st != DL_OK)
                return st;
            have_gamma |= k == 0;
        }
    }
    if (!have_gamma)
        return dl_fail(err, DL_EINVAL,
                       "%s: the sound file's comment holds no gamma_ratio=... (as the shaker "
                       "writes into its drive recordings)",
                       path);
    *p = work;
    return DL_OK;
}

/* A hold log's measured gamma/gamma_F (dl_gamma_band: the held readings,
 * or the open-loop spread when not held): the mean into p, what it is into
 * the note.  0 when nothing was measured (the set gamma is used). */
static int session_measured(const char *text, size_t len, const char *path, dl_params *p,
                            char *note, size_t note_size)
{
    static dl_gamma_band b; /* 1.5 kB of models: not on the stack */
    dl_err e;
    if (dl_gamma_band_parse(text, len, path, &b, &e) != DL_OK || b.used == 0)
        return 0;
    p->gamma_ratio = b.mean;
    if (note_size)
        dl_gamma_band_text(&b, note, note_size);
    return 1;
}

dl_status dl_compare_session(const char *path, dl_params *p, char *note, size_t note_size,
                             dl_err *err)
{
    if (note_size)
        note[0] = '\0';
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return dl_fail(err, DL_EIO, "%s: cannot open the session file", path);
    unsigned char magic[4] = {0};
    size_t m = fread(magic, 1, 4, fp);
    fclose(fp);
    if (m == 4 && (memcmp(magic, "RIFF", 4) == 0 || memcmp(magic, "RIFX", 4) == 0 ||
                   memcmp(magic, "FORM", 4) == 0 || memcmp(magic, "fLaC", 4) == 0 ||
                   memcmp(magic, "OggS", 4) == 0))
        return session_sound(path, p, err);

    char *text;
    size_t len;
    dl_status st = dl_read_file(path, &text, &len, err);
    if (st != DL_OK)
        return st;
    dl_params work = *p;
    int applied = 0;
    long line_no = 0;
    for (size_t i = 0; i < len && st == DL_OK;) {
        size_t j = i;
        while (j < len && text[j] != '\n')
            j++;
        line_no++;
        char buf[512];
        size_t l = j - i;
        if (l > 2 && l < sizeof buf && text[i] == '#') {
            memcpy(buf, text + i, l);
            buf[l] = '\0';
            char sec[64], key[64], val[128];
            if (sscanf(buf, "# %63[a-z_].%63[a-z_0-9] = %127s", sec, key, val) == 3 &&
                dl_field_find(sec, key)) {
                char where[400];
                snprintf(where, sizeof where, "%s:%ld: ", path, line_no);
                st = dl_params_set(&work, sec, key, val, where, err);
                applied++;
            }
        }
        i = j + 1;
    }
    if (st == DL_OK) {
        /* the session log's rows: gamma while running */
        dl_table tb;
        dl_err terr;
        dl_table_opts to = {0, -1};
        if (dl_table_parse(text, len, path, &to, &tb, &terr) == DL_OK) {
            long cg = -1, cs = -1, cm = -1, ch = -1;
            for (size_t c = 0; c < tb.ncols; c++) {
                if (strcmp(tb.names[c], "gamma_over_gammaF") == 0)
                    cg = (long)c;
                if (strcmp(tb.names[c], "state") == 0)
                    cs = (long)c;
                if (strcmp(tb.names[c], "measured_gamma_over_gammaF") == 0)
                    cm = (long)c;
                if (strcmp(tb.names[c], "hold") == 0)
                    ch = (long)c;
            }
            /* shaker --hold: the gamma measured, not the set one */
            if (cm >= 0 && ch >= 0 && cs >= 0 &&
                session_measured(text, len, path, &work, note, note_size)) {
                applied++;
                cg = -1;
            }
            double first = NAN, last = NAN;
            for (size_t r = 0; cg >= 0 && cs >= 0 && r < tb.nrows; r++) {
                const char *state = dl_table_cell(&tb, r, (size_t)cs);
                double g;
                if (!state || strcmp(state, "running") != 0)
                    continue;
                if (dl_table_number(&tb, r, (size_t)cg, &g, &terr) != DL_OK || isnan(g))
                    continue;
                if (isnan(first))
                    first = g;
                last = g;
            }
            if (!isnan(last)) {
                work.gamma_ratio = last;
                applied++;
                if (fabs(last - first) > 1e-9 && note_size)
                    snprintf(note, note_size,
                             "the forcing changed during the session (gamma/gamma_F %.6g to "
                             "%.6g while running): the last value is used; --gamma chooses",
                             first, last);
            }
            dl_table_free(&tb);
        }
    }
    free(text);
    if (st != DL_OK)
        return st;
    if (applied == 0)
        return dl_fail(err, DL_EINVAL,
                       "%s: no '# section.key = value' parameter lines (as droplab writes at the "
                       "top of its files) and no session rows",
                       path);
    if ((st = dl_params_validate(&work, err)) != DL_OK) {
        dl_err_prefix(err, "%s: ", path);
        return st;
    }
    *p = work;
    return DL_OK;
}
