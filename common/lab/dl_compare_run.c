/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The comparison: simulated recordings like the observed one, the rank
 * tests with Holm's rule and sequential M, the observation's own block
 * bootstrap intervals, and each model's verdict (dl_compare.h). */
#include "dl_compare.h"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "dl_mctest.h"
#include "dl_sim.h"
#include "dl_table.h"

static const char *const stat_names[DL_COMPARE_NSTATS] = {"velocity sd", "velocity mean", "D",
                                                      "KS distance"};
static const char *const stat_units[DL_COMPARE_NSTATS] = {"cm/s", "cm/s", "lambda_F^2/T_F", ""};

void dl_compare_rec_free(dl_compare_rec *r, size_t n)
{
    for (size_t i = 0; r && i < n; i++) {
        free(r[i].v);
        r[i].v = NULL;
    }
}

static void rec_from_stats(dl_compare_rec *o, dl_compare_recording *ts)
{
    o->val[DL_COMPARE_SD] = ts->n_v >= 2 ? ts->vel.sd : (double)NAN;
    o->val[DL_COMPARE_MEAN] = ts->n_v >= 1 ? ts->vel.mean : (double)NAN;
    o->val[DL_COMPARE_D] = ts->D;
    o->val[DL_COMPARE_KS] = NAN;
    memcpy(o->d, ts->d, sizeof o->d);
    for (size_t k = ts->K; k < DL_COMPARE_MAX_LAGS; k++)
        o->d[k] = NAN;
    o->v = ts->v_cm_s;
    o->n_v = ts->n_v;
    ts->v_cm_s = NULL;
}

typedef struct sim_slot {
    dl_status st;
    dl_err err;
} sim_slot;

static void simulate_one(const dl_model *m, const struct dl_solver *solver,
                         const unsigned char *marked, size_t n_frames, double dt_s,
                         const dl_compare_config *c, size_t j, dl_compare_rec *o, sim_slot *sl)
{
    memset(o, 0, sizeof *o);
    sl->st = DL_OK;
    double *x = calloc(n_frames, sizeof *x);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    if (!x || !r) {
        free(x);
        if (r)
            gsl_rng_free(r);
        sl->st = dl_fail(&sl->err, DL_ENOMEM, "out of memory");
        return;
    }
    /* one stream per recording: the same results whatever the threads */
    gsl_rng_set(r, c->seed * 1000003ul + j);
    double x0 = gsl_rng_uniform(r);
    sl->st = dl_compare_record(m, solver, x0, c->transient_s, dt_s, c->noise_mm, r, x, n_frames,
                               &sl->err);
    if (sl->st != DL_OK)
        dl_err_prefix(&sl->err, "simulated recording %zu (x0 = %.6f): ", j + 1, x0);
    if (sl->st == DL_OK) {
        dl_compare_recording ts;
        sl->st = dl_compare_recording_compute(x, marked, n_frames, dt_s, &m->params, &ts, &sl->err);
        if (sl->st == DL_OK) {
            rec_from_stats(o, &ts);
            dl_compare_recording_free(&ts);
        }
    }
    free(x);
    gsl_rng_free(r);
}

dl_status dl_compare_simulate(const dl_model *m, const struct dl_solver *solver,
                              const unsigned char *marked, size_t n_frames, double dt_s,
                              const dl_compare_config *c, size_t j0, size_t j1, dl_compare_rec *out,
                              dl_err *err)
{
    if (j1 <= j0)
        return DL_OK;
    size_t n = j1 - j0;
    sim_slot *sl = calloc(n, sizeof *sl);
    if (!sl)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    const dl_model mm = *m;
    int threads = c->threads > 0 ? c->threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic) num_threads(threads)
    for (size_t i = 0; i < n; i++)
        simulate_one(&mm, solver, marked, n_frames, dt_s, c, j0 + i, &out[i], &sl[i]);
    dl_status st = DL_OK;
    for (size_t i = 0; i < n && st == DL_OK; i++)
        if (sl[i].st != DL_OK) {
            st = sl[i].st;
            if (err)
                *err = sl[i].err;
        }
    free(sl);
    if (st != DL_OK)
        dl_compare_rec_free(out, n);
    return st;
}

void dl_compare_rec_ks(dl_compare_rec *r, size_t n, const double *pool, size_t n_pool)
{
    for (size_t i = 0; i < n; i++)
        r[i].val[DL_COMPARE_KS] = r[i].n_v > 0 && n_pool > 0
                                  ? dl_compare_ks_distance(r[i].v, r[i].n_v, pool, n_pool)
                                  : (double)NAN;
}

double *dl_compare_pool(const dl_compare_rec *r, size_t n, size_t *n_pool)
{
    size_t N = 0;
    for (size_t i = 0; i < n; i++)
        N += r[i].n_v;
    double *pool = malloc((N ? N : 1) * sizeof *pool);
    if (!pool)
        return NULL;
    size_t at = 0;
    for (size_t i = 0; i < n; i++) {
        memcpy(pool + at, r[i].v, r[i].n_v * sizeof *pool);
        at += r[i].n_v;
    }
    gsl_sort(pool, 1, N);
    *n_pool = N;
    return pool;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* the scale a statistic is tested on: the log for the skewed positive ones */
static int on_log(int k)
{
    return k == DL_COMPARE_D || k == DL_COMPARE_KS;
}

/* The finite simulated values of statistic k (positive on the log scale),
 * sorted, into w; returns their number. */
static size_t sim_values(const dl_compare_rec *sims, size_t M, int k, double *w)
{
    size_t n = 0;
    for (size_t j = 0; j < M; j++) {
        double v = sims[j].val[k];
        if (isfinite(v) && (!on_log(k) || v > 0))
            w[n++] = v;
    }
    qsort(w, n, sizeof *w, cmp_double);
    return n;
}

/* k of n sorted simulated values w at least as far out as obs. */
static size_t beyond_of(int k, double obs, const double *w, size_t n)
{
    size_t b = 0;
    if (k == DL_COMPARE_KS) {
        for (size_t j = 0; j < n; j++)
            b += w[j] >= obs;
        return b;
    }
    double med = gsl_stats_median_from_sorted_data(w, 1, n);
    if (on_log(k) && !(obs > 0))
        return 0; /* D = 0: farther out on the log than any positive value */
    if (on_log(k)) {
        double lo = log(obs) - log(med);
        for (size_t j = 0; j < n; j++)
            b += fabs(log(w[j]) - log(med)) >= fabs(lo);
    } else {
        for (size_t j = 0; j < n; j++)
            b += fabs(w[j] - med) >= fabs(obs - med);
    }
    return b;
}

/* an observed value that can be tested against statistic k */
static int testable(int k, double obs)
{
    return isfinite(obs) && (!on_log(k) || obs >= 0);
}

int dl_compare_test(const dl_compare_rec *obs, const dl_compare_rec *sims, size_t M, double alpha,
                    size_t k[DL_COMPARE_NSTATS], size_t Mi[DL_COMPARE_NSTATS],
                    double p[DL_COMPARE_NSTATS], int reject[DL_COMPARE_NSTATS])
{
    double *w = malloc((M ? M : 1) * sizeof *w);
    double pp[DL_COMPARE_NSTATS];
    int rj[DL_COMPARE_NSTATS], any = 0;
    for (int s = 0; s < DL_COMPARE_NSTATS; s++) {
        size_t n = w ? sim_values(sims, M, s, w) : 0, b = 0;
        double o = obs->val[s];
        int ok = n >= 3 && testable(s, o);
        if (ok)
            b = beyond_of(s, o, w, n);
        if (k)
            k[s] = ok ? b : 0;
        if (Mi)
            Mi[s] = ok ? n : 0;
        pp[s] = ok ? dl_rank_p(b, n) : (double)NAN;
        if (p)
            p[s] = pp[s];
    }
    free(w);
    dl_holm(pp, DL_COMPARE_NSTATS, alpha, rj);
    for (int s = 0; s < DL_COMPARE_NSTATS; s++) {
        any |= rj[s];
        if (reject)
            reject[s] = rj[s];
    }
    return any;
}

/* The simulated distribution's summary and the parametric p where the
 * simulated values' shape is checked normal. */
static void describe(dl_compare_stat *st, int k, const dl_compare_rec *sims, size_t M)
{
    st->sim_median = st->sim_lo = st->sim_hi = st->z = st->p = st->normal_p = NAN;
    double *w = malloc((M ? M : 1) * sizeof *w), *lw = malloc((M ? M : 1) * sizeof *lw);
    size_t n = w && lw ? sim_values(sims, M, k, w) : 0;
    if (n >= 3) {
        st->sim_median = gsl_stats_median_from_sorted_data(w, 1, n);
        st->sim_lo = gsl_stats_quantile_from_sorted_data(w, 1, n, 0.025);
        st->sim_hi = gsl_stats_quantile_from_sorted_data(w, 1, n, 0.975);
        for (size_t j = 0; j < n; j++)
            lw[j] = on_log(k) ? log(w[j]) : w[j];
        double mu = gsl_stats_mean(lw, 1, n), sd = gsl_stats_sd(lw, 1, n);
        st->normal_p = dl_normality_p(lw, n);
        if (testable(k, st->obs) && (!on_log(k) || st->obs > 0)) {
            double o = on_log(k) ? log(st->obs) : st->obs;
            st->z = sd > 0 ? (o - mu) / sd : (o == mu ? 0 : copysign(INFINITY, o - mu));
            /* Student's t_{n-1} predictive: a new value from the normal the
             * n simulated ones came from lies (o - mu) / (sd sqrt(1 + 1/n))
             * from their mean.  Only where the normal shape holds on the
             * simulated values, and never below what n simulations support. */
            if (st->normal_p >= 0.05 && n >= 30 && sd > 0) {
                double tt = (o - mu) / (sd * sqrt(1 + 1.0 / (double)n));
                double nu = (double)(n - 1);
                double pt = k == DL_COMPARE_KS ? gsl_cdf_tdist_Q(tt, nu)
                                           : 2 * gsl_cdf_tdist_Q(fabs(tt), nu);
                st->p = fmax(pt, 1.0 / (double)(n + 1));
            }
        }
    }
    free(w);
    free(lw);
}

/* ---- the observation's own intervals -------------------------------------- */

/* Velocities of the observation in time order (between consecutive marked
 * frames), cm/s; *n of them. */
static double *ordered_velocities(const double *x_mm, const unsigned char *marked, size_t n_frames,
                                  double dt_s, size_t *n)
{
    double *v = malloc((n_frames ? n_frames : 1) * sizeof *v);
    *n = 0;
    if (!v)
        return NULL;
    for (size_t i = 0; i + 1 < n_frames; i++)
        if (marked[i] && marked[i + 1])
            v[(*n)++] = (x_mm[i + 1] - x_mm[i]) / dt_s / 10.0;
    return v;
}

dl_status dl_compare_boot(const double *x_mm, const unsigned char *marked, size_t n_frames,
                          double dt_s, const dl_params *p, const double *pool, size_t n_pool,
                          long B, unsigned long seed, double lo[DL_COMPARE_NSTATS],
                          double hi[DL_COMPARE_NSTATS], size_t *block_len, dl_err *err)
{
    size_t n;
    double *v = ordered_velocities(x_mm, marked, n_frames, dt_s, &n);
    if (B < 1)
        B = 999;
    double *rs = malloc((n + 1) * sizeof *rs), *xs = malloc((n + 1) * sizeof *xs);
    unsigned char *mk = malloc(n + 1);
    double *vals[DL_COMPARE_NSTATS];
    for (int k = 0; k < DL_COMPARE_NSTATS; k++)
        vals[k] = malloc((size_t)B * sizeof *vals[k]);
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    dl_status st = DL_OK;
    if (!v || !rs || !xs || !mk || !g || !vals[0] || !vals[1] || !vals[2] || !vals[3])
        st = dl_fail(err, DL_ENOMEM, "out of memory");
    size_t L = n > 0 ? dl_block_length(v, n) : 1;
    if (block_len)
        *block_len = L;
    size_t got[DL_COMPARE_NSTATS] = {0};
    if (st == DL_OK) {
        gsl_rng_set(g, seed * 7919ul + 17);
        memset(mk, 1, n + 1);
        for (long b = 0; b < B; b++) {
            dl_block_resample(v, n, L, g, rs);
            xs[0] = 0;
            for (size_t i = 0; i < n; i++)
                xs[i + 1] = xs[i] + rs[i] * dt_s * 10.0;
            dl_compare_recording ts;
            dl_err e2;
            if (dl_compare_recording_compute(xs, mk, n + 1, dt_s, p, &ts, &e2) != DL_OK)
                continue; /* too short for any statistic: no interval */
            dl_compare_rec one;
            rec_from_stats(&one, &ts);
            dl_compare_recording_free(&ts);
            dl_compare_rec_ks(&one, 1, pool, n_pool);
            for (int k = 0; k < DL_COMPARE_NSTATS; k++)
                if (isfinite(one.val[k]))
                    vals[k][got[k]++] = one.val[k];
            dl_compare_rec_free(&one, 1);
        }
    }
    for (int k = 0; k < DL_COMPARE_NSTATS; k++) {
        lo[k] = hi[k] = NAN;
        /* too few resamples with a value (D of a very short track): none */
        if (st == DL_OK && got[k] >= 20) {
            qsort(vals[k], got[k], sizeof *vals[k], cmp_double);
            lo[k] = gsl_stats_quantile_from_sorted_data(vals[k], 1, got[k], 0.025);
            hi[k] = gsl_stats_quantile_from_sorted_data(vals[k], 1, got[k], 0.975);
        }
        free(vals[k]);
    }
    free(v);
    free(rs);
    free(xs);
    free(mk);
    if (g)
        gsl_rng_free(g);
    return st;
}

static dl_status observation_intervals(dl_compare_result *r, const double *x_mm,
                                       const unsigned char *marked, size_t n_frames, double dt_s,
                                       const dl_params *p, const dl_compare_config *c,
                                       dl_err *err)
{
    double lo[DL_COMPARE_NSTATS], hi[DL_COMPARE_NSTATS];
    dl_status st = dl_compare_boot(x_mm, marked, n_frames, dt_s, p, r->pool_v, r->n_pool, c->boot,
                                   c->seed, lo, hi, &r->block_len, err);
    for (int k = 0; k < DL_COMPARE_NSTATS; k++) {
        int ok = st == DL_OK && isfinite(r->stat[k].obs);
        r->stat[k].obs_lo = ok ? lo[k] : (double)NAN;
        r->stat[k].obs_hi = ok ? hi[k] : (double)NAN;
    }
    return st;
}

/* ---- one model's verdict ---------------------------------------------------- */

/* Relative scatter of the simulated velocity sd above which a recording is
 * too short: the model then allows a +-20 % (2 sd) range of spreads, and
 * only grossly wrong forcings could be told apart.  At 1.047 and 30 Hz a
 * 3 s recording scatters by 13 %, 10 s by 6 %, 60 s by 3 %. */
#define CV_TOO_SHORT 0.10
#define MIN_VELOCITIES 60

static void fmt_p(char *buf, size_t size, const dl_compare_stat *s)
{
    if (s->beyond == 0)
        snprintf(buf, size, "p < %.2g = 1/(M+1), M = %zu", 1.0 / (double)(s->M + 1), s->M);
    else
        snprintf(buf, size, "p = %.2g, M = %zu", s->p_emp, s->M);
}

/* seconds the recording must last for the velocity spread to scatter by
 * CV_TOO_SHORT (scatter falls as one over the root of the length) */
static double needed_seconds(const dl_compare_result *r)
{
    double secs = (double)r->obs.n_frames * r->obs.frame_dt_s;
    double need = isfinite(r->sd_cv) && r->sd_cv > 0
                      ? secs * (r->sd_cv / CV_TOO_SHORT) * (r->sd_cv / CV_TOO_SHORT)
                      : (double)NAN;
    if (r->obs.n_v < MIN_VELOCITIES && r->obs.n_v > 0)
        need = fmax(isfinite(need) ? need : 0,
                    secs * (double)MIN_VELOCITIES / (double)r->obs.n_v);
    return need;
}

int dl_compare_short(const dl_compare_result *r, double *need_s)
{
    if (need_s)
        *need_s = needed_seconds(r);
    return r->obs.n_v < MIN_VELOCITIES || !(r->sd_cv <= CV_TOO_SHORT);
}

static void model_verdict(dl_compare_result *r)
{
    char *t = r->verdict_text;
    size_t ts = sizeof r->verdict_text;
    size_t tested = 0, rejected = 0;
    for (int k = 0; k < DL_COMPARE_NSTATS; k++) {
        tested += isfinite(r->stat[k].p_emp);
        rejected += r->stat[k].reject;
    }
    double secs = (double)r->obs.n_frames * r->obs.frame_dt_s, need;
    int short_rec = dl_compare_short(r, &need);
    t[0] = '\0';
    if (rejected) {
        r->verdict = DL_COMPARE_INCONSISTENT;
        dl_appendf(t, ts, "NOT consistent with the model at gamma/gamma_F = %.4g (Holm's rule at "
                          "%.3g over the %zu statistics tested rejects",
                   r->gamma_ratio, r->alpha, tested);
        int first = 1;
        for (int k = 0; k < DL_COMPARE_NSTATS; k++) {
            const dl_compare_stat *s = &r->stat[k];
            if (!s->reject)
                continue;
            char pb[96];
            fmt_p(pb, sizeof pb, s);
            dl_appendf(t, ts, "%s %s: %.3g%s%s against %.3g to %.3g%s, %s", first ? "" : ";",
                       s->name, s->obs, s->unit[0] ? " " : "", s->unit, s->band_lo, s->band_hi,
                       r->band && s->band_lo != s->sim_lo ? " over the measured band" : "", pb);
            first = 0;
        }
        dl_appendf(t, ts, ")");
        const dl_compare_stat *sd = &r->stat[DL_COMPARE_SD];
        if (sd->reject)
            dl_appendf(t, ts, ": the droplet moves %s than the model predicts",
                       sd->obs > sd->sim_median ? "faster" : "slower");
        if (r->stat[DL_COMPARE_MEAN].reject)
            dl_appendf(t, ts, "%s it drifts one way (is the dish level and the channel clean?)",
                       sd->reject ? ";" : ":");
        dl_appendf(t, ts, ".");
        if (!r->settled)
            dl_appendf(t, ts, " (%zu simulated recordings did not settle every p against its "
                              "threshold: the decision on the closest one is uncertain.)",
                       r->M);
    } else if (short_rec) {
        r->verdict = DL_COMPARE_TOO_LITTLE;
        dl_appendf(t, ts, "Too little data to tell: %zu velocities over %.3g s; recordings this "
                          "short under the model scatter by +-%.0f %% in velocity spread, so "
                          "nothing but a grossly wrong forcing would show.",
                   r->obs.n_v, secs, 200 * r->sd_cv);
        if (isfinite(need) && need > secs)
            dl_appendf(t, ts, " Record about %.0f s or more (%.0f s longer).", 1.2 * need,
                       1.2 * need - secs);
    } else {
        r->verdict = DL_COMPARE_CONSISTENT;
        const dl_compare_stat *s = &r->stat[DL_COMPARE_SD], *D = &r->stat[DL_COMPARE_D];
        const char *over = r->band ? " over the measured band" : "";
        dl_appendf(t, ts, "Consistent with the model at gamma/gamma_F = %.4g%s: velocity spread "
                          "%.3g cm/s (model%s %.3g to %.3g)",
                   r->gamma_ratio, r->band ? " and the band measured about it" : "", s->obs, over,
                   s->band_lo, s->band_hi);
        if (isfinite(D->obs))
            dl_appendf(t, ts, ", D = %.3g lambda_F^2/T_F (model%s %.3g to %.3g)", D->obs, over,
                       D->band_lo, D->band_hi);
        dl_appendf(t, ts, "; Holm's rule at %.3g over the %zu statistics tested rejects none",
                   r->alpha, tested);
        for (int k = 0, first = 1; k < DL_COMPARE_NSTATS; k++)
            if (!isfinite(r->stat[k].p_emp)) {
                dl_appendf(t, ts, "%s%s", first ? "; not tested (no value): " : ", ",
                           r->stat[k].name);
                first = 0;
            }
        dl_appendf(t, ts, ".");
    }
}

/* ---- the run ------------------------------------------------------------------ */

static dl_status grow(dl_compare_rec **sims, size_t *cap, size_t want, dl_err *err)
{
    if (want <= *cap)
        return DL_OK;
    dl_compare_rec *n = realloc(*sims, want * sizeof *n);
    if (!n)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    memset(n + *cap, 0, (want - *cap) * sizeof *n);
    *sims = n;
    *cap = want;
    return DL_OK;
}

static int has_band(const dl_compare_config *c)
{
    return c->band_sd_lo > 0 && c->band_sd_hi > 0 && c->band_D_lo > 0 && c->band_D_hi > 0;
}

/* The observation as tested against the band (dl_compare_config): its sd
 * and D divided by the band's ratio nearest to them, its KS distance from
 * its velocities scaled by the sd's; ratio[] the ratios used (1: none). */
static void band_obs(const dl_compare_rec *obs, const dl_compare_result *r,
                     const dl_compare_rec *sims, size_t M, const dl_compare_config *c,
                     dl_compare_rec *t, double ratio[DL_COMPARE_NSTATS])
{
    *t = *obs;
    for (int k = 0; k < DL_COMPARE_NSTATS; k++)
        ratio[k] = 1.0;
    if (!has_band(c))
        return;
    double *w = malloc((M ? M : 1) * sizeof *w);
    const int which[2] = {DL_COMPARE_SD, DL_COMPARE_D};
    const double lo[2] = {c->band_sd_lo, c->band_D_lo}, hi[2] = {c->band_sd_hi, c->band_D_hi};
    for (int i = 0; w && i < 2; i++) {
        int k = which[i];
        size_t n = sim_values(sims, M, k, w);
        double o = obs->val[k];
        if (n < 3 || !(o > 0))
            continue;
        double q = o / gsl_stats_median_from_sorted_data(w, 1, n);
        ratio[k] = q < lo[i] ? lo[i] : q > hi[i] ? hi[i] : q;
        t->val[k] = o / ratio[k];
    }
    free(w);
    if (ratio[DL_COMPARE_SD] != 1.0 && r->obs.n_v > 0 && r->n_pool > 0) {
        double *v = malloc(r->obs.n_v * sizeof *v);
        if (v) {
            for (size_t j = 0; j < r->obs.n_v; j++)
                v[j] =
                    r->obs.v_cm_s[j] / ratio[DL_COMPARE_SD]; /* a positive scale keeps the order */
            t->val[DL_COMPARE_KS] = dl_compare_ks_distance(v, r->obs.n_v, r->pool_v, r->n_pool);
            ratio[DL_COMPARE_KS] = ratio[DL_COMPARE_SD];
            free(v);
        }
    }
}

/* Simulates in doubling rounds until Holm's decision is settled or
 * max_sims is reached; *M the recordings made. */
static dl_status sequential(const unsigned char *marked, size_t n_frames,
                            double dt_s, const dl_model *m, const dl_compare_config *c,
                            dl_compare_result *r, dl_compare_rec *obs, dl_compare_rec **sims,
                            size_t *M, dl_err *err)
{
    size_t max = c->max_sims ? c->max_sims : 4 * c->n_sims;
    if (max > 100000)
        max = 100000;
    if (max < c->n_sims)
        max = c->n_sims;
    size_t have = 0, cap = 0, want = c->n_sims;
    dl_status st = DL_OK;
    for (;;) {
        *M = have; /* what the caller frees, also after a failure */
        if ((st = grow(sims, &cap, want, err)) != DL_OK)
            return st;
        st = dl_compare_simulate(m, c->solver, marked, n_frames, dt_s, c, have, want, *sims + have,
                                 err);
        if (st != DL_OK)
            return st;
        dl_compare_rec_ks(*sims + have, want - have, r->pool_v, r->n_pool);
        have = want;
        size_t k[DL_COMPARE_NSTATS], Mi[DL_COMPARE_NSTATS];
        dl_compare_rec t;
        double ratio[DL_COMPARE_NSTATS];
        band_obs(obs, r, *sims, have, c, &t, ratio);
        dl_compare_test(&t, *sims, have, c->alpha, k, Mi, NULL, NULL);
        r->settled = dl_holm_settled(k, Mi, DL_COMPARE_NSTATS, c->alpha);
        if (r->settled || have >= max)
            break;
        want = 2 * have < max ? 2 * have : max;
    }
    *M = have;
    return DL_OK;
}

/* The simulated d(lag) bands and the velocity spread's scatter. */
static void sim_bands(dl_compare_result *r, const dl_compare_rec *sims, size_t M, double *v)
{
    size_t n = 0;
    for (size_t j = 0; j < M; j++)
        if (isfinite(sims[j].val[DL_COMPARE_SD]))
            v[n++] = sims[j].val[DL_COMPARE_SD];
    double mu = n > 1 ? gsl_stats_mean(v, 1, n) : (double)NAN;
    r->sd_cv = mu > 0 ? gsl_stats_sd(v, 1, n) / mu : (double)NAN;
    for (size_t k = 0; k < r->obs.K; k++) {
        n = 0;
        for (size_t j = 0; j < M; j++)
            if (isfinite(sims[j].d[k]))
                v[n++] = sims[j].d[k];
        qsort(v, n, sizeof *v, cmp_double);
        r->d_sim_median[k] = n ? gsl_stats_median_from_sorted_data(v, 1, n) : (double)NAN;
        r->d_sim_lo[k] = n ? gsl_stats_quantile_from_sorted_data(v, 1, n, 0.025) : (double)NAN;
        r->d_sim_hi[k] = n ? gsl_stats_quantile_from_sorted_data(v, 1, n, 0.975) : (double)NAN;
    }
}

static void fill_stats(dl_compare_result *r, const dl_compare_rec *obs, const dl_compare_rec *sims,
                       size_t M, const dl_compare_config *c)
{
    size_t k[DL_COMPARE_NSTATS], Mi[DL_COMPARE_NSTATS];
    double p[DL_COMPARE_NSTATS], ratio[DL_COMPARE_NSTATS];
    int rej[DL_COMPARE_NSTATS];
    dl_compare_rec t;
    band_obs(obs, r, sims, M, c, &t, ratio);
    dl_compare_test(&t, sims, M, c->alpha, k, Mi, p, rej);
    for (int s = 0; s < DL_COMPARE_NSTATS; s++) {
        dl_compare_stat *st = &r->stat[s];
        memset(st, 0, sizeof *st);
        st->obs_lo = st->obs_hi = NAN;
        st->name = stat_names[s];
        st->unit = stat_units[s];
        st->obs = obs->val[s];
        st->lo_bound = s == DL_COMPARE_MEAN ? -(double)INFINITY : 0.0;
        st->hi_bound = s == DL_COMPARE_KS ? 1.0 : (double)INFINITY;
        st->beyond = k[s];
        st->M = Mi[s];
        st->p_emp = p[s];
        st->reject = rej[s];
        describe(st, s, sims, M);
        st->band = ratio[s];
        st->band_lo = st->sim_lo;
        st->band_hi = st->sim_hi;
        if (has_band(c) && (s == DL_COMPARE_SD || s == DL_COMPARE_D)) {
            st->band_lo *= s == DL_COMPARE_SD ? c->band_sd_lo : c->band_D_lo;
            st->band_hi *= s == DL_COMPARE_SD ? c->band_sd_hi : c->band_D_hi;
        }
    }
}

dl_status dl_compare_run(const double *x_mm, const unsigned char *marked, size_t n_frames,
                         double frame_dt_s, const dl_model *model, const dl_compare_config *c,
                         dl_compare_result *r, dl_err *err)
{
    const dl_params *p = &model->params;
    memset(r, 0, sizeof *r);
    r->gamma_ratio = p->gamma_ratio;
    r->dt_TF = model->params.dt_TF;
    r->alpha = c->alpha;
    r->band = has_band(c);
    if (c->n_sims < 20 || c->n_sims > 100000)
        return dl_fail(err, DL_EINVAL, "%zu simulated recordings: allowed 20 to 100000",
                       c->n_sims);
    if (!(c->alpha > 0 && c->alpha < 1))
        return dl_fail(err, DL_EINVAL, "level %g: allowed between 0 and 1", c->alpha);
    dl_status st =
        dl_compare_recording_compute(x_mm, marked, n_frames, frame_dt_s, p, &r->obs, err);
    if (st != DL_OK)
        return st;
    if (r->obs.n_v < 2) {
        dl_compare_free(r);
        return dl_fail(err, DL_EINVAL, "fewer than two velocities (consecutive marked frames)");
    }
    /* the KS reference pool: recordings of their own streams */
    size_t P = c->pool_sims ? c->pool_sims : 25;
    dl_compare_rec *pool = calloc(P, sizeof *pool), *sims = NULL;
    dl_compare_rec obs;
    memset(&obs, 0, sizeof obs);
    size_t M = 0;
    if (!pool)
        st = dl_fail(err, DL_ENOMEM, "out of memory");
    if (st == DL_OK)
        st = dl_compare_simulate(model, c->solver, marked, n_frames, frame_dt_s, c,
                                 DL_COMPARE_POOL_STREAM, DL_COMPARE_POOL_STREAM + P, pool, err);
    if (st == DL_OK && !(r->pool_v = dl_compare_pool(pool, P, &r->n_pool)))
        st = dl_fail(err, DL_ENOMEM, "out of memory");
    dl_compare_rec_free(pool, P);
    free(pool);
    if (st == DL_OK) {
        obs.val[DL_COMPARE_SD] = r->obs.vel.sd;
        obs.val[DL_COMPARE_MEAN] = r->obs.vel.mean;
        obs.val[DL_COMPARE_D] = r->obs.D;
        obs.v = r->obs.v_cm_s;
        obs.n_v = r->obs.n_v;
        dl_compare_rec_ks(&obs, 1, r->pool_v, r->n_pool);
        obs.v = NULL;
        st = sequential(marked, n_frames, frame_dt_s, model, c, r, &obs, &sims, &M, err);
    }
    double *v = st == DL_OK ? malloc((M ? M : 1) * sizeof *v) : NULL;
    if (st == DL_OK && !v)
        st = dl_fail(err, DL_ENOMEM, "out of memory");
    if (st == DL_OK) {
        fill_stats(r, &obs, sims, M, c);
        st = observation_intervals(r, x_mm, marked, n_frames, frame_dt_s, p, c, err);
    }
    if (st == DL_OK) {
        r->M = M;
        r->M_start = c->n_sims;
        sim_bands(r, sims, M, v);
        double ne_obs = (double)r->obs.n_v / r->obs.vel_tau;
        double ne = ne_obs * (double)r->n_pool / (ne_obs + (double)r->n_pool);
        r->ks_p_asymptotic = dl_compare_ks_pvalue(r->stat[DL_COMPARE_KS].obs, ne);
        model_verdict(r);
    }
    free(v);
    dl_compare_rec_free(sims, M);
    free(sims);
    if (st != DL_OK)
        dl_compare_free(r);
    return st;
}
