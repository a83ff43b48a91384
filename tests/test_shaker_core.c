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
#include "test_util.h"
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

/* Upward zero crossings of a signal fed block by block: their count and
 * the (linearly interpolated) times of the first and the last. */
typedef struct zcross {
    double first_s, last_s; /* s */
    long n;
    float prev;
    uint64_t idx; /* frames fed */
} zcross;

static void zc_feed(zcross *z, const float *x, size_t n, double rate)
{
    for (size_t i = 0; i < n; i++, z->idx++) {
        if (z->idx > 0 && z->prev < 0.0f && x[i] >= 0.0f) {
            double t = ((double)(z->idx - 1) +
                        (double)-z->prev / ((double)x[i] - (double)z->prev)) / rate;
            if (z->n == 0)
                z->first_s = t;
            z->last_s = t;
            z->n++;
        }
        z->prev = x[i];
    }
}

/* Frequency over 60 s: the phase drift between the fitted phases of the
 * second second and the last second.  A relative error e moves the phase by
 * 2 pi f e 58 s; the fit resolves ~1e-9 rad (float samples), i.e. e ~ 1e-12,
 * so the 1e-6 requirement is checked with a wide margin.  The drift is
 * known only modulo 2 pi (e modulo 1 / (f 58 s) = 2.2e-4): a coarse
 * frequency from the zero crossings over the same 58 s (interpolated
 * crossing times, good to ~1e-9 relative) picks the whole number of
 * cycles, so a gross error cannot read as ~0.  The must-fail cases (a
 * deliberate 2e-6 detuning, and one of exactly one cycle in 58 s) show the
 * analysis can see them. */
static double measure_rel_freq_error(double rate, double f_req, double f_ref)
{
    setup_run(rate, f_req, 0.5, 0.1, 0.4);
    size_t win = (size_t)rate;
    float *a = malloc(win * sizeof *a), *b = malloc(win * sizeof *b);
    assert_non_null(a);
    assert_non_null(b);
    zcross z = {0};
    render(a, win, 1, NULL); /* t in [0, 1): ramp */
    render(a, win, 1, NULL); /* t in [1, 2) */
    zc_feed(&z, a, win, rate);
    for (int s = 2; s < 59; s++) {
        render(b, win, 1, NULL);
        zc_feed(&z, b, win, rate);
    }
    render(b, win, 1, NULL); /* t in [59, 60) */
    zc_feed(&z, b, win, rate);
    double amp_a, ph_a, amp_b, ph_b;
    assert_int_equal(fit_sine(a, win, 1, f_ref, rate, 1.0, &amp_a, &ph_a), 0);
    assert_int_equal(fit_sine(b, win, 1, f_ref, rate, 59.0, &amp_b, &ph_b), 0);
    free(a);
    free(b);
    assert_true(z.n > 2);
    double f_coarse = (double)(z.n - 1) / (z.last_s - z.first_s);
    double drift_coarse = 2.0 * M_PI * (f_coarse - f_ref) * 58.0;
    double dph = remainder(ph_b - ph_a, 2.0 * M_PI);
    dph += 2.0 * M_PI * round((drift_coarse - dph) / (2.0 * M_PI));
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
        /* the issue asks 1e-6; the phase accumulator is exact to ~1e-15, so
         * the test holds it to 1e-10 (the looser check could never fail
         * first) */
        assert_close_msg(e, 0.0, 1e-10,
                         "relative frequency error over 60 s (accumulator precision)");
    }
    /* must-fail: a 2e-6 mistuning is seen as 2e-6 (to 1 %) */
    double e = measure_rel_freq_error(FS, 80.0 * (1.0 + 2e-6), 80.0);
    assert_close_msg(e, 2e-6, 2e-8, "analysis sees a deliberate 2e-6 mistuning");
    /* must-fail: exactly one extra cycle in the 58 s (the phase drift alone
     * reads 0 here) */
    const double one = 1.0 / (80.0 * 58.0);
    e = measure_rel_freq_error(FS, 80.0 * (1.0 + one), 80.0);
    print_message("one-cycle mistuning %.6g read as %.6g\n", one, e);
    assert_close_msg(e, one, 1e-8, "analysis sees a one-cycle (2.2e-4) mistuning");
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
        /* the issue asks 0.1 %; float samples leave ~1e-7, so 1e-5 */
        assert_close_msg(amp / levels[i], 1.0, 1e-5, "amplitude / level (float precision)");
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
    assert_close_msg(expect, 0.206, 1e-12, "dl_drive_level(1.03) with level_at_threshold 0.2");
    double amp, ph;
    assert_int_equal(fit_sine(x, n, 1, 80.0, FS, 1.0, &amp, &ph), 0);
    assert_close_msg(amp / expect, 1.0, 1e-3, "amplitude / drive level at gamma 1.03");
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
    assert_close_msg(bad, -70.0, 0.1, "THD of a signal with a -70 dB second harmonic");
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
    assert_close_msg(peak_step, shk_max_step(FS), 0.05 * shk_max_step(FS), "largest envelope step");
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
        float pe = 0.0f, p2 = 0.0f;
        double f_hi = 80.0, lim_prev = max, lim_hi = max;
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
            /* channel 2: below the highest f of the sequence (f/2 or f -
             * delta, a fading mode keeps an older f), an envelope at most
             * the highest limit of the sequence (above a lowered limit it
             * descends at the fastest ramp, clipped); the sine's slope plus
             * the envelope step bound */
            f_hi = fmax(f_hi, atomic_load(&ctl.frequency_hz));
            lim_hi = fmax(lim_hi, lim);
            double slope2 = 2.0 * M_PI * f_hi / rate * lim_hi +
                            shk_max_step(rate) * (1.0 + 1e-6) + 1e-7;
            size_t m = 1 + gsl_rng_uniform_int(rng, MAXF);
            render(x, m, ch, env);
            for (size_t i = 0; i < m; i++) {
                double a = fabs((double)x[i * (size_t)ch]);
                double a2 = ch == 2 ? fabs((double)x[i * 2 + 1]) : 0.0;
                /* the limiter clamps in float: no rounding tolerance */
                if (a > lim || (double)env[i] > DL_LEVEL_CEILING || a2 > lim) {
                    print_error("sequence %d command %d ('%s'): sample %.9g / %.9g above limit "
                                "%.9g\n",
                                s, k, line, a, a2, lim);
                    fail();
                }
                if (ch == 2) {
                    /* a limit lowered under the strobe clips at once (as on
                     * channel 1): that drop is allowed at the block's start */
                    double d2 = fabs((double)x[i * 2 + 1] - (double)p2);
                    double b2 = slope2 + (i == 0 ? fmax(0.0, lim_prev - lim) : 0.0);
                    if (d2 > b2) {
                        print_error("sequence %d command %d ('%s'): channel-2 step %.3g > %.3g\n",
                                    s, k, line, d2, b2);
                        fail();
                    }
                    p2 = x[i * 2 + 1];
                }
                double de = fabs((double)env[i] - (double)pe);
                if (de > shk_max_step(rate) * (1.0 + 1e-6) + 1e-7) {
                    print_error("sequence %d command %d ('%s'): envelope step %.3g\n", s, k,
                                line, de);
                    fail();
                }
                pe = env[i];
            }
            lim_prev = lim;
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
    case SHK_FAULT_RAMP:
    case SHK_FAULT:
        shk_ctl_start(&ctl, &err);
        for (size_t i = 0; i < ramp_frames / 2; i += 64)
            render(buf, 64, 1, NULL);
        shk_ctl_fault(&ctl);
        render(buf, 64, 1, NULL);
        if (want == SHK_FAULT_RAMP)
            break;
        for (size_t i = 0; i < (size_t)(SHK_RAMP_MIN_S * FS) + 64; i += 64)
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

/* The device callback's policy: an underflow faults and ramps down within
 * the fast ramp; the stream completes only when asked and silent. */
static void test_device_block(void **state)
{
    (void)state;
    setup_run(FS, 80.0, 0.5, 2.0, 0.4);
    float buf[512];
    for (int i = 0; i < 400; i++) /* 4.3 s: running */
        assert_int_equal(shk_device_block(&ctl, &dsp, buf, 512, 1, 0, 0), 0);
    assert_int_equal(atomic_load(&ctl.state), SHK_RUNNING);
    assert_int_equal(shk_device_block(&ctl, &dsp, buf, 512, 1, 1, 0), 0);
    assert_int_equal(atomic_load(&ctl.underflows), 1);
    assert_int_equal(atomic_load(&ctl.state), SHK_FAULT_RAMP); /* still sounding */
    size_t n = (size_t)(SHK_RAMP_MIN_S * FS) / 512 + 1;
    for (size_t i = 0; i < n; i++)
        shk_device_block(&ctl, &dsp, buf, 512, 1, 0, 0);
    assert_int_equal(atomic_load(&ctl.state), SHK_FAULT);
    assert_close_msg(atomic_load(&ctl.level), 0.0, 0.0,
                     "level after an underflow and the fast ramp");
    for (size_t i = 0; i < 512; i++)
        assert_true(buf[i] == 0.0f);
    /* completes only when finishing */
    assert_int_equal(shk_device_block(&ctl, &dsp, buf, 512, 1, 0, 0), 0);
    assert_int_equal(shk_device_block(&ctl, &dsp, buf, 512, 1, 0, 1), 1);
    /* a start-up in idle never completes, even when finishing */
    setup_run(FS, 80.0, 0.5, 2.0, 0.0);
    assert_int_equal(shk_device_block(&ctl, &dsp, buf, 512, 1, 0, 1), 0);
}

/* The callback's atomics must not hide a lock (a libatomic fallback would
 * break the real-time contract). */
static void test_atomics_lock_free(void **state)
{
    (void)state;
    assert_true(atomic_is_lock_free(&ctl.target_level));
    assert_true(atomic_is_lock_free(&ctl.frames));
    assert_true(atomic_is_lock_free(&ctl.run));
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
        assert_close_msg(amp, 0.25, 1e-5, "strobe amplitude");
        assert_close_msg(amp1, 0.3, 1e-5, "drive amplitude with the strobe on");
    }
    setup_run(FS, 80.0, 0.5, 0.1, 0.3);
    assert_int_equal(shk_ctl_set_strobe(&ctl, SHK_STROBE_DETUNE, 90.0, 0.25, &err), DL_EINVAL);
    free(x);
}


/* Largest |x[i] - x[i-1]| over a channel, from the sample *prev before x[0]. */
static double worst_step(const float *x, size_t n, size_t stride, float *prev)
{
    double w = 0.0;
    for (size_t i = 0; i < n; i++) {
        w = fmax(w, fabs((double)x[i * stride] - (double)*prev));
        *prev = x[i * stride];
    }
    return w;
}

/* S1: an emergency stop, a second signal or an underflow ramps down before
 * the machine counts as safe, and the device stream completes only once
 * the signal is silent; the step bound holds through the transitions. */
static void test_fault_ramps_before_safe(void **state)
{
    (void)state;
    /* 0: estop; 1: estop then quit (stop); 2: a signal then a second one
     * (fault); 3: an underflow reported by the device */
    for (int c = 0; c < 4; c++) {
        setup_run(FS, 80.0, 0.5, 2.0, 0.4);
        float buf[256], px = 0.0f;
        double bound = 2.0 * M_PI * 80.0 / FS * 0.4 + shk_max_step(FS) + 1e-6;
        for (int i = 0; i < 200; i++) { /* 1.07 s: mid-ramp, level ~0.21 */
            assert_int_equal(shk_device_block(&ctl, &dsp, buf, 256, 1, 0, 0), 0);
            assert_true(worst_step(buf, 256, 1, &px) <= bound);
        }
        assert_true(atomic_load(&ctl.level) > 0.1);
        int underflow = 0;
        if (c == 0 || c == 1)
            shk_ctl_fault(&ctl);
        else if (c == 2)
            shk_ctl_signal(&ctl);
        else
            underflow = 1;
        int done = 0, blocks = 0;
        while (!done && blocks < 1000) {
            if (c == 1 && blocks == 1)
                shk_ctl_stop(&ctl);
            if (c == 2 && blocks == 3)
                shk_ctl_fault(&ctl);
            done = shk_device_block(&ctl, &dsp, buf, 256, 1, underflow, 1);
            underflow = 0;
            blocks++;
            double lv = atomic_load(&ctl.level);
            shk_state st = (shk_state)atomic_load(&ctl.state);
            if (lv > 0.0 && shk_state_is_safe(st)) {
                print_error("case %d block %d: state %s counted safe at level %g\n", c, blocks,
                            shk_state_name(st), lv);
                fail();
            }
            if (done && (lv != 0.0 || buf[255] != 0.0f)) {
                print_error("case %d: stream completed at level %g, last sample %g\n", c, lv,
                            (double)buf[255]);
                fail();
            }
            double w = worst_step(buf, 256, 1, &px);
            if (w > bound) {
                print_error("case %d block %d: step %.3g > %.3g\n", c, blocks, w, bound);
                fail();
            }
        }
        assert_true(done);
        /* at most the fast ramp (plus the signal's 3 blocks in case 2) */
        assert_true((double)blocks * 256.0 <= (SHK_RAMP_MIN_S + 4.0 * 256.0 / FS) * FS + 256.0);
        assert_true(shk_state_is_safe((shk_state)atomic_load(&ctl.state)));
    }
}

/* S2: channel 2 never jumps: strobe off, a mode change and a level change
 * while running are ramped; a mode change keeps the old frequency until
 * the strobe envelope is at 0. */
static void test_strobe_changes_ramped(void **state)
{
    (void)state;
    dl_err err;
    enum { N = 2400 };
    static float x[2 * N];
    for (int c = 0; c < 3; c++) {
        setup_run(FS, 80.0, 0.5, 0.1, 0.3);
        assert_int_equal(shk_ctl_set_strobe(&ctl, SHK_STROBE_HALF, 0.0, 0.45, &err), DL_OK);
        float p1 = 0.0f, p2 = 0.0f;
        for (int i = 0; i < 20; i++)
            render(x, N, 2, NULL);
        render(x, 517, 2, NULL); /* the change lands mid-period */
        (void)worst_step(x, 517, 2, &p1);
        (void)worst_step(x + 1, 517, 2, &p2);
        if (c == 0)
            shk_ctl_set_strobe(&ctl, SHK_STROBE_OFF, 0.0, 0.45, &err);
        else if (c == 1)
            shk_ctl_set_strobe(&ctl, SHK_STROBE_DETUNE, 0.5, 0.45, &err);
        else
            shk_ctl_set_strobe(&ctl, SHK_STROBE_HALF, 0.0, 0.05, &err);
        /* the sine's slope at the faster of f/2 and f - delta, plus the
         * envelope step bound */
        double bound = 2.0 * M_PI * 80.0 / FS * 0.45 + shk_max_step(FS) + 1e-6;
        for (int i = 0; i < 40; i++) {
            render(x, N, 2, NULL);
            double w = worst_step(x + 1, N, 2, &p2);
            if (w > bound) {
                print_error("case %d block %d: channel-2 step %.3g > %.3g\n", c, i, w, bound);
                fail();
            }
        }
        double amp, ph;
        double f2 = c == 1 ? 79.5 : 40.0, want = c == 0 ? 0.0 : c == 1 ? 0.45 : 0.05;
        assert_int_equal(fit_sine(x + 1, N, 2, f2, FS, 0.0, &amp, &ph), 0);
        assert_close_msg(amp, want, 1e-5, "channel-2 amplitude after the change");
    }
}

/* S2: a mode change fades out at the old frequency: during the fade the
 * channel-2 zero crossings are those of f/2, not of f - delta. */
static void test_strobe_switch_after_fade(void **state)
{
    (void)state;
    dl_err err;
    setup_run(FS, 80.0, 0.5, 1.0, 0.3);
    assert_int_equal(shk_ctl_set_strobe(&ctl, SHK_STROBE_HALF, 0.0, 0.45, &err), DL_OK);
    enum { N = 48000 };
    static float x[2 * N];
    render(x, N, 2, NULL);
    render(x, N, 2, NULL);
    assert_int_equal(shk_ctl_set_strobe(&ctl, SHK_STROBE_DETUNE, 0.5, 0.45, &err), DL_OK);
    /* the fade of 0.45 lasts 0.45 / 0.9 of the 1 s ramp: 0.5 s; the first
     * 0.2 s (8 periods of 40 Hz) must still be f/2 */
    render(x, 9600, 2, NULL);
    double a40, a79, ph;
    assert_int_equal(fit_sine(x + 1, 9600, 2, 40.0, FS, 0.0, &a40, &ph), 0);
    assert_int_equal(fit_sine(x + 1, 9600, 2, 79.5, FS, 0.0, &a79, &ph), 0);
    print_message("fade: %.3g at 40 Hz, %.3g at 79.5 Hz\n", a40, a79);
    assert_true(a40 > 0.2 && a79 < 0.02);
}

/* S3: with a detuned strobe, a drive frequency at or below delta (+ a
 * floor) is refused; rendered anyway (shk_render trusts nothing), channel
 * 2 fades out instead of freezing its phase into DC. */
static void test_strobe_no_dc(void **state)
{
    (void)state;
    dl_err err;
    setup_run(FS, 80.0, 0.5, 0.1, 0.3);
    assert_int_equal(shk_ctl_set_strobe(&ctl, SHK_STROBE_DETUNE, 5.0, 0.45, &err), DL_OK);
    assert_int_equal(shk_ctl_set_frequency(&ctl, 3.0, &err), DL_EINVAL);
    assert_int_equal(shk_ctl_set_frequency(&ctl, 5.5, &err), DL_EINVAL);
    assert_close_msg(atomic_load(&ctl.frequency_hz), 80.0, 0.0, "frequency unchanged by a refusal");
    assert_int_equal(shk_ctl_set_frequency(&ctl, 40.0, &err), DL_OK);
    enum { N = 48000 };
    static float x[2 * N];
    shk_input in = {.rate_hz = FS, .frequency_hz = 80.0, .target_level = 0.3, .max_level = 0.5,
                    .ramp_s = 0.1, .strobe_level = 0.45, .strobe_delta_hz = 5.0,
                    .strobe = SHK_STROBE_DETUNE, .run = 1};
    shk_dsp_init(&dsp);
    shk_render(&dsp, &in, x, N, 2, NULL);
    in.frequency_hz = 3.0; /* f - delta < 0 */
    shk_render(&dsp, &in, x, N, 2, NULL);
    double mean = 0.0, peak = 0.0;
    for (size_t i = N / 2; i < N; i++) {
        mean += (double)x[2 * i + 1] / (N / 2);
        peak = fmax(peak, fabs((double)x[2 * i + 1]));
    }
    print_message("channel 2 after f < delta: mean %.3g, peak %.3g\n", mean, peak);
    assert_close_msg(mean, 0.0, 0.0, "no DC on channel 2");
    assert_close_msg(peak, 0.0, 0.0, "channel 2 silent when f - delta is not a frequency");
}

/* S4: channel 2 obeys the max level too. */
static void test_strobe_max_level(void **state)
{
    (void)state;
    dl_err err;
    setup_run(FS, 80.0, 0.2, 0.1, 0.1);
    assert_int_equal(shk_ctl_set_strobe(&ctl, SHK_STROBE_HALF, 0.0, 0.5, &err), DL_OK);
    enum { N = 48000 };
    static float x[2 * N];
    render(x, N, 2, NULL);
    render(x, N, 2, NULL);
    double peak = 0.0, amp, ph;
    for (size_t i = 0; i < N; i++)
        peak = fmax(peak, fabs((double)x[2 * i + 1]));
    assert_int_equal(fit_sine(x + 1, N, 2, 40.0, FS, 0.0, &amp, &ph), 0);
    assert_true(peak <= 0.2);
    assert_close_msg(amp, 0.2, 1e-5, "strobe amplitude clamped to the max level");
}

/* S7: shk_render trusts no input: a NaN limit is silence, a NaN or huge
 * ramp is the fastest (step-bounded) or longest ramp, never a cast of NaN. */
static void test_render_nan_inputs(void **state)
{
    (void)state;
    enum { N = 4800 };
    static float x[N], env[N];
    shk_input in = {.rate_hz = FS, .frequency_hz = 80.0, .target_level = 0.3,
                    .max_level = NAN, .ramp_s = 0.1, .run = 1};
    shk_dsp_init(&dsp);
    shk_render(&dsp, &in, x, N, 1, env);
    for (size_t i = 0; i < N; i++)
        if (x[i] != 0.0f || env[i] != 0.0f) {
            print_error("NaN max level: sample %zu is %g\n", i, (double)x[i]);
            fail();
        }
    in.max_level = 0.5;
    in.ramp_s = NAN;
    shk_dsp_init(&dsp);
    shk_render(&dsp, &in, x, N, 1, env); /* 0.1 s > the fastest ramp of 0.3 */
    float pe = 0.0f;
    assert_true(worst_step(env, N, 1, &pe) <= shk_max_step(FS) * (1.0 + 1e-6) + 1e-7);
    assert_close_msg(dsp.level, 0.3, 0.0, "NaN ramp: the fastest ramp reached the level");
    in.ramp_s = 1e300;
    shk_dsp_init(&dsp);
    shk_render(&dsp, &in, x, N, 1, env);
    assert_true(dsp.level > 0.0 && dsp.level < 1e-3);
    in.rate_hz = NAN;
    in.ramp_s = 0.1;
    shk_dsp_init(&dsp);
    shk_render(&dsp, &in, x, N, 1, env);
    pe = 0.0f;
    assert_true(worst_step(env, N, 1, &pe) <= shk_max_step(FS) * (1.0 + 1e-6) + 1e-7);
}

/* S8: at level == max the float samples stay at or under the max level
 * itself (0.3 is not a float: (float)0.3 > 0.3). */
static void test_limit_in_float(void **state)
{
    (void)state;
    enum { N = 48000 };
    static float x[N];
    setup_run(FS, 80.0, 0.3, 0.1, 0.3);
    render(x, N, 1, NULL);
    render(x, N, 1, NULL);
    double peak = 0.0;
    for (size_t i = 0; i < N; i++)
        peak = fmax(peak, fabs((double)x[i]));
    print_message("peak %.12g at max level 0.3\n", peak);
    assert_true(peak <= 0.3);
    assert_close_msg(peak, 0.3, 1e-6, "the peak reaches the level");
}

/* S9: lowering the max level under the envelope gets back under it at the
 * fastest ramp, not the (slow) ramp time: the limiter clips for at most
 * SHK_RAMP_MIN_S, and the envelope step bound holds. */
static void test_lower_max_mid_run(void **state)
{
    (void)state;
    dl_err err;
    enum { N = 4800 };
    static float x[N], env[N];
    setup_run(FS, 80.0, 0.5, 5.0, 0.5);
    for (int i = 0; i < 60; i++) /* 6 s: running at 0.5 */
        render(x, N, 1, env);
    assert_int_equal(atomic_load(&ctl.state), SHK_RUNNING);
    float pe = env[N - 1];
    uint64_t hits0 = dsp.limit_hits;
    assert_int_equal(shk_ctl_set_max_level(&ctl, 0.2, &err), DL_OK);
    for (int i = 0; i < 60; i++) {
        render(x, N, 1, env);
        assert_true(worst_step(env, N, 1, &pe) <= shk_max_step(FS) * (1.0 + 1e-6) + 1e-7);
        for (size_t k = 0; k < N; k++)
            assert_true(fabs((double)x[k]) <= 0.2);
    }
    uint64_t hits = dsp.limit_hits - hits0;
    print_message("clipped %llu samples after the max level fell from 0.5 to 0.2\n",
                  (unsigned long long)hits);
    assert_true((double)hits <= SHK_RAMP_MIN_S * FS);
    assert_close_msg(dsp.level, 0.2, 0.0, "level at the new max");
    /* a stop from there ramps at the ramp time again */
    shk_ctl_stop(&ctl);
    render(x, N, 1, env);
    assert_true(dsp.level > 0.18);
}

/* The hold's trim ramp: a change while running takes the trim ramp (0.1 s
 * here), a start and a stop keep the ramp time (2 s), and every step stays
 * under the bound. */
static void test_trim_ramp(void **state)
{
    (void)state;
    dl_err err;
    enum { N = 480 }; /* 10 ms blocks */
    static float x[N], env[N];
    setup_run(FS, 80.0, 0.5, 2.0, 0.3);
    assert_int_equal(shk_ctl_set_trim_ramp(&ctl, 0.01, &err), DL_EINVAL); /* < 50 ms */
    assert_int_equal(shk_ctl_set_trim_ramp(&ctl, 0.1, &err), DL_OK);
    for (int i = 0; i < 100; i++) /* 1 s: still ramping up at the ramp time */
        render(x, N, 1, env);
    assert_close_msg(dsp.level, 0.15, 0.003, "half way up after 1 s of a 2 s ramp");
    for (int i = 0; i < 110; i++)
        render(x, N, 1, env);
    assert_int_equal(atomic_load(&ctl.state), SHK_RUNNING);
    float pe = env[N - 1];
    assert_int_equal(shk_ctl_set_level(&ctl, 0.31, &err), DL_OK);
    for (int i = 0; i < 10; i++) {
        render(x, N, 1, env);
        assert_true(worst_step(env, N, 1, &pe) <= shk_max_step(FS) * (1.0 + 1e-6) + 1e-7);
    }
    assert_close_msg(dsp.level, 0.31, 1e-12, "the trim done in 0.1 s");
    shk_ctl_stop(&ctl);
    for (int i = 0; i < 100; i++)
        render(x, N, 1, env);
    assert_close_msg(dsp.level, 0.155, 0.003, "half way down after 1 s of a 2 s ramp");
    /* 0 = back to the ramp time */
    assert_int_equal(shk_ctl_set_trim_ramp(&ctl, 0.0, &err), DL_OK);
}

/* The f/2 strobe is phase-locked to the drive: switched on at any time, its
 * phase is half the drive's (mod pi), and stays so across a frequency
 * change. */
static void test_strobe_half_locked(void **state)
{
    (void)state;
    dl_err err;
    enum { N = 48000 };
    static float x[2 * N];
    setup_run(FS, 80.0, 0.5, 0.1, 0.3);
    render(x, 17777, 2, NULL); /* the strobe starts 0.37 s into the run */
    assert_int_equal(shk_ctl_set_strobe(&ctl, SHK_STROBE_HALF, 0.0, 0.25, &err), DL_OK);
    for (int k = 0; k < 2; k++) {
        if (k == 1) {
            assert_int_equal(shk_ctl_set_frequency(&ctl, 61.3, &err), DL_OK);
            render(x, 7001, 2, NULL);
        }
        double f = k ? 61.3 : 80.0;
        render(x, N, 2, NULL); /* past the strobe's fade-in */
        render(x, N, 2, NULL);
        double a1, p1, a2, p2;
        assert_int_equal(fit_sine(x, N, 2, f, FS, 0.0, &a1, &p1), 0);
        assert_int_equal(fit_sine(x + 1, N, 2, f / 2.0, FS, 0.0, &a2, &p2), 0);
        /* sin(2 pi f t + p1) and sin(pi f t + p2) locked: 2 p2 = p1 mod 2 pi */
        double lock = remainder(2.0 * p2 - p1, 2.0 * M_PI);
        print_message("f %g Hz: 2 phase2 - phase1 = %.3g rad\n", f, lock);
        assert_close_msg(lock, 0.0, 1e-6, "f/2 strobe phase-locked to the drive");
    }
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
        cmocka_unit_test(test_device_block),
        cmocka_unit_test(test_atomics_lock_free),
        cmocka_unit_test(test_strobe),
        cmocka_unit_test(test_fault_ramps_before_safe),
        cmocka_unit_test(test_strobe_changes_ramped),
        cmocka_unit_test(test_strobe_switch_after_fade),
        cmocka_unit_test(test_strobe_no_dc),
        cmocka_unit_test(test_strobe_max_level),
        cmocka_unit_test(test_render_nan_inputs),
        cmocka_unit_test(test_limit_in_float),
        cmocka_unit_test(test_lower_max_mid_run),
        cmocka_unit_test(test_trim_ramp),
        cmocka_unit_test(test_strobe_half_locked),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
