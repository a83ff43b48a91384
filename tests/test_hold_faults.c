/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Every sensor fault through the whole host loop (firmware/hold.c, the
 * shk_loop controller, the core's ramps), in simulated time: the drive
 * rendered by the core, the dish by the plant (tests/plant.c), and as the
 * sensor either
 *   - the sound card's input (one axis, the drive's own clock, the plant's
 *     sensor signal with its faults: silent, stalled, noisy, a gain far off,
 *     clipping), or
 *   - a phone: the real phyphox client (firmware/phyphox.c, libcurl) over
 *     HTTP on 127.0.0.1 to the phone emulator (tests/phyphox_emu.c) fed by
 *     the plant, with its bad answers (cut mid-JSON, dropped mid-answer,
 *     null values, null times, a huge buffer, a wrong content type, an HTTP
 *     error).
 * For each: held first; then the fault freezes the level at its last good
 * value (never raised), the loop says why (the sensor's state and the
 * source's own message, as the console and the session log get them),
 * ramps down after freeze_s and stays down; never above max_level.  The
 * same through the real PortAudio path with JACK, fewer and shorter:
 * tests/test_shaker_hold.sh and tests/test_hold_phyphox.sh. */
#include "../firmware/hold.c"
#include "plant.c"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>

#include <cmocka.h>

#include "phyphox.h"
#include "phyphox_emu.h"
#include "test_util.h"

/* 16 kHz, not the shaker's 48: a third of the cost (this test runs under
 * the sanitizers too); the lock-in's standard error on the input is then
 * 1e-4 of the fundamental, still 10 times under the noisy limit */
#define FS 16000.0
#define BLOCK 800 /* 50 ms: the shaker's tick */
#define MAX_LEVEL 0.5
#define TARGET 1.047
#define FREEZE_S 1.0
#define G_M_S2 9.81
/* the emulator gets every drive sample: its linear interpolation of the
 * 80 Hz sine between them is 0.01 % low, far under what is checked */
#define PUSH_EVERY 1

typedef struct sim {
    double t; /* host time, s */
    uint64_t n;
    shk_ctl ctl;
    shk_dsp dsp;
    plant pl;
    /* the sound card's input: this tick's sensor samples */
    float in[BLOCK];
    size_t in_n;
    uint64_t in_first;
    phyphox_emu *emu;
    double peak_level;
    char said[4][512]; /* the loop's last messages */
    int n_said;
} sim;

static sim S;
static hold H;

static double sim_clock(void *ctx) { return ((sim *)ctx)->t; }

static void say(const char *line)
{
    print_message("%s\n", line);
    snprintf(S.said[S.n_said % 4], sizeof S.said[0], "%s", line);
    S.n_said++;
}

static const char *last_said(void) { return S.n_said ? S.said[(S.n_said - 1) % 4] : ""; }

/* the sound card's input as sink_portaudio.c gives it: the drive's frames */
static size_t card_poll(void *self, sensor_sample *buf, size_t max, shk_sense *status, char *why,
                        size_t why_cap)
{
    sim *s = self;
    *status = SHK_SENSE_OK;
    (void)why_cap;
    why[0] = '\0';
    size_t n = s->in_n < max ? s->in_n : max;
    for (size_t i = 0; i < n; i++) {
        buf[i].t_s = (double)(s->in_first + i) / FS;
        buf[i].a_g[0] = (double)s->in[i] * s->pl.cfg.g_per_fs;
    }
    s->in_n = 0;
    return n;
}

static void card_info(void *self, sensor_info *info)
{
    (void)self;
    memset(info, 0, sizeof *info);
    info->name = "simulated input:1";
    info->axes = 1;
    info->rate_hz = FS;
    info->uniform = 1;
    info->clip_g = 0.999 * 10.0;
    info->latency_s = 0.0;
}

static void card_close(void *self) { (void)self; }

static const sensor_ops card_ops = {card_poll, card_info, card_close};

static void setup(int phone, double rate_hz)
{
    memset(&S, 0, sizeof S);
    dl_err err;
    assert_ok(shk_ctl_init(&S.ctl, FS, 80.0, MAX_LEVEL, 0.5, &err), err);
    shk_dsp_init(&S.dsp);
    plant_cfg pc;
    plant_default(&pc);
    pc.rate_hz = FS;
    pc.latency_s = 0.0;
    assert_int_equal(plant_init(&S.pl, &pc), 0);
    dl_params p;
    dl_params_default(&p);
    p.level_at_threshold = 0.2; /* 21.45 g per level; the plant gives 20.8 */
    p.max_level = MAX_LEVEL;
    p.freeze_s = FREEZE_S;
    p.g_per_full_scale = 10.0;
    shaker_sensor sensor = {&card_ops, &S};
    if (phone) {
        emu_config ec;
        emu_config_default(&ec);
        ec.rate_hz = rate_hz;
        ec.clock_error = 0.02;
        ec.clock_offset_s = 100.0;
        ec.delay_s = 0.0; /* simulated time: the app's slowness would only cost real time */
        char eb[200], spec[96];
        S.emu = emu_start(&ec, eb, sizeof eb);
        assert_non_null(S.emu);
        snprintf(spec, sizeof spec, "phyphox:http://127.0.0.1:%u", emu_port(S.emu));
        assert_ok(ppx_sensor_open(spec, G_M_S2, &sensor, &err), err);
    }
    assert_ok(hold_init(&H, &p, TARGET, 0, sensor, FS, &err), err);
    H.clock = sim_clock;
    H.clock_ctx = &S;
    assert_ok(shk_ctl_set_trim_ramp(&S.ctl, HOLD_UPDATE_S, &err), err);
    H.loop.cfg.slew_per_s = MAX_LEVEL / 0.5;
    assert_ok(shk_ctl_set_level(&S.ctl, TARGET * 0.2, &err), err);
    assert_ok(shk_ctl_start(&S.ctl, &err), err);
}

static void teardown(void)
{
    hold_close(&H);
    emu_stop(S.emu);
    S.emu = NULL;
}

/* `seconds` more in 50 ms ticks; returns the highest level commanded. */
static double run(double seconds)
{
    static float out[BLOCK];
    double peak = 0;
    int ticks = (int)(seconds / (BLOCK / FS) + 0.5);
    for (int b = 0; b < ticks; b++) {
        shk_ctl_render(&S.ctl, &S.dsp, out, BLOCK, 1, NULL);
        S.in_first = S.n;
        for (int i = 0; i < BLOCK; i++, S.n++) {
            float x;
            plant_process(&S.pl, &out[i], &x, 1);
            S.in[i] = x;
            /* the phone flat on the dish, its x axis seeing 3 % of the
             * vertical (the dish rocking) */
            if (S.emu && S.n % PUSH_EVERY == 0)
                emu_push(S.emu, (double)S.n / FS, G_M_S2 * 0.03 * S.pl.accel_g, 0.0,
                         G_M_S2 * (1.0 + S.pl.accel_g));
        }
        S.in_n = BLOCK;
        S.t += BLOCK / FS;
        hold_step(&H, &S.ctl, say);
        shk_status st;
        shk_ctl_status(&S.ctl, &st);
        if (st.level > peak)
            peak = st.level;
        assert_true(st.level <= MAX_LEVEL);
    }
    return peak;
}

/* Held, then the fault: frozen with `state` at the last good level, saying
 * `why` (in the loop's message and the hold's own text), after FREEZE_S
 * down, then silent; nothing above the level held before. */
static void fault_then_down(shk_sense state, const char *why)
{
    assert_int_equal(H.loop.mode, SHK_LOOP_HOLD);
    double good = H.loop.level;
    /* the fault is set by the caller just before; first frozen at the
     * next update or the one after (a cut answer at the next poll; a
     * silent input once the window has lost enough of the drive) */
    int frozen_at = -1;
    for (int k = 0; k < 10 && frozen_at < 0; k++) {
        /* still held (a window only partly noisy is measured well enough):
         * the level it commands is the good one */
        if (H.loop.mode == SHK_LOOP_HOLD)
            good = H.loop.level;
        double peak = run(HOLD_UPDATE_S);
        assert_true(peak <= fmax(good, H.loop.level) + 1e-12);
        if (H.loop.mode == SHK_LOOP_FROZEN)
            frozen_at = k;
    }
    assert_true(frozen_at >= 0);
    /* frozen at the last level commanded from a good measurement */
    assert_true(fabs(H.loop.level - H.loop.good_level) < 1e-12);
    assert_true(H.loop.level <= good + 1e-12);
    good = H.loop.level;
    double t_frozen = S.t;
    /* a sound card's fault may first show as another one (a silent input
     * halves the window's amplitude before it is gone: implausible) */
    for (int k = 0; k < 5 && H.loop.reason != state; k++)
        assert_true(run(HOLD_UPDATE_S) <= good + 1e-12);
    assert_int_equal(H.loop.mode, SHK_LOOP_FROZEN);
    assert_int_equal(H.loop.reason, state);
    char fields[256];
    hold_log_fields(&H, fields, sizeof fields);
    char want[64];
    snprintf(want, sizeof want, ",frozen,%s", shk_sense_name(state));
    assert_contains(fields, want);
    /* the message: the state's sentence, its name and the source's reason */
    int said = 0;
    for (int i = 0; i < 4 && i < S.n_said; i++)
        if (strstr(S.said[i], shk_sense_text(state)) && strstr(S.said[i], "level frozen at") &&
            (!why || strstr(S.said[i], why)))
            said = 1;
    if (!said)
        fail_msg("no message '%s ... %s ... level frozen at' (last: %s)", shk_sense_text(state),
                 why ? why : "", last_said());
    if (why)
        assert_contains(H.why, why);
    /* frozen: the level does not move, and freeze_s after the first fault
     * (whichever) it ramps down; 0.15 s either side: an update is 0.1 s */
    double left = FREEZE_S - (S.t - t_frozen) - 0.15;
    if (left > 0)
        assert_true(run(left) <= good + 1e-12);
    assert_int_equal(H.loop.mode, SHK_LOOP_FROZEN);
    assert_true(fabs(H.loop.level - good) < 1e-12);
    assert_true(run(0.3) <= good + 1e-12);
    assert_int_equal(H.loop.mode, SHK_LOOP_DOWN);
    assert_contains(last_said(), "ramping down");
    assert_true(run(0.7) <= good + 1e-12);
    shk_status st;
    shk_ctl_status(&S.ctl, &st);
    assert_true(st.silent);
    /* down is latched: the sensor's recovery does not start the drive */
    if (S.emu)
        emu_set_fault(S.emu, EMU_FAULT_NONE);
    else
        S.pl.cfg.fault = PLANT_OK;
    run(1.0);
    shk_ctl_status(&S.ctl, &st);
    assert_true(st.silent);
    assert_int_equal(H.loop.mode, SHK_LOOP_DOWN);
    hold_log_fields(&H, fields, sizeof fields);
    assert_contains(fields, ",down,");
}

/* ---- the sound card's input ---------------------------------------------- */

static void card_fault(plant_fault f, shk_sense state)
{
    setup(0, 0);
    /* ramp 0.5 s, settle one window (0.5 s), then the 3 % gain error
     * integrated out */
    run(2.0);
    assert_int_equal(H.loop.mode, SHK_LOOP_HOLD);
    char tail[16];
    hold_log_tail(&H, tail, sizeof tail);
    assert_string_equal(tail, "-"); /* one axis: no h/v */
    S.pl.cfg.fault = f;
    S.pl.cfg.fault_at_s = plant_time_s(&S.pl);
    fault_then_down(state, NULL);
    teardown();
}

static void test_card_silent(void **state)
{
    (void)state;
    card_fault(PLANT_SILENT, SHK_SENSE_SILENT);
}

static void test_card_stall(void **state)
{
    (void)state;
    /* a hung ADC repeats its last value: samples come, the drive is not in them */
    card_fault(PLANT_STALL, SHK_SENSE_SILENT);
}

static void test_card_noise(void **state)
{
    (void)state;
    card_fault(PLANT_NOISE, SHK_SENSE_NOISY);
}

static void test_card_gain(void **state)
{
    (void)state;
    card_fault(PLANT_GAIN, SHK_SENSE_IMPLAUSIBLE);
}

static void test_card_clip(void **state)
{
    (void)state;
    card_fault(PLANT_CLIP, SHK_SENSE_CLIPPING);
}

/* A sensor silent from the start (the cable never plugged in): never held,
 * frozen at the calibration's level, never raised to look for the signal,
 * then down. */
static void test_card_silent_from_start(void **state)
{
    (void)state;
    setup(0, 0);
    S.pl.cfg.fault = PLANT_SILENT;
    S.pl.cfg.fault_at_s = 0.0;
    double ff = shk_loop_ff(&H.loop);
    int frozen = 0;
    for (int k = 0; k < 30 && H.loop.mode != SHK_LOOP_DOWN; k++) {
        assert_true(run(HOLD_UPDATE_S) <= ff + 1e-12);
        assert_true(H.loop.mode != SHK_LOOP_HOLD);
        frozen += H.loop.mode == SHK_LOOP_FROZEN;
    }
    assert_true(frozen >= 5);
    assert_int_equal(H.loop.mode, SHK_LOOP_DOWN);
    assert_int_equal(H.loop.reason, SHK_SENSE_SILENT);
    assert_true(run(0.7) <= ff + 1e-12);
    shk_status st;
    shk_ctl_status(&S.ctl, &st);
    assert_true(st.silent);
    char sum[256];
    hold_summary(&H, sum, sizeof sum);
    assert_contains(sum, "never held");
    teardown();
}

/* ---- the phone's bad answers --------------------------------------------- */

static void phone_fault(emu_fault f, double rate_hz, const char *why)
{
    setup(1, rate_hz);
    /* a clocked source: a 2 s window, the frequency fitted in the phone's
     * clock, settle one window after the ramp: held from 3.2-3.9 s (how
     * well it converges is tests/test_shaker_holdsim.c's and
     * tests/test_hold_phyphox.sh's) */
    run(4.5);
    assert_int_equal(H.loop.mode, SHK_LOOP_HOLD);
    assert_true(H.loop.updates >= 3);
    /* the phone's h/v (3 %, its x axis) in the log's last column */
    char tail[16];
    hold_log_tail(&H, tail, sizeof tail);
    assert_close(strtod(tail, NULL), 3.0, 0.05);
    emu_set_fault(S.emu, f);
    fault_then_down(SHK_SENSE_BAD_DATA, why);
    teardown();
}

static void test_phone_cut(void **state)
{
    (void)state;
    phone_fault(EMU_FAULT_CUT, 400, "cut short");
}

static void test_phone_drop(void **state)
{
    (void)state;
    phone_fault(EMU_FAULT_DROP, 100, "closed in the middle of the answer");
}

static void test_phone_nulls(void **state)
{
    (void)state;
    phone_fault(EMU_FAULT_NULLS, 400, "dropped for a null value");
}

static void test_phone_null_time(void **state)
{
    (void)state;
    phone_fault(EMU_FAULT_NULL_TIME, 100, "dropped for a null value");
}

static void test_phone_huge(void **state)
{
    (void)state;
    phone_fault(EMU_FAULT_HUGE, 400, "the answer is over 1048576 bytes");
}

static void test_phone_ctype(void **state)
{
    (void)state;
    phone_fault(EMU_FAULT_CTYPE, 100, "text/html, not JSON");
}

static void test_phone_http_error(void **state)
{
    (void)state;
    phone_fault(EMU_FAULT_ERROR, 400, "HTTP 500");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_card_silent),      cmocka_unit_test(test_card_stall),
        cmocka_unit_test(test_card_noise),       cmocka_unit_test(test_card_gain),
        cmocka_unit_test(test_card_clip),        cmocka_unit_test(test_card_silent_from_start),
        cmocka_unit_test(test_phone_cut),        cmocka_unit_test(test_phone_drop),
        cmocka_unit_test(test_phone_nulls),      cmocka_unit_test(test_phone_null_time),
        cmocka_unit_test(test_phone_huge),       cmocka_unit_test(test_phone_ctype),
        cmocka_unit_test(test_phone_http_error),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
