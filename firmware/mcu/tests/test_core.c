/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The shaker core's unit tests on the Cortex-M4F itself (QEMU
 * netduinoplus2): the same firmware/core code the firmware runs, with the
 * target's compiler, soft double arithmetic and picolibc's libm.  The
 * analytic oracles of the host tests (tests/test_shaker_core.c), fewer
 * and shorter (an emulated M4 renders ~50x slower than the host): exact
 * frequency, 24-bit amplitude resolution, ramps and their step bound, the
 * limiter, the state machine, the console's refusals, the link's lab
 * line, and the random-script safety test. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "harness.h"
#include "link.h"
#include "shaker_random.h"
#include "shk_cmd.h"
#include "shk_core.h"

#define FS 48000.0

static shk_ctl ctl;
static shk_dsp dsp;
static float buf[8192]; /* 4096 frames of 2 channels */

static int setup(double rate, double f, double max, double ramp, double level)
{
    dl_err err;
    if (shk_ctl_init(&ctl, rate, f, max, ramp, &err) != DL_OK)
        return 0;
    shk_dsp_init(&dsp);
    if (level > 0.0)
        return shk_ctl_set_level(&ctl, level, &err) == DL_OK &&
               shk_ctl_start(&ctl, &err) == DL_OK;
    return 1;
}

/* 80 Hz to 1e-6 at any rate: the upward zero crossings
 * (interpolated: ~1e-9 of a period with float samples; the crossings'
 * count fixes the whole cycles) over 0.6 s after the ramp: a 1e-6 error
 * would move the last crossing by 0.6 us, 2.9 % of a sample at 48 kHz. */
static void test_frequency_exact(void)
{
    static const double rates[] = {8000.0, 44100.0, 48000.0, 96000.0};
    for (size_t k = 0; k < sizeof rates / sizeof rates[0]; k++) {
        const double rate = rates[k];
        CHECK(setup(rate, 80.0, 0.5, 0.05, 0.4));
        const size_t total = (size_t)(0.7 * rate), skip = (size_t)(0.1 * rate);
        double first = -1.0, last = -1.0;
        long n = 0;
        float prev = 0.0f;
        for (size_t done = 0; done < total;) {
            size_t m = total - done < 1024 ? total - done : 1024;
            shk_ctl_render(&ctl, &dsp, buf, m, 1, NULL);
            for (size_t i = 0; i < m; i++) {
                size_t idx = done + i;
                if (idx > skip && prev < 0.0f && buf[i] >= 0.0f) {
                    double t = ((double)(idx - 1) +
                                (double)-prev / ((double)buf[i] - (double)prev)) / rate;
                    if (first < 0.0)
                        first = t;
                    last = t;
                    n++;
                }
                prev = buf[i];
            }
            done += m;
        }
        CHECK(n > 40);
        const double f = (double)(n - 1) / (last - first);
        CHECKF(fabs(f / 80.0 - 1.0) < 1e-6, "rate %g: %.12g Hz\n", rate, f);
        /* and the accumulator itself: inc * rate / 2^64 */
        const double inc = floor(80.0 / rate * 18446744073709551616.0 + 0.5);
        CHECK(fabs(inc * rate / 18446744073709551616.0 / 80.0 - 1.0) < 1e-12);
    }
}

/* Amplitude steps of 0.01 % of the level are resolved in 24 bits: the
 * rendered peaks of L and L (1 + 1e-4) differ by the expected number of
 * LSBs (within 1), at the smallest useful level too. */
static int32_t peak24(double level)
{
    if (!setup(FS, 80.0, 0.9, 0.05, level))
        return -1;
    int32_t peak = 0;
    /* after the 50 ms ramp: 0.1 s, 8 periods */
    for (int b = 0; b < 10; b++) {
        shk_ctl_render(&ctl, &dsp, buf, 480, 1, NULL);
        if (b < 5)
            continue;
        for (int i = 0; i < 480; i++) {
            int32_t v = (int32_t)lrintf(buf[i] * 8388607.0f);
            if (v > peak)
                peak = v;
        }
    }
    return peak;
}

static void test_amplitude_resolution(void)
{
    static const double levels[] = {0.02, 0.1, 0.5};
    for (size_t k = 0; k < 3; k++) {
        const double l = levels[k];
        int32_t a = peak24(l), b = peak24(l * (1.0 + 1e-4));
        const double want = l * 1e-4 * 8388607.0; /* LSBs of 0.01 % */
        CHECKF(a > 0 && b > a, "level %g: peaks %ld %ld\n", l, (long)a, (long)b);
        /* the peak sample is within 1 - cos(pi f / rate) ~ 1.4e-5 of the
         * crest: both peaks see the same phase, so the step is exact to
         * the rounding of each (1 LSB) */
        CHECKF(fabs((double)(b - a) - want) <= 1.0 + want * 2e-5, "level %g: step %ld, want %.2f\n",
               l, (long)(b - a), want);
    }
}

/* A 0.5 s ramp: reaches the level in 24000 frames, every step within
 * shk_max_step, running after; then stop: silent and stopped. */
static void test_ramp_and_states(void)
{
    dl_err err;
    CHECK(setup(FS, 80.0, 0.5, 0.5, 0.0));
    CHECK(dsp.state == SHK_IDLE && dsp.silent);
    CHECK(shk_ctl_start(&ctl, &err) != DL_OK); /* level 0: refused */
    CHECK(shk_ctl_set_level(&ctl, 0.3, &err) == DL_OK);
    CHECK(shk_ctl_start(&ctl, &err) == DL_OK);
    float env[1000];
    double prev = 0.0, maxstep = 0.0;
    size_t reached = 0;
    for (size_t done = 0; done < 30000; done += 1000) {
        shk_ctl_render(&ctl, &dsp, buf, 1000, 1, env);
        for (size_t i = 0; i < 1000; i++) {
            maxstep = fmax(maxstep, fabs((double)env[i] - prev));
            prev = env[i];
            if (!reached && env[i] >= 0.3f)
                reached = done + i + 1;
        }
    }
    CHECKF(reached == 24000, "reached at %u\n", (unsigned)reached);
    CHECK(maxstep <= 0.3 / 24000.0 * (1.0 + 1e-6) + 1e-7);
    CHECK(maxstep <= shk_max_step(FS));
    CHECK(dsp.state == SHK_RUNNING);
    shk_ctl_stop(&ctl);
    shk_ctl_render(&ctl, &dsp, buf, 1000, 1, NULL);
    CHECK(dsp.state == SHK_RAMP_DOWN);
    for (int b = 0; b < 30; b++)
        shk_ctl_render(&ctl, &dsp, buf, 1000, 1, NULL);
    CHECK(dsp.state == SHK_STOPPED && dsp.silent);
    /* estop mid-tone: the 50 ms fault ramp, then fault until reset */
    CHECK(shk_ctl_start(&ctl, &err) == DL_OK);
    for (int b = 0; b < 30; b++)
        shk_ctl_render(&ctl, &dsp, buf, 1000, 1, NULL);
    shk_ctl_fault(&ctl);
    shk_ctl_render(&ctl, &dsp, buf, 2400, 1, NULL);
    shk_ctl_render(&ctl, &dsp, buf, 10, 1, NULL);
    CHECKF(dsp.state == SHK_FAULT && dsp.silent, "state %s\n", shk_state_name(dsp.state));
    CHECK(shk_ctl_start(&ctl, &err) != DL_OK);
    shk_ctl_reset(&ctl);
    shk_ctl_render(&ctl, &dsp, buf, 10, 1, NULL);
    CHECK(dsp.state == SHK_STOPPED);
}

/* The limiter: no sample above the max level, not even by float rounding
 * (0.3 rounds up as a float), on both channels; a lowered limit is
 * reached within 50 ms. */
static void test_limiter(void)
{
    dl_err err;
    CHECK(setup(FS, 80.0, 0.3, 0.05, 0.3));
    CHECK(shk_ctl_set_strobe(&ctl, SHK_STROBE_HALF, 0.0, 0.5, &err) == DL_OK);
    float mx = 0.0f;
    for (int b = 0; b < 10; b++) {
        shk_ctl_render(&ctl, &dsp, buf, 2000, 2, NULL);
        for (int i = 0; i < 4000; i++)
            mx = fmaxf(mx, fabsf(buf[i]));
    }
    CHECK((double)mx <= 0.3);
    CHECK(mx > 0.2999f);
    CHECK(shk_ctl_set_max_level(&ctl, 0.1, &err) == DL_OK);
    shk_ctl_render(&ctl, &dsp, buf, 2400, 2, NULL);
    shk_ctl_render(&ctl, &dsp, buf, 2000, 2, NULL);
    mx = 0.0f;
    for (int i = 0; i < 4000; i++)
        mx = fmaxf(mx, fabsf(buf[i]));
    CHECK((double)mx <= 0.1 && dsp.level <= 0.1);
}

/* The console refuses bad lines, changing nothing, with a message that
 * names the problem. */
static void test_console_refusals(void)
{
    dl_params p;
    dl_params_default(&p);
    p.level_at_threshold = 0.2;
    CHECK(setup(FS, 80.0, 0.5, 2.0, 0.0));
    shk_console con;
    shk_console_init(&con, &ctl, &p);
    shk_reply r;
    dl_err err;
    static const char *const bad[] = {"level 0.6", "level nan", "level 0,2", "level 0x10",
                                      "bogus",     "gamma 5",   "ramp 0.01", "level",
                                      "wait -1",   "frequency 1e9", "level 0.1 0.2 0.3 0.4 0.5"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        CHECKF(shk_cmd_exec(&con, bad[i], &r, &err) == DL_EINVAL, "'%s' taken\n", bad[i]);
        CHECK(strlen(err.msg) > 10);
        CHECK(atomic_load(&ctl.target_level) == 0.0);
    }
    char longline[400];
    memset(longline, 'x', sizeof longline - 1);
    longline[sizeof longline - 1] = '\0';
    CHECK(shk_cmd_exec(&con, longline, &r, &err) == DL_EINVAL);
    CHECK(strstr(err.msg, "too long") != NULL);
    CHECK(shk_cmd_exec(&con, "gamma 1.03", &r, &err) == DL_OK);
    CHECK(fabs(atomic_load(&ctl.target_level) - 0.206) < 1e-12);
    CHECK(shk_cmd_exec(&con, "wait 1.5", &r, &err) == DL_OK && r.action == SHK_ACT_WAIT &&
          r.wait_s == 1.5);
    CHECK(shk_cmd_exec(&con, "status", &r, &err) == DL_OK && strstr(r.text, "state idle"));
}

/* The link's lab line: round trip, and every corruption refused. */
static void test_link_lab_line(void)
{
    dl_params p, q;
    dl_params_default(&p);
    p.level_at_threshold = 0.123456789;
    p.max_level = 0.4;
    p.threshold_frequency_hz = 80.0;
    char l[SHK_LINK_LINE_MAX + 1];
    size_t n = shk_link_lab_line(&p, l, sizeof l);
    CHECK(n > 0 && n < sizeof l);
    dl_err err;
    uint32_t crc;
    CHECK(shk_link_lab_parse(l, &q, &crc, &err) == DL_OK);
    CHECK(q.level_at_threshold == p.level_at_threshold && q.max_level == 0.4);
    /* one character changed: the checksum refuses it */
    char m[sizeof l];
    memcpy(m, l, n + 1);
    char *v = strstr(m, "=0.4");
    CHECK(v != NULL);
    v[3] = '8';
    dl_params_default(&q);
    CHECK(shk_link_lab_parse(m, &q, &crc, &err) == DL_EINVAL && strstr(err.msg, "checksum"));
    CHECK(q.max_level == 0.5); /* untouched */
    CHECK(shk_link_lab_parse("lab shaker.max_level=0.4", &q, &crc, &err) == DL_EINVAL);
    /* a value out of range, correctly checksummed, is still refused */
    char bad[96];
    int k = snprintf(bad, sizeof bad, "lab shaker.max_level=2");
    snprintf(bad + k, sizeof bad - (size_t)k, " crc=%08lx",
             (unsigned long)shk_link_crc32(bad, (size_t)k));
    CHECK(shk_link_lab_parse(bad, &q, &crc, &err) == DL_EINVAL);
    /* the CRC-32 check value of "123456789" */
    CHECK(shk_link_crc32("123456789", 9) == 0xCBF43926u);
}

/* ---- the random-script safety test, fewer scripts ---- */

static uint64_t rng_s = 0x9E3779B97F4A7C15u;

static double rng_uniform(void *st)
{
    (void)st;
    /* xorshift64*: 53 bits to a double in [0, 1) */
    rng_s ^= rng_s >> 12;
    rng_s ^= rng_s << 25;
    rng_s ^= rng_s >> 27;
    return (double)((rng_s * 2685821657736338717u) >> 11) * (1.0 / 9007199254740992.0);
}

static unsigned long rng_uniform_int(void *st, unsigned long n)
{
    return (unsigned long)(rng_uniform(st) * (double)n);
}

#define SCRIPTS 10

static void test_random_scripts(void)
{
    static const double rates[] = {SHK_RATE_MIN_HZ, 22050.0, 48000.0};
    static char script[SHK_RANDOM_LINES * (SHK_LINE_MAX + 2) + 64];
    shk_rng g = {rng_uniform, rng_uniform_int, NULL};
    long lines = 0, refused = 0, sounding = 0;
    unsigned long long frames = 0;
    for (int k = 0; k < SCRIPTS; k++) {
        shk_script_setup su;
        shk_random_script(&g, rates, sizeof rates / sizeof rates[0], &su, script, sizeof script);
        su.max_wait_s = 0.1; /* an emulated M4 is slow: shorter waits */
        su.end_ramp_s = 0.5;
        shk_script_result r;
        int bad = shk_script_run(&su, script, &r);
        CHECKF(!bad, "script %d (rate %g, max %g): %s\n", k, su.rate_hz, su.max_level, r.why);
        lines += r.lines;
        refused += r.refused;
        sounding += r.peak > 0.01;
        frames += r.frames;
    }
    mt_print("%d scripts (%ld drove the speaker), %ld lines (%ld refused), %llu frames checked\n",
             SCRIPTS, sounding, lines, refused, frames);
    CHECK(refused > 0 && refused < lines);
    CHECK(sounding > SCRIPTS / 3);
    CHECK(frames > 40000ULL);
}

/* The checker catches a broken promise on the target too. */
static void test_checker_catches(void)
{
    shk_script_result r;
    memset(&r, 0, sizeof r);
    shk_safety s = {FS, 0.2, 0.2, 80.0, 0.0f, 0.0f, 1};
    float x[4] = {0.0f, 0.0f, 0.2001f, 0.0f}, env[4] = {0};
    CHECK(shk_script_check(&s, x, env, 4, 0.2, &r) == 1 && strstr(r.why, "above the limit"));
}

int main(void)
{
    static const mt_case cases[] = {
        {"frequency_exact", test_frequency_exact},
        {"amplitude_resolution", test_amplitude_resolution},
        {"ramp_and_states", test_ramp_and_states},
        {"limiter", test_limiter},
        {"console_refusals", test_console_refusals},
        {"link_lab_line", test_link_lab_line},
        {"checker_catches", test_checker_catches},
        {"random_scripts", test_random_scripts},
    };
    return mt_main(cases, sizeof cases / sizeof cases[0]);
}
