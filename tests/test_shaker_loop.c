/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The hold controller (firmware/core/shk_loop) on a first-order plant with
 * the lock-in's window as its measurement: settling, overshoot, gain
 * drift, anti-windup at the limits, and every fault: frozen at the last
 * good level, then down after freeze_s, never wound up. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "shk_loop.h"
#include "test_util.h"

#define DT 0.01     /* plant step, s */
#define WIN 50      /* measurement window, steps (0.5 s, the lock-in's default) */
#define EVERY 10    /* a measurement and a control step every 0.1 s */

/* The plant: the drive level ramps to the commanded one in 0.1 s (the
 * core's ramp at hold's update rate), the acceleration follows it with a
 * 20 ms lag (a speaker of Q 3 at 80 Hz: Q / (pi f) ~ 12 ms, rounded up),
 * gain G(t) g per level; the sensor reports the mean of the last WIN steps
 * (a boxcar, as the lock-in's window). */
typedef struct plant {
    double t, level, cmd, from, ramp_t, y;
    double gain;            /* g per level now */
    double hist[WIN];
    double lhist[WIN];
    int nh, k;
    double max_level_seen;
} plant;

static void plant_step(plant *p)
{
    p->ramp_t += DT;
    double f = p->ramp_t >= 0.1 ? 1.0 : p->ramp_t / 0.1;
    p->level = p->from + (p->cmd - p->from) * f;
    if (p->level > p->max_level_seen)
        p->max_level_seen = p->level;
    p->y += (p->gain * p->level - p->y) * (DT / 0.02);
    p->hist[p->k] = p->y;
    p->lhist[p->k] = p->level;
    p->k = (p->k + 1) % WIN;
    if (p->nh < WIN)
        p->nh++;
    p->t += DT;
}

static void plant_command(plant *p, double level)
{
    if (level == p->cmd)
        return;
    p->from = p->level;
    p->cmd = level;
    p->ramp_t = 0;
}

static double mean_of(const plant *p, const double *h)
{
    double s = 0;
    for (int i = 0; i < p->nh; i++)
        s += h[i];
    return p->nh ? s / p->nh : 0;
}

static double plant_measure(const plant *p) { return mean_of(p, p->hist); }

static shk_loop loop;
static plant pl;

static void setup_loop(double target, double cal_gain, double true_gain, double max_level)
{
    shk_loop_cfg c;
    dl_err err;
    shk_loop_default(&c);
    c.target = target;
    c.threshold_g = 4.29;
    c.gain_g_per_level = cal_gain;
    c.max_level = max_level;
    assert_ok(shk_loop_init(&loop, &c, &err), err);
    memset(&pl, 0, sizeof pl);
    pl.gain = true_gain;
    pl.ramp_t = 1;
}

/* Runs `seconds`; se_rel is the reported relative standard error; a
 * sensor verdict and a stall flag inject faults.  Tracks the measured ratio's
 * extremes after t_from. */
typedef struct run_opts {
    double se_rel;
    shk_sense sensor;
    int stalled;     /* 1: no sample arrives */
    int silent;      /* 1: the sensor reads 0 */
    double gain_mul; /* the sensor's reading times this (a sensor slipping) */
} run_opts;

static double last_sample;

static void run(double seconds, const run_opts *o, double t_from, double *lo, double *hi)
{
    int steps = (int)(seconds / DT + 0.5);
    for (int i = 0; i < steps; i++) {
        plant_step(&pl);
        if (!o->stalled)
            last_sample = pl.t;
        if (((int)(pl.t / DT + 0.5)) % EVERY)
            continue;
        double amp = o->silent ? 0 : plant_measure(&pl) * (o->gain_mul > 0 ? o->gain_mul : 1);
        shk_loop_in in = {
            .now_s = pl.t,
            .sample_s = last_sample,
            .fresh = !o->stalled,
            .amp_g = amp,
            .amp_se_g = o->silent ? 1e-6 : amp * (o->se_rel > 0 ? o->se_rel : 1e-4),
            .level_now = pl.level,
            .level_window = mean_of(&pl, pl.lhist),
            .drive_steady = 1,
            .sensor = o->sensor,
        };
        double lv = shk_loop_update(&loop, &in);
        assert_true(lv <= loop.cfg.max_level);
        if (loop.mode == SHK_LOOP_DOWN)
            lv = 0; /* the shaker ramps down */
        plant_command(&pl, lv);
        double ratio = plant_measure(&pl) / loop.cfg.threshold_g;
        if (lo && pl.t >= t_from) {
            if (ratio < *lo)
                *lo = ratio;
            if (ratio > *hi)
                *hi = ratio;
        }
    }
}

static const run_opts CLEAN = {0};

/* The speaker 4 % weaker than its calibration: the feed-forward misses by
 * 4 %, the loop closes it.  Settled within 0.05 % (half the hold
 * specification) 3 s after the first measurement, and the overshoot of a
 * 1 % step under 0.3 % of gamma. */
static void test_settles_and_step(void **state)
{
    (void)state;
    setup_loop(1.047, 20.0, 19.2, 0.5);
    double lo = 1e9, hi = -1e9;
    run(4.0, &CLEAN, 4.0, &lo, &hi);
    assert_int_equal(loop.mode, SHK_LOOP_HOLD);
    lo = 1e9, hi = -1e9;
    run(4.0, &CLEAN, 0, &lo, &hi);
    assert_close(lo, 1.047, 1.047 * 5e-4);
    assert_close(hi, 1.047, 1.047 * 5e-4);
    /* a 1 % step up */
    dl_err err;
    assert_ok(shk_loop_set_target(&loop, 1.047 * 1.01, &err), err);
    lo = 1e9, hi = -1e9;
    double t0 = pl.t;
    run(3.0, &CLEAN, t0, &lo, &hi);
    assert_true(hi <= 1.047 * 1.01 * 1.003);
    lo = 1e9, hi = -1e9;
    run(1.0, &CLEAN, 0, &lo, &hi);
    assert_close(lo, 1.047 * 1.01, 1.047 * 1e-3);
    assert_close(hi, 1.047 * 1.01, 1.047 * 1e-3);
    assert_true(pl.max_level_seen <= 0.5);
}

/* A coil warming: the gain falls 5 % over 60 s; the loop holds within
 * 0.1 % of gamma all along after settling. */
static void test_drift_held(void **state)
{
    (void)state;
    setup_loop(1.047, 20.0, 20.0, 0.5);
    run(5.0, &CLEAN, 1e9, NULL, NULL);
    double lo = 1e9, hi = -1e9;
    for (int s = 0; s < 60; s++) {
        pl.gain = 20.0 * (1 - 0.05 * s / 60.0);
        run(1.0, &CLEAN, 0, &lo, &hi);
    }
    assert_close(lo, 1.047, 1.047 * 1e-3);
    assert_close(hi, 1.047, 1.047 * 1e-3);
    assert_int_equal(loop.mode, SHK_LOOP_HOLD);
}

/* max_level under what the target needs: the level sits at max_level,
 * never above, flagged as limited; once the speaker recovers, the level
 * comes off the limit at once (nothing stored: no windup), and gamma does
 * not overshoot by more than the step's own transient. */
static void test_anti_windup_at_limit(void **state)
{
    (void)state;
    setup_loop(1.047, 20.0, 20.0, 0.24); /* ff = 0.2246 */
    pl.gain = 18.0;                      /* needs 0.2495 > 0.24 */
    run(20.0, &CLEAN, 1e9, NULL, NULL);
    assert_true(loop.limited);
    assert_close(loop.level, 0.24, 1e-12);
    assert_true(pl.max_level_seen <= 0.24);
    pl.gain = 20.0; /* needs 0.2246: gamma jumps to 1.119 at the level 0.24 */
    run(2.0, &CLEAN, 1e9, NULL, NULL);
    /* 2 s later it is back within 0.1 %: an integral wound up by 20 s at
     * the limit would still hold the level up */
    double lo = 1e9, hi = -1e9;
    run(2.0, &CLEAN, 0, &lo, &hi);
    assert_close(hi, 1.047, 1.047 * 1e-3);
    assert_close(lo, 1.047, 1.047 * 1e-3);
    /* the trim bounds what a slipping sensor can ask for */
    setup_loop(1.047, 20.0, 20.0, 0.5);
    run(3.0, &CLEAN, 1e9, NULL, NULL);
    run_opts slip = {.gain_mul = 0.78};
    run(20.0, &slip, 1e9, NULL, NULL);
    assert_true(loop.level <= shk_loop_ff(&loop) * 1.25 + 1e-12);
}

static void check_fault(const run_opts *bad, shk_sense want)
{
    setup_loop(1.047, 20.0, 19.0, 0.5);
    run(5.0, &CLEAN, 1e9, NULL, NULL);
    assert_int_equal(loop.mode, SHK_LOOP_HOLD);
    double good = loop.good_level;
    run(2.0, bad, 1e9, NULL, NULL);
    assert_int_equal(loop.mode, SHK_LOOP_FROZEN);
    assert_int_equal(loop.reason, want);
    /* frozen at the last good level: not raised while the sensor is lost */
    assert_true(loop.level <= good + 1e-12);
    assert_close(pl.cmd, loop.good_level, 1e-12);
    run(5.0, bad, 1e9, NULL, NULL);
    assert_int_equal(loop.mode, SHK_LOOP_DOWN);
    assert_int_equal(loop.reason, want);
    assert_close(pl.cmd, 0.0, 0);
    /* latched: even a good sensor does not bring it back */
    run(1.0, &CLEAN, 1e9, NULL, NULL);
    assert_int_equal(loop.mode, SHK_LOOP_DOWN);
}

static void test_faults(void **state)
{
    (void)state;
    run_opts stall = {.stalled = 1};
    check_fault(&stall, SHK_SENSE_STALLED);
    run_opts silent = {.silent = 1};
    check_fault(&silent, SHK_SENSE_SILENT);
    run_opts noisy = {.se_rel = 0.02};
    check_fault(&noisy, SHK_SENSE_NOISY);
    run_opts wrong = {.gain_mul = 3.0};
    check_fault(&wrong, SHK_SENSE_IMPLAUSIBLE);
    run_opts gone = {.sensor = SHK_SENSE_GONE};
    check_fault(&gone, SHK_SENSE_GONE);
    run_opts stopped = {.sensor = SHK_SENSE_STOPPED};
    check_fault(&stopped, SHK_SENSE_STOPPED);
}

/* A stall of 1.5 s (frozen) then samples again: back to holding, the
 * level resumed from the frozen one. */
static void test_fault_recovers(void **state)
{
    (void)state;
    setup_loop(1.047, 20.0, 19.0, 0.5);
    run(5.0, &CLEAN, 1e9, NULL, NULL);
    run_opts stall = {.stalled = 1};
    run(2.0, &stall, 1e9, NULL, NULL);
    assert_int_equal(loop.mode, SHK_LOOP_FROZEN);
    double lo = 1e9, hi = -1e9;
    run(3.0, &CLEAN, 0, &lo, &hi);
    assert_int_equal(loop.mode, SHK_LOOP_HOLD);
    assert_int_equal(loop.reason, SHK_SENSE_OK);
    assert_close(hi, 1.047, 1.047 * 1e-3);
}

static void test_names_and_config(void **state)
{
    (void)state;
    for (int s = 0; s < SHK_SENSE_COUNT; s++) {
        assert_true(strlen(shk_sense_name((shk_sense)s)) > 0);
        assert_true(strlen(shk_sense_text((shk_sense)s)) > 0);
    }
    assert_string_equal(shk_sense_name(SHK_SENSE_STALLED), "stalled");
    assert_string_equal(shk_sense_name((shk_sense)99), "unknown");
    assert_false(shk_sense_is_fault(SHK_SENSE_WAIT));
    assert_true(shk_sense_is_fault(SHK_SENSE_NOISY));
    assert_string_equal(shk_loop_mode_name(SHK_LOOP_FROZEN), "frozen");
    shk_loop_cfg c;
    dl_err err;
    shk_loop_default(&c);
    assert_int_equal(shk_loop_init(&loop, &c, &err), DL_EINVAL); /* no calibration */
    assert_contains(err.msg, "gain_g_per_level");
    c.gain_g_per_level = 20;
    c.max_level = 0.95;
    assert_int_equal(shk_loop_init(&loop, &c, &err), DL_EINVAL);
    assert_contains(err.msg, "max_level");
    c.max_level = 0.5;
    c.ki = NAN;
    assert_int_equal(shk_loop_init(&loop, &c, &err), DL_EINVAL);
    c.ki = 2;
    assert_ok(shk_loop_init(&loop, &c, &err), err);
    assert_int_equal(shk_loop_set_target(&loop, -1, &err), DL_EINVAL);
    assert_close(shk_loop_ff(&loop), 4.29 / 20, 1e-12);
    /* the feed-forward never exceeds max_level */
    assert_ok(shk_loop_set_target(&loop, 50, &err), err);
    assert_close(shk_loop_ff(&loop), 0.5, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_settles_and_step),
        cmocka_unit_test(test_drift_held),
        cmocka_unit_test(test_anti_windup_at_limit),
        cmocka_unit_test(test_faults),
        cmocka_unit_test(test_fault_recovers),
        cmocka_unit_test(test_names_and_config),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
