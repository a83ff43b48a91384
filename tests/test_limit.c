/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The converged paper model (dl_limit.c): its lift-off rules against
 * brute-force scans, the invariants of its events, paper mode converging to
 * it trajectory by trajectory (first order in dt) and in its statistics,
 * and the solver never switching the physics. */
#include "solver_util.h"

#include <gsl/gsl_rng.h>
#include <math.h>

#include "dl_converge.h"
#include "dl_limit.h"

/* The default model at gamma/gamma_F = ratio on the paper's physics. */
static dl_model paper_model(double ratio, double dt)
{
    dl_model m = model_at(ratio);
    m.params.dt_TF = dt;
    return m;
}

/* G + Psi_TT(T, x) in long double, from the product form of model.md. */
static long double vertical_f(const dl_model *m, long double T, double x)
{
    const long double w = 2.0L * (long double)M_PI;
    return (long double)m->G -
           w * w * (long double)m->A * cosl(w * T) * cosl(w * (long double)x) -
           4.0L * w * w * (long double)m->gamma * cosl(w * (2.0L * T - (long double)m->phi));
}

/* ---- lift-off rules ---- */

/* With s = v_x Psi_x = K cos 2 pi T not identically zero the droplet leaves
 * at the first instant s > 0: T0 itself, or the quarter turn where cos takes
 * K's sign.  Checked against a scan of s at 1e-4 T_F steps. */
static void test_liftoff_quarter_turns(void **state)
{
    (void)state;
    const dl_model m = paper_model(1.047, 1e-3);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 7);
    for (int i = 0; i < 2000; i++) {
        const double x = 4.0 * gsl_rng_uniform(r) - 2.0, vx = gsl_rng_uniform(r) - 0.5;
        const dl_time T0 = dl_time_make(50.0 * gsl_rng_uniform(r));
        dl_time TL;
        assert_int_equal(dl_limit_liftoff(&m, T0, x, vx, &TL), 1);
        const double K = -DL_TWO_PI * m.A * vx * sin(DL_TWO_PI * x);
        const double d = dl_time_diff(TL, T0);
        assert_true(d >= 0.0 && d <= 0.5); /* at most half a period */
        if (d > 0.0) /* a crossing: at a quarter turn exactly */
            assert_true(TL.frac == 0.25 || TL.frac == 0.75);
        /* s <= 0 before it (scan), > 0 just after */
        for (double t = 0.0; t < d - 1e-4; t += 1e-4)
            assert_true(K * cos(DL_TWO_PI * (T0.frac + t)) <= 1e-12);
        assert_true(K * cos(DL_TWO_PI * (TL.frac + 1e-7)) > 0.0);
    }
    gsl_rng_free(r);
}

/* With v_x = 0 the droplet leaves at the first instant G + Psi_TT < 0 (the
 * surface decelerating faster than gravity): against a scan at 1e-5 T_F in
 * long double, for a wave, a flat bath, and a bath too weak ever to throw it
 * (gamma* < 1: no lift-off at all). */
static void test_liftoff_vertical(void **state)
{
    (void)state;
    const double ratios[] = {1.0, 1.047, 1.3, 0.9};
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 11);
    for (size_t g = 0; g < sizeof ratios / sizeof ratios[0]; g++) {
        const dl_model m = paper_model(ratios[g], 1e-3);
        for (int i = 0; i < 60; i++) {
            const double x = gsl_rng_uniform(r);
            const dl_time T0 = dl_time_make(10.0 * gsl_rng_uniform(r));
            dl_time TL;
            assert_int_equal(dl_limit_liftoff(&m, T0, x, 0.0, &TL), 1);
            const double d = dl_time_diff(TL, T0);
            /* the scan's first negative step: the root lies within one step
             * of it (1e-5), and the rule may not be later than the scan */
            double scan = -1.0;
            for (double t = 0.0; t < 1.0; t += 1e-5)
                if (vertical_f(&m, (long double)T0.frac + t, x) < 0.0L) {
                    scan = t;
                    break;
                }
            assert_true(scan >= 0.0);
            assert_true(fabs(d - scan) <= 1.1e-5);
        }
    }
    /* gamma* = 0.2 * 4.29 < 1: the bath never decelerates faster than G */
    const dl_model weak = paper_model(0.2, 1e-3);
    dl_time TL;
    assert_int_equal(dl_limit_liftoff(&weak, dl_time_make(0.3), 0.1, 0.0, &TL), 0);
    gsl_rng_free(r);
}

/* ---- events of the converged model ---- */

/* Rides keep x frozen (state.vx = 0, the kept v_x beside it), lift off at
 * the ride's x on the surface with v_y = Psi_T + v_x Psi_x, at a quarter
 * turn unless at once (K != 0); impacts of zero duration follow a lift-off
 * or an impact only (the rebound's own path into the surface: an impact at
 * once, the limit of the paper's bisection closing onto dt/2); time never
 * goes back. */
static void test_event_invariants(void **state)
{
    (void)state;
    const double ratios[] = {1.01, 1.047, 1.2};
    long rides = 0, grazes = 0;
    for (size_t g = 0; g < sizeof ratios / sizeof ratios[0]; g++) {
        const dl_model m = paper_model(ratios[g], 1e-3);
        for (int k = 0; k < 8; k++) {
            dl_sim s;
            dl_sim_start(&s, &m, &dl_solver_certified, 0.07 + 0.11 * k, dl_time_make(0.0));
            dl_event ev, prev = {0};
            for (int e = 0; e < 3000; e++) {
                const dl_launch before = s.cur;
                next_ok(&s, &ev);
                const dl_launch *L = &ev.state;
                assert_true(isfinite(L->x) && isfinite(L->y) && isfinite(L->vx) &&
                            isfinite(L->vy) && isfinite(L->T.frac));
                assert_true(dl_time_diff(L->T, before.T) >= 0.0);
                assert_true(ev.kind != DL_EV_SNAP); /* no steps in the limit */
                if (ev.kind == DL_EV_STICK) {
                    assert_true(L->vx == 0.0 && isfinite(ev.vx_kept));
                    rides++;
                } else if (ev.kind == DL_EV_LIFTOFF) {
                    assert_int_equal(prev.kind, DL_EV_STICK);
                    assert_true(L->x == prev.state.x && L->vx == prev.vx_kept);
                    dl_surf sf;
                    dl_surface(&m, L->T.frac, L->x, &sf);
                    assert_close_msg(L->y, sf.psi + m.R, 1e-12, "lift-off on the surface");
                    assert_close_msg(L->vy, sf.psi_T + sf.psi_x * L->vx, 1e-9,
                                     "lift-off with the surface's rate");
                    const double K = L->vx * sin(DL_TWO_PI * L->x);
                    if (ev.t_flight > 0.0 && K != 0.0)
                        assert_true(L->T.frac == 0.25 || L->T.frac == 0.75);
                } else if (ev.kind == DL_EV_IMPACT && ev.t_flight == 0.0) {
                    if (!(prev.kind == DL_EV_LIFTOFF || prev.kind == DL_EV_IMPACT ||
                          prev.kind == DL_EV_FIRST_IMPACT))
                        fail_msg("zero-length impact after kind %d at T = %.17g (g %zu k %d e %d)", prev.kind, T_of(&ev), g, k, e);
                    grazes++;
                }
                prev = ev;
            }
        }
    }
    /* the run did exercise both (thousands of each at these gammas) */
    assert_true(rides > 1000 && grazes > 1000);
}

/* ---- paper mode converges to it ---- */

/* The n-th impact (FIRST counts as 0) of a trajectory. */
static void nth_impacts(const dl_model *m, const dl_solver *solver, double x0, int n,
                        double (*out)[2])
{
    dl_sim s;
    dl_sim_start(&s, m, solver, x0, dl_time_make(0.0));
    dl_event ev;
    for (int k = 0; k < n; k++) {
        next_impact(&s, &ev);
        out[k][0] = T_of(&ev);
        out[k][1] = ev.state.x;
    }
}

/* Single trajectories agree with the limit over their first impacts, with
 * an error of first order in dt: impacts 2..5 of three starts (before chaos
 * and the first cascades make the counts drift), at dt = 1e-4 and 1e-5.
 * Measured: error ratios 9.4-10.3 per decade (order 0.97-1.01); the band
 * [0.7, 1.3] on the order and 3e-3 on the error at 1e-5 (measured <= 1e-3)
 * leave room for the bisection's own 1e-4 Y floor (~1e-6 in T). */
static void test_trajectories_first_order(void **state)
{
    (void)state;
    const double x0s[] = {0.37, 0.61, 0.05};
    for (size_t i = 0; i < sizeof x0s / sizeof x0s[0]; i++) {
        double lim[6][2], a[6][2], b[6][2];
        const dl_model m0 = paper_model(1.047, 1e-3);
        nth_impacts(&m0, &dl_solver_certified, x0s[i], 6, lim);
        const dl_model m4 = paper_model(1.047, 1e-4), m5 = paper_model(1.047, 1e-5);
        nth_impacts(&m4, &dl_solver_paper, x0s[i], 6, a);
        nth_impacts(&m5, &dl_solver_paper, x0s[i], 6, b);
        double e4 = 0.0, e5 = 0.0;
        for (int k = 2; k < 6; k++) {
            e4 += fabs(a[k][0] - lim[k][0]) + fabs(a[k][1] - lim[k][1]);
            e5 += fabs(b[k][0] - lim[k][0]) + fabs(b[k][1] - lim[k][1]);
        }
        const double order = log10(e4 / e5);
        if (!(order > 0.7 && order < 1.3 && e5 < 3e-3))
            fail_msg("x0 = %g: error %.3g at dt = 1e-4, %.3g at 1e-5: order %.2f", x0s[i], e4,
                     e5, order);
    }
}

/* The statistics of paper mode approach the converged model's: a small
 * ensemble (40 starts, T = 40), paired over the starts.  At dt = 1e-5 the
 * velocity sd agrees with the limit (its 99 % interval of the relative
 * error contains 0); at the paper's dt = 1e-3 it does not (+20-35 %: the
 * test can tell a wrong model from a right one).  The tolerance-only rows
 * (certified at 1e-6 against 1e-10) must agree too.  (D needs more starts
 * than a unit test can afford: the converge bench shows it.) */
static void test_statistics_converge(void **state)
{
    (void)state;
    const dl_model m = paper_model(1.047, 1e-3);
    const dl_conv_setting set[] = {{&dl_solver_paper, 1e-3},
                                   {&dl_solver_paper, 1e-5},
                                   {&dl_solver_certified, 1e-6},
                                   {&dl_solver_certified, 1e-10}};
    dl_conv_config c;
    dl_conv_config_default(&c);
    c.vel_starts = 40;
    c.diff_starts = 40;
    c.T_max = 40.0;
    c.boot = 400;
    c.level = 0.99;
    /* under the sanitizers the same code paths on 8 starts, T = 10: the
     * intervals below need the 40 starts, so only the construction is checked */
    const int small = test_sanitized();
    if (small) {
        c.vel_starts = c.diff_starts = 8;
        c.T_max = 10.0;
        c.boot = 100;
    }
    dl_conv_row rows[4];
    dl_err err;
    assert_ok(dl_converge_run(&m, set, 4, 3, &c, rows, &err), err);
    if (small) {
        assert_true(rows[3].err[DL_STAT_VEL_SD].estimate == 0.0);
        for (int r = 0; r < 3; r++)
            assert_true(isfinite(rows[r].err[DL_STAT_VEL_SD].estimate));
        print_message("the intervals at 40 starts: checked in the normal pass\n");
    } else {
        const dl_interval *e3 = &rows[0].err[DL_STAT_VEL_SD], *e5 = &rows[1].err[DL_STAT_VEL_SD];
        const dl_interval *et = &rows[2].err[DL_STAT_VEL_SD];
        if (!(e3->lo > 0.05))
            fail_msg("dt = 1e-3 should be far above the limit: %+.3f [%+.3f, %+.3f]", e3->estimate,
                     e3->lo, e3->hi);
        if (!(e5->lo <= 0.0 && e5->hi >= 0.0))
            fail_msg("dt = 1e-5 should agree with the limit: %+.3f [%+.3f, %+.3f]", e5->estimate,
                     e5->lo, e5->hi);
        if (!(et->lo <= 0.0 && et->hi >= 0.0))
            fail_msg("tol 1e-6 should agree with tol 1e-10: %+.3f [%+.3f, %+.3f]", et->estimate,
                     et->lo, et->hi);
        /* the reference row's errors are zero by construction */
        assert_true(rows[3].err[DL_STAT_VEL_SD].estimate == 0.0);
        /* 40 starts cannot resolve 1 % for paper mode: never "within 1 %" at 1e-3 */
        assert_int_equal(rows[0].within_1pc, 0);
    }
}

/* ---- the solver never switches the physics ---- */

static void test_physics_is_honoured_or_refused(void **state)
{
    (void)state;
    dl_model m = paper_model(1.047, 1e-3);
    dl_sim s;
    dl_event ev;
    dl_err err;
    /* moving while shadowing: the stepped solver only */
    m.shadowing = DL_SHADOW_MOVING;
    dl_sim_start(&s, &m, &dl_solver_certified, 0.3, dl_time_make(0.0));
    assert_int_equal(dl_sim_next(&s, &ev, &err), DL_EINVAL);
    assert_contains(err.msg, "shadowing = moving");
    /* sticking: the exact solver only */
    m.shadowing = DL_SHADOW_STICK;
    dl_sim_start(&s, &m, &dl_solver_paper, 0.3, dl_time_make(0.0));
    assert_int_equal(dl_sim_next(&s, &ev, &err), DL_EINVAL);
    assert_contains(err.msg, "shadowing = stick");
    /* the converged model is the paper law's */
    m.shadowing = DL_SHADOW_PAPER;
    m.law = &dl_law_classic;
    dl_sim_start(&s, &m, &dl_solver_certified, 0.3, dl_time_make(0.0));
    assert_int_equal(dl_sim_next(&s, &ev, &err), DL_EINVAL);
    assert_contains(err.msg, "shadowing = stick");
    /* the same solver, two physics, two different event sequences: the
     * converged model's rides end at quarter turns (s = v_x Psi_x changing
     * sign), sticking's where G + d2Psi/dT2 along the moving path turns
     * negative (a quarter turn only by coincidence) */
    m.law = &dl_law_paper;
    long quarter[2] = {0, 0}, lifts[2] = {0, 0};
    for (int ph = 0; ph < 2; ph++) {
        m.shadowing = ph ? DL_SHADOW_STICK : DL_SHADOW_PAPER;
        dl_sim_start(&s, &m, &dl_solver_certified, 0.37, dl_time_make(0.0));
        for (int e = 0; e < 600; e++) {
            next_ok(&s, &ev);
            if (ev.kind == DL_EV_LIFTOFF && ev.t_flight > 0.0) {
                lifts[ph]++;
                quarter[ph] += ev.state.T.frac == 0.25 || ev.state.T.frac == 0.75;
            }
        }
    }
    assert_true(lifts[0] > 20 && lifts[1] > 20);
    assert_true(quarter[0] > lifts[0] / 2);
    assert_true(quarter[1] == 0);
}

/* Sampling follows the same cut: the grid is the stepped solver's
 * numerics, dropping exact zeros the paper's statistic (so the converged
 * model drops them too, sticking keeps them); and the convergence study
 * refuses any other physics than the paper's. */
static void test_sampling_and_study_follow_the_physics(void **state)
{
    (void)state;
    dl_model m = paper_model(1.047, 1e-3);
    dl_ens_config c;
    dl_ens_config_default(&c, &m.params);
    dl_ens_config_sampling(&c, &dl_solver_paper, &m);
    assert_true(c.paper_sampling == 1 && c.drop_zeros == 1);
    dl_ens_config_sampling(&c, &dl_solver_certified, &m);
    assert_true(c.paper_sampling == 0 && c.drop_zeros == 1);
    m.shadowing = DL_SHADOW_STICK;
    dl_ens_config_sampling(&c, &dl_solver_certified, &m);
    assert_true(c.paper_sampling == 0 && c.drop_zeros == 0);
    assert_false(dl_model_paper_physics(&m));
    const dl_conv_setting set[] = {{&dl_solver_paper, 1e-3}, {&dl_solver_certified, 1e-10}};
    dl_conv_config cc;
    dl_conv_config_default(&cc);
    cc.vel_starts = cc.diff_starts = 4;
    cc.T_max = 2.0;
    dl_conv_row rows[2];
    dl_err err;
    assert_int_equal(dl_converge_run(&m, set, 2, 1, &cc, rows, &err), DL_EINVAL);
    assert_contains(err.msg, "shadowing = stick");
    m.shadowing = DL_SHADOW_PAPER;
    m.law = &dl_law_classic;
    assert_int_equal(dl_converge_run(&m, set, 2, 1, &cc, rows, &err), DL_EINVAL);
    assert_contains(err.msg, "classic");
    m.law = &dl_law_paper;
    assert_true(dl_model_paper_physics(&m));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_liftoff_quarter_turns),
        cmocka_unit_test(test_liftoff_vertical),
        cmocka_unit_test(test_event_invariants),
        cmocka_unit_test(test_trajectories_first_order),
        cmocka_unit_test(test_statistics_converge),
        cmocka_unit_test(test_physics_is_honoured_or_refused),
        cmocka_unit_test(test_sampling_and_study_follow_the_physics),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
