/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The measured band of gamma/gamma_F (dl_gamma_band) from synthetic
 * session logs written here: which rows count (warm-up, settling, faults,
 * an earlier target left out and counted), the band's ends exactly as
 * defined (GSL's 2.5/97.5 % quantiles), a flat log (lo = hi, the band's
 * model is the point model bit for bit), "not held", bad logs naming file,
 * line and field, and the model over the band through the scene path (D's
 * band is the min/max over the samples: not monotone in paper mode). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dl_compare.h"
#include "dl_gamma_band.h"
#include "dl_scene.h"
#include "dl_scene_band.h"
#include "dl_scene_run.h"
#include "test_util.h"

#define HEAD                                                                               \
    "# droplab 0.1.0, shaker session log\n"                                                \
    "# sensor.window_s = 0.5 s\n"                                                          \
    "t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,"           \
    "measured_gamma_over_gammaF,measured_se,measured_g,harmonic2_pct,harmonic3_pct,hold,"  \
    "sensor,event\n"

typedef struct logbuf {
    char s[1 << 16];
    size_t n;
    double t;
} logbuf;

static void row(logbuf *l, const char *state, double set, double meas, const char *hold,
                const char *sensor)
{
    l->n += (size_t)snprintf(l->s + l->n, sizeof l->s - l->n,
                             "%.1f,%s,%.6g,0.2,0.2,80,%.9g,4e-05,4.4,0.01,0.07,%s,%s,\"\"\n",
                             l->t, state, set, meas, hold, sensor);
    l->t += 0.1;
}

static void start(logbuf *l)
{
    l->n = (size_t)snprintf(l->s, sizeof l->s, HEAD);
    l->t = 0.0;
    row(l, "ramping-up", 1.047, 0, "open", "wait");
}

/* 3 warm-up rows (open), 5 settling rows (held within 0.5 s of closing),
 * 101 held readings 1.040 + 1e-5 k, 2 frozen rows, the ramp down */
static void known_series(logbuf *l)
{
    start(l);
    for (int i = 0; i < 3; i++)
        row(l, "running", 1.047, 1.03, "open", "ok");
    for (int i = 0; i < 5; i++)
        row(l, "running", 1.047, 1.02, "hold", "ok");
    for (int k = 0; k <= 100; k++)
        row(l, "running", 1.047, 1.040 + 1e-5 * (double)((k * 37) % 101), "hold", "ok");
    row(l, "running", 1.047, NAN, "frozen", "silent");
    row(l, "running", 1.047, NAN, "frozen", "silent");
    row(l, "ramping-down", 1.047, NAN, "down", "silent");
}

static void test_known_series(void **state)
{
    (void)state;
    static logbuf l;
    known_series(&l);
    dl_gamma_band b;
    dl_err err;
    assert_ok(dl_gamma_band_parse(l.s, l.n, "known.csv", &b, &err), err);
    assert_int_equal(b.used, 101);
    assert_int_equal(b.out_open, 3);
    assert_int_equal(b.out_settling, 5);
    assert_int_equal(b.out_fault, 2);
    assert_int_equal(b.running, 111);
    assert_true(b.held);
    /* 101 evenly spaced readings (shuffled): the quantile at p sits at
     * index p (n - 1) = 2.5 and 97.5 of the sorted ones, half way between
     * two: 1.040025 and 1.040975 (the tolerance: the readings' own
     * rounding to 9 digits in the log) */
    assert_close(b.lo, 1.040025, 1e-9);
    assert_close(b.hi, 1.040975, 1e-9);
    assert_close(b.mean, 1.0405, 1e-9);
    /* sd of 0..100 times 1e-5: sqrt(101 * 102 / 12 / ... ) = 29.30 e-5 */
    assert_close(b.sd, 1e-5 * sqrt(101.0 * 102.0 / 12.0), 1e-9);
    assert_close(b.used_s, 10.1, 1e-9);
    assert_close(b.held_s, 10.6, 1e-9);
    assert_close(b.run_s, 11.1, 1e-9);
    double g[DL_BAND_SAMPLES];
    assert_int_equal(dl_gamma_band_gammas(&b, g), DL_BAND_SAMPLES);
    assert_close(g[0], b.lo, 0);
    assert_close(g[DL_BAND_SAMPLES - 1], b.hi, 0);
    char t[2048];
    dl_gamma_band_text(&b, t, sizeof t);
    assert_contains(t, "measured gamma/gamma_F 1.0405 +/- ");
    assert_contains(t, "held 10.6 s of 11.1 s running");
    assert_contains(t, "3 open loop");
    assert_contains(t, "5 settling");
    assert_contains(t, "2 frozen or down");
    assert_contains(t, "calibration error is not in the band");
}

/* a target changed by the console: the earlier target's rows left out */
static void test_target_change(void **state)
{
    (void)state;
    static logbuf l;
    start(&l);
    for (int i = 0; i < 20; i++)
        row(&l, "running", 1.040, 1.040, "hold", "ok");
    for (int i = 0; i < 30; i++)
        row(&l, "running", 1.045, 1.045 + 1e-4 * (i % 2), "hold", "ok");
    dl_gamma_band b;
    dl_err err;
    assert_ok(dl_gamma_band_parse(l.s, l.n, "step.csv", &b, &err), err);
    assert_close(b.target, 1.045, 0);
    assert_int_equal(b.out_target, 20);
    assert_int_equal(b.out_settling, 5);
    assert_int_equal(b.used, 25);
    assert_true(b.lo >= 1.045 && b.hi <= 1.0451);
}

static void small_scene(dl_scene *sc, const char *starts, const char *T)
{
    dl_err err;
    assert_ok(dl_scene_open("histogram", NULL, NULL, sc, &err), err);
    assert_ok(dl_scene_set(sc, "ensemble", "starts", starts, "test: ", &err), err);
    assert_ok(dl_scene_set(sc, "ensemble", "T_max", T, "test: ", &err), err);
    assert_ok(dl_scene_check(sc, &err), err);
}

/* sd 0: lo = hi = the mean; the band's model is the point model */
static void test_flat(void **state)
{
    (void)state;
    static logbuf l;
    start(&l);
    row(&l, "running", 1.047, 1.047, "open", "ok");
    for (int i = 0; i < 40; i++)
        row(&l, "running", 1.047, 1.047, "hold", "ok");
    dl_gamma_band b;
    dl_err err;
    assert_ok(dl_gamma_band_parse(l.s, l.n, "flat.csv", &b, &err), err);
    assert_close(b.sd, 0, 0);
    assert_close(b.lo, 1.047, 0);
    assert_close(b.hi, 1.047, 0);
    double g[DL_BAND_SAMPLES];
    assert_int_equal(dl_gamma_band_gammas(&b, g), 1);
    dl_scene sc;
    small_scene(&sc, "6", "10");
    assert_ok(dl_scene_band(&sc, &b, 200, 1, &err), err);
    assert_int_equal(b.n_model, 1);
    /* the point model: the same scene's ensemble at 1.047 */
    dl_plan plan;
    dl_model m;
    dl_ens_config c;
    sc.outputs |= DL_OUT_DIFFUSION;
    assert_ok(dl_plan_compile(&sc, &plan, &err), err);
    double g0 = 1.047, x0[6];
    assert_ok(dl_scene_models_at(&sc, &plan, &g0, 1, &m, &err), err);
    assert_ok(dl_scene_ens_config(&sc, &plan, &m, &c, &err), err);
    dl_scene_starts(&sc, x0);
    dl_ens_result r;
    assert_ok(dl_ens_run(&c, &m, 1, x0, 6, &r, &err), err);
    dl_interval sd;
    assert_ok(dl_ens_boot_velocity_sd(&r, 200, 0.95, 1, &sd, &err), err);
    dl_ens_result_free(&r);
    assert_true(b.sd_min == sd.estimate && b.sd_max == sd.estimate);
    assert_true(b.at_mean_sd == sd.estimate);
    double lo, hi;
    dl_gamma_band_ratio(&b, 1, &lo, &hi);
    assert_true(lo == 1.0 && hi == 1.0);
}

static void test_not_held(void **state)
{
    (void)state;
    static logbuf l;
    dl_gamma_band b;
    dl_err err;
    char t[2048];
    /* the loop never closed, the sensor measured: the open-loop spread */
    start(&l);
    for (int i = 0; i < 30; i++)
        row(&l, "running", 1.047, 1.03 + 1e-4 * i, "open", "ok");
    assert_ok(dl_gamma_band_parse(l.s, l.n, "open.csv", &b, &err), err);
    assert_false(b.held);
    assert_int_equal(b.used, 30);
    assert_int_equal(b.out_open, 30);
    dl_gamma_band_text(&b, t, sizeof t);
    assert_contains(t, "the drive was NOT held (held 0.0 s of 3.0 s running");
    assert_contains(t, "open-loop spread");
    /* held under 90 % of the time: not held either */
    start(&l);
    for (int i = 0; i < 10; i++)
        row(&l, "running", 1.047, 1.046, "hold", "ok");
    for (int i = 0; i < 10; i++)
        row(&l, "running", 1.047, NAN, "frozen", "stalled");
    assert_ok(dl_gamma_band_parse(l.s, l.n, "half.csv", &b, &err), err);
    assert_false(b.held);
    dl_gamma_band_text(&b, t, sizeof t);
    assert_contains(t, "NOT held");
    /* nothing measured at all */
    start(&l);
    for (int i = 0; i < 10; i++)
        row(&l, "running", 1.047, 0, "open", "wait");
    assert_ok(dl_gamma_band_parse(l.s, l.n, "none.csv", &b, &err), err);
    assert_int_equal(b.used, 0);
    assert_true(isnan(b.lo));
    dl_gamma_band_text(&b, t, sizeof t);
    assert_contains(t, "NOT held and nothing was measured");
    double g[DL_BAND_SAMPLES];
    assert_int_equal(dl_gamma_band_gammas(&b, g), 0);
}

static void expect_bad(const char *text, const char *name, const char *m1, const char *m2)
{
    dl_gamma_band b;
    dl_err err;
    assert_int_not_equal(dl_gamma_band_parse(text, strlen(text), name, &b, &err), DL_OK);
    assert_contains(err.msg, m1);
    assert_contains(err.msg, m2);
}

static void test_bad_logs(void **state)
{
    (void)state;
    expect_bad("t_s,state,gamma_over_gammaF,measured_gamma_over_gammaF,measured_se,sensor\n"
               "0.1,running,1.047,1.047,1e-5,ok\n0.2,running,1.047,1.047,1e-5,ok\n",
               "nohold.csv", "nohold.csv:1:", "no column 'hold'");
    expect_bad(HEAD "0.1,running,1.047,0.2,0.2,80,1.047,4e-05,4.4,0,0,hold,ok,\"\"\n"
                    "0.2,running,1.047,0.2,0.2,80,abc,4e-05,4.4,0,0,hold,ok,\"\"\n",
               "text.csv", "text.csv:5:", "measured_gamma_over_gammaF");
    expect_bad(HEAD "0.1,running,1.047,0.2,0.2,80,1.047,4e-05,4.4,0,0,hold,ok,\"\"\n"
                    "0.7,running,1.047,0.2,0.2,80,nan,4e-05,4.4,0,0,hold,ok,\"\"\n",
               "nan.csv", "nan.csv:5: field measured_gamma_over_gammaF is nan",
               "the loop held");
    expect_bad(HEAD "0.1,running,1.047,0.2,0.2,80,1.047,4e-05,4.4,0,0,hold,ok,\"\"\n",
               "one.csv", "one.csv:3:", "1 data row(s)");
    expect_bad(HEAD "nan,running,1.047,0.2,0.2,80,1.047,4e-05,4.4,0,0,hold,ok,\"\"\n"
                    "0.2,running,1.047,0.2,0.2,80,1.047,4e-05,4.4,0,0,hold,ok,\"\"\n",
               "t.csv", "t.csv:4: field t_s", "not a time");
    dl_gamma_band b;
    dl_err err;
    assert_int_not_equal(dl_gamma_band_read("/nonexistent/x.csv", &b, &err), DL_OK);
    assert_contains(err.msg, "/nonexistent/x.csv");
}

/* a band of n readings spread evenly over [lo, hi] */
static void spread(dl_gamma_band *b, double lo, double hi)
{
    static logbuf l;
    start(&l);
    for (int k = 0; k <= 100; k++)
        row(&l, "running", 1.047, lo + (hi - lo) * (double)k / 100.0, "hold", "ok");
    dl_err err;
    assert_ok(dl_gamma_band_parse(l.s, l.n, "spread.csv", b, &err), err);
}

/* The model over a band, paper mode.  sd: from 1.002 (a droplet barely
 * walking) to 1.047 the model's sd rises sevenfold, so the band's lowest sd
 * is at its low end and its highest at its high end, even at 20 starts x 40
 * T_F (0.68 and 4.41 cm/s; in between paper mode is not monotone at this
 * size).  D over 1.040 to 1.045 (60 starts x 80 T_F): its highest value is
 * inside the band (0.21 at 1.0425 against 0.14 and 0.10 at the ends), as
 * the full ensembles show too (droplab sweep: 0.156 at 1.042, 0.099 at
 * 1.040, 0.097 at 1.045), so the band of D is the max over the samples. */
static void test_model_over_band(void **state)
{
    (void)state;
    dl_gamma_band b;
    dl_err err;
    dl_scene sc;
    spread(&b, 1.00, 1.05);
    /* the first 5 settling: 96 readings 1.00 + 0.0005 k, k = 5..100, the
     * 2.5 % quantile at index 0.025 x 95 = 2.375: k = 7.375 */
    assert_int_equal(b.used, 96);
    assert_close(b.lo, 1.0036875, 1e-12);
    b.lo = 1.002;
    b.hi = 1.047;
    small_scene(&sc, "20", "40");
    assert_ok(dl_scene_band(&sc, &b, 200, 0, &err), err);
    assert_int_equal(b.n_model, DL_BAND_SAMPLES);
    assert_close(b.model[0].gamma, 1.002, 1e-15);
    assert_close(b.model[DL_BAND_SAMPLES - 1].gamma, 1.047, 1e-15);
    assert_true(b.sd_min == b.model[0].sd.estimate);
    assert_true(b.sd_max == b.model[DL_BAND_SAMPLES - 1].sd.estimate);
    assert_true(b.sd_ci_lo <= b.sd_min && b.sd_ci_hi >= b.sd_max);

    spread(&b, 1.040, 1.045);
    b.lo = 1.040;
    b.hi = 1.045;
    small_scene(&sc, "60", "80");
    assert_ok(dl_scene_band(&sc, &b, 200, 0, &err), err);
    double ends = fmax(b.model[0].D.estimate, b.model[DL_BAND_SAMPLES - 1].D.estimate);
    assert_true(b.D_max > ends);
    double mx = -1;
    for (size_t i = 0; i < b.n_model; i++)
        mx = fmax(mx, b.model[i].D.estimate);
    assert_true(b.D_max == mx);
    char t[2048];
    dl_gamma_band_text(&b, t, sizeof t);
    assert_contains(t, "over that band (5 gammas)");
}

/* compare's test against a band: a model track at 1.047 with positions
 * doubled (velocities x 2, D x 4) is rejected at 1.047 alone, and is no
 * disagreement against a band over which the model's sd reaches 2.05 and
 * its D 4.1 times their values at 1.047 (the observation is tested at the
 * band's nearest ratio).  3 s at 30 Hz, M = 80 fixed: 1/(M + 1) is below
 * Holm's first threshold alpha/4, so a far value can be rejected. */
static void test_compare_band(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_model m;
    dl_err err;
    assert_ok(dl_model_init(&m, &p, &err), err);
    enum { N = 90 };
    double x[N];
    unsigned char mk[N];
    assert_ok(dl_compare_record(&m, NULL, 0.37, 2.0, 1.0 / 30, 0.0, NULL, x, N, &err), err);
    for (int i = 0; i < N; i++) {
        x[i] *= 2.0;
        mk[i] = 1;
    }
    dl_compare_config c;
    dl_compare_config_default(&c);
    c.n_sims = c.max_sims = 80;
    c.boot = 50;
    c.pool_sims = 10;     /* the KS pool: enough for a distance, cheap */
    c.transient_s = 0.5;  /* the recordings' start from rest: cheap, the same for both runs */
    dl_compare_result r;
    assert_ok(dl_compare_run(x, mk, N, 1.0 / 30, &m, &c, &r, &err), err);
    assert_int_equal(r.verdict, DL_COMPARE_INCONSISTENT);
    assert_true(r.stat[DL_COMPARE_SD].reject);
    assert_false(r.band);
    assert_true(r.stat[DL_COMPARE_SD].band == 1.0 &&
                r.stat[DL_COMPARE_SD].band_hi == r.stat[DL_COMPARE_SD].sim_hi);
    const double sd_hi = r.stat[DL_COMPARE_SD].sim_hi;
    dl_compare_free(&r);
    c.band_sd_lo = c.band_D_lo = 1.0;
    c.band_sd_hi = 2.05;
    c.band_D_hi = 4.1;
    assert_ok(dl_compare_run(x, mk, N, 1.0 / 30, &m, &c, &r, &err), err);
    assert_true(r.band);
    for (int k = 0; k < DL_COMPARE_NSTATS; k++)
        assert_false(r.stat[k].reject);
    assert_int_not_equal(r.verdict, DL_COMPARE_INCONSISTENT);
    /* the observed sd is reported as it is; it is tested at ratio obs/median
     * (about 2, inside the band) */
    assert_true(r.stat[DL_COMPARE_SD].band > 1.5 && r.stat[DL_COMPARE_SD].band <= 2.05);
    assert_close(r.stat[DL_COMPARE_SD].band_hi, 2.05 * sd_hi, 1e-12 * sd_hi);
    dl_compare_free(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_known_series),  cmocka_unit_test(test_target_change),
        cmocka_unit_test(test_flat),          cmocka_unit_test(test_not_held),
        cmocka_unit_test(test_bad_logs),      cmocka_unit_test(test_model_over_band),
        cmocka_unit_test(test_compare_band),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
