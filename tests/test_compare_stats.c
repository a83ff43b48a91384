/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* What compare's numbers may claim: the rank p and Holm's rule (known
 * answers), the sequential rule's settling, the block bootstrap's coverage
 * (an AR(1) series of known long-run mean, and simulated recordings of the
 * model against its long-run velocity spread), the property that every
 * printed p is at least 1/(M + 1) and every bounded statistic and interval
 * inside its bounds over random tracks, the test's size at the model's own
 * gamma and its power at a far one against what --plan predicts, and the
 * conclusion naming geometry first.
 *
 * Under the sanitizers (DROPLAB_SANITIZED=1) the simulation-heavy cases
 * (size, power, the model's coverage) are skipped: they are the same code
 * as the plain run's, only slower. */
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dl_compare.h"
#include "dl_converge.h"
#include "dl_mctest.h"
#include "dl_model.h"
#include "dl_params.h"
#include "dl_sim.h"
#include "test_util.h"

static void test_rank_p_and_holm(void **state)
{
    (void)state;
    assert_close(dl_rank_p(0, 99), 0.01, 1e-15);
    assert_close(dl_rank_p(4, 19), 0.25, 1e-15);
    assert_true(isnan(dl_rank_p(0, 0)));
    /* Holm at 0.05 over four: thresholds 0.0125, 0.0167, 0.025, 0.05 in
     * order of the p's.  0.01 <= 0.0125 rejects, 0.02 > 0.0167 stops. */
    double p[4] = {0.02, 0.01, 0.5, 0.03};
    int rej[4];
    assert_int_equal(dl_holm(p, 4, 0.05, rej), 4);
    assert_true(rej[1] && !rej[0] && !rej[2] && !rej[3]);
    double q[4] = {0.012, 0.016, 0.024, 0.049};
    dl_holm(q, 4, 0.05, rej);
    assert_true(rej[0] && rej[1] && rej[2] && rej[3]);
    /* NaN is not tested and does not count: three left, thresholds
     * 0.0167, 0.025, 0.05 */
    double r[4] = {0.016, NAN, 0.02, 0.6};
    assert_int_equal(dl_holm(r, 4, 0.05, rej), 3);
    assert_true(rej[0] && !rej[1] && rej[2] && !rej[3]);
}

/* The Monte Carlo band and the settling rule: none of 100 beyond cannot
 * yet settle a rejection at 0.0125 (the limit p could be 0.03), none of
 * 400 can; 50 of 100 settles "keep" at once; 0 of 20 can never reject
 * (1/21 > 0.0125) and is unsettled. */
static void test_sequential_rule(void **state)
{
    (void)state;
    double lo, hi;
    dl_rank_p_band(0, 100, &lo, &hi);
    assert_true(lo == 0 && hi > 0.03 && hi < 0.04);
    dl_rank_p_band(50, 100, &lo, &hi);
    assert_true(lo < 0.5 && hi > 0.5 && hi - lo < 0.2);
    size_t k[4] = {0, 30, 40, 50}, M[4] = {100, 100, 100, 100};
    assert_false(dl_holm_settled(k, M, 4, 0.05));
    size_t M4[4] = {400, 400, 400, 400}, k4[4] = {0, 120, 160, 200};
    assert_true(dl_holm_settled(k4, M4, 4, 0.05));
    size_t kk[4] = {50, 30, 40, 60};
    assert_true(dl_holm_settled(kk, M, 4, 0.05));
    size_t k20[4] = {0, 5, 9, 10}, M20[4] = {20, 20, 20, 0};
    assert_false(dl_holm_settled(k20, M20, 4, 0.05));
}

/* AR(1) x_t = rho x_{t-1} + e_t, rho = 0.8: integrated autocorrelation
 * time (1 + rho)/(1 - rho) = 9, blocks of 3 tau.  The block bootstrap's 95 % percentile
 * interval of the mean of n = 1000 must hold the long-run mean 0 in about
 * 95 % of 300 series; an iid bootstrap (L = 1) would hold it in ~55 %
 * (its interval is sqrt(9) = 3 times too narrow).  Accepted 88 % to 99 %:
 * a block bootstrap's coverage falls short of its level by a few percent
 * at n / tau ~ 100 (its variance estimate is biased low by ~L/n-ish
 * terms), and the binomial 99.9 % band of 300 at 0.95 is +-4 %. */
static void test_block_bootstrap_coverage_ar1(void **state)
{
    (void)state;
    enum { N = 1000, SERIES = 300, B = 199 };
    double *x = malloc(N * sizeof *x), *y = malloc(N * sizeof *y), m[B];
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 11);
    int covered = 0, covered_iid = 0;
    double tau_sum = 0;
    for (int s = 0; s < SERIES; s++) {
        double a = gsl_ran_gaussian(r, 1) / sqrt(1 - 0.64);
        for (int i = 0; i < N; i++) {
            a = 0.8 * a + gsl_ran_gaussian(r, 1);
            x[i] = a;
        }
        size_t L = dl_block_length(x, N);
        tau_sum += dl_autocorr_time(x, N);
        for (int pass = 0; pass < 2; pass++) {
            for (int b = 0; b < B; b++) {
                dl_block_resample(x, N, pass ? 1 : L, r, y);
                m[b] = gsl_stats_mean(y, 1, N);
            }
            gsl_sort(m, 1, B);
            double lo = gsl_stats_quantile_from_sorted_data(m, 1, B, 0.025);
            double hi = gsl_stats_quantile_from_sorted_data(m, 1, B, 0.975);
            if (pass)
                covered_iid += lo <= 0 && 0 <= hi;
            else
                covered += lo <= 0 && 0 <= hi;
        }
    }
    print_message("AR(1): block bootstrap covers %d of %d, iid %d; mean tau %.2f\n", covered,
                  SERIES, covered_iid, tau_sum / SERIES);
    /* the truncated estimate of tau (9) within 30 % on average */
    assert_rel_close(tau_sum / SERIES, 9.0, 0.3);
    assert_in_range(covered, 264, 297);
    assert_true(covered_iid < 220);
    gsl_rng_free(r);
    free(x);
    free(y);
}

static dl_params params_at(double gamma)
{
    dl_params p;
    dl_params_default(&p);
    p.gamma_ratio = gamma;
    return p;
}

static void config(dl_compare_config *c, size_t sims, unsigned long seed)
{
    dl_compare_config_default(c);
    c->n_sims = sims;
    c->noise_mm = 0.05;
    c->transient_s = 0.5;
    c->seed = seed;
}

/* Random tracks of every kind a tracker makes: a walk, a droplet at rest,
 * uniform motion, wild jumps (a glitch), holes; 12 to 150 frames at 25 to
 * 240 frames/s.  Whatever the track: every rank p at least 1/(M + 1) and
 * at most 1, the parametric p (where shown) never below it; the observed
 * value and its interval inside the statistic's bounds (sd, D >= 0, KS in
 * [0, 1]), the interval's ends in order; the simulated range inside the
 * bounds too. */
static void test_property_p_floor_and_bounds(void **state)
{
    (void)state;
    dl_params p = params_at(1.047);
    dl_model model;
    dl_err err;
    assert_ok(dl_model_init(&model, &p, &err), err);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 5);
    const int tracks = test_sanitized() ? 4 : 10;
    for (int t = 0; t < tracks; t++) {
        size_t n = 12 + gsl_rng_uniform_int(r, 139);
        double fps = 25 + 215 * gsl_rng_uniform(r);
        double *x = malloc(n * sizeof *x);
        unsigned char *mk = malloc(n);
        int kind = t % 5;
        double pos = 100 * gsl_rng_uniform(r);
        for (size_t i = 0; i < n; i++) {
            double step = kind == 0   ? gsl_ran_gaussian(r, 0.5)
                          : kind == 1 ? 0.0
                          : kind == 2 ? 0.3
                          : kind == 3 ? (gsl_rng_uniform(r) < 0.1 ? 200.0 : 0.01)
                                      : gsl_ran_gaussian(r, 2.0);
            pos += step;
            x[i] = pos;
            mk[i] = kind == 4 ? gsl_rng_uniform(r) > 0.3 : 1;
        }
        mk[0] = mk[1] = 1; /* at least two velocities */
        mk[n - 1] = mk[n - 2] = 1;
        dl_compare_config c;
        config(&c, 20, 3 + (unsigned long)t);
        c.max_sims = 40;
        c.pool_sims = 5;
        c.boot = 99;
        c.transient_s = 0.5;
        dl_compare_result res;
        dl_status st = dl_compare_run(x, mk, n, 1 / fps, &model, &c, &res, &err);
        if (st == DL_EINVAL) { /* too few velocities: refused, nothing printed */
            free(x);
            free(mk);
            continue;
        }
        assert_ok(st, err);
        for (int k = 0; k < DL_COMPARE_NSTATS; k++) {
            const dl_compare_stat *s = &res.stat[k];
            if (isfinite(s->p_emp)) {
                assert_true(s->M >= 3 && s->M <= res.M);
                assert_true(s->p_emp >= 1.0 / (double)(s->M + 1) - 1e-15 && s->p_emp <= 1);
            }
            if (isfinite(s->p))
                assert_true(s->p >= 1.0 / (double)(s->M + 1) - 1e-15 && s->p <= 1);
            if (isfinite(s->obs))
                assert_true(s->obs >= s->lo_bound && s->obs <= s->hi_bound);
            if (isfinite(s->obs_lo)) {
                assert_true(s->obs_lo >= s->lo_bound && s->obs_hi <= s->hi_bound);
                assert_true(s->obs_lo <= s->obs_hi);
            }
            if (isfinite(s->sim_lo))
                assert_true(s->sim_lo >= s->lo_bound && s->sim_hi <= s->hi_bound);
        }
        assert_true(res.M >= 20 && res.M <= 40);
        dl_compare_free(&res);
        free(x);
        free(mk);
    }
    gsl_rng_free(r);
}

/* The block bootstrap on simulated recordings of the model (1.047, 20 s
 * at 30 frames/s): the interval of each film's velocity sd and mean holds
 * the long-run value (the sd of all 100 films' velocities pooled, ~59000;
 * the mean 0 by the channel's symmetry) in about 95 % of 100 films.
 * Accepted 85 to 100: the binomial 99.9 % band of 100 at 0.95 is +-7 %,
 * and a 20 s film's sd is biased low by its own correlation (a few %),
 * which a percentile interval does not correct. */
static void test_block_bootstrap_coverage_model(void **state)
{
    (void)state;
    if (test_sanitized())
        skip();
    enum { FILMS = 100, NF = 600 };
    dl_params p = params_at(1.047);
    dl_model model;
    dl_err err;
    assert_ok(dl_model_init(&model, &p, &err), err);
    double *x = malloc((size_t)FILMS * NF * sizeof *x), lo[FILMS][DL_COMPARE_NSTATS],
           hi[FILMS][DL_COMPARE_NSTATS];
    unsigned char mk[NF];
    memset(mk, 1, NF);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 77);
    double s2 = 0, s1 = 0;
    size_t nv = 0;
    for (int f = 0; f < FILMS; f++) {
        double *xf = x + (size_t)f * NF;
        assert_ok(dl_compare_record(&model, NULL, gsl_rng_uniform(r), 2.0, 1.0 / 30, 0.0, NULL, xf,
                                    NF, &err),
                  err);
        for (int i = 0; i + 1 < NF; i++) {
            double v = (xf[i + 1] - xf[i]) * 30 / 10.0;
            s1 += v;
            s2 += v * v;
            nv++;
        }
    }
    double mean = s1 / (double)nv, sd_long = sqrt(s2 / (double)nv - mean * mean);
    int cov_sd = 0, cov_mean = 0;
    for (int f = 0; f < FILMS; f++) {
        assert_ok(dl_compare_boot(x + (size_t)f * NF, mk, NF, 1.0 / 30, &p, NULL, 0, 199,
                                  (unsigned long)f + 1, lo[f], hi[f], NULL, &err),
                  err);
        cov_sd += lo[f][DL_COMPARE_SD] <= sd_long && sd_long <= hi[f][DL_COMPARE_SD];
        cov_mean += lo[f][DL_COMPARE_MEAN] <= 0 && 0 <= hi[f][DL_COMPARE_MEAN];
        assert_true(isnan(lo[f][DL_COMPARE_KS])); /* no pool: no KS interval */
    }
    print_message("model films: long-run sd %.3f cm/s (pooled mean %.3f); sd covered %d of %d, "
                  "mean %d\n", sd_long, mean, cov_sd, FILMS, cov_mean);
    assert_in_range(cov_sd, 85, 100);
    assert_in_range(cov_mean, 85, 100);
    gsl_rng_free(r);
    free(x);
}

/* ---- known answers from simulated recordings ------------------------------ */

/* S recordings of `model` (n_frames at 30 frames/s, all marked) from streams
 * j0.., with their KS distances to `pool`. */
static dl_compare_rec *recordings(const dl_model *model, const struct dl_solver *solver, size_t S,
                                  size_t j0, const dl_compare_config *c, const double *pool,
                                  size_t np, size_t n_frames)
{
    unsigned char *mk = malloc(n_frames);
    memset(mk, 1, n_frames);
    dl_compare_rec *r = calloc(S, sizeof *r);
    dl_err err;
    assert_ok(dl_compare_simulate(model, solver, mk, n_frames, 1.0 / 30, c, j0, j0 + S, r, &err),
              err);
    if (pool)
        dl_compare_rec_ks(r, S, pool, np);
    free(mk);
    return r;
}

/* Trial i: observation obs[i] against M references drawn without
 * replacement from ref[0..R) (a partial Fisher-Yates shuffle per trial):
 * returns how many trials Holm's rule rejects. */
static int trials_seq(const dl_compare_rec *obs, size_t n_obs, const dl_compare_rec *ref, size_t R,
                      size_t M, size_t M_max, double alpha, unsigned long seed, int *grown);

static int trials(const dl_compare_rec *obs, size_t n_obs, const dl_compare_rec *ref, size_t R,
                  size_t M, double alpha, unsigned long seed)
{
    return trials_seq(obs, n_obs, ref, R, M, M, alpha, seed, NULL);
}

/* The same with compare's sequential rule: M doubled (up to M_max) while
 * dl_holm_settled says the Monte Carlo error could change the decision;
 * *grown counts the trials that needed more. */
static int trials_seq(const dl_compare_rec *obs, size_t n_obs, const dl_compare_rec *ref, size_t R,
                      size_t M0, size_t M_max, double alpha, unsigned long seed, int *grown)
{
    size_t M = M_max;
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(g, seed);
    size_t *idx = malloc(R * sizeof *idx);
    dl_compare_rec *pick = malloc(M * sizeof *pick);
    int rej = 0;
    for (size_t i = 0; i < n_obs; i++) {
        for (size_t j = 0; j < R; j++)
            idx[j] = j;
        for (size_t j = 0; j < M; j++) {
            size_t s = j + gsl_rng_uniform_int(g, R - j), tmp = idx[j];
            idx[j] = idx[s];
            idx[s] = tmp;
            pick[j] = ref[idx[j]];
        }
        size_t m = M0, k[DL_COMPARE_NSTATS], Mi[DL_COMPARE_NSTATS];
        int r;
        for (;;) {
            r = dl_compare_test(&obs[i], pick, m, alpha, k, Mi, NULL, NULL);
            if (m >= M_max || dl_holm_settled(k, Mi, DL_COMPARE_NSTATS, alpha))
                break;
            m = 2 * m < M_max ? 2 * m : M_max;
            if (grown && m == 2 * M0)
                ++*grown;
        }
        rej += r;
    }
    free(idx);
    free(pick);
    gsl_rng_free(g);
    return rej;
}

enum { FRAMES = 90, POOL = 25 };

/* Size: 200 recordings (3 s) simulated at gamma 1.047, each against 100
 * references simulated at 1.047, rejected by Holm at 0.05 in about 5 % of
 * them (at most: Holm is conservative when the statistics are correlated,
 * as sd and KS are).  The references of each trial are drawn from 400
 * separate recordings (so that trials share few of them; a single shared
 * set would make the 200 decisions depend on where its extremes fell).
 * The same films with compare's sequential rule (M = 100 doubled to 200
 * while the decision is not settled): measured 6 rejections, 27 trials
 * grown; the same band.
 * Accepted 1 to 21 rejections: the binomial 99.9 % band of 200 at 0.05
 * (mean 10, sd 3.1, +-3.3 sd), open below for Holm's conservatism. */
static void test_size_at_the_model_gamma(void **state)
{
    (void)state;
    if (test_sanitized())
        skip();
    dl_params p = params_at(1.047);
    dl_model model;
    dl_err err;
    assert_ok(dl_model_init(&model, &p, &err), err);
    dl_compare_config c;
    config(&c, 100, 21);
    dl_compare_rec *pool =
        recordings(&model, NULL, POOL, DL_COMPARE_POOL_STREAM, &c, NULL, 0, FRAMES);
    size_t np;
    double *pv = dl_compare_pool(pool, POOL, &np);
    dl_compare_rec *all = recordings(&model, NULL, 600, 0, &c, pv, np, FRAMES);
    int rej = trials(all, 200, all + 200, 400, 100, 0.05, 7), grown = 0;
    /* and with the sequential rule (100 doubled to 200 while unsettled):
     * stopping when clear must not raise the size */
    int rej_seq = trials_seq(all, 200, all + 200, 400, 100, 200, 0.05, 7, &grown);
    print_message("size: %d of 200 rejected at 0.05 (Holm over 4); sequential %d (%d trials "
                  "grew M)\n", rej, rej_seq, grown);
    assert_in_range(rej, 1, 21);
    assert_in_range(rej_seq, 1, 21);
    dl_compare_rec_free(all, 600);
    dl_compare_rec_free(pool, POOL);
    free(all);
    free(pool);
    free(pv);
}

/* Power at a far gamma: films at 1.047 (2 s at 30 frames/s) against the
 * model at 1.02, where the droplet barely moves (velocity spread ~0.2
 * cm/s against ~4).  --plan's estimate (dl_compare_power: 100 films, its
 * own seeds) and 100 direct trials (each against 100 of 300 separate
 * references) must agree within their binomial bands: |a - b| <= 3.3
 * sqrt(p(1 - p)(1/100 + 1/100)) (floored at p(1 - p) = 0.01), and both
 * find it nearly always.  (At an intermediate power the estimate also
 * carries the spread of its one KS reference pool: measured at 1.047
 * against 1.03 over 4 s, 0.50 planned against 0.36 direct; see
 * docs/findings.md.)  The plan's shortest film for 80 % power here is
 * its first rung. */
static void test_power_as_planned(void **state)
{
    (void)state;
    if (test_sanitized())
        skip();
    enum { F = 60 };
    dl_params pt = params_at(1.047), ph = params_at(1.02);
    dl_model mt, mh;
    dl_err err;
    assert_ok(dl_model_init(&mt, &pt, &err), err);
    assert_ok(dl_model_init(&mh, &ph, &err), err);
    dl_compare_config c;
    config(&c, 100, 31);
    /* compare's own transient: after 0.5 s from rest some droplets at 1.02
     * still walk (its confinement is transient), a heavy tail in the
     * references that lets 12 of 100 films at 1.047 pass (measured) */
    c.transient_s = 2.0;
    dl_compare_plan_case pc = {"1.047 against 1.02", &mt, NULL, &mh, NULL};
    double pw, se;
    assert_ok(dl_compare_power(&pc, 30, F, 100, &c, &pw, &se, &err), err);
    dl_compare_rec *pool =
        recordings(&mh, NULL, POOL, DL_COMPARE_POOL_STREAM + 1000, &c, NULL, 0, F);
    size_t np;
    double *pv = dl_compare_pool(pool, POOL, &np);
    dl_compare_rec *ref = recordings(&mh, NULL, 300, 1000, &c, pv, np, F);
    dl_compare_rec *obs = recordings(&mt, NULL, 100, 200000, &c, pv, np, F);
    int rej = trials(obs, 100, ref, 300, 100, 0.05, 9);
    double direct = rej / 100.0, pm = 0.5 * (pw + direct);
    double band = 3.3 * sqrt(fmax(pm * (1 - pm), 0.01) * (1.0 / 100 + 1.0 / 100));
    print_message("power 1.047 vs 1.02 at 2 s: plan %.3f (se %.3f), direct %.3f, band %.3f\n", pw,
                  se, direct, band);
    assert_true(fabs(pw - direct) <= band);
    assert_true(direct >= 0.95 && pw >= 0.95);
    double secs, at;
    assert_ok(dl_compare_plan(&pc, 30, 2.0, 8.0, 0.8, 100, &c, &secs, &at, &err), err);
    assert_close(secs, 2.0, 0);
    assert_close(at, pw, 0); /* the same seed: the same films */
    dl_compare_rec_free(ref, 300);
    dl_compare_rec_free(obs, 100);
    dl_compare_rec_free(pool, POOL);
    free(ref);
    free(obs);
    free(pool);
    free(pv);
}

/* ---- the conclusion --------------------------------------------------------- */

static void fake_result(dl_compare_result *r, dl_compare_verdict v, double sd_obs)
{
    memset(r, 0, sizeof *r);
    r->gamma_ratio = 1.047;
    r->dt_TF = 1e-3;
    r->alpha = 0.05;
    r->verdict = v;
    r->obs.n_frames = 1800;
    r->obs.frame_dt_s = 1.0 / 30;
    r->obs.n_v = 1799;
    r->sd_cv = 0.03;
    dl_compare_stat *s = &r->stat[DL_COMPARE_SD];
    s->obs = sd_obs;
    s->sim_lo = 3.8;
    s->sim_median = 4.3;
    s->sim_hi = 4.9;
    s->reject = v == DL_COMPARE_INCONSISTENT;
}

/* Geometry before dynamics: a track at 125.5 mm in a 66.3 mm channel is
 * called wrong geometry first even though both answers reject it; a track
 * wider than the channel, or 200 times too fast, too.  A track that
 * matches paper mode only "matches the published numerics" with no
 * advice to recalibrate; one that fits both is consistent; one that fits
 * neither names the dynamics; a short one says how much longer to film. */
static void test_conclusion_names_the_first_cause(void **state)
{
    (void)state;
    dl_compare_result a, b;
    dl_compare_geometry g;
    dl_compare_geometry_unknown(&g);
    g.channel_radius_mm = 66.3;
    g.channel_width_mm = 7.5;
    g.radius_median_mm = 125.5;
    g.radius_p05_mm = 124;
    g.radius_p95_mm = 127;
    char t[2048];
    fake_result(&a, DL_COMPARE_INCONSISTENT, 9.0);
    fake_result(&b, DL_COMPARE_INCONSISTENT, 9.0);
    assert_int_equal(dl_compare_conclude(&a, &b, &g, t, sizeof t), DL_COMPARE_CAUSE_GEOMETRY);
    assert_true(strncmp(t, "Wrong geometry first", 20) == 0);
    assert_contains(t, "125.5 mm");
    assert_true(strstr(t, "forcing") == NULL && strstr(t, "calibrat") == NULL);
    g.radius_median_mm = 66;
    g.radius_p05_mm = 50;
    g.radius_p95_mm = 80;
    assert_int_equal(dl_compare_conclude(&a, &b, &g, t, sizeof t), DL_COMPARE_CAUSE_GEOMETRY);
    assert_contains(t, "in a channel 7.5 mm wide");
    g.radius_p05_mm = 63;
    g.radius_p95_mm = 69;
    fake_result(&a, DL_COMPARE_INCONSISTENT, 860.0);
    assert_int_equal(dl_compare_conclude(&a, &b, &g, t, sizeof t), DL_COMPARE_CAUSE_GEOMETRY);
    assert_contains(t, "length scale or unit");
    fake_result(&a, DL_COMPARE_CONSISTENT, 4.4);
    assert_int_equal(dl_compare_conclude(&a, &b, &g, t, sizeof t), DL_COMPARE_CAUSE_NUMERICS);
    assert_contains(t, "Matches the published numerics, not the model's converged answer");
    assert_true(strstr(t, "check the forcing") == NULL && strstr(t, "calibrat") == NULL);
    fake_result(&b, DL_COMPARE_CONSISTENT, 4.4);
    assert_int_equal(dl_compare_conclude(&a, &b, &g, t, sizeof t), DL_COMPARE_CAUSE_NONE);
    assert_contains(t, "Consistent");
    fake_result(&a, DL_COMPARE_INCONSISTENT, 9.0);
    fake_result(&b, DL_COMPARE_INCONSISTENT, 9.0);
    assert_int_equal(dl_compare_conclude(&a, &b, NULL, t, sizeof t), DL_COMPARE_CAUSE_DYNAMICS);
    assert_contains(t, "faster");
    fake_result(&a, DL_COMPARE_TOO_LITTLE, 4.4);
    fake_result(&b, DL_COMPARE_TOO_LITTLE, 4.4);
    a.obs.n_frames = 90;
    a.obs.n_v = 89;
    a.sd_cv = 0.13; /* 3 s: 13 % scatter, 10 % wants (1.3)^2 x 3 s = 5.1 s */
    assert_int_equal(dl_compare_conclude(&a, &b, &g, t, sizeof t), DL_COMPARE_CAUSE_TOO_LITTLE);
    assert_contains(t, "Film about 6 s (3 s longer)");
}

/* converge's choice: by cost, never by CPU time (which varies with load),
 * among the rows within 1 %; the reference is never chosen. */
static void test_converge_cheapest_by_cost(void **state)
{
    (void)state;
    dl_conv_row rows[4];
    memset(rows, 0, sizeof rows);
    rows[0] = (dl_conv_row){.cost = 5e6, .cpu_s = 0.01, .within_1pc = 1};
    rows[1] = (dl_conv_row){.cost = 2e6, .cpu_s = 0.50, .within_1pc = 1};
    rows[2] = (dl_conv_row){.cost = 1e5, .cpu_s = 0.02, .within_1pc = 0};
    rows[3] = (dl_conv_row){.cost = 1e3, .cpu_s = 0.01, .within_1pc = 1};
    assert_int_equal(dl_converge_fastest(rows, 4, 3), 1);
    rows[1].within_1pc = 0;
    assert_int_equal(dl_converge_fastest(rows, 4, 3), 0);
    rows[0].within_1pc = 0;
    assert_int_equal(dl_converge_fastest(rows, 4, 3), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rank_p_and_holm),
        cmocka_unit_test(test_sequential_rule),
        cmocka_unit_test(test_block_bootstrap_coverage_ar1),
        cmocka_unit_test(test_block_bootstrap_coverage_model),
        cmocka_unit_test(test_property_p_floor_and_bounds),
        cmocka_unit_test(test_size_at_the_model_gamma),
        cmocka_unit_test(test_power_as_planned),
        cmocka_unit_test(test_conclusion_names_the_first_cause),
        cmocka_unit_test(test_converge_cheapest_by_cost),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
