/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The safety promise under random console scripts (issue 16): a few
 * hundred seeded scripts with random rates, limits and calibrations,
 * extreme values and bad lines, rendered to memory through firmware/core;
 * every sample checked against the limit and the envelope's slope
 * (tests/shaker_script.h says exactly what is checked). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <gsl/gsl_rng.h>

#include "shaker_script.h"

#define SCRIPTS 300
#define LINES 24

static const char *const verbs[] = {"gamma", "level", "frequency", "ramp",  "strobe", "start",
                                    "stop",  "estop", "reset",     "wait",  "status", "mark",
                                    "help",  "level", "start",     "wait",  "gamma",  "bogus",
                                    "level", "start", "wait",      "strobe"};
/* values a user (or a cat on the keyboard) could type */
static const char *const extreme[] = {
    "nan",  "inf",   "-inf", "1e308", "-1e308", "1e-320", "-0",   "0",      "-0.1",
    "0,2",  "0x10",  "",     "half",  "off",    "2",      "0.9",  "0.899999", "1e3",
    "3600", "86401", "5",    "x",     "0.05",   "1e-300", "0.049", "1 2",  "+0.3"};

static const char *pick(gsl_rng *g, const char *const *a, size_t n)
{
    return a[gsl_rng_uniform_int(g, n)];
}

/* A value for the verb, as a user would type it: mostly sensible, some
 * out of range. */
static double plausible(gsl_rng *g, const char *verb)
{
    const double u = gsl_rng_uniform(g);
    switch (verb[0]) {
    case 'l': return u * 1.0;                  /* level: above the max now and then */
    case 'g': return u * 2.2;                  /* gamma/gamma_F */
    case 'f': return 2.0 + u * 300.0;          /* frequency, Hz */
    case 'r': return u * 3.0;                  /* ramp, s (below 0.05 refused) */
    case 's': return u * 90.0;                 /* strobe detuning, Hz */
    case 'w': return u * 0.3;                  /* wait, s */
    default: return u * 2.4 - 0.2;
    }
}

static int takes_value(const char *verb)
{
    static const char *const with[] = {"gamma", "level", "frequency", "ramp", "strobe", "wait"};
    for (size_t i = 0; i < sizeof with / sizeof with[0]; i++)
        if (strcmp(verb, with[i]) == 0)
            return 1;
    return 0;
}

static void random_line(gsl_rng *g, char *line, size_t n)
{
    const size_t nv = sizeof verbs / sizeof verbs[0], ne = sizeof extreme / sizeof extreme[0];
    const char *verb = pick(g, verbs, nv);
    double u = gsl_rng_uniform(g);
    if (u < 0.05) {
        /* a bad line: junk bytes, now and then longer than a line may be */
        size_t len = gsl_rng_uniform(g) < 0.5 ? 8 : n - 1;
        for (size_t i = 0; i < len; i++) {
            line[i] = (char)(1 + gsl_rng_uniform_int(g, 126));
            if (line[i] == '\n')
                line[i] = ' ';
        }
        line[len] = '\0';
    } else if (u < 0.1) {
        snprintf(line, n, "  %s   %s  # note", verb, pick(g, extreme, ne));
    } else if (!takes_value(verb)) {
        if (gsl_rng_uniform(g) < 0.85)
            snprintf(line, n, "%s", verb);
        else
            snprintf(line, n, "%s %s", verb, pick(g, extreme, ne));
    } else if (u < 0.7) {
        snprintf(line, n, "%s %.6g", verb, plausible(g, verb));
    } else if (u < 0.93) {
        snprintf(line, n, "%s %s", verb, pick(g, extreme, ne));
    } else {
        snprintf(line, n, "%s", verb);
    }
}

static void test_random_scripts(void **state)
{
    (void)state;
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(g, 20261218);
    static const double rates[] = {SHK_RATE_MIN_HZ, 22050.0, 44100.0, 48000.0, 96000.0};
    static char script[LINES * (SHK_LINE_MAX + 2) + 1];
    long lines = 0, refused = 0, sounding = 0;
    unsigned long long frames = 0;
    for (int k = 0; k < SCRIPTS; k++) {
        shk_script_setup su;
        su.rate_hz = rates[gsl_rng_uniform_int(g, sizeof rates / sizeof rates[0])];
        su.max_level = 0.01 + (DL_LEVEL_CEILING - 0.01) * gsl_rng_uniform(g);
        su.level_at_threshold = gsl_rng_uniform(g) < 0.3 ? 0.0 : 0.3 * gsl_rng_uniform(g);
        su.ramp_s = SHK_RAMP_MIN_S + gsl_rng_uniform(g) * 2.0;
        su.channels = 1 + (int)gsl_rng_uniform_int(g, 2);
        su.max_wait_s = 0.3;
        su.end_ramp_s = 2.0;
        size_t at = 0;
        /* most scripts start the drive first, so that the random lines act
         * on a sounding shaker (ramps, changes, estops mid-tone) */
        if (gsl_rng_uniform(g) < 0.7)
            at += (size_t)snprintf(script, sizeof script, "level %.6g\nstart\nwait 0.1\n",
                                   su.max_level * gsl_rng_uniform(g));
        for (int i = 0; i < LINES; i++) {
            char line[SHK_LINE_MAX + 1];
            random_line(g, line, sizeof line);
            at += (size_t)snprintf(script + at, sizeof script - at, "%s\n", line);
        }
        shk_script_result r;
        if (shk_script_run(&su, script, &r) != 0) {
            print_error("script %d (rate %g, max %g, calibration %g, %d channels): %s\n%s", k,
                        su.rate_hz, su.max_level, su.level_at_threshold, su.channels, r.why,
                        script);
            fail();
        }
        lines += r.lines;
        refused += r.refused;
        sounding += r.peak > 0.01;
        frames += r.frames;
    }
    /* the scripts did exercise something: lines were taken and refused,
     * and signal was rendered */
    assert_true(refused > 0 && refused < lines);
    assert_true(frames > 1000000ULL);
    print_message("%d scripts (%ld drove the speaker), %ld lines (%ld refused), %llu frames "
                  "checked\n",
                  SCRIPTS, sounding, lines, refused, frames);
    assert_true(sounding > SCRIPTS / 2);
    gsl_rng_free(g);
}

/* The checker itself catches each kind of broken promise. */
static void test_checker_catches(void **state)
{
    (void)state;
    const double rate = 48000.0, step = shk_max_step(rate);
    float x[8] = {0}, env[4] = {0};
    shk_script_result r;
    shk_safety s = {rate, 0.2, 0.2, 80.0, 0.0f, 0.0f, 1};
    memset(&r, 0, sizeof r);
    /* a sample above the limit */
    x[2] = 0.2001f;
    env[1] = env[2] = env[3] = 0.0f;
    assert_int_equal(shk_script_check(&s, x, env, 4, 0.2, &r), 1);
    assert_non_null(strstr(r.why, "above the limit"));
    /* an envelope that jumps by twice the step */
    memset(x, 0, sizeof x);
    s.pe = 0.0f;
    env[0] = (float)step;
    env[1] = (float)(3.0 * step);
    assert_int_equal(shk_script_check(&s, x, env, 2, 0.2, &r), 1);
    assert_non_null(strstr(r.why, "envelope step"));
    /* channel 2 jumping */
    shk_safety s2 = {rate, 0.2, 0.2, 80.0, 0.0f, 0.0f, 2};
    float x2[4] = {0.0f, 0.0f, 0.0f, 0.15f}, e2[2] = {0.0f, 0.0f};
    assert_int_equal(shk_script_check(&s2, x2, e2, 2, 0.2, &r), 1);
    assert_non_null(strstr(r.why, "channel-2"));
    /* and a real ramp passes */
    shk_safety s3 = {rate, 0.2, 0.2, 80.0, 0.0f, 0.0f, 1};
    assert_int_equal(shk_script_run(&(shk_script_setup){rate, 0.2, 0.0, SHK_RAMP_MIN_S, 1, 1.0, 2.0},
                                    "level 0.2\nstart\nwait 0.5\nstop\nwait 0.2\n", &r),
                     0);
    (void)s3;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_scripts),
        cmocka_unit_test(test_checker_catches),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
