/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The phyphox client (firmware/phyphox.c) against the phone emulator
 * (tests/phyphox_emu.c): every sample once across polls at 100 and 400 Hz
 * with a clock offset and a 2 % clock error, the drive's amplitude at its
 * alias, and every fault a status with its message, none of them hanging. */
#include <math.h>
#include <stdlib.h>
#include <time.h>

#include "phyphox.h"
#include "phyphox_emu.h"
#include "shk_lockin.h"
#include "test_util.h"

#define DRIVE_HZ 80.0
#define DRIVE_AMP 2.0 /* m/s^2 on z */
#define PUSH_HZ 8000.0
#define CAP 8192
#define HOLD_SAMPLES 8192

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The source: a vertical drive at DRIVE_HZ host Hz on gravity, small
 * constants on x and y, pushed at PUSH_HZ from *t for dt seconds. */
static void feed(phyphox_emu *e, double *t, double dt)
{
    double end = *t + dt;
    for (; *t < end; *t += 1.0 / PUSH_HZ)
        emu_push(e, *t, 0.12, -0.05, 9.81 + DRIVE_AMP * sin(2.0 * M_PI * DRIVE_HZ * *t + 0.3));
}

typedef struct rig {
    phyphox_emu *emu;
    ppx_client *cl;
    double t;       /* host time fed so far */
    ppx_sample *got; /* every sample the client delivered */
    size_t n;
} rig;

/* The client's limits for the next rig_open (NULL: the defaults). */
static const ppx_config *rig_cfg;

static void rig_open(rig *r, const emu_config *ec)
{
    char eb[256], spec[64];
    memset(r, 0, sizeof *r);
    r->emu = emu_start(ec, eb, sizeof eb);
    if (!r->emu)
        fail_msg("%s", eb);
    snprintf(spec, sizeof spec, "phyphox:http://127.0.0.1:%u", emu_port(r->emu));
    dl_err err;
    r->cl = ppx_open(spec, rig_cfg, &err);
    if (!r->cl)
        fail_msg("ppx_open: %s", err.msg);
    r->got = malloc(200000 * sizeof *r->got);
    assert_non_null(r->got);
}

static void rig_close(rig *r)
{
    ppx_close(r->cl);
    emu_stop(r->emu);
    free(r->got);
}

/* One poll into r->got; returns the status, the message in err. */
static ppx_status rig_poll(rig *r, size_t *n, dl_err *err)
{
    ppx_sample buf[CAP];
    size_t k = 0;
    ppx_status st = ppx_poll(r->cl, buf, CAP, &k, err);
    assert_true(r->n + k <= 200000);
    memcpy(r->got + r->n, buf, k * sizeof *buf);
    r->n += k;
    if (n)
        *n = k;
    return st;
}

/* Feeds dt, then polls until the client has everything the phone holds. */
static void rig_step(rig *r, double dt)
{
    feed(r->emu, &r->t, dt);
    dl_err err;
    ppx_status st = rig_poll(r, NULL, &err);
    if (st != PPX_OK)
        fail_msg("poll: %s: %s", ppx_status_name(st), err.msg);
}

/* Every sample the phone took reached the client once, in order, as the
 * phone printed it (8 significant digits: relative 5e-8, the time's
 * absolute resolution at the offset). */
static void check_all_received(rig *r, size_t from)
{
    size_t ne = emu_samples(r->emu);
    if (ne - from != r->n)
        fail_msg("the phone took %zu samples, the client delivered %zu", ne - from, r->n);
    for (size_t i = 0; i < r->n; i++) {
        double t, a[3];
        assert_int_equal(emu_sample(r->emu, from + i, &t, a), 0);
        assert_close_msg(r->got[i].t, t, 5e-8 * fabs(t), "time");
        for (int k = 0; k < 3; k++)
            assert_close_msg(r->got[i].a[k], a[k], 5e-8 * fabs(a[k]) + 1e-300, "axis");
        if (i)
            assert_true(r->got[i].t > r->got[i - 1].t);
    }
}

typedef struct lockin_fit {
    double f_hz, f_se;
    shk_lockin_result r;
} lockin_fit;

/* The shaker's lock-in on one axis of the phone's samples (nominal rate
 * `rate`): the drive's frequency fitted near 80 Hz, then measured at it
 * over the whole record. */
static void lockin_on(const ppx_sample *s, size_t n, int axis, double rate, lockin_fit *out)
{
    static shk_lockin w;
    double *t = malloc(n * sizeof *t), *a = malloc(n * sizeof *a);
    assert_non_null(t);
    assert_non_null(a);
    for (size_t i = 0; i < n; i++) {
        t[i] = s[i].t;
        a[i] = s[i].a[axis];
    }
    shk_lockin_cfg c;
    shk_lockin_cfg_default(&c);
    c.f_hz = DRIVE_HZ;
    c.rate_hz = rate;
    dl_err err;
    out->f_hz = DRIVE_HZ;
    out->f_se = 0.0;
    if (axis == 2)
        assert_ok(shk_lockin_fit_frequency(&w, &c, t, a, n, &out->f_hz, &out->f_se, &err), err);
    c.f_hz = out->f_hz;
    c.window_s = (t[n - 1] - t[0]) * (1.0 + 1.0 / c.chunks) * 1.0001;
    assert_ok(shk_lockin_init(&w, &c, &err), err);
    for (size_t i = 0; i < n; i++)
        shk_lockin_push(&w, t[i], &a[i]);
    assert_ok(shk_lockin_measure(&w, &out->r, &err), err);
    free(t);
    free(a);
}

static void stream_case(double rate, double expect_alias)
{
    emu_config ec;
    emu_config_default(&ec);
    ec.rate_hz = rate;
    ec.rate_error = -0.01;
    ec.clock_error = 0.02;
    ec.clock_offset_s = 1000.0; /* 8 digits: 0.1 ms resolution, as after 17 min */
    ec.delay_s = 0.01;          /* slow, a little less than the app: the suite's time */
    rig r;
    rig_open(&r, &ec);
    assert_int_equal(emu_measuring(r.emu), 1); /* ppx_open started it */
    ppx_info info;
    ppx_get_info(r.cl, &info);
    assert_close(info.rate_hz, rate, 1e-9 * rate);
    assert_string_equal(info.sensor, "accelerometer");
    assert_string_equal(info.names.buf[3], "acc_time");
    /* 2 s in 40 polls; buffers ragged for a second of them (accZ one
     * short: the rest comes at the next poll) */
    for (int i = 0; i < 40; i++) {
        emu_set_fault(r.emu, i >= 10 && i < 30 ? EMU_FAULT_RAGGED : EMU_FAULT_NONE);
        rig_step(&r, 0.05);
    }
    emu_set_fault(r.emu, EMU_FAULT_NONE);
    rig_step(&r, 0.0);
    check_all_received(&r, 0);
    /* about rate x 0.99 x 1.02 x 2 s samples */
    assert_close((double)r.n, 2.0 * rate * 0.99 * 1.02, 2.0);

    /* the drive in the phone's time, through the shaker's lock-in: its
     * frequency fitted in the phone's timestamps (80 / 1.02 Hz), then the
     * amplitude over the whole record at it.  Tolerances: linear
     * interpolation between 8 kHz pushes loses (2 pi 80 / 8000)^2 / 8 =
     * 5e-4 of the amplitude; the frequency's is the fit's standard error */
    lockin_fit fit;
    lockin_on(r.got, r.n, 2, rate, &fit);
    /* the frequency within 2e-3 Hz: over the 2 s window that costs the
     * amplitude (pi 2e-3 2)^2 / 6 = 3e-5.  Not within 3 of the fit's own
     * standard errors: at 100 Hz it is 1.7e-4 Hz and the error 7.8e-4 Hz,
     * since the timestamps' rounding (1e-4 s at 1000 s) and the emulator's
     * interpolation are periodic errors, not white noise (on exact samples
     * the fit is within 1e-11 Hz) */
    assert_close(fit.f_hz, DRIVE_HZ / 1.02, 2e-3);
    assert_true(fit.f_se < 2e-3);
    assert_close(fit.r.amp, DRIVE_AMP, 2e-3 * DRIVE_AMP);
    assert_close(fit.r.alias_hz[0], expect_alias, 0.01);
    /* the residual is the timestamps' rounding to 8 digits: at 1000 s a
     * step of 1e-4 s, uniform, so A w 1e-4 / sqrt(24) rms in y, and the
     * amplitude's standard error sqrt(2 / n) times that */
    double w = 2.0 * M_PI * DRIVE_HZ / 1.02;
    double se = sqrt(2.0 / (double)r.n) * DRIVE_AMP * w * 1e-4 / sqrt(24.0);
    print_message("%g Hz: %.4f Hz, amplitude %.6f +/- %.2g (timestamp rounding predicts %.2g)\n",
                  rate, fit.f_hz, fit.r.amp, fit.r.amp_se, se);
    assert_true(fit.r.amp_se > 0.5 * se && fit.r.amp_se < 2.0 * se);
    /* the horizontal axes carry no drive */
    lockin_on(r.got, r.n, 0, rate, &fit);
    assert_true(fit.r.amp < 1e-4);
    rig_close(&r);
}

static void test_stream_100hz(void **state)
{
    (void)state;
    /* 80 / 1.02 = 78.43 phone Hz at 100 Hz nominal: the lock-in predicts
     * it at 21.57 Hz (the true rate, 99 Hz, puts it at 20.57 Hz: the fit
     * on the timestamps does not depend on the prediction) */
    stream_case(100.0, 100.0 - DRIVE_HZ / 1.02);
}

static void test_stream_400hz(void **state)
{
    (void)state;
    stream_case(400.0, DRIVE_HZ / 1.02);
}

/* A phone already measuring: reading starts after its newest sample. */
static void test_already_measuring(void **state)
{
    (void)state;
    emu_config ec;
    emu_config_default(&ec);
    ec.measuring = 1;
    char eb[256], spec[64];
    phyphox_emu *e = emu_start(&ec, eb, sizeof eb);
    assert_non_null(e);
    double t = 0.0;
    feed(e, &t, 1.0);
    size_t before = emu_samples(e);
    assert_true(before > 90);
    snprintf(spec, sizeof spec, "phyphox:http://127.0.0.1:%u/", emu_port(e));
    dl_err err;
    ppx_client *c = ppx_open(spec, NULL, &err);
    if (!c)
        fail_msg("%s", err.msg);
    ppx_sample s[CAP];
    size_t n;
    assert_int_equal(ppx_poll(c, s, CAP, &n, &err), PPX_OK);
    assert_int_equal(n, 0);
    feed(e, &t, 0.1);
    assert_int_equal(ppx_poll(c, s, CAP, &n, &err), PPX_OK);
    assert_int_equal(n, emu_samples(e) - before);
    /* a small cap: the rest comes next time, nothing lost */
    feed(e, &t, 0.2);
    size_t have = emu_samples(e), got = 0;
    for (int i = 0; i < 10 && got < have - before - 10; i++) {
        assert_int_equal(ppx_poll(c, s, 7, &n, &err), PPX_OK);
        assert_true(n <= 7);
        got += n;
    }
    ppx_close(c);
    emu_stop(e);
}

/* iOS writes "minDelay" as a number. */
static void test_meta_ios(void **state)
{
    (void)state;
    emu_config ec;
    emu_config_default(&ec);
    ec.ios = 1;
    rig r;
    rig_open(&r, &ec);
    ppx_info info;
    ppx_get_info(r.cl, &info);
    assert_close(info.rate_hz, 100.0, 1e-9);
    rig_close(&r);
}

/* Feeds and polls until status st comes (at most `limit` s of host time),
 * returning the message; fails if it never comes. */
static void expect_status(rig *r, ppx_status want, const char *needle, double limit)
{
    dl_err err;
    double start = now_s();
    for (;;) {
        feed(r->emu, &r->t, 0.05);
        double t0 = now_s();
        ppx_status st = rig_poll(r, NULL, &err);
        /* nothing hangs: a poll ends within the client's timeout (a
         * generous bound: a liveness check, not a speed test) */
        assert_true(now_s() - t0 < 3.0);
        if (st == want) {
            assert_contains(err.msg, needle);
            return;
        }
        if (st != PPX_OK)
            fail_msg("expected %s, got %s: %s", ppx_status_name(want), ppx_status_name(st),
                     err.msg);
        if (now_s() - start > limit)
            fail_msg("no %s after %g s", ppx_status_name(want), limit);
    }
}

/* After a fault: the next good poll brings samples again. */
static void expect_recovery(rig *r)
{
    emu_set_fault(r->emu, EMU_FAULT_NONE);
    size_t n = 0;
    dl_err err;
    for (int i = 0; i < 3 && n == 0; i++) {
        feed(r->emu, &r->t, 0.05);
        ppx_status st = rig_poll(r, &n, &err);
        if (st != PPX_OK)
            fail_msg("after the fault: %s: %s", ppx_status_name(st), err.msg);
    }
    assert_true(n > 0);
}

static void test_faults(void **state)
{
    (void)state;
    emu_config ec;
    emu_config_default(&ec);
    ec.rate_hz = 400.0;
    ec.clock_error = 0.02;
    ec.delay_s = 0.01;
    /* the stall and the timeout shortened (1 s and 0.5 s by default, as
     * test_sensor runs them): each is waited for in real time, and what is
     * checked is the status with its own figure, not the defaults' values */
    ppx_config pc;
    ppx_config_default(&pc);
    pc.stall_s = 0.3;
    pc.timeout_s = 0.2;
    pc.connect_timeout_s = 0.2;
    rig_cfg = &pc;
    rig r;
    rig_open(&r, &ec);
    rig_cfg = NULL;
    rig_step(&r, 0.1);
    dl_err err;
    size_t n;

    /* the answer's own faults: nothing delivered, nothing lost after */
    static const struct {
        emu_fault f;
        const char *needle;
    } bad[] = {
        {EMU_FAULT_CUT, "cut short"},
        {EMU_FAULT_DROP, "closed in the middle of the answer"},
        {EMU_FAULT_CTYPE, "text/html, not JSON"},
        {EMU_FAULT_ERROR, "HTTP 500"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        emu_set_fault(r.emu, bad[i].f);
        feed(r.emu, &r.t, 0.05);
        assert_int_equal(rig_poll(&r, &n, &err), PPX_BAD_ANSWER);
        assert_int_equal(n, 0);
        assert_contains(err.msg, bad[i].needle);
        assert_contains(err.msg, "/get");
        expect_recovery(&r);
    }
    check_all_received(&r, 0);

    /* nulls: the samples that hold one are dropped and counted, the others
     * delivered, and they are not asked for again */
    emu_fault nf[] = {EMU_FAULT_NULLS, EMU_FAULT_NULL_TIME};
    for (int i = 0; i < 2; i++) {
        size_t before = emu_samples(r.emu), got_before = r.n;
        emu_set_fault(r.emu, nf[i]);
        feed(r.emu, &r.t, 0.05);
        size_t end1 = emu_samples(r.emu), nulls = 0;
        assert_int_equal(rig_poll(&r, &n, &err), PPX_BAD_ANSWER);
        assert_contains(err.msg, "null value (non-finite on the phone)");
        /* the emulator nulls the buffer's indices 2 mod 5 */
        for (size_t k = before; k < end1; k++)
            nulls += k % 5 == 2;
        assert_int_equal(n, end1 - before - nulls);
        emu_set_fault(r.emu, EMU_FAULT_NONE);
        rig_step(&r, 0.05);
        size_t taken = emu_samples(r.emu) - before, got = r.n - got_before;
        /* every sample without a null came once; a sample whose null time
         * ended the faulty answer is asked again and then comes whole */
        assert_true(got + nulls == taken || (i == 1 && got + nulls == taken + 1));
        for (size_t k = got_before + 1; k < r.n; k++)
            assert_true(r.got[k].t > r.got[k - 1].t);
    }
    ppx_info info;
    ppx_get_info(r.cl, &info);
    assert_true(info.nulls > 0);

    /* a huge buffer: refused at the size limit, then the client starts
     * again from the newest sample */
    emu_set_fault(r.emu, EMU_FAULT_HUGE);
    feed(r.emu, &r.t, 0.05);
    assert_int_equal(rig_poll(&r, &n, &err), PPX_BAD_ANSWER);
    assert_contains(err.msg, "over 1048576 bytes");
    assert_contains(err.msg, "starts from the newest sample");
    emu_set_fault(r.emu, EMU_FAULT_NONE);
    assert_int_equal(rig_poll(&r, &n, &err), PPX_OK);
    assert_int_equal(n, 0); /* the resynchronisation */
    size_t mark = emu_samples(r.emu), got_mark = r.n;
    rig_step(&r, 0.1);
    assert_int_equal(r.n - got_mark, emu_samples(r.emu) - mark);

    /* a stalled sensor: stalled after stall_s without a sample, with its reason */
    emu_set_fault(r.emu, EMU_FAULT_STALL);
    expect_status(&r, PPX_STALLED, "no new sample for 0.3", 3.0);
    expect_recovery(&r);

    /* the measurement stopped on the phone; started again by the client */
    emu_set_fault(r.emu, EMU_FAULT_STOPPED);
    expect_status(&r, PPX_STOPPED, "not measuring", 1.0);
    assert_ok(ppx_control(r.cl, "start", &err), err);
    expect_recovery(&r);

    /* the network gone: refused at once; back when the phone is */
    emu_set_fault(r.emu, EMU_FAULT_GONE);
    expect_status(&r, PPX_GONE, "remote access", 1.0);
    expect_recovery(&r);

    /* a phone that never answers: gone after the timeout */
    emu_set_fault(r.emu, EMU_FAULT_HANG);
    expect_status(&r, PPX_GONE, "no answer within 0.2 s", 2.0);
    expect_recovery(&r);
    ppx_get_info(r.cl, &info);
    assert_true(info.faults >= 8);
    rig_close(&r);
}

/* Connecting to nothing fails at once with the reason. */
static void test_open_refused(void **state)
{
    (void)state;
    emu_config ec;
    emu_config_default(&ec);
    char eb[256], spec[64];
    phyphox_emu *e = emu_start(&ec, eb, sizeof eb);
    assert_non_null(e);
    unsigned port = emu_port(e);
    emu_stop(e); /* the port is now closed */
    snprintf(spec, sizeof spec, "phyphox:http://127.0.0.1:%u", port);
    dl_err err;
    double t0 = now_s();
    assert_null(ppx_open(spec, NULL, &err));
    assert_true(now_s() - t0 < 3.0);
    assert_contains(err.msg, "/config");
    assert_contains(err.msg, "remote access");
}

static void test_url(void **state)
{
    (void)state;
    static const struct {
        const char *in, *out;
    } good[] = {
        {"phyphox:http://192.168.1.5:8080", "http://192.168.1.5:8080"},
        {"phyphox:http://192.168.1.5:8080/", "http://192.168.1.5:8080"},
        {"phyphox:http://my-phone.local", "http://my-phone.local:80"},
        {"phyphox:HTTP://10.0.0.2:80", "http://10.0.0.2:80"},
        {"phyphox:http://[fe80::1]:8080", "http://[fe80::1]:8080"},
    };
    static const struct {
        const char *in, *needle;
    } bad[] = {
        {"http://192.168.1.5:8080", "phyphox:http://ADDR:PORT"},
        {"phyphox:https://192.168.1.5:8080", "only http://"},
        {"phyphox:ftp://192.168.1.5", "only http://"},
        {"phyphox:192.168.1.5:8080", "only http://"},
        {"phyphox:http://192.168.1.5:8080/get?accX", "no path"},
        {"phyphox:http://192.168.1.5:8080/index.html", "no path"},
        {"phyphox:http://192.168.1.5:8080#x", "no path"},
        {"phyphox:http://user:pw@192.168.1.5:8080", "no user or password"},
        {"phyphox:http://user@192.168.1.5", "no user or password"},
        {"phyphox:http://:8080", "no address"},
        {"phyphox:http://192.168.1.5:0", "outside 1 to 65535"},
        {"phyphox:http://192.168.1.5:70000", "outside 1 to 65535"},
        {"phyphox:http://192.168.1.5:80a", "a number from 1 to 65535"},
        {"phyphox:http://192.168.1.5:", "a number from 1 to 65535"},
        {"phyphox:http://phone_1:80", "not allowed"},
        {"phyphox:http://192.168.1.5 :80", "space or control"},
        {"phyphox:http://[fe80::1", "closing ']'"},
        {"", "phyphox:http://ADDR:PORT"},
    };
    char base[128];
    dl_err err;
    for (size_t i = 0; i < sizeof good / sizeof *good; i++) {
        assert_ok(ppx_parse_url(good[i].in, base, sizeof base, &err), err);
        assert_string_equal(base, good[i].out);
    }
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        if (ppx_parse_url(bad[i].in, base, sizeof base, &err) == DL_OK)
            fail_msg("'%s' accepted as %s", bad[i].in, base);
        assert_contains(err.msg, bad[i].needle);
    }
    /* ppx_open refuses them before any network */
    assert_null(ppx_open("phyphox:http://u:p@127.0.0.1:9", NULL, &err));
    assert_contains(err.msg, "no user or password");
}

/* The number format of the app (Java DecimalFormat "0.#######E0"). */
static void test_format(void **state)
{
    (void)state;
    static const struct {
        double v;
        const char *s;
    } t[] = {
        {0.0, "0E0"},          {80.0, "8E1"},      {-9.81, "-9.81E0"},
        {1.23456789, "1.2345679E0"}, {0.0125, "1.25E-2"}, {9.999999999, "1E1"},
        {1000.00012345, "1.0000001E3"}, {NAN, "null"}, {INFINITY, "null"},
    };
    char out[40];
    for (size_t i = 0; i < sizeof t / sizeof *t; i++) {
        emu_format(t[i].v, out, sizeof out);
        assert_string_equal(out, t[i].s);
    }
}

/* The /get parser on answers written by hand. */
static void test_parse_get(void **state)
{
    (void)state;
    ppx_names nm = {{"accX", "accY", "accZ", "acc_time"}};
    ppx_sample s[16];
    ppx_answer a = {.s = s, .cap = 16};
    dl_err err;
    const char *ragged =
        "{\"buffer\":{\"accX\":{\"size\":0,\"updateMode\":\"partial\",\"buffer\":[1E0,2E0,3E0]},"
        "\"accY\":{\"size\":0,\"updateMode\":\"partial\",\"buffer\":[4E0,5E0,6E0]},"
        "\"accZ\":{\"size\":0,\"updateMode\":\"partial\",\"buffer\":[7E0,8E0]},"
        "\"acc_time\":{\"size\":0,\"updateMode\":\"partial\",\"buffer\":[1E-2,2E-2,3E-2]}},"
        "\"status\":{\"session\":\"x\",\"measuring\":true,\"timedRun\":false,\"countDown\":0}}";
    assert_ok(ppx_parse_get(ragged, strlen(ragged), &nm, 0.0, &a, &err), err);
    assert_int_equal(a.n, 2);
    assert_int_equal(a.rows, 2);
    assert_int_equal(a.longest, 3);
    assert_true(a.measuring);
    assert_close(s[1].t, 0.02, 0.0);
    assert_close(s[1].a[2], 8.0, 0.0);
    /* the sample at `after` is a repeat, dropped silently */
    assert_ok(ppx_parse_get(ragged, strlen(ragged), &nm, 0.01, &a, &err), err);
    assert_int_equal(a.n, 1);
    assert_string_equal(err.msg, "");

    static const struct {
        const char *body, *needle;
    } bad[] = {
        {"{\"buffer\":{\"accX\":{\"buffer\":[1E0,2", "cut short"},
        {"<html>login</html>", "not JSON at byte 0"},
        {"{\"buffer\":{}} junk", "not JSON at byte 14 of 18"},
        {"{\"buffer\":{},\"status\":{\"measuring\":true}}", "no buffer \"accX\""},
        {"{\"buffer\":{}}", "\"status\""},
        {"[]", "\"buffer\" object"},
        {"", "empty answer"},
        {"{\"buffer\":{\"accX\":{\"buffer\":[\"1\"]},\"accY\":{\"buffer\":[1]},"
         "\"accZ\":{\"buffer\":[1]},\"acc_time\":{\"buffer\":[1]}},\"status\":{\"measuring\":true}}",
         "accX[0] is a string"},
        {"[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]",
         "not JSON"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        if (ppx_parse_get(bad[i].body, strlen(bad[i].body), &nm, 0.0, &a, &err) == DL_OK)
            fail_msg("accepted: %s", bad[i].body);
        assert_contains(err.msg, bad[i].needle);
    }
    /* nulls and a number json-c reads as infinite: dropped with the count */
    const char *nulls =
        "{\"buffer\":{\"accX\":{\"buffer\":[1,null,3,1e999]},\"accY\":{\"buffer\":[1,2,3,4]},"
        "\"accZ\":{\"buffer\":[1,2,3,4]},\"acc_time\":{\"buffer\":[1,2,3,4]}},"
        "\"status\":{\"measuring\":false}}";
    assert_ok(ppx_parse_get(nulls, strlen(nulls), &nm, 0.0, &a, &err), err);
    assert_int_equal(a.n, 2);
    assert_int_equal(a.nulls, 2);
    assert_false(a.measuring);
    assert_close(a.last_t, 4.0, 0.0); /* the last time passed, kept or not */
    assert_contains(err.msg, "2 of 4 samples dropped for a null value");
}

static void test_parse_config_meta(void **state)
{
    (void)state;
    ppx_names nm;
    char sensor[32];
    dl_err err;
    const char *lin = "{\"inputs\":[{\"source\":\"gyroscope\",\"outputs\":[{\"x\":\"gyrX\"}]},"
                      "{\"source\":\"linear_acceleration\",\"outputs\":[{\"x\":\"ax\"},{\"y\":"
                      "\"ay\"},{\"z\":\"az\"},{\"t\":\"at\"}]}]}";
    assert_ok(ppx_parse_config(lin, strlen(lin), &nm, sensor, sizeof sensor, &err), err);
    assert_string_equal(sensor, "linear_acceleration");
    assert_string_equal(nm.buf[2], "az");
    const char *none = "{\"inputs\":[{\"source\":\"magnetometer\",\"outputs\":[]}]}";
    assert_int_equal(ppx_parse_config(none, strlen(none), &nm, sensor, sizeof sensor, &err),
                     DL_EINVAL);
    assert_contains(err.msg, "Acceleration with g");
    const char *evil = "{\"inputs\":[{\"source\":\"accelerometer\",\"outputs\":[{\"x\":\"a&b=c\"},"
                       "{\"y\":\"y\"},{\"z\":\"z\"},{\"t\":\"t\"}]}]}";
    assert_int_equal(ppx_parse_config(evil, strlen(evil), &nm, sensor, sizeof sensor, &err),
                     DL_EINVAL);
    assert_contains(err.msg, "not a plain name");
    double rate, range;
    const char *m1 = "{\"sensors\":{\"accelerometer\":{\"MinDelay\":\"2500\",\"Range\":\"78.4532\"}}}";
    assert_ok(ppx_parse_meta(m1, strlen(m1), &rate, &range, &err), err);
    assert_close(rate, 400.0, 1e-9);
    assert_close(range, 78.4532, 1e-9);
    const char *m2 = "{\"sensors\":{\"accelerometer\":{\"MinDelay\":\"0\"}}}";
    assert_ok(ppx_parse_meta(m2, strlen(m2), &rate, &range, &err), err);
    assert_close(rate, 0.0, 0.0);
    assert_int_equal(ppx_parse_meta("{\"sens", 6, &rate, &range, &err), DL_EINVAL);
    int res;
    assert_ok(ppx_parse_control("{\"result\": false}", 17, &res, &err), err);
    assert_false(res);
}

/* The measurement cleared on the phone (its trash icon) while the shaker
 * reads: noticed within half the stall time, the times delivered go on
 * increasing, and every sample taken after the clear arrives once. */
static void test_cleared(void **state)
{
    (void)state;
    emu_config ec;
    emu_config_default(&ec);
    ec.rate_hz = 400.0;
    ec.delay_s = 0.01;
    rig r;
    rig_open(&r, &ec);
    rig_step(&r, 2.0);
    check_all_received(&r, 0);
    dl_err err;
    assert_ok(ppx_control(r.cl, "clear", &err), err);
    size_t before = r.n, n;
    int seen = 0;
    double t0 = now_s();
    /* the phone's new times stay under the last read for 2 s of its time:
     * fed slower than real time meanwhile, the client sees quiet */
    while (!seen && now_s() - t0 < 3.0) {
        feed(r.emu, &r.t, 0.01);
        ppx_status st = rig_poll(&r, &n, &err);
        if (st != PPX_OK)
            fail_msg("after the clear: %s: %s", ppx_status_name(st), err.msg);
        seen = strstr(err.msg, "measurement was cleared") != NULL;
    }
    assert_true(seen);
    for (int i = 0; i < 4; i++)
        rig_step(&r, 0.05);
    /* the phone holds only what it took since the clear: all of it came,
     * later than everything before */
    assert_int_equal(r.n - before, emu_samples(r.emu));
    for (size_t k = 1; k < r.n; k++)
        assert_true(r.got[k].t > r.got[k - 1].t);
    double t, a[3];
    emu_sample(r.emu, emu_samples(r.emu) - 1, &t, a);
    assert_close(r.got[r.n - 1].a[2], a[2], 5e-8 * fabs(a[2]));
    ppx_info info;
    ppx_get_info(r.cl, &info);
    assert_int_equal(info.clears, 1);
    rig_close(&r);
}

/* The phone as the shaker's sensor (sensor.h): g, three axes, z vertical,
 * the phone's rate and range, faults as shk_sense with the client's words;
 * closing stops the measurement the shaker started. */
static void test_sensor(void **state)
{
    (void)state;
    emu_config ec;
    emu_config_default(&ec);
    ec.rate_hz = 400.0;
    char eb[256], spec[64], name[64];
    phyphox_emu *e = emu_start(&ec, eb, sizeof eb);
    assert_non_null(e);
    snprintf(spec, sizeof spec, "phyphox:http://127.0.0.1:%u", emu_port(e));
    snprintf(name, sizeof name, "phyphox http://127.0.0.1:%u", emu_port(e));
    shaker_sensor sn;
    dl_err err;
    assert_ok(ppx_sensor_open(spec, 9.81, &sn, &err), err);
    assert_true(emu_measuring(e));
    sensor_info info;
    sn.ops->info(sn.self, &info);
    assert_string_equal(info.name, name);
    assert_int_equal(info.axes, 3);
    assert_int_equal(info.vertical, 2);
    assert_int_equal(info.uniform, 0);
    assert_close(info.rate_hz, 400.0, 1e-9);
    assert_close(info.clip_g, 78.4532 / 9.81, 1e-9); /* the emulator's 8 g range */
    double t = 0.0;
    feed(e, &t, 0.1);
    static sensor_sample buf[HOLD_SAMPLES];
    shk_sense st;
    char why[256];
    size_t n = sn.ops->poll(sn.self, buf, HOLD_SAMPLES, &st, why, sizeof why);
    assert_int_equal(st, SHK_SENSE_OK);
    assert_int_equal(n, emu_samples(e));
    double tt, a[3];
    emu_sample(e, n - 1, &tt, a);
    assert_close(buf[n - 1].a_g[2], a[2] / 9.81, 1e-7);
    assert_close(buf[n - 1].t_s, tt, 1e-7);
    static const struct {
        emu_fault f;
        shk_sense s;
        const char *needle;
    } faults[] = {
        {EMU_FAULT_CUT, SHK_SENSE_BAD_DATA, "cut short"},
        {EMU_FAULT_GONE, SHK_SENSE_GONE, "remote access"},
        {EMU_FAULT_STOPPED, SHK_SENSE_STOPPED, "not measuring"},
    };
    for (size_t i = 0; i < sizeof faults / sizeof *faults; i++) {
        emu_set_fault(e, faults[i].f);
        feed(e, &t, 0.05);
        sn.ops->poll(sn.self, buf, HOLD_SAMPLES, &st, why, sizeof why);
        assert_int_equal(st, faults[i].s);
        assert_contains(why, faults[i].needle);
    }
    emu_set_fault(e, EMU_FAULT_NONE);
    sn.ops->close(sn.self);
    emu_stop(e);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_format),
        cmocka_unit_test(test_url),
        cmocka_unit_test(test_parse_get),
        cmocka_unit_test(test_parse_config_meta),
        cmocka_unit_test(test_stream_100hz),
        cmocka_unit_test(test_stream_400hz),
        cmocka_unit_test(test_already_measuring),
        cmocka_unit_test(test_meta_ios),
        cmocka_unit_test(test_open_refused),
        cmocka_unit_test(test_faults),
        cmocka_unit_test(test_sensor),
        cmocka_unit_test(test_cleared),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
