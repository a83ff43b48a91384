/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Observation against model: the two-sample KS test (analytic values,
 * false-alarm rate over seeds, power), the statistics of one recording
 * (analytic oracles: uniform motion, a random walk of known D), the frame
 * grid, and the verdict: a model trajectory with tracking noise is called
 * consistent at its own gamma, inconsistent at a clearly wrong one, and a
 * recording too short gets "too little data". */
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sort.h>
#include <sndfile.h>
#include <unistd.h>
#include <stdlib.h>
#include <string.h>

#include "dl_compare.h"
#include "dl_params.h"
#include "dl_model.h"
#include "dl_sampler.h"
#include "dl_sim.h"
#include "test_util.h"

static void test_ks_distance_and_pvalue(void **state)
{
    (void)state;
    double a[] = {1, 2, 3, 4}, b[] = {5, 6, 7, 8}, c[] = {1, 2, 3, 4};
    assert_close(dl_compare_ks_distance(a, 4, b, 4), 1.0, 0);
    assert_close(dl_compare_ks_distance(a, 4, c, 4), 0.0, 0);
    double d[] = {1.5, 2.5, 3.5, 4.5};
    assert_close(dl_compare_ks_distance(a, 4, d, 4), 0.25, 1e-15);
    /* Kolmogorov's distribution: Q(1.3581) = 0.05, Q(1.6276) = 0.01 (the
     * tabulated critical values, 4 digits); for large ne the correction
     * (0.12 + 0.11/sqrt(ne)) D is below 1e-4 */
    double ne = 1e8;
    assert_close(dl_compare_ks_pvalue(1.3581 / sqrt(ne), ne), 0.05, 2e-4);
    assert_close(dl_compare_ks_pvalue(1.6276 / sqrt(ne), ne), 0.01, 1e-4);
    assert_close(dl_compare_ks_pvalue(0.0, 100), 1.0, 0);
    assert_true(dl_compare_ks_pvalue(1.0, 100) < 1e-30);
}

/* Two samples from one distribution: p < 0.05 in 5 % of 400 trials
 * (binomial mean 20, sd 4.4: accept 7..35, 3.4 sd); from normals one sd
 * apart with 100 values each: rejected nearly always (power > 0.99). */
static void test_ks_false_alarms_and_power(void **state)
{
    (void)state;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 42);
    double a[100], b[120];
    int alarms = 0, hits = 0;
    for (int t = 0; t < 400; t++) {
        for (int i = 0; i < 100; i++)
            a[i] = gsl_ran_gaussian(r, 1);
        for (int i = 0; i < 120; i++)
            b[i] = gsl_ran_gaussian(r, 1);
        gsl_sort(a, 1, 100);
        gsl_sort(b, 1, 120);
        alarms +=
            dl_compare_ks_pvalue(dl_compare_ks_distance(a, 100, b, 120), 100.0 * 120 / 220) < 0.05;
        for (int i = 0; i < 120; i++)
            b[i] += 1.0;
        hits +=
            dl_compare_ks_pvalue(dl_compare_ks_distance(a, 100, b, 120), 100.0 * 120 / 220) < 0.05;
    }
    print_message("KS: %d false alarms, %d of 400 shifts found\n", alarms, hits);
    assert_in_range(alarms, 7, 35);
    assert_true(hits >= 390);
    gsl_rng_free(r);
}

static dl_params params_at(double gamma)
{
    dl_params p;
    dl_params_default(&p);
    p.gamma_ratio = gamma;
    return p;
}

/* Uniform motion: every velocity is v exactly, every displacement over a
 * lag is the same, so d = 0; the velocities skip unmarked frames. */
static void test_stats_of_uniform_motion(void **state)
{
    (void)state;
    dl_params p = params_at(1.047);
    enum { N = 600 };
    double x[N];
    unsigned char m[N];
    double dt = 1.0 / 30, v = 12.5; /* mm/s */
    for (int i = 0; i < N; i++) {
        x[i] = 3.0 + v * dt * i;
        m[i] = i % 17 != 5;
    }
    dl_compare_recording s;
    dl_err err;
    assert_ok(dl_compare_recording_compute(x, m, N, dt, &p, &s, &err), err);
    assert_int_equal(s.n_v, (size_t)(N - 1) - 2 * 35); /* each hole removes two steps */
    assert_close(s.vel.mean, v / 10, 1e-12);           /* cm/s */
    assert_close(s.vel.sd, 0, 1e-9);
    assert_int_equal(s.K, 20);
    assert_close(s.lag_s[19], 60 * dt, 1e-12); /* a tenth of 600 frames */
    for (size_t k = 0; k < s.K; k++)
        assert_close(s.d[k], 0, 1e-18);
    dl_compare_recording_free(&s);
    /* too short */
    assert_int_equal(dl_compare_recording_compute(x, m, 5, dt, &p, &s, &err), DL_EINVAL);
    assert_contains(err.msg, "too few");
}

/* A random walk with steps N(0, 2 D dt): d(tau) = D at every lag.  At the
 * first lag (100 frames of 20000) there are ~200 independent windows: the
 * sample variance's relative sd is sqrt(2/200) = 10 %; accept 35 %.  D (the
 * upper lags, ~10 independent windows each) within a factor 2. */
static void test_stats_of_a_random_walk(void **state)
{
    (void)state;
    dl_params p = params_at(1.047);
    enum { N = 20000 };
    double *x = malloc(N * sizeof *x);
    unsigned char *m = malloc(N);
    double dt = 1.0 / 30;
    double D_dimless = 0.1;                                /* lambda_F^2/T_F */
    double D_mm2_s = D_dimless * 4.75 * 4.75 / 0.025;      /* mm^2/s */
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 3);
    x[0] = 0;
    for (int i = 1; i < N; i++)
        x[i] = x[i - 1] + gsl_ran_gaussian(r, sqrt(2 * D_mm2_s * dt));
    memset(m, 1, N);
    dl_compare_recording s;
    dl_err err;
    assert_ok(dl_compare_recording_compute(x, m, N, dt, &p, &s, &err), err);
    assert_rel_close(s.d[0], D_dimless, 0.35);
    assert_true(s.D > D_dimless / 2 && s.D < D_dimless * 2);
    /* white increments: the velocity autocorrelation time is ~1 frame */
    assert_true(s.vel_tau < 1.3);
    dl_compare_recording_free(&s);
    gsl_rng_free(r);
    free(x);
    free(m);
}

static void test_frame_grid(void **state)
{
    (void)state;
    double t[] = {0.0, 1.0 / 30, 2.0 / 30, 4.0 / 30, 5.0 / 30}, x[] = {1, 2, 3, 5, 6};
    double *xg, dt;
    unsigned char *mk;
    size_t nf;
    dl_err err;
    assert_ok(dl_compare_frames(t, x, 5, 0, 0, &xg, &mk, &nf, &dt, &err), err);
    assert_int_equal(nf, 6);
    assert_close(dt, 1.0 / 30, 1e-15);
    assert_int_equal(mk[3], 0);
    assert_close(xg[4], 5, 0);
    free(xg);
    free(mk);
    /* half a frame off: not a fixed rate */
    double t2[] = {0.0, 0.1, 0.2, 0.25, 0.4};
    assert_int_equal(dl_compare_frames(t2, x, 5, 0, 0, &xg, &mk, &nf, &dt, &err), DL_EINVAL);
    assert_contains(err.msg, "fixed frame rate");
}

/* ---- the verdict ------------------------------------------------------------ */

/* An "observed" recording: the model at gamma from x0, 30 frames/s after
 * 1 s, with 0.05 mm tracking noise (the library's own simulated recording)
 * and every 19th frame unmarked. */
static void observe_model(double gamma, double x0, double seconds, unsigned long seed,
                          double **x, unsigned char **m, size_t *n)
{
    dl_params p = params_at(gamma);
    dl_model model;
    dl_err err;
    assert_ok(dl_model_init(&model, &p, &err), err);
    *n = (size_t)(seconds * 30);
    *x = calloc(*n, sizeof **x);
    *m = malloc(*n);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, seed);
    assert_ok(dl_compare_record(&model, NULL, x0, 1.0, 1.0 / 30, 0.05, r, *x, *n, &err), err);
    for (size_t i = 0; i < *n; i++)
        (*m)[i] = i % 19 != 7;
    gsl_rng_free(r);
}

static dl_compare_verdict judge_max(const double *x, const unsigned char *m, size_t n, double gamma,
                                    size_t sims, size_t max_sims, unsigned long seed,
                                    dl_compare_result *out)
{
    dl_params p = params_at(gamma);
    dl_model model;
    dl_err err;
    assert_ok(dl_model_init(&model, &p, &err), err);
    dl_compare_config c;
    dl_compare_config_default(&c);
    c.n_sims = sims;
    c.max_sims = max_sims;
    c.boot = 199; /* the intervals' precision is not the point here */
    c.noise_mm = 0.05;
    c.seed = seed;
    dl_compare_result r;
    assert_ok(dl_compare_run(x, m, n, 1.0 / 30, &model, &c, &r, &err), err);
    print_message("gamma %.4g, %zu frames: %s\n", gamma, n, r.verdict_text);
    dl_compare_verdict v = r.verdict;
    if (out)
        *out = r;
    else
        dl_compare_free(&r);
    return v;
}

/* M fixed at `sims` (the sequential rule is exercised where it matters) */
static dl_compare_verdict judge(const double *x, const unsigned char *m, size_t n, double gamma,
                                size_t sims, unsigned long seed, dl_compare_result *out)
{
    return judge_max(x, m, n, gamma, sims, sims, seed, out);
}

/* At its own gamma a recording is called consistent; at 1.02 (transient
 * confinement: far slower) inconsistent.  False alarms: the tests reject at
 * a family-wise 5 %, so at least 2 of 3 independent recordings must pass
 * (probability >= 0.99 under the model). */
static void test_matching_gamma_consistent_wrong_gamma_not(void **state)
{
    (void)state;
    int consistent = 0;
    /* the false-alarm rate is statistics, not code paths: one recording
     * under the sanitizers */
    const int nrec = test_sanitized() ? 1 : 3;
    for (int k = 0; k < nrec; k++) {
        double *x;
        unsigned char *m;
        size_t n;
        observe_model(1.047, 0.21 + 0.3 * k, 30, 100 + (unsigned long)k, &x, &m, &n);
        dl_compare_result r;
        dl_compare_verdict v = judge(x, m, n, 1.047, 60, 7 + (unsigned long)k, &r);
        consistent += v == DL_COMPARE_CONSISTENT;
        if (k == 0) {
            assert_int_equal(r.obs.n_frames, 900);
            assert_true(r.stat[DL_COMPARE_SD].sim_lo < r.stat[DL_COMPARE_SD].sim_median &&
                        r.stat[DL_COMPARE_SD].sim_median < r.stat[DL_COMPARE_SD].sim_hi);
            assert_true(r.n_pool > 20 * 800); /* the KS pool: 25 recordings of ~840 */
            assert_contains(r.verdict_text, "gamma/gamma_F = 1.047");
        }
        dl_compare_free(&r);
        if (k == 0) {
            dl_compare_result w;
            assert_int_equal(judge_max(x, m, n, 1.02, 60, 120, 9, &w), DL_COMPARE_INCONSISTENT);
            /* 60 simulated recordings to start: every one nearer the
             * median, so the rank p is at its floor 1/(M + 1); M is
             * doubled toward the floor that settles the decision (about
             * 3.8/M below Holm's 0.05/4 wants M >= 400) and stops at the
             * maximum given, 120; the parametric p, where shown, is never
             * below the floor */
            const dl_compare_stat *sd = &w.stat[DL_COMPARE_SD];
            print_message("gamma 1.02: z = %g, p = %g, rank p = %g, M = %zu\n", sd->z, sd->p,
                          sd->p_emp, w.M);
            assert_int_equal(sd->beyond, 0);
            assert_int_equal(w.M, 120); /* the floor 1/121 is not yet settled */
            assert_false(w.settled);
            assert_close(sd->p_emp, 1.0 / (double)(sd->M + 1), 1e-15);
            assert_true(isnan(sd->p) || sd->p >= sd->p_emp);
            assert_true(sd->reject);
            assert_contains(w.verdict_text, "NOT consistent");
            assert_contains(w.verdict_text, "faster");
            dl_compare_free(&w);
            /* Above the truth no gamma is "clearly wrong" for a 30 s
             * recording: measured on this one, 1.06 and 1.15 are
             * consistent and 1.09 rejects at p = 0.006 only (the model's
             * velocity spread is not monotonic in gamma there), so no
             * such case is asserted. */
        }
        free(x);
        free(m);
    }
    if (nrec == 3)
        assert_true(consistent >= 2);
    else
        print_message("2 of 3 recordings consistent: checked in the normal pass\n");
}

/* 2 s of a droplet cannot pin anything down at gamma = 1.047. */
static void test_too_little_data(void **state)
{
    (void)state;
    double *x;
    unsigned char *m;
    size_t n;
    observe_model(1.047, 0.4, 2, 5, &x, &m, &n);
    dl_compare_result r;
    assert_int_equal(judge(x, m, n, 1.047, 40, 3, &r), DL_COMPARE_TOO_LITTLE);
    assert_contains(r.verdict_text, "Too little data");
    assert_contains(r.verdict_text, "Record about");
    dl_compare_free(&r);
    free(x);
    free(m);
}

/* Must-fail input. */
static void test_bad_input(void **state)
{
    (void)state;
    dl_params p = params_at(1.047);
    dl_model model;
    dl_err err;
    assert_ok(dl_model_init(&model, &p, &err), err);
    dl_compare_config c;
    dl_compare_config_default(&c);
    double x[8] = {0};
    unsigned char m[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    dl_compare_result r;
    assert_int_equal(dl_compare_run(x, m, 8, 1.0 / 30, &model, &c, &r, &err), DL_EINVAL);
    c.n_sims = 5;
    double y[40] = {0};
    unsigned char my[40];
    memset(my, 1, sizeof my);
    assert_int_equal(dl_compare_run(y, my, 40, 1.0 / 30, &model, &c, &r, &err), DL_EINVAL);
    assert_contains(err.msg, "allowed 20");
}

/* The experiment's gamma from a shaker session log (running rows), a drive
 * WAV's comment, or a droplab file's header; a file with none fails. */
static void test_session_parameters(void **state)
{
    (void)state;
    char path[] = "/tmp/droplab-session-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *fp = fdopen(fd, "w");
    dl_params p = params_at(1.03);
    p.frequency_hz = 75;
    dl_write_header(fp, "shaker session log", &p);
    fprintf(fp, "t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,event\n"
                "0.000000,ramping-up,0,0,0.3,75,\"start\"\n"
                "1.000000,running,1.03,0.3,0.3,75,\"\"\n"
                "2.000000,running,1.035,0.31,0.31,75,\"gamma 1.035\"\n"
                "3.000000,ramping-down,1.035,0.1,0,75,\"stop\"\n");
    fclose(fp);
    dl_params q;
    dl_params_default(&q);
    char note[300];
    dl_err err;
    assert_ok(dl_compare_session(path, &q, note, sizeof note, &err), err);
    assert_close(q.gamma_ratio, 1.035, 1e-12);
    assert_close(q.frequency_hz, 75, 0);
    assert_contains(note, "changed during the session");
    unlink(path);

    char wav[] = "/tmp/droplab-session-XXXXXX.wav";
    fd = mkstemps(wav, 4);
    close(fd);
    SF_INFO info = {.samplerate = 8000, .channels = 1, .format = SF_FORMAT_WAV | SF_FORMAT_PCM_16};
    SNDFILE *sf = sf_open(wav, SFM_WRITE, &info);
    assert_non_null(sf);
    short z[64] = {0};
    assert_int_equal(sf_writef_short(sf, z, 64), 64);
    sf_set_string(sf, SF_STR_COMMENT,
                  "frequency_hz=80 gamma_ratio=1.021 level=0.3 threshold_g=4.3");
    sf_close(sf);
    dl_params_default(&q);
    assert_ok(dl_compare_session(wav, &q, note, sizeof note, &err), err);
    assert_close(q.gamma_ratio, 1.021, 1e-12);
    assert_close(q.threshold_g, 4.3, 1e-12);
    assert_true(note[0] == '\0');
    /* a recording without the comment */
    sf = sf_open(wav, SFM_WRITE, &info);
    assert_int_equal(sf_writef_short(sf, z, 64), 64);
    sf_close(sf);
    assert_int_equal(dl_compare_session(wav, &q, note, sizeof note, &err), DL_EINVAL);
    assert_contains(err.msg, "gamma_ratio=");
    unlink(wav);

    char txt[] = "/tmp/droplab-session-XXXXXX";
    fd = mkstemp(txt);
    assert_int_equal(write(fd, "t,x\n0,1\n", 8), 8);
    close(fd);
    assert_int_equal(dl_compare_session(txt, &q, note, sizeof note, &err), DL_EINVAL);
    assert_contains(err.msg, "no '# section.key = value'");
    unlink(txt);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ks_distance_and_pvalue),
        cmocka_unit_test(test_ks_false_alarms_and_power),
        cmocka_unit_test(test_stats_of_uniform_motion),
        cmocka_unit_test(test_stats_of_a_random_walk),
        cmocka_unit_test(test_frame_grid),
        cmocka_unit_test(test_matching_gamma_consistent_wrong_gamma_not),
        cmocka_unit_test(test_too_little_data),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_session_parameters),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
