/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_ensemble.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_histogram.h>
#include <omp.h>

#include "dl_sampler.h"

void dl_ens_config_default(dl_ens_config *c, const dl_params *p)
{
    memset(c, 0, sizeof *c);
    c->solver = &dl_solver_paper;
    c->T_max = 80.0;
    c->vel_dT = dl_s_to_T(p, 1.0 / 30.0);
    c->paper_sampling = 1;
    c->drop_zeros = 1;
    c->hist_lo = -60.0;
    c->hist_hi = 60.0;
    c->hist_bins = 12000;
    c->disp_dT = 1.0;
    c->tail = 20;
    c->site_radius = 0.5;
}

void dl_ens_config_sampling(dl_ens_config *c, const dl_solver *solver, const dl_model *m)
{
    c->paper_sampling = solver && (solver->caps & DL_SOLVER_STEPPED);
    c->drop_zeros = m->shadowing != DL_SHADOW_STICK;
}

/* Samples per trajectory at most: beyond, the counts and buffers overflow
 * long before the run would end. */
#define DL_ENS_MAX_SAMPLES 1e8

size_t dl_ens_disp_count(const dl_ens_config *c)
{
    if (!(c->disp_dT > 0.0))
        return 0;
    const double n = floor(c->T_max / c->disp_dT * (1.0 + 1e-9));
    return n <= DL_ENS_MAX_SAMPLES ? (size_t)n : 0; /* 0: refused by check_config */
}

void dl_starts_histogram(double *x0, size_t n)
{
    for (size_t k = 0; k < n; k++)
        x0[k] = (double)(k + 1) / (double)(n + 1);
}

void dl_starts_diffusion(double *x0, size_t n)
{
    for (size_t k = 0; k < n; k++)
        x0[k] = (double)k / (double)n;
}

/* ---- one job ------------------------------------------------------------- */

typedef struct slot {
    dl_status st;
    dl_err err;
    long impacts, snaps, unconverged;
    dl_moments vel;
    long zeros, outside;
    uint32_t *counts;   /* hist_bins */
    double *disp;       /* K */
    double *disp_code;  /* K */
    dl_residence res;
} slot;

typedef struct job {
    const dl_ens_config *c;
    const dl_model *m;
    double x0;
    slot *out;
    /* velocity sampling */
    dl_sampler vs;
    dl_launch next;     /* the event that ends the flight in progress */
    double x_prev;
    double cm_s_per_lambda; /* velocity for a displacement of one lambda_F per sample, cm/s */
    double hist_w;
    /* diffusion sampling */
    dl_sampler ds;
} job;

static void on_velocity_sample(void *user, long k, dl_time T, double x)
{
    job *j = user;
    const dl_ens_config *c = j->c;
    if (c->paper_sampling) {
        /* The author's code saw positions only on its search grid t = n dt
         * since launch: take the first grid point at or after the boundary
         * (the 1e-9 slack keeps a boundary that falls on a grid point there
         * despite rounding).  Past the end of the flight that point is the
         * next launch itself. */
        const dl_launch *L = &j->vs.flight;
        double dt = j->m->dt;
        double steps = ceil(dl_time_diff(T, L->T) / dt - 1e-9);
        dl_time Ts = dl_time_add(L->T, steps * dt);
        if (dl_time_cmp(Ts, j->next.T) >= 0)
            x = j->next.x;
        else if (j->m->drag != 0.0)
            x = dl_xi(j->m, L, steps * dt);
        else
            x = L->x + L->vx * steps * dt; /* this rounding order, as always */
    }
    if (k > 0) {
        double v = (x - j->x_prev) * j->cm_s_per_lambda;
        if (c->drop_zeros && v == 0.0) {
            j->out->zeros++;
        } else {
            dl_moments_add(&j->out->vel, v);
            double b = floor((v - c->hist_lo) / j->hist_w);
            if (b >= 0.0 && b < (double)c->hist_bins)
                j->out->counts[(size_t)b]++;
            else
                j->out->outside++;
        }
    }
    j->x_prev = x;
}

static void on_disp_sample(void *user, long k, dl_time T, double x)
{
    (void)T;
    job *j = user;
    j->out->disp[k] = x - j->x0;
    /* the flight in progress began at the last event at or before T */
    j->out->disp_code[k] = j->ds.flight.x - j->x0;
}

static void run_job(job *j, size_t K)
{
    const dl_ens_config *c = j->c;
    slot *o = j->out;
    dl_sim s;
    dl_time T0 = dl_time_make(0.0), T_end = dl_time_make(c->T_max);
    dl_sim_start(&s, j->m, c->solver, j->x0, T0);
    if (c->velocities) {
        dl_sampler_init(&j->vs, T0, c->vel_dT, &s.cur);
        if (j->m->drag != 0.0)
            j->vs.m = j->m;
        j->x_prev = j->x0;
    }
    if (K) {
        dl_sampler_init(&j->ds, dl_time_make(c->disp_dT), c->disp_dT, &s.cur);
        if (j->m->drag != 0.0)
            j->ds.m = j->m;
    }
    if (c->residence) {
        dl_residence_init(&o->res, c->site_radius);
        dl_residence_add(&o->res, 0.0, j->x0);
    }
    /* The next sample times: most events (shadowing snaps) fall between
     * two samples and need only the flight updated. */
    dl_time v_next = c->velocities ? dl_sampler_time(&j->vs, 0) : T_end;
    dl_time d_next = K ? dl_sampler_time(&j->ds, 0) : T_end;
    dl_event ev;
    for (;;) {
        o->st = dl_sim_next(&s, &ev, &o->err);
        if (o->st != DL_OK) {
            dl_err_prefix(&o->err, "gamma/gamma_F = %.6g, x0 = %.6g: ", j->m->params.gamma_ratio,
                          j->x0);
            return;
        }
        j->next = ev.state;
        if (dl_time_cmp(ev.state.T, T_end) > 0)
            break;
        if (c->velocities) {
            if (dl_time_cmp(v_next, ev.state.T) < 0) {
                dl_sampler_event(&j->vs, &ev.state, on_velocity_sample, j);
                v_next = dl_sampler_time(&j->vs, j->vs.k);
            } else {
                j->vs.flight = ev.state;
            }
        }
        if (K) {
            if (dl_time_cmp(d_next, ev.state.T) < 0) {
                dl_sampler_event(&j->ds, &ev.state, on_disp_sample, j);
                d_next = dl_sampler_time(&j->ds, j->ds.k);
            } else {
                j->ds.flight = ev.state;
            }
        }
        if (c->residence)
            dl_residence_add(&o->res, dl_time_to_double(ev.state.T), ev.state.x);
    }
    /* `next` is now the first event after T_end: it closes the last flight */
    if (c->velocities)
        dl_sampler_advance(&j->vs, T_end, 1, on_velocity_sample, j);
    if (K)
        dl_sampler_advance(&j->ds, T_end, 1, on_disp_sample, j);
    if (c->residence)
        dl_residence_end(&o->res, c->T_max);
    o->impacts = s.impacts;
    o->snaps = s.snaps;
    o->unconverged = s.unconverged;
}

/* ---- the ensemble -------------------------------------------------------- */

void dl_ens_result_free(dl_ens_result *r)
{
    free(r->x0);
    free(r->vel_start);
    if (r->hist)
        gsl_histogram_free(r->hist);
    dl_diffusion_free(&r->diff);
    free(r->tail_disp);
    free(r->tail_disp_code);
    free(r->paths);
    free(r->res);
    memset(r, 0, sizeof *r);
}

static dl_status check_config(const dl_ens_config *c, size_t n_models, size_t n_starts,
                              dl_err *err)
{
    if (n_models == 0)
        return dl_fail(err, DL_EINVAL, "ensemble: no parameter values (an empty gamma range?)");
    if (n_starts == 0)
        return dl_fail(err, DL_EINVAL, "ensemble: no starts: the number of starts must be >= 1");
    if (!(c->T_max > 0.0 && c->T_max <= 1e9))
        return dl_fail(err, DL_EINVAL, "ensemble: T_max = %g: allowed (0, 1e9] T_F", c->T_max);
    if (c->velocities) {
        if (!(c->vel_dT > 0.0) || !(c->T_max / c->vel_dT <= DL_ENS_MAX_SAMPLES))
            return dl_fail(err, DL_EINVAL,
                           "ensemble: velocity sample interval %g T_F: must be > 0 and give at "
                           "most %g samples over T_max = %g",
                           c->vel_dT, DL_ENS_MAX_SAMPLES, c->T_max);
        if (c->hist_bins == 0 || !(c->hist_hi > c->hist_lo))
            return dl_fail(err, DL_EINVAL, "ensemble: histogram [%g, %g) with %zu bins is empty",
                           c->hist_lo, c->hist_hi, c->hist_bins);
    }
    if (c->disp_dT < 0.0 || (c->disp_dT > 0.0 && dl_ens_disp_count(c) == 0))
        return dl_fail(err, DL_EINVAL,
                       "ensemble: diffusion sample interval %g T_F: allowed (0, T_max = %g], "
                       "at most %g samples",
                       c->disp_dT, c->T_max, DL_ENS_MAX_SAMPLES);
    if (c->residence && !(c->site_radius > 0.0))
        return dl_fail(err, DL_EINVAL, "ensemble: site radius %g: must be > 0", c->site_radius);
    return DL_OK;
}

static dl_status result_alloc(dl_ens_result *r, const dl_ens_config *c, const dl_model *m,
                              const double *x0, size_t N, size_t K, dl_err *err)
{
    memset(r, 0, sizeof *r);
    r->gamma_ratio = m->params.gamma_ratio;
    r->n_starts = N;
    r->T_max = c->T_max;
    r->x0 = malloc(N * sizeof *r->x0);
    if (!r->x0)
        goto nomem;
    memcpy(r->x0, x0, N * sizeof *x0);
    dl_moments_init(&r->vel);
    if (c->velocities) {
        r->vel_start = calloc(N, sizeof *r->vel_start);
        r->hist = gsl_histogram_alloc(c->hist_bins);
        if (!r->vel_start || !r->hist)
            goto nomem;
        gsl_histogram_set_ranges_uniform(r->hist, c->hist_lo, c->hist_hi);
    }
    if (K) {
        double *T = malloc(K * sizeof *T);
        if (!T)
            goto nomem;
        for (size_t k = 0; k < K; k++)
            T[k] = (double)(k + 1) * c->disp_dT;
        dl_status st = dl_diffusion_init(&r->diff, K, T, err);
        free(T);
        if (st != DL_OK)
            return st;
        r->tail = c->tail == 0 || c->tail > K ? K : c->tail;
        r->tail_disp = malloc(N * r->tail * sizeof *r->tail_disp);
        r->tail_disp_code = malloc(N * r->tail * sizeof *r->tail_disp_code);
        if (!r->tail_disp || !r->tail_disp_code)
            goto nomem;
        if (c->keep_paths && !(r->paths = malloc(N * K * sizeof *r->paths)))
            goto nomem;
    }
    if (c->residence && !(r->res = calloc(N, sizeof *r->res)))
        goto nomem;
    return DL_OK;
nomem:
    return dl_fail(err, DL_ENOMEM, "ensemble: out of memory for %zu starts", N);
}

static void reduce(dl_ens_result *r, const dl_ens_config *c, size_t i, const slot *s, size_t K)
{
    r->impacts += s->impacts;
    r->snaps += s->snaps;
    r->unconverged += s->unconverged;
    if (c->velocities) {
        r->vel_start[i] = s->vel;
        dl_moments_merge(&r->vel, &s->vel);
        r->vel_zeros += s->zeros;
        r->hist_outside += s->outside;
        for (size_t b = 0; b < c->hist_bins; b++)
            r->hist->bin[b] += (double)s->counts[b];
    }
    if (K) {
        dl_diffusion_add(&r->diff, s->disp, s->disp_code);
        memcpy(r->tail_disp + i * r->tail, s->disp + (K - r->tail), r->tail * sizeof(double));
        memcpy(r->tail_disp_code + i * r->tail, s->disp_code + (K - r->tail),
               r->tail * sizeof(double));
        if (r->paths)
            memcpy(r->paths + i * K, s->disp, K * sizeof(double));
    }
    if (c->residence) {
        dl_regime_rule rule;
        dl_regime_rule_default(&rule);
        r->res[i] = s->res;
        r->regime_count[dl_regime_classify(&s->res, c->T_max, &rule)]++;
    }
}

dl_status dl_ensemble_run(const dl_ens_config *c, const dl_model *models, size_t n_models,
                          const double *x0, size_t n_starts, dl_ens_result *results,
                          dl_err *err)
{
    if (results)
        for (size_t g = 0; g < n_models; g++)
            memset(&results[g], 0, sizeof results[g]);
    dl_status st = check_config(c, n_models, n_starts, err);
    if (st != DL_OK)
        return st;
    size_t K = dl_ens_disp_count(c);
    for (size_t g = 0; g < n_models; g++)
        if ((st = result_alloc(&results[g], c, &models[g], x0, n_starts, K, err)) != DL_OK)
            return st;

    size_t total = n_models * n_starts;
    size_t bins = c->velocities ? c->hist_bins : 0;
    int threads = c->threads > 0 ? c->threads : omp_get_max_threads();
    /* The block's scratch (histogram counts and two displacement rows per
     * job) is held to about 64 MB, so that a very long run (large K) uses
     * smaller blocks instead of more memory; at least 4 jobs per thread keep
     * the threads busy. */
    size_t per_job = bins * sizeof(uint32_t) + 2 * K * sizeof(double) + 1;
    size_t chunk = c->chunk ? c->chunk : 256;
    size_t fit = ((size_t)64 << 20) / per_job, floor_jobs = 4 * (size_t)threads;
    if (!c->chunk && chunk > fit)
        chunk = fit > floor_jobs ? fit : floor_jobs;
    if (chunk > total)
        chunk = total;
    slot *slots = calloc(chunk, sizeof *slots);
    uint32_t *counts = bins ? malloc(chunk * bins * sizeof *counts) : NULL;
    double *disp = K ? malloc(2 * chunk * K * sizeof *disp) : NULL;
    if (!slots || (bins && !counts) || (K && !disp)) {
        free(slots);
        free(counts);
        free(disp);
        return dl_fail(err, DL_ENOMEM, "ensemble: out of memory for a block of %zu jobs", chunk);
    }
    st = DL_OK;
    for (size_t first = 0; first < total && st == DL_OK; first += chunk) {
        size_t n = total - first < chunk ? total - first : chunk;
        if (bins)
            memset(counts, 0, n * bins * sizeof *counts);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
        for (size_t q = 0; q < n; q++) {
            size_t jid = first + q, g = jid / n_starts, i = jid % n_starts;
            slot *s = &slots[q];
            memset(s, 0, sizeof *s);
            s->counts = bins ? counts + q * bins : NULL;
            s->disp = K ? disp + 2 * q * K : NULL;
            s->disp_code = K ? disp + (2 * q + 1) * K : NULL;
            job j;
            memset(&j, 0, sizeof j);
            j.c = c;
            j.m = &models[g];
            j.x0 = x0[i];
            j.out = s;
            j.cm_s_per_lambda = models[g].params.wavelength_mm / 10.0 /
                                (c->vel_dT * models[g].derived.T_F_s);
            j.hist_w = (c->hist_hi - c->hist_lo) / (double)(bins ? bins : 1);
            run_job(&j, K);
        }
        for (size_t q = 0; q < n && st == DL_OK; q++) {
            size_t jid = first + q;
            if (slots[q].st != DL_OK) {
                st = slots[q].st;
                if (err)
                    *err = slots[q].err;
                break;
            }
            reduce(&results[jid / n_starts], c, jid % n_starts, &slots[q], K);
        }
        if (c->progress)
            c->progress(c->progress_user, first + n, total);
    }
    free(slots);
    free(counts);
    free(disp);
    return st;
}

/* ---- bootstrap over starts ----------------------------------------------- */

typedef struct vel_boot {
    const dl_ens_result *r;
    int want_sd;
} vel_boot;

static double vel_stat(void *user, const size_t *idx, size_t n)
{
    const vel_boot *b = user;
    dl_moments m;
    dl_moments_init(&m);
    for (size_t i = 0; i < n; i++)
        dl_moments_merge(&m, &b->r->vel_start[idx[i]]);
    if (!b->want_sd)
        return m.n > 0.0 ? m.mean : nan("");
    return m.n > 1.0 ? sqrt(m.M2 / (m.n - 1.0)) : nan("");
}

dl_status dl_ens_boot_velocity_sd(const dl_ens_result *r, long reps, double level,
                                  unsigned long seed, dl_interval *out, dl_err *err)
{
    if (!r->vel_start)
        return dl_fail(err, DL_EINVAL, "bootstrap: no velocities were collected");
    vel_boot b = {r, 1};
    return dl_bootstrap(r->n_starts, vel_stat, &b, reps, level, seed, out, err);
}

dl_status dl_ens_boot_velocity_mean(const dl_ens_result *r, long reps, double level,
                                    unsigned long seed, dl_interval *out, dl_err *err)
{
    if (!r->vel_start)
        return dl_fail(err, DL_EINVAL, "bootstrap: no velocities were collected");
    vel_boot b = {r, 0};
    return dl_bootstrap(r->n_starts, vel_stat, &b, reps, level, seed, out, err);
}

typedef struct D_boot {
    const dl_ens_result *r;
    dl_dconv c;
} D_boot;

static double D_stat(void *user, const size_t *idx, size_t n)
{
    const D_boot *b = user;
    const dl_ens_result *r = b->r;
    return dl_D_from_tail(b->c == DL_DCONV_PAPER ? r->tail_disp : r->tail_disp_code, r->tail,
                          idx, n, r->diff.T + (r->diff.K - r->tail), r->tail, b->c);
}

dl_status dl_ens_boot_D(const dl_ens_result *r, dl_dconv c, long reps, double level,
                        unsigned long seed, dl_interval *out, dl_err *err)
{
    if (!r->tail_disp)
        return dl_fail(err, DL_EINVAL, "bootstrap: no displacements were collected");
    D_boot b = {r, c};
    return dl_bootstrap(r->n_starts, D_stat, &b, reps, level, seed, out, err);
}

const char *dl_ens_stat_name(dl_ens_stat_kind k)
{
    static const char *const names[] = {"velocity_sd_cm_per_s", "velocity_excess_kurtosis",
                                        "D_lambda2_per_TF"};
    return (unsigned)k < DL_STAT_COUNT ? names[k] : "?";
}

double dl_ens_stat(const dl_ens_result *r, dl_ens_stat_kind k, const size_t *idx, size_t n)
{
    if (k == DL_STAT_D)
        return r->tail_disp ? dl_D_from_tail(r->tail_disp, r->tail, idx, n,
                                             r->diff.T + (r->diff.K - r->tail), r->tail,
                                             DL_DCONV_PAPER)
                            : nan("");
    if (!r->vel_start)
        return nan("");
    dl_moments m;
    dl_moments_init(&m);
    for (size_t i = 0; i < n; i++)
        dl_moments_merge(&m, &r->vel_start[idx[i]]);
    dl_summary s;
    dl_moments_summary(&m, &s);
    return k == DL_STAT_VEL_SD ? s.sd : s.kurtosis;
}

typedef struct stat_boot {
    const dl_ens_result *a, *b;
    dl_ens_stat_kind k;
} stat_boot;

static double one_stat(void *user, const size_t *idx, size_t n)
{
    const stat_boot *sb = user;
    return dl_ens_stat(sb->a, sb->k, idx, n);
}

static double reldiff_stat(void *user, const size_t *idx, size_t n)
{
    const stat_boot *sb = user;
    const double a = dl_ens_stat(sb->a, sb->k, idx, n), b = dl_ens_stat(sb->b, sb->k, idx, n);
    return (a - b) / b;
}

dl_status dl_ens_boot_stat(const dl_ens_result *r, dl_ens_stat_kind k, long reps, double level,
                           unsigned long seed, dl_interval *out, dl_err *err)
{
    stat_boot sb = {r, NULL, k};
    return dl_bootstrap(r->n_starts, one_stat, &sb, reps, level, seed, out, err);
}

dl_status dl_ens_boot_reldiff(const dl_ens_result *a, const dl_ens_result *b,
                              dl_ens_stat_kind k, long reps, double level, unsigned long seed,
                              dl_interval *out, dl_err *err)
{
    if (a->n_starts != b->n_starts)
        return dl_fail(err, DL_EINVAL,
                       "paired bootstrap: the ensembles have %zu and %zu starts (the same "
                       "starts are needed)",
                       a->n_starts, b->n_starts);
    for (size_t i = 0; i < a->n_starts; i++)
        if (a->x0[i] != b->x0[i])
            return dl_fail(err, DL_EINVAL, "paired bootstrap: start %zu differs (%.17g, %.17g)",
                           i, a->x0[i], b->x0[i]);
    stat_boot sb = {a, b, k};
    return dl_bootstrap(a->n_starts, reldiff_stat, &sb, reps, level, seed, out, err);
}

dl_regime dl_ens_regime(const dl_ens_result *r, const dl_regime_rule *rule, double *tau_w)
{
    double s1 = 0.0, s2 = 0.0;
    long trapped = 0;
    for (size_t i = 0; r->res && i < r->n_starts; i++) {
        s1 += r->res[i].sum_t;
        s2 += r->res[i].sum_t2;
        trapped += dl_regime_classify(&r->res[i], r->T_max, rule) == DL_REGIME_TRAPPED;
    }
    double w = s1 > 0.0 ? s2 / s1 : nan("");
    if (tau_w)
        *tau_w = w;
    if (2 * trapped > (long)r->n_starts)
        return DL_REGIME_TRAPPED;
    return w > rule->tau_c ? DL_REGIME_CONFINED : DL_REGIME_ERRATIC;
}
