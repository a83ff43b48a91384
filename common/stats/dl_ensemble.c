/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_ensemble.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <stdio.h>

#include <gsl/gsl_histogram.h>
#include <omp.h>

#include "dl_ckpt.h"
#include "dl_params.h"
#include "dl_jobs.h"
#include "dl_sampler.h"

void dl_ens_config_default(dl_ens_config *c, const dl_params *p)
{
    memset(c, 0, sizeof *c);
    c->solver = &dl_solver_paper;
    c->T_max = DL_PAPER_T_MAX;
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

/* How a record stores the fine histogram (pack below). */
enum { HIST_NONE = 0, HIST_SPARSE = 1, HIST_DENSE = 2 };

typedef struct slot {
    dl_status st;
    dl_err err;
    long impacts, snaps, unconverged;
    long work; /* gap evaluations */
    dl_moments vel;
    long zeros, outside;
    uint32_t *counts;   /* hist_bins (NULL when taken from a record: hist_rec) */
    const unsigned char *hist_rec; /* the record's histogram block, hist_mode/nnz */
    uint32_t hist_mode, hist_nnz;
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
        double dt = j->m->params.dt_TF;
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
    /* the exact solvers count their gap evaluations; a stepped one makes
     * one per step of its fixed grid over the run (its halvings, a few per
     * event, are left out) */
    o->work = s.cert.work + ((s.solver->caps & DL_SOLVER_STEPPED) && j->m->params.dt_TF > 0
                                 ? lround(c->T_max / j->m->params.dt_TF)
                                 : 0);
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
    r->work += s->work;
    r->unconverged += s->unconverged;
    if (c->velocities) {
        r->vel_start[i] = s->vel;
        dl_moments_merge(&r->vel, &s->vel);
        r->vel_zeros += s->zeros;
        r->hist_outside += s->outside;
        /* Only the bins a job filled: adding 0 leaves a bin's bits as they
         * are (counts are >= +0), so sparse and dense give the same result,
         * and the taking thread's cost does not grow with the bins. */
        const unsigned char *h = s->hist_rec;
        if (s->hist_mode == HIST_SPARSE) {
            for (uint32_t k = 0; k < s->hist_nnz; k++) {
                uint32_t b, n;
                memcpy(&b, h + 8 * (size_t)k, 4);
                memcpy(&n, h + 8 * (size_t)k + 4, 4);
                r->hist->bin[b] += (double)n;
            }
        } else {
            for (size_t b = 0; b < c->hist_bins; b++) {
                uint32_t n;
                memcpy(&n, h + 4 * b, 4);
                if (n)
                    r->hist->bin[b] += (double)n;
            }
        }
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

/* ---- jobs and records ---------------------------------------------------- */

/* An ensemble as a job list (dl_jobs.h): job = model g x start i, numbered
 * g * n_starts + i.  A record holds what the ordered reduction needs: the
 * counters, the velocity moments, the fine histogram (sparse: (bin, count)
 * pairs when shorter than the dense counts), d(T) at every sample time and
 * the residence summary, all copied bit for bit. */
typedef struct ens_ctx {
    const dl_ens_config *c;
    const dl_model *models;
    size_t n_models, n_starts;
    const double *x0;
    size_t K, bins;
    dl_ens_result *results;   /* rank 0 / in process: where records are taken */
    void *take_scratch;       /* one job's dense scratch for unpacking there */
    /* a worker's own copies (dl_ens_spec_open) */
    dl_ens_config own_c;
    dl_model *own_models;
    double *own_x0;
} ens_ctx;

static size_t rec_max(const ens_ctx *e)
{
    return 4 + 4 + sizeof(dl_err) + 5 * 8 + sizeof(dl_moments) + 8 + 4 * e->bins +
           2 * e->K * sizeof(double) + sizeof(dl_residence);
}

static size_t scratch_size(const ens_ctx *e)
{
    return e->bins * sizeof(uint32_t) + 2 * e->K * sizeof(double);
}

#define PUT(p, v) (memcpy((p), &(v), sizeof(v)), (p) += sizeof(v))
#define GET(p, v) (memcpy(&(v), (p), sizeof(v)), (p) += sizeof(v))

static size_t pack(const ens_ctx *e, const slot *s, unsigned char *rec)
{
    unsigned char *p = rec;
    uint32_t st = (uint32_t)s->st, elen = s->st != DL_OK ? (uint32_t)strlen(s->err.msg) : 0;
    PUT(p, st);
    PUT(p, elen);
    memcpy(p, s->err.msg, elen);
    p += elen;
    int64_t v[6] = {s->impacts, s->snaps, s->unconverged, s->zeros, s->outside, s->work};
    PUT(p, v);
    PUT(p, s->vel);
    if (e->bins) {
        uint32_t nnz = 0;
        for (size_t b = 0; b < e->bins; b++)
            nnz += s->counts[b] != 0;
        uint32_t mode = 2u * nnz < e->bins ? HIST_SPARSE : HIST_DENSE;
        PUT(p, mode);
        PUT(p, nnz);
        if (mode == HIST_DENSE) {
            memcpy(p, s->counts, e->bins * sizeof(uint32_t));
            p += e->bins * sizeof(uint32_t);
        } else {
            for (uint32_t b = 0; b < e->bins; b++)
                if (s->counts[b]) {
                    PUT(p, b);
                    PUT(p, s->counts[b]);
                }
        }
    }
    if (e->K) {
        memcpy(p, s->disp, e->K * sizeof(double));
        p += e->K * sizeof(double);
        memcpy(p, s->disp_code, e->K * sizeof(double));
        p += e->K * sizeof(double);
    }
    if (e->c->residence)
        PUT(p, s->res);
    return (size_t)(p - rec);
}

/* Inverse of pack into s (counts dense, zeroed first).  A record that does
 * not parse (a checkpoint from another build) is refused. */
static dl_status unpack(const ens_ctx *e, const unsigned char *rec, size_t len, slot *s,
                        dl_err *err)
{
    const unsigned char *p = rec, *end = rec + len;
#define NEED(n)                                                                               \
    do {                                                                                      \
        if ((size_t)(end - p) < (size_t)(n))                                                  \
            return dl_fail(err, DL_EINVAL, "ensemble: a job record is %zu bytes short", len); \
    } while (0)
    uint32_t st, elen;
    NEED(8);
    GET(p, st);
    GET(p, elen);
    if (elen >= sizeof s->err.msg)
        return dl_fail(err, DL_EINVAL, "ensemble: a job record has a bad error length");
    NEED(elen);
    s->st = (dl_status)st;
    memcpy(s->err.msg, p, elen);
    s->err.msg[elen] = '\0';
    p += elen;
    int64_t v[6];
    NEED(sizeof v + sizeof s->vel);
    GET(p, v);
    s->impacts = (long)v[0];
    s->snaps = (long)v[1];
    s->unconverged = (long)v[2];
    s->zeros = (long)v[3];
    s->outside = (long)v[4];
    s->work = (long)v[5];
    GET(p, s->vel);
    if (e->bins) {
        uint32_t mode, nnz;
        NEED(8);
        GET(p, mode);
        GET(p, nnz);
        size_t bytes = mode == HIST_DENSE ? e->bins * sizeof(uint32_t) : (size_t)nnz * 8;
        if (mode != HIST_DENSE && (mode != HIST_SPARSE || nnz > e->bins))
            return dl_fail(err, DL_EINVAL, "ensemble: a job record has no histogram");
        NEED(bytes);
        for (uint32_t k = 0; mode == HIST_SPARSE && k < nnz; k++) {
            uint32_t b;
            memcpy(&b, p + 8 * (size_t)k, 4);
            if (b >= e->bins)
                return dl_fail(err, DL_EINVAL, "ensemble: a job record names bin %u", b);
        }
        s->hist_rec = p;
        s->hist_mode = mode;
        s->hist_nnz = nnz;
        p += bytes;
    }
    if (e->K) {
        NEED(2 * e->K * sizeof(double));
        memcpy(s->disp, p, e->K * sizeof(double));
        p += e->K * sizeof(double);
        memcpy(s->disp_code, p, e->K * sizeof(double));
        p += e->K * sizeof(double);
    }
    if (e->c->residence) {
        NEED(sizeof s->res);
        GET(p, s->res);
    }
    if (p != end)
        return dl_fail(err, DL_EINVAL, "ensemble: a job record has %zu bytes too many",
                       (size_t)(end - p));
#undef NEED
    return DL_OK;
}

static void slot_bind(const ens_ctx *e, slot *s, void *scratch)
{
    memset(s, 0, sizeof *s);
    s->counts = e->bins ? scratch : NULL;
    double *d = (double *)((unsigned char *)scratch + e->bins * sizeof(uint32_t));
    s->disp = e->K ? d : NULL;
    s->disp_code = e->K ? d + e->K : NULL;
}

static size_t ens_run(void *user, size_t jid, void *scratch, unsigned char *rec)
{
    const ens_ctx *e = user;
    const dl_ens_config *c = e->c;
    size_t g = jid / e->n_starts, i = jid % e->n_starts;
    slot s;
    slot_bind(e, &s, scratch);
    if (e->bins)
        memset(s.counts, 0, e->bins * sizeof *s.counts);
    job j;
    memset(&j, 0, sizeof j);
    j.c = c;
    j.m = &e->models[g];
    j.x0 = e->x0[i];
    j.out = &s;
    j.cm_s_per_lambda =
        e->models[g].params.wavelength_mm / 10.0 / (c->vel_dT * e->models[g].derived.T_F_s);
    j.hist_w = (c->hist_hi - c->hist_lo) / (double)(e->bins ? e->bins : 1);
    run_job(&j, e->K);
    return pack(e, &s, rec);
}

static dl_status ens_take_rec(void *user, size_t jid, const unsigned char *rec, size_t len,
                              dl_err *err)
{
    const ens_ctx *e = user;
    slot s;
    slot_bind(e, &s, e->take_scratch);
    s.counts = NULL; /* the histogram is added from the record itself */
    dl_status st = unpack(e, rec, len, &s, err);
    if (st != DL_OK)
        return st;
    if (s.st != DL_OK) {
        if (err)
            *err = s.err;
        return s.st;
    }
    reduce(&e->results[jid / e->n_starts], e->c, jid % e->n_starts, &s, e->K);
    return DL_OK;
}

/* ---- the specification a worker rank rebuilds the jobs from ------------- */

typedef struct spec_buf {
    unsigned char *p;
    size_t n, cap;
    int failed;
} spec_buf;

static void spec_put(spec_buf *b, const void *v, size_t n)
{
    if (b->failed)
        return;
    if (b->n + n > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->n + n)
            cap *= 2;
        unsigned char *q = realloc(b->p, cap);
        if (!q) {
            b->failed = 1;
            return;
        }
        b->p = q;
        b->cap = cap;
    }
    memcpy(b->p + b->n, v, n);
    b->n += n;
}

static void spec_put_name(spec_buf *b, const char *name)
{
    char buf[64] = {0};
    if (name)
        snprintf(buf, sizeof buf, "%s", name);
    spec_put(b, buf, sizeof buf);
}

#define DL_ENS_SPEC_MAGIC 0x31534e45u /* "ENS1" */

/* Same binary on every rank (one program launched N times): the structs go
 * as bytes, with the pointers (solver, law, callbacks) sent by name. */
static int spec_build(const ens_ctx *e, spec_buf *b)
{
    memset(b, 0, sizeof *b);
    uint32_t magic = DL_ENS_SPEC_MAGIC;
    uint64_t nm = e->n_models, ns = e->n_starts;
    dl_ens_config c = *e->c;
    spec_put(b, &magic, sizeof magic);
    spec_put_name(b, c.solver ? c.solver->name : NULL);
    c.solver = NULL;
    c.progress = NULL;
    c.progress_user = NULL;
    c.checkpoint = NULL;
    c.command = NULL;
    c.ckpt_resumed = NULL;
    c.threads = 0; /* each rank its own (sent with the hand-out) */
    c.chunk = 0;
    spec_put(b, &c, sizeof c);
    spec_put(b, &nm, sizeof nm);
    spec_put(b, &ns, sizeof ns);
    for (size_t g = 0; g < e->n_models; g++) {
        dl_model m = e->models[g];
        spec_put_name(b, m.law ? m.law->name : NULL);
        m.law = NULL;
        spec_put(b, &m, sizeof m);
    }
    spec_put(b, e->x0, e->n_starts * sizeof *e->x0);
    return b->failed ? -1 : 0;
}

struct dl_ens_spec_state {
    ens_ctx e;
};

static dl_status spec_name(const unsigned char **p, const unsigned char *end, char *name,
                           dl_err *err)
{
    if (end - *p < 64)
        return dl_fail(err, DL_EINVAL, "ensemble spec: truncated");
    memcpy(name, *p, 64);
    name[63] = '\0';
    *p += 64;
    return DL_OK;
}

dl_status dl_ens_spec_open(const void *spec, size_t len, dl_jobs *js, dl_ens_spec_state **out,
                           dl_err *err)
{
    *out = NULL;
    const unsigned char *p = spec, *end = p + len;
    uint32_t magic;
    char name[64];
    uint64_t nm, ns;
    if (len < sizeof magic + 64 + sizeof(dl_ens_config) + 16)
        return dl_fail(err, DL_EINVAL, "ensemble spec: %zu bytes is too short", len);
    GET(p, magic);
    if (magic != DL_ENS_SPEC_MAGIC)
        return dl_fail(err, DL_EINVAL, "ensemble spec: bad magic (another droplab build?)");
    dl_ens_spec_state *s = calloc(1, sizeof *s);
    if (!s)
        return dl_fail(err, DL_ENOMEM, "ensemble spec: out of memory");
    ens_ctx *e = &s->e;
    dl_status st = spec_name(&p, end, name, err);
    if (st != DL_OK)
        goto fail;
    GET(p, e->own_c);
    e->own_c.solver = name[0] ? dl_solver_find(name) : NULL;
    if (name[0] && !e->own_c.solver) {
        st = dl_fail(err, DL_EINVAL, "ensemble spec: unknown solver '%s'", name);
        goto fail;
    }
    GET(p, nm);
    GET(p, ns);
    if (nm == 0 || ns == 0 || nm > SIZE_MAX / sizeof(dl_model) ||
        (size_t)(end - p) != nm * (64 + sizeof(dl_model)) + ns * sizeof(double)) {
        st = dl_fail(err, DL_EINVAL, "ensemble spec: sizes do not match");
        goto fail;
    }
    e->own_models = malloc(nm * sizeof *e->own_models);
    e->own_x0 = malloc(ns * sizeof *e->own_x0);
    if (!e->own_models || !e->own_x0) {
        st = dl_fail(err, DL_ENOMEM, "ensemble spec: out of memory");
        goto fail;
    }
    for (size_t g = 0; g < nm; g++) {
        if ((st = spec_name(&p, end, name, err)) != DL_OK)
            goto fail;
        GET(p, e->own_models[g]);
        e->own_models[g].law = name[0] ? dl_law_find(name) : NULL;
        if (name[0] && !e->own_models[g].law) {
            st = dl_fail(err, DL_EINVAL, "ensemble spec: unknown law '%s'", name);
            goto fail;
        }
    }
    memcpy(e->own_x0, p, ns * sizeof *e->own_x0);
    e->c = &e->own_c;
    e->models = e->own_models;
    e->x0 = e->own_x0;
    e->n_models = nm;
    e->n_starts = ns;
    e->K = dl_ens_disp_count(e->c);
    e->bins = e->c->velocities ? e->c->hist_bins : 0;
    memset(js, 0, sizeof *js);
    js->n = nm * ns;
    js->rec_max = rec_max(e);
    js->scratch = scratch_size(e);
    js->run = ens_run;
    js->user = e;
    *out = s;
    return DL_OK;
fail:
    dl_ens_spec_close(s);
    return st;
}

void dl_ens_spec_close(dl_ens_spec_state *s)
{
    if (!s)
        return;
    free(s->e.own_models);
    free(s->e.own_x0);
    free(s);
}

/* ---- the ensemble -------------------------------------------------------- */

dl_status dl_ens_run(const dl_ens_config *c, const dl_model *models, size_t n_models,
                          const double *x0, size_t n_starts, dl_ens_result *results,
                          dl_err *err)
{
    if (results)
        for (size_t g = 0; g < n_models; g++)
            memset(&results[g], 0, sizeof results[g]);
    if (c->ckpt_resumed)
        *c->ckpt_resumed = 0;
    dl_status st = check_config(c, n_models, n_starts, err);
    if (st != DL_OK)
        return st;
    size_t K = dl_ens_disp_count(c);
    for (size_t g = 0; g < n_models; g++)
        if ((st = result_alloc(&results[g], c, &models[g], x0, n_starts, K, err)) != DL_OK)
            return st;

    ens_ctx e;
    memset(&e, 0, sizeof e);
    e.c = c;
    e.models = models;
    e.n_models = n_models;
    e.n_starts = n_starts;
    e.x0 = x0;
    e.K = K;
    e.bins = c->velocities ? c->hist_bins : 0;
    e.results = results;
    size_t total = n_models * n_starts;
    int threads = c->threads > 0 ? c->threads : omp_get_max_threads();
    /* The block's records (a dense histogram and two displacement rows per
     * job at most) are held to about 64 MB, so that a very long run (large
     * K) uses smaller blocks instead of more memory; at least 4 jobs per
     * thread keep the threads busy. */
    size_t per_job = rec_max(&e);
    size_t chunk = c->chunk ? c->chunk : 256;
    size_t fit = ((size_t)64 << 20) / per_job, floor_jobs = 4 * (size_t)threads;
    if (!c->chunk && chunk > fit)
        chunk = fit > floor_jobs ? fit : floor_jobs;
    if (chunk > total)
        chunk = total;

    e.take_scratch = malloc(scratch_size(&e) ? scratch_size(&e) : 1);
    spec_buf spec = {0};
    char *man = NULL;
    dl_ckpt *ck = NULL;
    if (!e.take_scratch || spec_build(&e, &spec) != 0) {
        st = dl_fail(err, DL_ENOMEM, "ensemble: out of memory");
        goto done;
    }
    if (c->checkpoint) {
        if (!(man = dl_ckpt_manifest(c, models, n_models, x0, n_starts))) {
            st = dl_fail(err, DL_ENOMEM, "ensemble: out of memory");
            goto done;
        }
        if ((st = dl_ckpt_open(&ck, c->checkpoint, man, total, per_job, err)) != DL_OK)
            goto done;
        if (c->ckpt_resumed)
            *c->ckpt_resumed = dl_ckpt_resumed(ck);
    }
    dl_jobs js = {total,      per_job, scratch_size(&e), ens_run, ens_take_rec,
                  &e,         spec.p,  spec.n};
    dl_jobs_opts o = {c->threads, chunk, ck, c->progress, c->progress_user};
    st = dl_jobs_execute(&js, &o, err);
done:
    dl_ckpt_close(ck);
    free(spec.p);
    free(man);
    free(e.take_scratch);
    return st;
}
