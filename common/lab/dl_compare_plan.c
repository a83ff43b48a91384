/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* How long to film: the power of the comparison from simulated recordings
 * (compare --plan). */
#include "dl_compare.h"

#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Streams of the recordings a power run makes: the hypothesis's test
 * recordings at j < TRUTH_STREAM (as compare makes them), its pool at
 * DL_COMPARE_POOL_STREAM, the truth's recordings from TRUTH_STREAM on. */
#define TRUTH_STREAM 300000u

/* How many of the films tr[0..n) Holm rejects, each against its own M
 * references drawn without replacement from ref[0..R): one shared set
 * would make every film's decision hang on where that set's extremes fell
 * (measured: 0.59 against 0.36 from independent sets at one pair). */
static size_t rejections(const dl_compare_rec *tr, size_t n, const dl_compare_rec *ref, size_t R,
                         size_t M, double alpha, unsigned long seed, dl_err *err, int *failed)
{
    size_t *idx = malloc(R * sizeof *idx);
    dl_compare_rec *pick = malloc(M * sizeof *pick);
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    size_t rej = 0;
    *failed = !idx || !pick || !g;
    if (*failed)
        dl_fail(err, DL_ENOMEM, "out of memory");
    for (size_t i = 0; !*failed && i < n; i++) {
        if (i == 0)
            gsl_rng_set(g, seed * 7717ul + 3);
        for (size_t j = 0; j < R; j++)
            idx[j] = j;
        for (size_t j = 0; j < M; j++) {
            size_t s = j + (size_t)gsl_rng_uniform_int(g, R - j), t = idx[j];
            idx[j] = idx[s];
            idx[s] = t;
            pick[j] = ref[idx[j]];
        }
        rej += (size_t)dl_compare_test(&tr[i], pick, M, alpha, NULL, NULL, NULL, NULL);
    }
    free(idx);
    free(pick);
    if (g)
        gsl_rng_free(g);
    return rej;
}

dl_status dl_compare_power(const dl_compare_plan_case *pc, double fps, size_t n_frames, size_t reps,
                           const dl_compare_config *c, double *power, double *se, dl_err *err)
{
    *power = *se = NAN;
    if (n_frames < 10 || !(fps > 0) || reps < 1 || c->n_sims < 20)
        return dl_fail(err, DL_EINVAL,
                       "power: %zu frames at %g fps, %zu recordings, %zu simulations", n_frames,
                       fps, reps, c->n_sims);
    double dt = 1.0 / fps;
    size_t M = c->n_sims, P = c->pool_sims ? c->pool_sims : 25, R = 2 * M;
    unsigned char *mk = malloc(n_frames);
    dl_compare_rec *hyp = calloc(R, sizeof *hyp), *pool = calloc(P, sizeof *pool);
    dl_compare_rec *tr = calloc(reps, sizeof *tr);
    double *pv = NULL;
    size_t np = 0, got_h = 0, got_p = 0, got_t = 0;
    dl_status st = DL_OK;
    if (!mk || !hyp || !pool || !tr)
        st = dl_fail(err, DL_ENOMEM, "out of memory");
    if (st == DL_OK) {
        memset(mk, 1, n_frames);
        st = dl_compare_simulate(pc->hyp, pc->hyp_solver, mk, n_frames, dt, c,
                                 DL_COMPARE_POOL_STREAM, DL_COMPARE_POOL_STREAM + P, pool, err);
        got_p = st == DL_OK ? P : 0;
    }
    if (st == DL_OK && !(pv = dl_compare_pool(pool, P, &np)))
        st = dl_fail(err, DL_ENOMEM, "out of memory");
    if (st == DL_OK) {
        st = dl_compare_simulate(pc->hyp, pc->hyp_solver, mk, n_frames, dt, c, 0, R, hyp, err);
        got_h = st == DL_OK ? R : 0;
    }
    if (st == DL_OK) {
        st = dl_compare_simulate(pc->truth, pc->truth_solver, mk, n_frames, dt, c, TRUTH_STREAM,
                                 TRUTH_STREAM + reps, tr, err);
        got_t = st == DL_OK ? reps : 0;
    }
    if (st == DL_OK) {
        dl_compare_rec_ks(hyp, R, pv, np);
        dl_compare_rec_ks(tr, reps, pv, np);
        int failed;
        size_t rej = rejections(tr, reps, hyp, R, M, c->alpha, c->seed, err, &failed);
        if (failed)
            st = DL_ENOMEM;
        double pw = (double)rej / (double)reps;
        *power = pw;
        *se = sqrt(fmax(pw * (1 - pw), 0.25 / (double)reps) / (double)reps);
        if (failed)
            *power = *se = NAN;
    }
    dl_compare_rec_free(hyp, got_h);
    dl_compare_rec_free(pool, got_p);
    dl_compare_rec_free(tr, got_t);
    free(hyp);
    free(pool);
    free(tr);
    free(pv);
    free(mk);
    return st;
}

dl_status dl_compare_plan(const dl_compare_plan_case *pc, double fps, double t_min_s,
                          double t_max_s, double target, size_t reps, const dl_compare_config *c,
                          double *seconds, double *power_at, dl_err *err)
{
    *seconds = *power_at = NAN;
    if (!(t_min_s > 0) || !(t_max_s >= t_min_s) || !(target > 0 && target < 1))
        return dl_fail(err, DL_EINVAL, "plan: lengths %g to %g s, power %g", t_min_s, t_max_s,
                       target);
    double lo = 0, hi = NAN, pw_hi = NAN, pw, se;
    for (double t = t_min_s;; t = fmin(2 * t, t_max_s)) {
        size_t nf = (size_t)ceil(t * fps);
        dl_status st = dl_compare_power(pc, fps, nf < 10 ? 10 : nf, reps, c, &pw, &se, err);
        if (st != DL_OK)
            return st;
        if (pw >= target) {
            hi = t;
            pw_hi = pw;
            break;
        }
        lo = t;
        if (t >= t_max_s)
            return DL_OK;
    }
    /* bisect between the last length short of the target and the first
     * that reaches it, to 10 % */
    while (lo > 0 && hi - lo > 0.1 * hi) {
        double mid = 0.5 * (lo + hi);
        size_t nf = (size_t)ceil(mid * fps);
        dl_status st = dl_compare_power(pc, fps, nf, reps, c, &pw, &se, err);
        if (st != DL_OK)
            return st;
        if (pw >= target) {
            hi = mid;
            pw_hi = pw;
        } else {
            lo = mid;
        }
    }
    *seconds = hi;
    *power_at = pw_hi;
    return DL_OK;
}
