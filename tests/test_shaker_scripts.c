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

#include "shaker_random.h"

#define SCRIPTS 300

static double rng_uniform(void *g) { return gsl_rng_uniform(g); }
static unsigned long rng_uniform_int(void *g, unsigned long n) { return gsl_rng_uniform_int(g, n); }

static void test_random_scripts(void **state)
{
    (void)state;
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(g, 20261218);
    static const double rates[] = {SHK_RATE_MIN_HZ, 22050.0, 44100.0, 48000.0, 96000.0};
    static char script[SHK_RANDOM_LINES * (SHK_LINE_MAX + 2) + 64];
    long lines = 0, refused = 0, sounding = 0;
    unsigned long long frames = 0;
    shk_rng rng = {rng_uniform, rng_uniform_int, g};
    for (int k = 0; k < SCRIPTS; k++) {
        shk_script_setup su;
        shk_random_script(&rng, rates, sizeof rates / sizeof rates[0], &su, script, sizeof script);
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
