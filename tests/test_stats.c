/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* dl_stats against known answers: GSL's two-pass moments, a sampled
 * Gaussian, a synthetic random walk of known D, bootstrap coverage, the
 * residence/regime rules on constructed paths, and bad input. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_statistics_double.h>

#include "dl_stats.h"
#include "test_util.h"


static gsl_rng *rng(unsigned long seed)
{
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, seed);
    return r;
}

/* Streaming moments agree with GSL's two-pass formulas, and merging blocks
 * agrees with one pass; 1e-12 relative: the updates lose a few ulps per
 * value, far less over 1000 values of order one. */
static void test_moments_match_two_pass(void **state)
{
    (void)state;
    enum { N = 1000 };
    double x[N];
    gsl_rng *r = rng(7);
    for (int i = 0; i < N; i++)
        x[i] = 3.0 + gsl_ran_exponential(r, 2.0); /* skewed, heavy-ish tail */
    gsl_rng_free(r);
    dl_moments all, a, b;
    dl_moments_init(&all);
    dl_moments_init(&a);
    dl_moments_init(&b);
    for (int i = 0; i < N; i++) {
        dl_moments_add(&all, x[i]);
        dl_moments_add(i < 337 ? &a : &b, x[i]);
    }
    dl_moments_merge(&a, &b);
    dl_summary s, sm;
    dl_moments_summary(&all, &s);
    dl_moments_summary(&a, &sm);
    double mean = gsl_stats_mean(x, 1, N), sd = gsl_stats_sd(x, 1, N);
    assert_close(s.mean, mean, 1e-12 * fabs(mean));
    assert_close(s.sd, sd, 1e-12 * sd);
    /* GSL's skew/kurtosis use the N-1 sd: convert to the population form */
    double c = pow((N - 1.0) / N, 1.5), c4 = pow((N - 1.0) / N, 2.0);
    assert_close(s.skewness, gsl_stats_skew(x, 1, N) / c, 1e-10);
    assert_close(s.kurtosis, (gsl_stats_kurtosis(x, 1, N) + 3.0) / c4 - 3.0, 1e-10);
    assert_close(sm.mean, s.mean, 1e-12 * fabs(mean));
    assert_close(sm.sd, s.sd, 1e-12 * sd);
    assert_close(sm.skewness, s.skewness, 1e-10);
    assert_close(sm.kurtosis, s.kurtosis, 1e-10);
    /* exponential: skewness 2, excess kurtosis 6 (loosely: N = 1000) */
    assert_true(s.skewness > 1.2 && s.kurtosis > 2.0);
    assert_true(s.jb_p < 1e-6); /* must fail normality */
}

/* The fitted spread of a sampled Gaussian.  sd = 2.5, n = 20000: the
 * estimate's standard error is sd/sqrt(2n) = 0.0125, so 5 standard errors
 * (0.0625) fail with probability 6e-7 for a fresh seed.  The mean: SE
 * sd/sqrt(n) = 0.0177, 5 SE.  Skewness SE sqrt(6/n) = 0.017, kurtosis
 * sqrt(24/n) = 0.035: 5 SE each.  Jarque-Bera p: uniform under H0, so
 * p > 1e-4 fails with probability 1e-4. */
static void test_gaussian_fit(void **state)
{
    (void)state;
    const long n = 20000;
    const double mu = -1.3, sd = 2.5;
    gsl_rng *r = rng(2026);
    dl_moments m;
    dl_moments_init(&m);
    for (long i = 0; i < n; i++)
        dl_moments_add(&m, mu + gsl_ran_gaussian(r, sd));
    gsl_rng_free(r);
    dl_summary s;
    dl_moments_summary(&m, &s);
    assert_int_equal(s.n, n);
    assert_close(s.sd, sd, 5.0 * sd / sqrt(2.0 * n));
    assert_close(s.mean, mu, 5.0 * sd / sqrt((double)n));
    assert_close(s.skewness, 0.0, 5.0 * sqrt(6.0 / n));
    assert_close(s.kurtosis, 0.0, 5.0 * sqrt(24.0 / n));
    assert_true(s.jb_p > 1e-4);
    /* the fitted density integrates to one over +-8 sd (Riemann sum) */
    double integral = 0.0;
    for (int i = -800; i < 800; i++)
        integral += dl_normal_pdf(mu + (i + 0.5) * 0.01 * sd, s.mean, s.sd) * 0.01 * sd;
    assert_close(integral, 1.0, 1e-6);
}

/* Must-fail: a uniform sample (excess kurtosis -1.2) is not normal. */
static void test_normality_rejects_uniform(void **state)
{
    (void)state;
    gsl_rng *r = rng(11);
    dl_moments m;
    dl_moments_init(&m);
    for (int i = 0; i < 5000; i++)
        dl_moments_add(&m, gsl_rng_uniform(r));
    gsl_rng_free(r);
    dl_summary s;
    dl_moments_summary(&m, &s);
    assert_close(s.kurtosis, -1.2, 5.0 * sqrt(24.0 / 5000)); /* the known value */
    assert_true(s.jb_p < 1e-10);
}

/* Rebinning keeps every count whose fine bin centre lies in range. */
static void test_rebin_conserves(void **state)
{
    (void)state;
    gsl_histogram *f = gsl_histogram_alloc(1000);
    gsl_histogram_set_ranges_uniform(f, -10.0, 10.0);
    gsl_rng *r = rng(3);
    for (int i = 0; i < 10000; i++)
        gsl_histogram_increment(f, gsl_ran_gaussian(r, 2.0));
    gsl_rng_free(r);
    gsl_histogram *h = dl_hist_rebin(f, -10.0, 10.0, 40);
    assert_non_null(h);
    assert_close(gsl_histogram_sum(h), gsl_histogram_sum(f), 0.0);
    gsl_histogram_free(h);
    assert_null(dl_hist_rebin(f, 1.0, 1.0, 10));
    assert_null(dl_hist_rebin(f, 0.0, 1.0, 0));
    gsl_histogram_free(f);
}

/* ---- diffusion ----------------------------------------------------------- */

enum { WALKERS = 400, TIMES = 80, TAIL = 20 };

/* N walkers of +-a steps every T_F: sigma^2(T) = a^2 T exactly in
 * expectation, so d(T) = a^2/2 for every T and D = a^2/2. */
static void walk(gsl_rng *r, double a, double drift, double *disp /* WALKERS x TIMES */)
{
    for (int i = 0; i < WALKERS; i++) {
        double x = 0.0;
        for (int k = 0; k < TIMES; k++) {
            x += (gsl_rng_uniform(r) < 0.5 ? -a : a) + drift;
            disp[i * TIMES + k] = x;
        }
    }
}

typedef struct tail_ctx {
    const double *disp;
    const double *T;
    dl_dconv c;
} tail_ctx;

static double tail_stat(void *user, const size_t *idx, size_t n)
{
    const tail_ctx *t = user;
    return dl_D_from_tail(t->disp + (TIMES - TAIL), TIMES, idx, n, t->T + (TIMES - TAIL), TAIL,
                          t->c);
}

/* d(T) of a random walk equals its known D: the true D lies inside the
 * 99% bootstrap interval (fails with probability ~1% for a fresh seed; the
 * seed is fixed), the interval is informative (narrower than D itself),
 * and the one-pass D agrees with the D from the stored tail. */
static void test_random_walk_D(void **state)
{
    (void)state;
    const double a = 0.3, D_true = 0.5 * a * a;
    double *disp = malloc(WALKERS * TIMES * sizeof *disp);
    double T[TIMES];
    for (int k = 0; k < TIMES; k++)
        T[k] = k + 1.0;
    gsl_rng *r = rng(99);
    walk(r, a, 0.0, disp);
    gsl_rng_free(r);
    dl_diffusion d;
    dl_err err;
    assert_int_equal(dl_diffusion_init(&d, TIMES, T, &err), DL_OK);
    for (int i = 0; i < WALKERS; i++)
        dl_diffusion_add(&d, disp + i * TIMES, NULL);
    double D = dl_diffusion_D(&d, DL_DCONV_PAPER, TAIL);
    tail_ctx t = {disp, T, DL_DCONV_PAPER};
    dl_interval ci;
    assert_int_equal(dl_bootstrap(WALKERS, tail_stat, &t, 2000, 0.99, 5, &ci, &err), DL_OK);
    assert_close(ci.estimate, D, 1e-12 * D);
    if (!(ci.lo <= D_true && D_true <= ci.hi))
        fail_msg("true D %.6g outside the 99%% interval [%.6g, %.6g] (estimate %.6g)", D_true,
                 ci.lo, ci.hi, D);
    assert_true(ci.hi - ci.lo < D_true);
    /* every d(T), not only the tail: within 5 standard errors */
    for (int k = 0; k < TIMES; k++)
        assert_close(dl_diffusion_d(&d, DL_DCONV_PAPER, (size_t)k), D_true,
                     5.0 * dl_diffusion_d_se(&d, (size_t)k));
    /* with no drift the code convention estimates the same D: its mean
     * square over N = 400 walkers has a relative standard deviation of
     * sqrt(2 / N) = 0.071 (near-Gaussian x), which the tail's 20 strongly
     * correlated times hardly reduce, so 0.25 is 3.5 of those; removing the
     * mean (the paper's) changes it by ~1/N only */
    assert_close(dl_diffusion_D(&d, DL_DCONV_CODE, TAIL), D_true, 0.25 * D_true);
    dl_diffusion_free(&d);
    free(disp);
}

/* The conventions differ where they should: a common drift v per T_F adds
 * v^2 T/2 to the code convention's d (no mean removed), nothing to the
 * paper's. */
static void test_conventions_drift(void **state)
{
    (void)state;
    const double a = 0.3, v = 0.05, D_true = 0.5 * a * a;
    double *disp = malloc(WALKERS * TIMES * sizeof *disp);
    double T[TIMES];
    for (int k = 0; k < TIMES; k++)
        T[k] = k + 1.0;
    gsl_rng *r = rng(100);
    walk(r, a, v, disp);
    gsl_rng_free(r);
    dl_diffusion d;
    dl_err err;
    assert_int_equal(dl_diffusion_init(&d, TIMES, T, &err), DL_OK);
    for (int i = 0; i < WALKERS; i++)
        dl_diffusion_add(&d, disp + i * TIMES, NULL);
    size_t k = TIMES - 1;
    /* 5 standard errors of d(T); the code convention's drift term (v T +
     * m)^2 / 2T carries the sample mean's noise m ~ a sqrt(T/N), a cross
     * term v m of standard deviation v a sqrt(T/N) = 0.0067 here: 0.1 v^2 T
     * = 0.02 allows 3 of those */
    assert_close(dl_diffusion_d(&d, DL_DCONV_PAPER, k), D_true, 5.0 * dl_diffusion_d_se(&d, k));
    assert_close(dl_diffusion_d(&d, DL_DCONV_CODE, k), D_true + 0.5 * v * v * T[k],
                 5.0 * dl_diffusion_d_se(&d, k) + 0.1 * v * v * T[k]);
    dl_diffusion_free(&d);
    free(disp);
}

/* ---- bootstrap coverage -------------------------------------------------- */

typedef struct mean_ctx {
    const double *x;
} mean_ctx;

static double mean_stat(void *user, const size_t *idx, size_t n)
{
    const mean_ctx *c = user;
    double s = 0.0;
    for (size_t i = 0; i < n; i++)
        s += c->x[idx[i]];
    return s / (double)n;
}

/* A 90% interval for the mean of n = 60 normal values covers the true mean
 * in about 90% of repetitions.  The percentile bootstrap undercovers
 * slightly at small n (its interval is sqrt((n-1)/n) too narrow and uses z
 * instead of t: expected ~0.885 here).  400 repetitions: binomial SD
 * sqrt(0.9 * 0.1 / 400) = 0.015; accept 0.885 +- 4 SD = [0.825, 0.945].
 * Must-fail: the same check at a stated 50% gives ~0.5, far outside. */
static double coverage(double level, int reps)
{
    enum { n = 60 };
    double x[n];
    gsl_rng *r = rng(424242);
    mean_ctx c = {x};
    int hits = 0;
    for (int k = 0; k < reps; k++) {
        for (int i = 0; i < n; i++)
            x[i] = 1.0 + gsl_ran_gaussian(r, 1.0);
        dl_interval ci;
        dl_err err;
        if (dl_bootstrap(n, mean_stat, &c, 400, level, (unsigned long)k + 1, &ci, &err) != DL_OK)
            fail_msg("%s", err.msg);
        hits += ci.lo <= 1.0 && 1.0 <= ci.hi;
    }
    gsl_rng_free(r);
    return (double)hits / reps;
}

static void test_bootstrap_coverage(void **state)
{
    (void)state;
    double c90 = coverage(0.90, 400);
    if (!(c90 >= 0.825 && c90 <= 0.945))
        fail_msg("90%% interval covered %.3f of 400 repetitions (accepted [0.825, 0.945])", c90);
    double c50 = coverage(0.50, 400);
    if (!(c50 >= 0.42 && c50 <= 0.58)) /* 0.5 +- 3.2 SD (SD 0.025) */
        fail_msg("50%% interval covered %.3f", c50);
}

/* The same seed gives the same interval; another seed another one. */
static void test_bootstrap_seeded(void **state)
{
    (void)state;
    double x[30];
    for (int i = 0; i < 30; i++)
        x[i] = sin(i * 1.3);
    mean_ctx c = {x};
    dl_interval a, b, e;
    dl_err err;
    assert_int_equal(dl_bootstrap(30, mean_stat, &c, 200, 0.9, 17, &a, &err), DL_OK);
    assert_int_equal(dl_bootstrap(30, mean_stat, &c, 200, 0.9, 17, &b, &err), DL_OK);
    assert_int_equal(dl_bootstrap(30, mean_stat, &c, 200, 0.9, 18, &e, &err), DL_OK);
    assert_true(a.lo == b.lo && a.hi == b.hi);
    assert_true(a.lo != e.lo || a.hi != e.hi);
}

static void test_bad_input(void **state)
{
    (void)state;
    double x[3] = {1, 2, 3};
    mean_ctx c = {x};
    dl_interval ci;
    dl_err err;
    assert_int_equal(dl_bootstrap(1, mean_stat, &c, 100, 0.9, 1, &ci, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "at least 2"));
    assert_int_equal(dl_bootstrap(3, mean_stat, &c, 5, 0.9, 1, &ci, &err), DL_EINVAL);
    assert_int_equal(dl_bootstrap(3, mean_stat, &c, 100, 1.0, 1, &ci, &err), DL_EINVAL);
    dl_diffusion d;
    double T[3] = {1, 3, 2};
    assert_int_equal(dl_diffusion_init(&d, 3, T, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "increasing"));
    assert_int_equal(dl_diffusion_init(&d, 0, T, &err), DL_EINVAL);
    /* too few values: NaN, not a number that looks right */
    dl_moments m;
    dl_moments_init(&m);
    dl_moments_add(&m, 1.0);
    dl_summary s;
    dl_moments_summary(&m, &s);
    assert_true(isnan(s.sd) && isnan(s.jb_p));
}

/* ---- residence and regimes ----------------------------------------------- */

static void feed(dl_residence *r, double t0, double t1, double site, double jitter)
{
    for (double t = t0; t < t1; t += 0.5)
        dl_residence_add(r, t, site + jitter * sin(7.0 * t));
}

static void test_regimes(void **state)
{
    (void)state;
    dl_regime_rule rule;
    dl_regime_rule_default(&rule);
    dl_residence r;
    /* trapped: one site, jitter 0.4 < 1/2, for the whole run of 100 */
    dl_residence_init(&r, 0.5);
    feed(&r, 0.0, 100.0, 1.5, 0.4);
    dl_residence_end(&r, 100.0);
    assert_int_equal(r.episodes, 0);
    assert_close(r.max_t, 100.0, 1e-12);
    assert_int_equal(dl_regime_classify(&r, 100.0, &rule), DL_REGIME_TRAPPED);
    /* confinement: stays of 40 and 60 with a jump of one wavelength */
    dl_residence_init(&r, 0.5);
    feed(&r, 0.0, 40.0, 0.0, 0.3);
    feed(&r, 40.0, 100.0, 1.0, 0.3);
    dl_residence_end(&r, 100.0);
    assert_int_equal(r.episodes, 1);
    assert_close(dl_residence_weighted(&r), (40.0 * 40.0 + 60.0 * 60.0) / 100.0, 1e-9);
    assert_int_equal(dl_regime_classify(&r, 100.0, &rule), DL_REGIME_CONFINED);
    /* stays of 40 and 60 T_F: bins floor(2 log2(t / 0.5)) = 12 and 13 */
    assert_int_equal(r.hist[12], 1);
    assert_int_equal(r.hist[13], 1);
    assert_true(dl_residence_bin_lo(12) <= 40.0 && 40.0 < dl_residence_bin_lo(13));
    assert_true(dl_residence_bin_lo(13) <= 60.0 && 60.0 < dl_residence_bin_lo(14));
    /* erratic: a new site every 4 T_F */
    dl_residence_init(&r, 0.5);
    for (int j = 0; j < 25; j++)
        feed(&r, 4.0 * j, 4.0 * (j + 1), (j % 2 ? 1.0 : -1.0) * 0.5 * j, 0.1);
    dl_residence_end(&r, 100.0);
    assert_int_equal(r.episodes, 24);
    assert_close(dl_residence_weighted(&r), 4.0, 1e-9);
    assert_int_equal(dl_regime_classify(&r, 100.0, &rule), DL_REGIME_ERRATIC);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_moments_match_two_pass),
        cmocka_unit_test(test_gaussian_fit),
        cmocka_unit_test(test_normality_rejects_uniform),
        cmocka_unit_test(test_rebin_conserves),
        cmocka_unit_test(test_random_walk_D),
        cmocka_unit_test(test_conventions_drift),
        cmocka_unit_test(test_bootstrap_coverage),
        cmocka_unit_test(test_bootstrap_seeded),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_regimes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
