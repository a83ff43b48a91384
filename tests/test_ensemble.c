/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The ensemble runner: bitwise the same results for 1 and 2 threads and
 * for any block size, sample counts that add up, the bootstrap D equal to
 * the one-pass D, paper sampling close to exact sampling, and bad input. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "dl_ensemble.h"

enum { NG = 2, NS = 12 };
static const double T_MAX = 16.0;

static void models(dl_model *m)
{
    const double g[NG] = {1.047, 1.02};
    for (int i = 0; i < NG; i++) {
        dl_params p;
        dl_params_default(&p);
        p.gamma_ratio = g[i];
        dl_err err;
        assert_int_equal(dl_model_init(&m[i], &p, &err), DL_OK);
    }
}

static void config(dl_ens_config *c, const dl_model *m)
{
    dl_ens_config_default(c, &m->params);
    c->T_max = T_MAX;
    c->velocities = 1;
    c->disp_dT = 1.0;
    c->tail = 5;
    c->keep_paths = 1;
    c->residence = 1;
}

static void run(const dl_ens_config *c, const dl_model *m, dl_ens_result *r)
{
    double x0[NS];
    dl_starts_diffusion(x0, NS);
    dl_err err;
    dl_status st = dl_ens_run(c, m, NG, x0, NS, r, &err);
    if (st != DL_OK)
        fail_msg("%s", err.msg);
}

static void assert_same(const dl_ens_result *a, const dl_ens_result *b)
{
    for (int g = 0; g < NG; g++) {
        assert_int_equal(a[g].impacts, b[g].impacts);
        assert_int_equal(a[g].snaps, b[g].snaps);
        assert_memory_equal(&a[g].vel, &b[g].vel, sizeof a[g].vel);
        assert_memory_equal(a[g].vel_start, b[g].vel_start, NS * sizeof *a[g].vel_start);
        assert_memory_equal(a[g].hist->bin, b[g].hist->bin, a[g].hist->n * sizeof(double));
        size_t K = a[g].diff.K;
        assert_memory_equal(a[g].diff.paper, b[g].diff.paper, K * sizeof *a[g].diff.paper);
        assert_memory_equal(a[g].diff.code_sum2, b[g].diff.code_sum2, K * sizeof(double));
        assert_memory_equal(a[g].paths, b[g].paths, NS * K * sizeof(double));
        assert_memory_equal(a[g].res, b[g].res, NS * sizeof *a[g].res);
        assert_memory_equal(a[g].regime_count, b[g].regime_count, sizeof a[g].regime_count);
    }
}

static void free_all(dl_ens_result *r)
{
    for (int g = 0; g < NG; g++)
        dl_ens_result_free(&r[g]);
}

/* Threads and block sizes change the schedule, never the numbers. */
static void test_threads_bitwise(void **state)
{
    (void)state;
    dl_model m[NG];
    models(m);
    dl_ens_config c;
    config(&c, &m[0]);
    dl_ens_result r1[NG], r2[NG], r3[NG];
    c.threads = 1;
    c.chunk = 256;
    run(&c, m, r1);
    c.threads = 2;
    c.chunk = 5; /* blocks straddle the two gammas */
    run(&c, m, r2);
    c.threads = 2;
    c.chunk = 1;
    run(&c, m, r3);
    assert_same(r1, r2);
    assert_same(r1, r3);
    free_all(r1);
    free_all(r2);
    free_all(r3);
}

/* A checkpointed run gives the plain run's bits; so does one resumed from a
 * log cut in the middle of a frame, with another thread count and block. */
static void test_checkpoint_bitwise(void **state)
{
    (void)state;
    dl_model m[NG];
    models(m);
    dl_ens_config c;
    config(&c, &m[0]);
    dl_ens_result r1[NG], r2[NG], r3[NG];
    c.threads = 1;
    run(&c, m, r1);
    char dir[] = "/tmp/dl_test_ckpt_XXXXXX";
    assert_non_null(mkdtemp(dir));
    size_t resumed = 99;
    c.checkpoint = dir;
    c.command = "test";
    c.ckpt_resumed = &resumed;
    c.threads = 2;
    run(&c, m, r2);
    assert_int_equal(resumed, 0);
    char log[128];
    snprintf(log, sizeof log, "%s/jobs.log", dir);
    FILE *fp = fopen(log, "rb");
    assert_non_null(fp);
    fseek(fp, 0, SEEK_END);
    long size = ftell(fp);
    fclose(fp);
    assert_int_equal(truncate(log, size / 2 + 3), 0);
    c.threads = 3;
    c.chunk = 7;
    run(&c, m, r3);
    assert_true(resumed > 0 && resumed < (size_t)(NG * NS));
    assert_same(r1, r2);
    assert_same(r1, r3);
    /* another configuration is refused, naming the field */
    c.T_max = 2.0 * T_MAX;
    double x0[NS];
    dl_starts_diffusion(x0, NS);
    dl_ens_result r4[NG];
    dl_err err;
    assert_int_equal(dl_ens_run(&c, m, NG, x0, NS, r4, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "(T_max)"));
    free_all(r4);
    free_all(r1);
    free_all(r2);
    free_all(r3);
    char cmd[160];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
}

/* Counts add up: with exact sampling and zeros kept every start gives
 * floor(T / dT) velocities; dropping drops exact zeros only.  A
 * trajectory's displacement path ends where d(T)'s last column says. */
static void test_counts_and_consistency(void **state)
{
    (void)state;
    dl_model m[NG];
    models(m);
    dl_ens_config c;
    config(&c, &m[0]);
    c.paper_sampling = 0;
    c.drop_zeros = 0;
    dl_ens_result r[NG];
    run(&c, m, r);
    long per_start = (long)floor(T_MAX / c.vel_dT + 1e-9);
    for (int g = 0; g < NG; g++) {
        assert_int_equal((long)r[g].vel.n, NS * per_start);
        assert_int_equal(r[g].vel_zeros, 0);
        assert_int_equal((long)(gsl_histogram_sum(r[g].hist) + (double)r[g].hist_outside),
                         NS * per_start);
        long classes = r[g].regime_count[0] + r[g].regime_count[1] + r[g].regime_count[2];
        assert_int_equal(classes, NS);
        /* D from the stored tail equals the one-pass D (same formula, the
         * same values; 1e-12 relative for the different summation order) */
        size_t idx[NS];
        for (size_t i = 0; i < NS; i++)
            idx[i] = i;
        size_t K = r[g].diff.K;
        assert_int_equal(K, 16);
        double D1 = dl_diffusion_D(&r[g].diff, DL_DCONV_PAPER, r[g].tail);
        double D2 = dl_D_from_tail(r[g].tail_disp, r[g].tail, idx, NS, r[g].diff.T + K - r[g].tail,
                                   r[g].tail, DL_DCONV_PAPER);
        assert_true(fabs(D1 - D2) <= 1e-12 * fabs(D1));
        double Dc1 = dl_diffusion_D(&r[g].diff, DL_DCONV_CODE, r[g].tail);
        double Dc2 = dl_D_from_tail(r[g].tail_disp_code, r[g].tail, idx, NS,
                                    r[g].diff.T + K - r[g].tail, r[g].tail, DL_DCONV_CODE);
        assert_true(fabs(Dc1 - Dc2) <= 1e-12 * fabs(Dc1));
        for (size_t i = 0; i < NS; i++)
            assert_true(r[g].paths[i * K + K - 1] == r[g].tail_disp[i * r[g].tail + r[g].tail - 1]);
    }
    /* paper sampling: every sample kept or counted as a dropped zero */
    dl_ens_result rp[NG];
    c.paper_sampling = 1;
    run(&c, m, rp);
    for (int g = 0; g < NG; g++) {
        assert_int_equal((long)rp[g].vel.n + rp[g].vel_zeros, NS * per_start);
        /* The samplings differ by at most a search step of flight per
         * sample, |vx| dt ~ 0.2 x 0.001 lambda_F, i.e. ~0.003 cm/s on a
         * velocity of ~4 cm/s; the dropped zeros add nothing to the sum of
         * squares, so sum(v^2) must agree to well within 1% (0.1% expected). */
        double qa = r[g].vel.M2 + r[g].vel.n * r[g].vel.mean * r[g].vel.mean;
        double qb = rp[g].vel.M2 + rp[g].vel.n * rp[g].vel.mean * rp[g].vel.mean;
        if (!(fabs(qa - qb) <= 0.01 * qa))
            fail_msg("gamma %g: sum of squared velocities exact %.6g vs paper sampling %.6g "
                     "(cm/s)^2; %ld zeros dropped", r[g].gamma_ratio, qa, qb, rp[g].vel_zeros);
    }
    free_all(r);
    free_all(rp);
}

/* Bootstrap intervals over starts contain their estimate and are seeded. */
static void test_bootstrap_over_starts(void **state)
{
    (void)state;
    dl_model m[NG];
    models(m);
    dl_ens_config c;
    config(&c, &m[0]);
    dl_ens_result r[NG];
    run(&c, m, r);
    dl_interval a, b;
    dl_err err;
    assert_int_equal(dl_ens_boot_D(&r[0], DL_DCONV_PAPER, 300, 0.9, 4, &a, &err), DL_OK);
    assert_int_equal(dl_ens_boot_D(&r[0], DL_DCONV_PAPER, 300, 0.9, 4, &b, &err), DL_OK);
    assert_true(a.lo == b.lo && a.hi == b.hi);
    /* and the seed is used: another one resamples other starts (with 300
     * resamples of the starts, equal bounds would mean the seed is ignored) */
    dl_interval c5;
    assert_int_equal(dl_ens_boot_D(&r[0], DL_DCONV_PAPER, 300, 0.9, 5, &c5, &err), DL_OK);
    assert_true(c5.lo != a.lo || c5.hi != a.hi);
    assert_true(c5.estimate == a.estimate); /* the estimate is the data's, not resampled */
    assert_true(a.lo <= a.estimate && a.estimate <= a.hi && a.lo < a.hi);
    assert_int_equal(dl_ens_boot_velocity_sd(&r[0], 300, 0.9, 4, &a, &err), DL_OK);
    assert_true(a.lo <= a.estimate && a.estimate <= a.hi && a.lo > 0.0);
    free_all(r);
}

/* Paper sampling against a brute-force oracle: walk the author's search
 * grid (t = k dt since each launch) forward through every flight and give
 * each 1/30 s boundary the position at the first grid point at or after it
 * (the next launch when the flight ends first).  A different algorithm
 * for the same definition; velocities must agree to rounding (1e-12
 * relative: positions are computed with differently grouped products).
 * T = 80 so that boundaries also fall inside shadowing steps, where the
 * position is frozen and the next launch must be taken. */
static void test_paper_sampling_oracle(void **state)
{
    (void)state;
    dl_model m;
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    assert_int_equal(dl_model_init(&m, &p, &err), DL_OK);
    const double x0 = 0.37, T_end = 80.0;
    dl_ens_config c;
    dl_ens_config_default(&c, &p);
    c.T_max = T_end;
    c.velocities = 1;
    c.disp_dT = 0.0;
    dl_ens_result r;
    assert_int_equal(dl_ens_run(&c, &m, 1, &x0, 1, &r, &err), DL_OK);

    /* the launches: the start, every event to the first one after T_end */
    size_t cap = 100000, n = 0;
    dl_launch *L = malloc(cap * sizeof *L);
    dl_sim s;
    dl_sim_start(&s, &m, &dl_solver_paper, x0, dl_time_make(0.0));
    L[n++] = s.cur;
    dl_event ev;
    do {
        assert_int_equal(dl_sim_next(&s, &ev, &err), DL_OK);
        assert_true(n < cap);
        L[n++] = ev.state;
    } while (dl_time_to_double(ev.state.T) <= T_end);

    size_t J = (size_t)floor(T_end / c.vel_dT + 1e-9) + 1, j = 0;
    double *xs = malloc(J * sizeof *xs);
    for (size_t i = 0; i + 1 < n && j < J; i++) {
        for (long k = 0; j < J; k++) {
            dl_time g = dl_time_add(L[i].T, (double)k * m.params.dt_TF);
            if (dl_time_cmp(g, L[i + 1].T) >= 0)
                break; /* the next flight's k = 0 takes the remaining boundaries */
            while (j < J && dl_time_diff(dl_time_make((double)j * c.vel_dT), g) <= 1e-9 * m.params.dt_TF)
                xs[j++] = L[i].x + L[i].vx * ((double)k * m.params.dt_TF);
        }
    }
    assert_int_equal(j, J);
    const double cm_s = p.wavelength_mm / 10.0 / (c.vel_dT * 2.0 / p.frequency_hz);
    dl_moments o;
    dl_moments_init(&o);
    long zeros = 0;
    for (size_t q = 1; q < J; q++) {
        double v = (xs[q] - xs[q - 1]) * cm_s;
        if (v == 0.0)
            zeros++;
        else
            dl_moments_add(&o, v);
    }
    assert_int_equal((long)o.n, (long)r.vel.n);
    assert_int_equal(zeros, r.vel_zeros);
    if (!(fabs(o.mean - r.vel.mean) <= 1e-12 * (fabs(o.mean) + 1.0) &&
          fabs(o.M2 - r.vel.M2) <= 1e-12 * o.M2))
        fail_msg("oracle mean %.17g M2 %.17g, ensemble mean %.17g M2 %.17g", o.mean, o.M2,
                 r.vel.mean, r.vel.M2);
    free(xs);
    free(L);
    dl_ens_result_free(&r);
}

static void test_bad_input(void **state)
{
    (void)state;
    dl_model m[NG];
    models(m);
    dl_ens_config c;
    config(&c, &m[0]);
    dl_ens_result r[NG];
    double x0[2] = {0.1, 0.2};
    dl_err err;
    assert_int_equal(dl_ens_run(&c, m, NG, x0, 0, r, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "starts"));
    free_all(r);
    assert_int_equal(dl_ens_run(&c, m, 0, x0, 2, r, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "gamma"));
    c.T_max = 0.0;
    assert_int_equal(dl_ens_run(&c, m, NG, x0, 2, r, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "T_max"));
    free_all(r);
    config(&c, &m[0]);
    c.disp_dT = 2.0 * T_MAX;
    assert_int_equal(dl_ens_run(&c, m, NG, x0, 2, r, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "diffusion sample interval"));
    free_all(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_threads_bitwise),
        cmocka_unit_test(test_checkpoint_bitwise),
        cmocka_unit_test(test_counts_and_consistency),
        cmocka_unit_test(test_bootstrap_over_starts),
        cmocka_unit_test(test_paper_sampling_oracle),
        cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
