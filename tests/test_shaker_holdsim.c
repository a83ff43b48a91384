/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The host's hold loop (firmware/hold.c) in simulated time with a clocked
 * sensor: a phone on the dish sampling the plant (tests/plant.c) at 100 Hz
 * on its own clock, 2 % fast and offset, its samples arriving 150 ms late
 * in batches.  The loop must find the drive frequency in the phone's clock
 * (80 / 1.02 Hz), then hold the dish's TRUE gamma at the target; a phone
 * that stops measuring or stalls freezes the level and ramps down. */
#include "../firmware/hold.c"
#include "plant.c"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>

#include <cmocka.h>

#include "test_util.h"

#define FS 48000.0
#define BLOCK 2400 /* 50 ms: the shaker's tick */
#define QMAX 8192
#define HV_X 0.03 /* the phone's horizontal axes see these fractions of the vertical */
#define HV_Y 0.04

typedef struct sim {
    double t;             /* host time, s */
    uint64_t n;           /* drive samples rendered */
    shk_ctl ctl;
    shk_dsp dsp;
    plant pl;
    shk_lockin truth;     /* the dish's true fundamental, host clock */
    /* the phone */
    double clock_err, offset, noise_g, latency_s;
    uint64_t k;           /* next phone sample number */
    sensor_sample q[QMAX];
    double due[QMAX];     /* host time each queued sample is delivered */
    size_t head, tail;
    double stop_at, stall_from, stall_to; /* faults (host time; inf = never) */
    uint64_t rng;
} sim;

static sim S;

static double sim_clock(void *ctx) { return ((sim *)ctx)->t; }

static double phone_gauss(void)
{
    S.rng ^= S.rng >> 12;
    S.rng ^= S.rng << 25;
    S.rng ^= S.rng >> 27;
    double u = ((double)((S.rng * 2685821657736338717ull) >> 11) + 0.5) / 9007199254740992.0;
    S.rng ^= S.rng >> 12;
    S.rng ^= S.rng << 25;
    S.rng ^= S.rng >> 27;
    double v = ((double)((S.rng * 2685821657736338717ull) >> 11) + 0.5) / 9007199254740992.0;
    return sqrt(-2 * log(u)) * cos(6.283185307179586 * v);
}

static size_t phone_poll(void *self, sensor_sample *buf, size_t max, shk_sense *status, char *why,
                         size_t why_cap)
{
    sim *s = self;
    *status = SHK_SENSE_OK;
    why[0] = '\0';
    if (s->t >= s->stop_at) {
        *status = SHK_SENSE_STOPPED;
        snprintf(why, why_cap, "the phone's measurement was stopped");
        return 0;
    }
    if (s->t >= s->stall_from && s->t < s->stall_to)
        return 0;
    size_t n = 0;
    while (s->head != s->tail && n < max && s->due[s->head] <= s->t) {
        buf[n++] = s->q[s->head];
        s->head = (s->head + 1) % QMAX;
    }
    return n;
}

static void phone_info(void *self, sensor_info *info)
{
    (void)self;
    info->name = "simulated phone";
    info->axes = 3;
    info->vertical = 2;
    info->rate_hz = 100.0;
    info->uniform = 0;
    info->clip_g = 8.0; /* a phone IMU's +/- 8 g */
    info->latency_s = 0.15;
}

static void phone_close(void *self) { (void)self; }

static const sensor_ops phone_ops = {phone_poll, phone_info, phone_close};

static void say(const char *line) { print_message("%s\n", line); }

static hold H;

static void setup(void)
{
    memset(&S, 0, sizeof S);
    S.clock_err = 0.02;
    S.offset = 1234.5;
    S.noise_g = 0.02;
    S.latency_s = 0.15;
    S.stop_at = S.stall_from = S.stall_to = INFINITY;
    S.rng = 99;
    dl_err err;
    assert_ok(shk_ctl_init(&S.ctl, FS, 80.0, 0.5, 0.5, &err), err);
    shk_dsp_init(&S.dsp);
    plant_cfg pc;
    plant_default(&pc);
    pc.noise_g = 0.0; /* the phone adds its own */
    pc.latency_s = 0.0;
    assert_int_equal(plant_init(&S.pl, &pc), 0);
    shk_lockin_cfg lc;
    shk_lockin_cfg_default(&lc);
    lc.rate_hz = FS;
    assert_ok(shk_lockin_init(&S.truth, &lc, &err), err);
    dl_params p;
    dl_params_default(&p);
    p.level_at_threshold = 0.2;
    p.max_level = 0.5;
    p.freeze_s = 1.5;
    shaker_sensor sensor = {&phone_ops, &S};
    assert_ok(hold_init(&H, &p, 1.047, 0, sensor, FS, &err), err);
    H.clock = sim_clock;
    H.clock_ctx = &S;
    assert_ok(shk_ctl_set_trim_ramp(&S.ctl, HOLD_UPDATE_S, &err), err);
    H.loop.cfg.slew_per_s = 0.5 / 0.5;
    assert_ok(shk_ctl_set_level(&S.ctl, 1.047 * 0.2, &err), err);
    assert_ok(shk_ctl_start(&S.ctl, &err), err);
}

/* Renders the drive for `seconds` in 50 ms ticks, the plant and the phone
 * sample by sample, the hold once per tick. */
static void run(double seconds)
{
    static float out[BLOCK], acc[1];
    int ticks = (int)(seconds / (BLOCK / FS) + 0.5);
    for (int b = 0; b < ticks; b++) {
        shk_ctl_render(&S.ctl, &S.dsp, out, BLOCK, 1, NULL);
        for (int i = 0; i < BLOCK; i++, S.n++) {
            double th = (double)S.n / FS;
            plant_process(&S.pl, &out[i], acc, 1);
            float a = (float)S.pl.accel_g;
            shk_lockin_push_uniform(&S.truth, &a, 1, 1, S.n);
            /* the phone's sample k at its clock's k / 100 s */
            double th_k = ((double)S.k / 100.0 - S.offset) / (1 + S.clock_err);
            if (th_k < 0) { /* before the host's 0: skip ahead */
                S.k = (uint64_t)ceil(S.offset * 100.0);
                continue;
            }
            if (th >= th_k) {
                size_t nx = (S.tail + 1) % QMAX;
                if (nx != S.head) {
                    sensor_sample *q = &S.q[S.tail];
                    q->t_s = (double)S.k / 100.0;
                    /* the dish rocking: a horizontal motion in phase with the
                     * vertical, h/v = hypot(0.03, 0.04) = 5 % */
                    q->a_g[0] = HV_X * S.pl.accel_g + S.noise_g * phone_gauss();
                    q->a_g[1] = HV_Y * S.pl.accel_g + S.noise_g * phone_gauss();
                    q->a_g[2] = 1.0 + S.pl.accel_g + S.noise_g * phone_gauss();
                    S.due[S.tail] = th + S.latency_s;
                    S.tail = nx;
                }
                S.k++;
            }
        }
        S.t += BLOCK / FS;
        hold_step(&H, &S.ctl, say);
    }
}

static double true_ratio(void)
{
    shk_lockin_result r;
    dl_err err;
    if (shk_lockin_measure(&S.truth, &r, &err) != DL_OK)
        return NAN;
    return r.amp / 4.29;
}

static void test_phone_held(void **state)
{
    (void)state;
    setup();
    run(8.0);
    /* the frequency in the phone's clock: 80 / 1.02 */
    assert_true(H.freq_locked);
    assert_close(H.win.cfg.f_hz, 80.0 / 1.02, 0.01);
    assert_int_equal(H.loop.mode, SHK_LOOP_HOLD);
    /* the plant is 3 % weaker than the calibration: open loop would be at
     * 0.97; held, the true gamma within 0.3 % (the phone's noise gives
     * 0.05 % per window, the loop's lag behind the drift 0.05 %) */
    double worst = 0;
    for (int i = 0; i < 40; i++) {
        run(0.25);
        double d = fabs(true_ratio() / 1.047 - 1);
        if (d > worst)
            worst = d;
        assert_true(S.ctl.level <= 0.5);
    }
    print_message("true gamma within %.3f %% over 10 s\n", 100 * worst);
    assert_true(worst < 0.003);
    /* h/v from the phone's three axes, as the session log and the
     * console show it: 5 % within 0.25 points.  Its standard error is
     * the phone's noise over the window's ~200 samples against the
     * vertical's 4.49 g: 0.02 sqrt(2/200) / 4.49 = 0.045 points, so 0.25
     * is 5 standard errors; the bias of the hypot from that noise is
     * 0.045^2 / (2 x 5) = 0.0002 points (the plant's distortion is the
     * same on every axis, the ratio is not moved by it). */
    char col[40], *end;
    hold_log_tail(&H, col, sizeof col);
    double hv = strtod(col, &end);
    assert_true(end != col && *end == '\0');
    print_message("h/v logged %s %% (lock-in: %.4f +/- %.4f %%)\n", col, 100 * H.res.h_to_v,
                  100 * H.res.h_to_v_se);
    assert_close(hv, 100 * hypot(HV_X, HV_Y), 0.25);
    assert_true(100 * H.res.h_to_v_se < 0.1);
}

/* The phone stops measuring: frozen at the last good level, then down. */
static void test_phone_stopped(void **state)
{
    (void)state;
    setup();
    run(8.0);
    assert_int_equal(H.loop.mode, SHK_LOOP_HOLD);
    double good = H.loop.good_level;
    S.stop_at = S.t;
    run(0.5);
    assert_int_equal(H.loop.mode, SHK_LOOP_FROZEN);
    assert_int_equal(H.loop.reason, SHK_SENSE_STOPPED);
    assert_true(H.loop.level <= good + 1e-12);
    run(1.5);
    assert_int_equal(H.loop.mode, SHK_LOOP_DOWN);
    run(1.0);
    shk_status st;
    shk_ctl_status(&S.ctl, &st);
    assert_true(st.silent);
}

/* The network stalls for 2 s: stalled after 1 s (the samples stop), and
 * the level frozen; the samples coming back before freeze_s resume it. */
static void test_phone_stall_recovers(void **state)
{
    (void)state;
    setup();
    run(8.0);
    S.stall_from = S.t;
    S.stall_to = S.t + 1.4;
    run(1.3);
    assert_int_equal(H.loop.mode, SHK_LOOP_FROZEN);
    assert_int_equal(H.loop.reason, SHK_SENSE_STALLED);
    run(2.0);
    assert_int_equal(H.loop.mode, SHK_LOOP_HOLD);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_phone_held),
        cmocka_unit_test(test_phone_stopped),
        cmocka_unit_test(test_phone_stall_recovers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
