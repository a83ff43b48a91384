/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The lock-in measurement (firmware/core/shk_lockin): analytic oracles (a
 * sum of known sines), the standard error's coverage under known noise,
 * the alias case of a 100 Hz phone, the frequency fit in a sensor's own
 * clock, the horizontal/vertical ratio, bad samples and configurations. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "shk_lockin.h"
#include "test_util.h"

#define TWO_PI 6.283185307179586476925

static shk_lockin win; /* ~22 kB: static, not on the stack */

static void init(double f, double rate, double window, int chunks, int axes)
{
    shk_lockin_cfg c;
    dl_err err;
    shk_lockin_cfg_default(&c);
    c.f_hz = f;
    c.rate_hz = rate;
    c.window_s = window;
    c.chunks = chunks;
    c.axes = axes;
    assert_ok(shk_lockin_init(&win, &c, &err), err);
}

/* a(t) = off + A1 sin(w t + p1) + A2 sin(2 w t + p2) + A3 sin(3 w t + p3) */
static double wave(double t, double f, double off, const double *A, const double *p)
{
    double v = off;
    for (int k = 0; k < 3; k++)
        v += A[k] * sin(TWO_PI * (k + 1) * f * t + p[k]);
    return v;
}

static void test_pure_sine_uniform(void **state)
{
    (void)state;
    /* 48 kHz, 0.5 s window: exact up to rounding of the float samples
     * (2^-24 relative on each, averaged: far below 1e-6) */
    init(80.0, 48000.0, 0.5, 10, 1);
    double A[3] = {0.3, 0.0, 0.0}, p[3] = {0.7, 0, 0};
    float buf[4800];
    uint64_t frame = 0;
    for (int blk = 0; blk < 10; blk++) {
        for (size_t i = 0; i < 4800; i++)
            buf[i] = (float)wave((double)(frame + i) / 48000.0, 80.0, 0.01, A, p);
        assert_int_equal(shk_lockin_push_uniform(&win, buf, 4800, 1, frame), 4800);
        frame += 4800;
    }
    shk_lockin_result r;
    dl_err err;
    assert_ok(shk_lockin_measure(&win, &r, &err), err);
    assert_close(r.amp, 0.3, 1e-6);
    assert_close(r.phase_rad, 0.7, 1e-5);
    assert_close(r.offset, 0.01, 1e-6);
    assert_true(r.fitted[0] && r.fitted[1] && r.fitted[2]);
    assert_close(r.harm_pct[0], 0.0, 1e-4);
    assert_close(r.harm_pct[1], 0.0, 1e-4);
    assert_true(isnan(r.h_to_v));
    /* the window holds 10 chunks of 50 ms: 24000 samples */
    assert_int_equal(r.n, 24000);
}

static void test_harmonics(void **state)
{
    (void)state;
    init(80.0, 48000.0, 0.5, 10, 1);
    double A[3] = {0.2, 0.01, 0.004}, p[3] = {-1.0, 0.4, 2.0};
    static float buf[24000];
    for (size_t i = 0; i < 24000; i++)
        buf[i] = (float)wave((double)i / 48000.0, 80.0, 0.0, A, p);
    shk_lockin_push_uniform(&win, buf, 24000, 1, 0);
    shk_lockin_result r;
    dl_err err;
    assert_ok(shk_lockin_measure(&win, &r, &err), err);
    assert_close(r.amp, 0.2, 1e-6);
    assert_close(r.harm_pct[0], 5.0, 1e-3);
    assert_close(r.harm_pct[1], 2.0, 1e-3);
}

/* Known white noise sigma on N samples: SE(A) = sigma sqrt(2 / N) (the
 * least-squares variance of a sine amplitude over whole periods), and the
 * interval A +/- 1.96 SE covers the truth 95 % of the time. */
static void test_se_coverage(void **state)
{
    (void)state;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 23);
    const int trials = 400;
    const double sigma = 0.05, A0 = 0.1, rate = 4000.0;
    int covered = 0, pcovered = 0;
    double se_sum = 0;
    size_t n = 0;
    for (int tr = 0; tr < trials; tr++) {
        init(80.0, rate, 0.5, 10, 1);
        double ph = gsl_rng_uniform(rng) * TWO_PI - 3.14159;
        for (int i = 0; i < 2000; i++) {
            double t = i / rate, a = A0 * sin(TWO_PI * 80.0 * t + ph) + 1.0 +
                                     gsl_ran_gaussian(rng, sigma);
            shk_lockin_push(&win, t, &a);
        }
        shk_lockin_result r;
        dl_err err;
        assert_ok(shk_lockin_measure(&win, &r, &err), err);
        covered += fabs(r.amp - A0) <= 1.96 * r.amp_se;
        double dp = remainder(r.phase_rad - ph, TWO_PI);
        pcovered += fabs(dp) <= 1.96 * r.phase_se_rad;
        se_sum += r.amp_se;
        n = r.n;
    }
    gsl_rng_free(rng);
    /* binomial(400, 0.95): sd 1.1 %, so +/- 3.3 % is three sd */
    double cov = (double)covered / trials, pcov = (double)pcovered / trials;
    assert_true(cov > 0.917 && cov < 0.983);
    assert_true(pcov > 0.917 && pcov < 0.983);
    /* the SE itself: the mean over trials within 3 % of the formula (its
     * own sampling spread over 400 trials is ~0.2 %; 7 fitted terms shift
     * the residual dof by 7/2000) */
    assert_rel_close(se_sum / trials, sigma * sqrt(2.0 / (double)n), 0.03);
}

/* A phone at 100 Hz: 80 Hz shows at 20 Hz, 2f at 40 Hz, and 3f (240 Hz)
 * folds onto 40 Hz too: it is dropped, the rest measured exactly. */
static void test_alias_100hz(void **state)
{
    (void)state;
    init(80.0, 100.0, 2.0, 10, 1);
    double A[3] = {3.0, 0.15, 0.0}, p[3] = {0.3, 1.1, 0};
    for (int i = 0; i < 200; i++) {
        double t = 12.0 + i / 100.0; /* a clock that does not start at 0 */
        double a = wave(t, 80.0, 1.0, A, p);
        assert_int_equal(shk_lockin_push(&win, t, &a), 1);
    }
    shk_lockin_result r;
    dl_err err;
    assert_ok(shk_lockin_measure(&win, &r, &err), err);
    assert_close(r.alias_hz[0], 20.0, 1e-9);
    assert_close(r.alias_hz[1], 40.0, 1e-9);
    assert_close(r.alias_hz[2], 40.0, 1e-9);
    assert_true(r.fitted[0] && r.fitted[1] && !r.fitted[2]);
    assert_true(isnan(r.harm_pct[1]));
    assert_close(r.amp, 3.0, 1e-9);
    assert_close(r.phase_rad, 0.3, 1e-9);
    assert_close(r.harm_pct[0], 5.0, 1e-7);
}

/* 80 Hz at 160 Hz sampling is on fs/2: refused with the reason. */
static void test_alias_unmeasurable(void **state)
{
    (void)state;
    init(80.0, 160.0, 1.0, 10, 1);
    for (int i = 0; i < 160; i++) {
        double t = i / 160.0, a = sin(TWO_PI * 80 * t + 0.5);
        shk_lockin_push(&win, t, &a);
    }
    shk_lockin_result r;
    dl_err err;
    assert_int_equal(shk_lockin_measure(&win, &r, &err), DL_ENUMERIC);
    assert_contains(err.msg, "cannot be measured");
    assert_true(isnan(r.amp));
}

/* A phone's clock running 2 % fast sees the 80 Hz drive at 80 / 1.02 Hz
 * in its timestamps.  The fit finds it within 3 standard errors, and the
 * standard error is the Cramer-Rao bound's order, sqrt(12) sigma /
 * (2 pi A T sqrt(N)), within a factor 2 (the fit uses chunk phases, not
 * every sample). */
static void test_frequency_fit_phone_clock(void **state)
{
    (void)state;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 5);
    const double rate = 100.0, span = 4.0, sigma = 0.05, A0 = 1.0;
    const double f_true = 80.0 / 1.02;
    size_t n = (size_t)(span * rate);
    double *t = malloc(n * sizeof *t), *a = malloc(n * sizeof *a);
    for (size_t i = 0; i < n; i++) {
        t[i] = 3.5 + i / rate + gsl_ran_gaussian(rng, 1e-4); /* jittered stamps, exact */
        a[i] = A0 * sin(TWO_PI * f_true * t[i] + 0.2) + gsl_ran_gaussian(rng, sigma);
    }
    shk_lockin_cfg c;
    shk_lockin_cfg_default(&c);
    c.f_hz = 80.0;
    c.rate_hz = rate;
    c.chunks = 16;
    double f, se;
    dl_err err;
    assert_ok(shk_lockin_fit_frequency(&win, &c, t, a, n, &f, &se, &err), err);
    assert_close(f, f_true, 3 * se);
    double crb = sqrt(12.0) * sigma / (TWO_PI * A0 * span * sqrt((double)n));
    assert_true(se > 0.5 * crb && se < 2.0 * crb);
    /* retuned to it, the amplitude is the truth (at the nominal 80 Hz a
     * 1.6 Hz mismatch over 4 s would average it away) */
    c.f_hz = f;
    c.window_s = 4.5;
    assert_ok(shk_lockin_init(&win, &c, &err), err);
    for (size_t i = 0; i < n; i++)
        shk_lockin_push(&win, t[i], &a[i]);
    shk_lockin_result r;
    assert_ok(shk_lockin_measure(&win, &r, &err), err);
    assert_close(r.amp, A0, 4 * r.amp_se + 1e-3);
    free(t);
    free(a);
    gsl_rng_free(rng);
}

static void test_h_to_v(void **state)
{
    (void)state;
    shk_lockin_cfg c;
    dl_err err;
    shk_lockin_cfg_default(&c);
    c.rate_hz = 400.0;
    c.window_s = 1.0;
    c.axes = 3;
    c.vertical = 2;
    assert_ok(shk_lockin_init(&win, &c, &err), err);
    for (int i = 0; i < 400; i++) {
        double t = i / 400.0, s = sin(TWO_PI * 80 * t);
        double a[3] = {0.06 * s, 0.08 * sin(TWO_PI * 80 * t + 1.0), 9.81 + 1.0 * s};
        shk_lockin_push(&win, t, a);
    }
    shk_lockin_result r;
    assert_ok(shk_lockin_measure(&win, &r, &err), err);
    assert_close(r.amp, 1.0, 1e-9);
    assert_close(r.offset, 9.81, 1e-9);
    assert_close(r.h_to_v, 0.1, 1e-9);
}

/* The window slides: 0.5 s after an amplitude step only the new amplitude
 * is in it. */
static void test_window_slides(void **state)
{
    (void)state;
    init(80.0, 8000.0, 0.5, 10, 1);
    shk_lockin_result r;
    dl_err err;
    for (int i = 0; i < 16000; i++) {
        double t = i / 8000.0, a = (t < 1.0 ? 0.5 : 0.25) * sin(TWO_PI * 80 * t);
        shk_lockin_push(&win, t, &a);
        if (i == 9999) { /* t = 1.25 s: a mix of both */
            assert_ok(shk_lockin_measure(&win, &r, &err), err);
            assert_true(r.amp > 0.26 && r.amp < 0.49);
        }
    }
    assert_ok(shk_lockin_measure(&win, &r, &err), err);
    assert_close(r.amp, 0.25, 1e-9);
    assert_true(r.span_s > 0.44 && r.span_s < 0.5);
}

static void test_bad_samples(void **state)
{
    (void)state;
    init(80.0, 1000.0, 0.5, 10, 1);
    double a = 1.0, nan_a = NAN;
    assert_int_equal(shk_lockin_push(&win, 1.0, &a), 1);
    assert_int_equal(shk_lockin_push(&win, 1.0, &a), 0);    /* not increasing */
    assert_int_equal(shk_lockin_push(&win, 0.5, &a), 0);    /* backwards */
    assert_int_equal(shk_lockin_push(&win, NAN, &a), 0);
    assert_int_equal(shk_lockin_push(&win, 2.0, &nan_a), 0);
    assert_int_equal(win.rejected, 4);
    shk_lockin_result r;
    dl_err err;
    assert_int_equal(shk_lockin_measure(&win, &r, &err), DL_ENUMERIC); /* one sample */
    assert_contains(err.msg, "too few");
    /* clipping is counted */
    shk_lockin_cfg c = win.cfg;
    c.clip = 0.99;
    assert_ok(shk_lockin_init(&win, &c, &err), err);
    for (int i = 0; i < 500; i++) {
        double v = 1.2 * sin(TWO_PI * 80 * i / 1000.0);
        v = v > 1 ? 1 : v < -1 ? -1 : v;
        shk_lockin_push(&win, i / 1000.0, &v);
    }
    assert_ok(shk_lockin_measure(&win, &r, &err), err);
    assert_true(r.clipped > 50);
    /* a gap longer than the window empties it */
    a = 0.0;
    shk_lockin_push(&win, 100.0, &a);
    assert_int_equal(shk_lockin_measure(&win, &r, &err), DL_ENUMERIC);
}

static void test_bad_config(void **state)
{
    (void)state;
    shk_lockin_cfg c;
    dl_err err;
    shk_lockin_cfg_default(&c);
    c.f_hz = NAN;
    assert_int_equal(shk_lockin_init(&win, &c, &err), DL_EINVAL);
    assert_contains(err.msg, "f_hz");
    shk_lockin_cfg_default(&c);
    c.chunks = 1;
    assert_int_equal(shk_lockin_init(&win, &c, &err), DL_EINVAL);
    assert_contains(err.msg, "chunks");
    shk_lockin_cfg_default(&c);
    c.axes = 2;
    assert_int_equal(shk_lockin_init(&win, &c, &err), DL_EINVAL);
    shk_lockin_cfg_default(&c);
    c.vertical = 1;
    assert_int_equal(shk_lockin_init(&win, &c, &err), DL_EINVAL);
    assert_contains(err.msg, "vertical");
    shk_lockin_cfg_default(&c);
    assert_ok(shk_lockin_init(&win, &c, &err), err);
    assert_int_equal(shk_lockin_retune(&win, -1.0), 0);
    assert_close(win.cfg.f_hz, 80.0, 0);
    assert_int_equal(shk_lockin_retune(&win, 81.0), 1);
    /* uniform input without a rate takes nothing */
    float x[4] = {0};
    assert_int_equal(shk_lockin_push_uniform(&win, x, 4, 1, 0), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pure_sine_uniform),
        cmocka_unit_test(test_harmonics),
        cmocka_unit_test(test_se_coverage),
        cmocka_unit_test(test_alias_100hz),
        cmocka_unit_test(test_alias_unmeasurable),
        cmocka_unit_test(test_frequency_fit_phone_clock),
        cmocka_unit_test(test_h_to_v),
        cmocka_unit_test(test_window_slides),
        cmocka_unit_test(test_bad_samples),
        cmocka_unit_test(test_bad_config),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
