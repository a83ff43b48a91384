/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The shaker's signal core rendered to memory: frequency, amplitude,
 * distortion, ramps, the limiter and the state machine. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>
#include <gsl/gsl_rng.h>

#include "shaker_analysis.h"
#include "shk_cmd.h"
#include "shk_core.h"

#define FS 48000.0

static shk_ctl ctl;
static shk_dsp dsp;

static void setup_run(double rate, double f, double max, double ramp, double level)
{
    dl_err err;
    assert_int_equal(shk_ctl_init(&ctl, rate, f, max, ramp, &err), DL_OK);
    shk_dsp_init(&dsp);
    if (level > 0.0) {
        assert_int_equal(shk_ctl_set_level(&ctl, level, &err), DL_OK);
        assert_int_equal(shk_ctl_start(&ctl, &err), DL_OK);
    }
}

static void render(float *buf, size_t frames, int ch, float *env)
{
    shk_ctl_render(&ctl, &dsp, buf, frames, ch, env);
}

/* Frequency over 60 s: the phase drift between the fitted phases of the
 * second second and the last second.  A relative error e moves the phase by
 * 2 pi f e 58 s; the fit resolves ~1e-9 rad (float samples), i.e. e ~ 1e-12,
 * so the 1e-6 requirement is checked with a wide margin, and the must-fail
 * case (a deliberate 2e-6 detuning) shows the analysis can see it. */
static double measure_rel_freq_error(double rate, double f_req, double f_ref)
{
    setup_run(rate, f_req, 0.5, 0.1, 0.4);
    size_t win = (size_t)rate;
    float *a = malloc(win * sizeof *a), *b = malloc(win * sizeof *b);
    assert_non_null(a);
    assert_non_null(b);
    render(a, win, 1, NULL); /* t in [0, 1): ramp */
    render(a, win, 1, NULL); /* t in [1, 2) */
    for (int s = 2; s < 59; s++)
        render(b, win, 1, NULL);
    render(b, win, 1, NULL); /* t in [59, 60) */
    double amp_a, ph_a, amp_b, ph_b;
    assert_int_equal(fit_sine(a, win, 1, f_ref, rate, 1.0, &amp_a, &ph_a), 0);
    assert_int_equal(fit_sine(b, win, 1, f_ref, rate, 59.0, &amp_b, &ph_b), 0);
    free(a);
    free(b);
    double dph = remainder(ph_b - ph_a, 2.0 * M_PI);
    return dph / (2.0 * M_PI * f_ref * 58.0);
}

static void test_frequency_60s(void **state)
{
    (void)state;
    const double cases[][2] = {{FS, 80.0}, {44100.0, 81.37}, {FS, 79.999}};
    for (size_t i = 0; i < 3; i++) {
        double e = measure_rel_freq_error(cases[i][0], cases[i][1], cases[i][1]);
        print_message("rate %g Hz, f %g Hz: relative frequency error %.3g\n", cases[i][0],
                      cases[i][1], e);
        CLOSE(0.0, e, 1e-6, "relative frequency error over 60 s");
        /* far tighter in fact: the phase accumulator is exact to ~1e-15 */
        CLOSE(0.0, e, 1e-10, "relative frequency error over 60 s (accumulator precision)");
    }
    /* must-fail: a 2e-6 mistuning is seen as 2e-6 (to 1 %) */
    double e = measure_rel_freq_error(FS, 80.0 * (1.0 + 2e-6), 80.0);
    CLOSE(2e-6, e, 2e-8, "analysis sees a deliberate 2e-6 mistuning");
}

static void test_amplitude(void **state)
{
    (void)state;
    const double levels[] = {0.01, 0.2, 0.5};
    size_t n = (size_t)FS;
    float *x = malloc(n * sizeof *x);
    assert_non_null(x);
    for (size_t i = 0; i < 3; i++) {
        setup_run(FS, 80.0, 0.5, 0.1, levels[i]);
        render(x, n, 1, NULL);
        render(x, n, 1, NULL);
        double amp, ph;
        assert_int_equal(fit_sine(x, n, 1, 80.0, FS, 1.0, &amp, &ph), 0);
        /* the 0.1 %; float samples leave ~1e-7 */
        CLOSE(1.0, amp / levels[i], 1e-3, "amplitude / level");
        CLOSE(1.0, amp / levels[i], 1e-5, "amplitude / level (float precision)");
    }
    free(x);
}

/* Through the physics: gamma/gamma_F = 1.03 with level_at_threshold = 0.2
 * drives 0.206 full scale, by common's dl_drive_level(). */
static void test_amplitude_from_gamma(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    p.level_at_threshold = 0.2;
    setup_run(FS, p.frequency_hz, p.max_level, 0.1, 0.0);
    shk_console con;
    shk_console_init(&con, &ctl, &p);
    shk_reply r;
    dl_err err;
    assert_int_equal(shk_cmd_exec(&con, "gamma 1.03", &r, &err), DL_OK);
    assert_int_equal(shk_cmd_exec(&con, "start", &r, &err), DL_OK);
    size_t n = (size_t)FS;
    float *x = malloc(n * sizeof *x);
    assert_non_null(x);
    render(x, n, 1, NULL);
    render(x, n, 1, NULL);
    double expect;
    assert_int_equal(dl_drive_level(&p, 1.03, &expect, &err), DL_OK);
    CLOSE(0.206, expect, 1e-12, "dl_drive_level(1.03) with level_at_threshold 0.2");
    double amp, ph;
    assert_int_equal(fit_sine(x, n, 1, 80.0, FS, 1.0, &amp, &ph), 0);
    CLOSE(1.0, amp / expect, 1e-3, "amplitude / drive level at gamma 1.03");
    free(x);
}

static void test_thd(void **state)
{
    (void)state;
    /* 48000 = 2^7 3 5^3 samples: 80 whole periods, exact harmonic bins */
    size_t n = 48000;
    float *x = malloc(n * sizeof *x);
    assert_non_null(x);
    setup_run(FS, 80.0, 0.9, 0.1, 0.9);
    render(x, n, 1, NULL);
    render(x, n, 1, NULL);
    double thd = thd_db(x, n, 1, 80, 20);
    print_message("THD at level 0.9: %.1f dB\n", thd);
    assert_true(thd < -80.0);
    /* must-fail: a second harmonic at -70 dB is measured as -70 dB */
    for (size_t i = 0; i < n; i++)
        x[i] += (float)(0.9 * pow(10.0, -70.0 / 20.0) * sin(2.0 * M_PI * 160.0 * (double)i / FS));
    double bad = thd_db(x, n, 1, 80, 20);
    CLOSE(-70.0, bad, 0.1, "THD of a signal with a -70 dB second harmonic");
    free(x);
}

/* The envelope's per-sample step never exceeds shk_max_step(rate); the
 * signal's step never exceeds the sine's slope plus that. */
static void check_steps(const float *x, const float *env, size_t n, double rate, double f,
                        double max, float *prev_x, float *prev_env)
{
    double bound = shk_max_step(rate) * (1.0 + 1e-6) + 1e-7; /* float rounding of env */
    double slope = 2.0 * M_PI * f / rate * max + bound + 1e-6;
    for (size_t i = 0; i < n; i++) {
        double de = fabs((double)env[i] - (double)*prev_env);
        double dx = fabs((double)x[i] - (double)*prev_x);
        if (de > bound || dx > slope) {
            print_error("sample %zu: envelope step %.3g (bound %.3g), signal step %.3g (bound %.3g)\n",
                        i, de, bound, dx, slope);
            fail();
        }
        *prev_env = env[i];
        *prev_x = x[i];
    }
}

static void test_ramp_steps(void **state)
{
    (void)state;
    size_t n = 4800;
    float *x = malloc(n * sizeof *x), *env = malloc(n * sizeof *env);
    assert_non_null(x);
    assert_non_null(env);
    dl_err err;
    /* The fastest ramp, full-ceiling swings, a fault and a signal. */
    setup_run(FS, 80.0, DL_LEVEL_CEILING, SHK_RAMP_MIN_S, DL_LEVEL_CEILING);
    float px = 0.0f, pe = 0.0f;
    double peak_step = 0.0;
    for (int k = 0; k < 40; k++) {
        switch (k % 8) {
        case 1: shk_ctl_set_level(&ctl, 0.01, &err); break;
        case 2: shk_ctl_set_level(&ctl, DL_LEVEL_CEILING, &err); break;
        case 3: shk_ctl_stop(&ctl); break;
        case 4: shk_ctl_start(&ctl, &err); break;
        case 5: shk_ctl_fault(&ctl); break;
        case 6: shk_ctl_reset(&ctl); shk_ctl_start(&ctl, &err); break;
        case 7: shk_ctl_signal(&ctl); break;
        default: shk_ctl_start(&ctl, &err); break;
        }
        size_t m = 100 + (size_t)k * 97;
        render(x, m, 1, env);
        check_steps(x, env, m, FS, 80.0, DL_LEVEL_CEILING, &px, &pe);
        for (size_t i = 1; i < m; i++)
            peak_step = fmax(peak_step, fabs((double)env[i] - (double)env[i - 1]));
    }
    /* the bound is reached (the test exercises it) but not exceeded */
    CLOSE(shk_max_step(FS), peak_step, 0.05 * shk_max_step(FS), "largest envelope step");
    /* A start always begins at the first step, never at the level. */
    setup_run(FS, 80.0, 0.5, 2.0, 0.5);
    render(x, 10, 1, env);
    assert_true((double)env[0] <= 0.5 / (2.0 * FS) * 1.0001);
    free(x);
    free(env);
}

static void test_duration_by_frames(void **state)
{
    (void)state;
    /* 1 s ramps, stop after 3 s: silence again after exactly 4 s - 1 frame */
    setup_run(FS, 80.0, 0.5, 1.0, 0.3);
    shk_ctl_stop_after(&ctl, (uint64_t)(3.0 * FS));
    size_t n = (size_t)(5.0 * FS);
    float *x = calloc(n, sizeof *x), *env = calloc(n, sizeof *env);
    assert_non_null(x);
    render(x, n, 1, env);
    size_t last = 0;
    for (size_t i = 0; i < n; i++)
        if (env[i] != 0.0f)
            last = i;
    assert_int_equal(last, (size_t)(4.0 * FS) - 2);
    assert_int_equal(atomic_load(&ctl.state), SHK_STOPPED);
    assert_int_equal(atomic_load(&ctl.run), 0); /* auto-stop visible to the control side */
    free(x);
    free(env);
}

/* Thousands of random command sequences, valid and not, through the console
 * and straight at the control block: no sample above the max level that was
 * in force, no envelope step above the bound. */
static void test_limit_random(void **state)
{
    (void)state;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 20260101);
    static const char *const verbs[] = {"gamma", "level", "frequency", "ramp", "strobe",
                                        "start", "stop", "estop", "reset", "status",
                                        "wait", "bogus", "level", "start", "gamma"};
    static const char *const junk[] = {"nan", "inf", "-inf", "1e308", "-0.1", "0,2", "",
                                       "half", "off", "2", "0.9", "x", "1e-300"};
    enum { SEQS = 3000, CMDS = 12, MAXF = 400 };
    float x[2 * MAXF], env[MAXF];
    long total = 0, clipped = 0;
    for (int s = 0; s < SEQS; s++) {
        double rate = gsl_rng_uniform(rng) < 0.5 ? 44100.0 : FS;
        double max = 0.01 + (DL_LEVEL_CEILING - 0.01) * gsl_rng_uniform(rng);
        dl_params p;
        dl_params_default(&p);
        p.max_level = max;
        p.level_at_threshold = 0.3 * gsl_rng_uniform(rng);
        dl_err err;
        assert_int_equal(shk_ctl_init(&ctl, rate, 80.0, max, SHK_RAMP_MIN_S, &err), DL_OK);
        shk_dsp_init(&dsp);
        shk_console con;
        shk_console_init(&con, &ctl, &p);
        int ch = 1 + (int)gsl_rng_uniform_int(rng, 2);
        float px = 0.0f, pe = 0.0f;
        for (int k = 0; k < CMDS; k++) {
            char line[128];
            double u = gsl_rng_uniform(rng);
            double v = (gsl_rng_uniform(rng) * 2.4 - 0.2) * (gsl_rng_uniform(rng) < 0.1 ? 1e3 : 1.0);
            const char *verb = verbs[gsl_rng_uniform_int(rng, sizeof verbs / sizeof verbs[0])];
            if (u < 0.6)
                snprintf(line, sizeof line, "%s %.6g", verb, v);
            else if (u < 0.8)
                snprintf(line, sizeof line, "%s %s", verb,
                         junk[gsl_rng_uniform_int(rng, sizeof junk / sizeof junk[0])]);
            else
                snprintf(line, sizeof line, "%s", verb);
            shk_reply r;
            shk_cmd_exec(&con, line, &r, &err);
            if (gsl_rng_uniform(rng) < 0.15) /* the limit itself changes */
                shk_ctl_set_max_level(&ctl, gsl_rng_uniform(rng) * 1.2, &err);
            if (gsl_rng_uniform(rng) < 0.1)
                shk_ctl_set_level(&ctl, v, &err);
            double lim = atomic_load(&ctl.max_level);
            assert_true(lim <= DL_LEVEL_CEILING);
            size_t m = 1 + gsl_rng_uniform_int(rng, MAXF);
            render(x, m, ch, env);
            for (size_t i = 0; i < m; i++) {
                double a = fabs((double)x[i * (size_t)ch]);
                if (a > lim + 1e-7 || (double)env[i] > DL_LEVEL_CEILING) {
                    print_error("sequence %d command %d ('%s'): sample %.9g above limit %.9g\n", s,
                                k, line, a, lim);
                    fail();
                }
                double de = fabs((double)env[i] - (double)pe);
                if (de > shk_max_step(rate) * (1.0 + 1e-6) + 1e-7) {
                    print_error("sequence %d command %d ('%s'): envelope step %.3g\n", s, k,
                                line, de);
                    fail();
                }
                pe = env[i];
                (void)px;
            }
            total += (long)m;
        }
        clipped += (long)dsp.limit_hits;
    }
    print_message("%d sequences, %ld frames, %ld samples clipped by the limiter\n", SEQS, total,
                  clipped);
    gsl_rng_free(rng);
}

/* Drives the machine into `want`; asserts it got there. */
static void reach(shk_state want, double ramp)
{
    dl_err err;
    setup_run(FS, 80.0, 0.5, ramp, 0.0);
    assert_int_equal(shk_ctl_set_level(&ctl, 0.4, &err), DL_OK);
    float buf[64];
    size_t ramp_frames = (size_t)(ramp * FS) + 2;
    switch (want) {
    case SHK_IDLE: break;
    case SHK_RAMP_UP: shk_ctl_start(&ctl, &err); render(buf, 10, 1, NULL); break;
    case SHK_RUNNING:
    case SHK_RAMP_DOWN:
    case SHK_STOPPED:
        shk_ctl_start(&ctl, &err);
        for (size_t i = 0; i < ramp_frames; i += 64)
            render(buf, 64, 1, NULL);
        if (want == SHK_RUNNING)
            break;
        shk_ctl_stop(&ctl);
        render(buf, 10, 1, NULL);
        if (want == SHK_RAMP_DOWN)
            break;
        for (size_t i = 0; i < ramp_frames; i += 64)
            render(buf, 64, 1, NULL);
        break;
    case SHK_FAULT:
        shk_ctl_start(&ctl, &err);
        render(buf, 64, 1, NULL);
        shk_ctl_fault(&ctl);
        render(buf, 64, 1, NULL);
        break;
    }
    assert_int_equal(atomic_load(&ctl.state), want);
}

static void test_safe_from_every_state(void **state)
{
    (void)state;
    const double ramp = 3.0;
    for (int s = SHK_IDLE; s <= SHK_FAULT; s++) {
        for (int ev = 0; ev < 3; ev++) {
            reach((shk_state)s, ramp);
            /* how long each event may take to reach silence */
            double limit_s = ev == 0 ? ramp : ev == 1 ? SHK_SIGNAL_RAMP_S : SHK_RAMP_MIN_S;
            if (ev == 0)
                shk_ctl_stop(&ctl);
            else if (ev == 1)
                shk_ctl_signal(&ctl);
            else
                shk_ctl_fault(&ctl);
            size_t n = (size_t)(limit_s * FS) + 2;
            float *x = malloc(n * sizeof *x);
            assert_non_null(x);
            render(x, n, 1, NULL);
            shk_state got = (shk_state)atomic_load(&ctl.state);
            if (!shk_state_is_safe(got) || atomic_load(&ctl.level) != 0.0 || x[n - 1] != 0.0f) {
                print_error("from %s, event %d: state %s, level %g after %g s\n",
                            shk_state_name((shk_state)s), ev, shk_state_name(got),
                            atomic_load(&ctl.level), limit_s);
                fail();
            }
            free(x);
        }
    }
    /* a fault refuses start until reset; then it runs again */
    reach(SHK_FAULT, 0.1);
    dl_err err;
    assert_int_equal(shk_ctl_start(&ctl, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "fault"));
    shk_ctl_reset(&ctl);
    float buf[4800];
    render(buf, 4800, 1, NULL);
    assert_int_equal(atomic_load(&ctl.state), SHK_STOPPED);
    assert_int_equal(shk_ctl_start(&ctl, &err), DL_OK);
    render(buf, 4800, 1, NULL);
    render(buf, 4800, 1, NULL);
    assert_int_equal(atomic_load(&ctl.state), SHK_RUNNING);
}

static void test_strobe(void **state)
{
    (void)state;
    dl_err err;
    size_t n = (size_t)FS;
    float *x = malloc(2 * n * sizeof *x);
    assert_non_null(x);
    const double delta[] = {0.0, 0.5};
    for (int i = 0; i < 2; i++) {
        setup_run(FS, 80.0, 0.5, 0.1, 0.3);
        assert_int_equal(shk_ctl_set_strobe(&ctl, i ? SHK_STROBE_DETUNE : SHK_STROBE_HALF,
                                            delta[i], 0.25, &err),
                         DL_OK);
        render(x, n, 2, NULL);
        render(x, n, 2, NULL);
        double f2 = i ? 80.0 - delta[i] : 40.0, amp, ph, amp1, ph1;
        assert_int_equal(fit_sine(x + 1, n, 2, f2, FS, 1.0, &amp, &ph), 0);
        assert_int_equal(fit_sine(x, n, 2, 80.0, FS, 1.0, &amp1, &ph1), 0);
        CLOSE(0.25, amp, 1e-5, "strobe amplitude");
        CLOSE(0.3, amp1, 1e-5, "drive amplitude with the strobe on");
    }
    setup_run(FS, 80.0, 0.5, 0.1, 0.3);
    assert_int_equal(shk_ctl_set_strobe(&ctl, SHK_STROBE_DETUNE, 90.0, 0.25, &err), DL_EINVAL);
    free(x);
}

int main(void)
{
    gsl_set_error_handler_off();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frequency_60s),
        cmocka_unit_test(test_amplitude),
        cmocka_unit_test(test_amplitude_from_gamma),
        cmocka_unit_test(test_thd),
        cmocka_unit_test(test_ramp_steps),
        cmocka_unit_test(test_duration_by_frames),
        cmocka_unit_test(test_limit_random),
        cmocka_unit_test(test_safe_from_every_state),
        cmocka_unit_test(test_strobe),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
