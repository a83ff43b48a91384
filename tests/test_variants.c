/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The flight and contact variants of the spec: Stokes drag in flight (closed
 * form, against GSL's odeiv2) and the radius offset along the surface
 * normal; both exact when off. */
#include <string.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include "dl_plan.h"
#include "dl_sampler.h"
#include "dl_sim.h"
#include "solver_util.h"
#include "test_util.h"

/* ---- drag ---------------------------------------------------------------- */

typedef struct ode_par {
    double nu, G;
} ode_par;

static int drag_rhs(double t, const double y[], double f[], void *params)
{
    (void)t;
    const ode_par *q = params;
    f[0] = y[2];
    f[1] = y[3];
    f[2] = -q->nu * y[2];
    f[3] = -q->nu * y[3] - q->G;
    return GSL_SUCCESS;
}

/* Integrates dv/dt = -nu v - G e_y from L to each time of ts[] and compares
 * with the closed form; returns the largest scaled difference seen against
 * the flight `cmp` (the closed form, or the parabola for the must-fail). */
static double ode_max_diff(const dl_model *cmp, double nu, const dl_launch *L, const double *ts,
                           size_t n)
{
    ode_par q = {nu, cmp->G};
    gsl_odeiv2_system sys = {drag_rhs, NULL, 4, &q};
    /* rk8pd with absolute and relative step tolerances of 1e-13: its
     * global error over a flight of ~1 T_F (a few hundred steps) stays
     * below ~1e-11 of the values (|y| ~ 10 Y, |vy| ~ 50 Y/T_F). */
    gsl_odeiv2_driver *d = gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, 1e-4,
                                                         1e-13, 1e-13);
    double y[4] = {L->x, L->y, L->vx, L->vy}, t = 0.0, worst = 0.0;
    for (size_t i = 0; i < n; i++) {
        int s = gsl_odeiv2_driver_apply(d, &t, ts[i], y);
        assert_int_equal(s, GSL_SUCCESS);
        dl_launch a;
        dl_flight(cmp, L, ts[i], &a);
        double got[4] = {a.x, a.y, a.vx, a.vy};
        for (int k = 0; k < 4; k++) {
            double e = fabs(got[k] - y[k]) / fmax(1.0, fabs(y[k]));
            if (e > worst)
                worst = e;
        }
        /* dl_eta and dl_xi are the same flight */
        assert_true(dl_eta(cmp, L, ts[i]) == a.y);
        assert_true(dl_xi(cmp, L, ts[i]) == a.x);
    }
    gsl_odeiv2_driver_free(d);
    return worst;
}

static void test_drag_flight_matches_ode(void **state)
{
    (void)state;
    dl_model m = model_at(1.047);
    const dl_launch L = {dl_time_make(0.3), 0.2, 8.0, 0.3, 45.0};
    double ts[60];
    for (int i = 0; i < 60; i++)
        ts[i] = 0.0005 + 0.02 * i; /* 1.2 T_F: the longest flights at 1.047 */
    /* the default rate (series branch of phi2: nu t < 1/2), and two larger
     * ones to exercise the expm1 branch (nu t up to 1.2 and 12) */
    const double rates[] = {dl_drag_rate(&m.params), 1.0, 10.0};
    for (size_t r = 0; r < 3; r++) {
        m.drag = rates[r];
        double e = ode_max_diff(&m, rates[r], &L, ts, 60);
        /* 1e-10: the integrator's ~1e-11 above and a factor 10 of margin;
         * the drag itself moves the flight by ~nu t vy ~ 1 at the default,
         * ten orders above it */
        if (!(e <= 1e-10)) {
            print_error("nu* = %g: closed form off the ODE by %.3g (scaled)\n", rates[r], e);
            fail();
        }
    }
    /* must fail: the parabola is not the drag flight */
    dl_model para = m;
    para.drag = 0.0;
    assert_true(ode_max_diff(&para, dl_drag_rate(&m.params), &L, ts, 60) > 1e-3);
}

/* nu* from its formula: 9 mu_a / (2 rho R^2) times T_F = 2/f. */
static void test_drag_rate_formula(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    double nu = 9.0 * 1.84e-8 / (2.0 * 9.5e-7 * 0.28 * 0.28); /* 1/s */
    assert_rel_close(dl_drag_rate(&p), nu * 2.0 / 80.0, 1e-15);
    assert_close(dl_drag_rate(&p), 0.02779, 1e-5); /* the value the README quotes */
    p.air_viscosity_kg_mm_s = 0.0;
    assert_true(dl_drag_rate(&p) == 0.0);
}

/* phi1, phi2 without cancellation: series and expm1 branches agree at the
 * switch, and both limits are right. */
static void test_drag_phi(void **state)
{
    (void)state;
    double p1, p2, q1, q2;
    dl_drag_phi(0.0, &p1, &p2);
    assert_true(p1 == 1.0 && p2 == 0.5);
    /* small s: the Taylor polynomials (the next terms are ~1e-20), to two
     * ulps of the value (a cancelling e^-s - 1 + s would be off by ~1e-10) */
    const double s = 1e-6;
    dl_drag_phi(s, &p1, &p2);
    assert_close(p1, 1.0 - s / 2.0 + s * s / 6.0, 2.3e-16);
    assert_close(p2, 0.5 - s / 6.0 + s * s / 24.0, 1.2e-16);
    /* the branch switch at s = 1/2: continuous to a few ulps (the expm1
     * form cancels a factor ~5 there, 1e-15 covers it) */
    dl_drag_phi(0.5 * (1.0 - 1e-15), &p1, &p2);
    dl_drag_phi(0.5, &q1, &q2);
    assert_close(p2, q2, 1e-15);
    assert_close(p1, q1, 1e-15);
    /* a value off the series: (e^-2 - 1 + 2)/4 */
    dl_drag_phi(2.0, &p1, &p2);
    assert_rel_close(p2, (exp(-2.0) + 1.0) / 4.0, 1e-15);
    assert_rel_close(p1, (1.0 - exp(-2.0)) / 2.0, 1e-15);
}

/* nu -> 0: the drag flight tends to the parabola, linearly in nu. */
static void test_drag_limit_is_the_parabola(void **state)
{
    (void)state;
    dl_model m = model_at(1.047), para = m;
    const dl_launch L = {dl_time_make(0.0), 0.1, 9.0, -0.2, 40.0};
    m.drag = 1e-9;
    for (int i = 1; i <= 100; i++) {
        double t = 0.01 * i;
        dl_launch a, b;
        dl_flight(&m, &L, t, &a);
        dl_flight(&para, &L, t, &b);
        /* the first-order change is nu t (|v| t + G t^2): at most
         * 1e-9 (40 + 158) ~ 2e-7 over t <= 1; 5e-7 bounds it */
        assert_close(a.x, b.x, 5e-7);
        assert_close(a.y, b.y, 5e-7);
        assert_close(a.vx, b.vx, 5e-7);
        assert_close(a.vy, b.vy, 5e-7);
        assert_true(a.y != b.y); /* it is not the parabola itself */
    }
}

static int same_event(const dl_event *a, const dl_event *b)
{
    return a->kind == b->kind && a->state.T.whole == b->state.T.whole &&
           a->state.T.frac == b->state.T.frac && a->state.x == b->state.x &&
           a->state.y == b->state.y && a->state.vx == b->state.vx && a->state.vy == b->state.vy;
}

/* Off is exact: a scene with both switches off compiles to m->drag = 0 and
 * m->normal_offset = 0, and its events are bit for bit those of a model that
 * never heard of them. */
static void test_off_is_bit_identical(void **state)
{
    (void)state;
    dl_scene sc;
    dl_scene_default(&sc);
    sc.outputs = DL_OUT_DIFFUSION;
    dl_plan plan;
    dl_err err;
    assert_ok(dl_plan_compile(&sc, &plan, &err), err);
    dl_model plain = model_at(sc.params.gamma_ratio), m = plain;
    dl_plan_apply(&plan, &m);
    assert_true(m.drag == 0.0 && m.normal_offset == 0);
    dl_sim a, b;
    dl_sim_start(&a, &plain, &dl_solver_paper, 0.37, dl_time_make(0.0));
    dl_sim_start(&b, &m, &dl_solver_paper, 0.37, dl_time_make(0.0));
    for (int i = 0; i < 3000; i++) {
        dl_event ea, eb;
        assert_ok(dl_sim_next(&a, &ea, &err), err);
        assert_ok(dl_sim_next(&b, &eb, &err), err);
        assert_true(same_event(&ea, &eb));
    }
    /* must fail: drag on changes the events */
    m.drag = dl_drag_rate(&m.params);
    dl_sim_start(&a, &plain, &dl_solver_paper, 0.37, dl_time_make(0.0));
    dl_sim_start(&b, &m, &dl_solver_paper, 0.37, dl_time_make(0.0));
    int differ = 0;
    for (int i = 0; i < 10; i++) {
        dl_event ea, eb;
        assert_ok(dl_sim_next(&a, &ea, &err), err);
        assert_ok(dl_sim_next(&b, &eb, &err), err);
        differ |= !same_event(&ea, &eb);
    }
    assert_true(differ);
}

/* A tiny drag rate gives the paper's first impacts to within its effect. */
static void test_tiny_drag_events_near_paper(void **state)
{
    (void)state;
    dl_model para = model_at(1.047), m = para;
    m.drag = 1e-12;
    dl_sim a, b;
    dl_err err;
    dl_sim_start(&a, &para, &dl_solver_paper, 0.21, dl_time_make(0.0));
    dl_sim_start(&b, &m, &dl_solver_paper, 0.21, dl_time_make(0.0));
    for (int i = 0; i < 4; i++) {
        dl_event ea, eb;
        assert_ok(dl_sim_next(&a, &ea, &err), err);
        assert_ok(dl_sim_next(&b, &eb, &err), err);
        assert_int_equal(ea.kind, eb.kind);
        /* the flight moves by ~1e-10; the bisection's stopping point moves
         * with it (it ends on the same branch), amplified by at most ~1e2
         * per impact over 4 impacts: 1e-6 is a wide bound */
        assert_close(dl_time_to_double(eb.state.T), dl_time_to_double(ea.state.T), 1e-6);
        assert_close(eb.state.x, ea.state.x, 1e-6);
        assert_close(eb.state.vx, ea.state.vx, 1e-6);
        assert_close(eb.state.vy, ea.state.vy, 1e-6);
    }
}

/* Invariants of a run with the variants on: no accepted impact more than the
 * bisection tolerance below the surface; each launch on the surface (plus
 * the offset); vx decays in flight by e^(-nu t). */
static void run_invariants(dl_model *m, double x0, long want)
{
    const int events = 200000; /* most events are shadowing snaps */
    dl_sim s;
    dl_err err;
    dl_sim_start(&s, m, &dl_solver_paper, x0, dl_time_make(0.0));
    long impacts = 0;
    for (int i = 0; i < events && impacts < want; i++) {
        dl_launch prev = s.cur;
        dl_event ev;
        assert_ok(dl_sim_next(&s, &ev, &err), err);
        if (ev.kind == DL_EV_SNAP)
            continue;
        impacts++;
        double g = dl_gap(m, &prev, ev.t_flight);
        if (!(g >= -m->tol)) {
            print_error("impact %d at T = %.17g: gap %.3g below -%g\n", i,
                        dl_time_to_double(ev.state.T), g, m->tol);
            fail();
        }
        dl_surf sf;
        dl_surface(m, ev.state.T.frac, ev.state.x, &sf);
        assert_true(ev.state.y == sf.psi + dl_radius_offset(m, sf.psi_x));
        if (m->drag != 0.0 && ev.kind == DL_EV_IMPACT) {
            dl_launch in;
            dl_flight(m, &prev, ev.t_flight, &in);
            /* the flight's own product vx e^(-nu t): equal to a few ulps
             * (the rounding of nu t); 1e-14 is ~45 ulps */
            assert_rel_close(in.vx, prev.vx * exp(-m->drag * ev.t_flight), 1e-14);
        }
    }
    assert_int_equal(impacts, want);
}

static void test_drag_no_impact_below_surface(void **state)
{
    (void)state;
    dl_model m = model_at(1.047);
    m.drag = dl_drag_rate(&m.params);
    run_invariants(&m, 0.13, 1000);
    m.normal_offset = 1;
    run_invariants(&m, 0.61, 1000);
}

/* The stepper's gap (rotations for the time phases, x evaluated each step
 * under drag, the normal offset from its psi_x) within its trust bound of
 * the exact gap at every step of a flight. */
static void test_stepper_with_variants(void **state)
{
    (void)state;
    dl_model m = model_at(1.047);
    const dl_launch L = {dl_time_make(0.17), 0.3, 20.0, 0.4, 30.0};
    for (int v = 0; v < 3; v++) {
        m.drag = v != 1 ? dl_drag_rate(&m.params) : 0.0;
        m.normal_offset = v >= 1;
        dl_stepper st;
        dl_stepper_init(&st, &m, &L, m.params.dt_TF, 1);
        for (long k = 1; k <= 4000; k++, dl_stepper_advance(&st)) {
            double exact = dl_gap(&m, &L, (double)k * m.params.dt_TF);
            double e = fabs(dl_stepper_gap(&st) - exact);
            if (!(e <= m.stepper_trust)) {
                print_error("variant %d step %ld: stepper off by %.3g > trust %.3g\n", v, k, e,
                            m.stepper_trust);
                fail();
            }
        }
    }
}

/* Positions between events follow the drag flight when the sampler has the
 * model, the parabola (bit for bit dl_launch_position) without it. */
static void on_x(void *user, long k, dl_time T, double x)
{
    (void)T;
    double *xs = user;
    if (k < 8)
        xs[k] = x;
}

static void test_sampler_positions(void **state)
{
    (void)state;
    dl_model m = model_at(1.047);
    m.drag = dl_drag_rate(&m.params);
    const dl_launch L = {dl_time_make(0.0), 0.1, 9.0, 0.5, 40.0};
    dl_launch end = L;
    end.T = dl_time_make(1.0);
    double xs[8];
    dl_sampler s;
    dl_sampler_init(&s, dl_time_make(0.0), 0.125, &L);
    s.m = &m;
    dl_sampler_event(&s, &end, on_x, xs);
    for (int k = 0; k < 8; k++)
        assert_true(xs[k] == dl_xi(&m, &L, 0.125 * k));
    assert_true(xs[7] < L.x + L.vx * 0.875 - 1e-4); /* drag slowed it */
    dl_sampler_init(&s, dl_time_make(0.0), 0.125, &L);
    dl_sampler_event(&s, &end, on_x, xs);
    for (int k = 0; k < 8; k++)
        assert_true(xs[k] == dl_launch_position(&L, dl_time_make(0.125 * k)));
}

/* ---- normal offset ------------------------------------------------------- */

/* On a flat bath (A* = 0) the normal offset is the vertical one, exactly:
 * the same events bit for bit. */
static void test_normal_offset_flat_bath(void **state)
{
    (void)state;
    dl_model v = model_at(0.9), n = v;
    assert_true(v.A == 0.0);
    n.normal_offset = 1;
    assert_true(dl_radius_offset(&n, 0.0) == n.R);
    dl_sim a, b;
    dl_err err;
    dl_sim_start(&a, &v, &dl_solver_paper, 0.3, dl_time_make(0.0));
    dl_sim_start(&b, &n, &dl_solver_paper, 0.3, dl_time_make(0.0));
    for (int i = 0; i < 500; i++) {
        dl_event ea, eb;
        assert_ok(dl_sim_next(&a, &ea, &err), err);
        assert_ok(dl_sim_next(&b, &eb, &err), err);
        assert_true(same_event(&ea, &eb));
    }
}

/* Where the slope is non-zero the normal offset is R* / cos(phi_s) > R*, and
 * the gap is lower by the difference; at a node of the slope it is R*. */
static void test_normal_offset_slope(void **state)
{
    (void)state;
    dl_model m = model_at(1.047);
    m.normal_offset = 1;
    dl_model vert = m;
    vert.normal_offset = 0;
    const dl_launch L = {dl_time_make(0.0), 0.125, 30.0, 0.0, 0.0};
    dl_surf sf;
    double gn = dl_gap_surface(&m, &L, 0.0, &sf), gv = dl_gap(&vert, &L, 0.0);
    assert_true(sf.psi_x != 0.0);
    const double phi_s = atan(sf.psi_x * m.Y_over_lambda);
    const double off = dl_radius_offset(&m, sf.psi_x);
    assert_true(off > m.R);
    assert_rel_close(off, m.R / cos(phi_s), 1e-14);
    /* the gaps differ by exactly the extra offset (to rounding of ~30 Y) */
    assert_close(gv - gn, off - m.R, 1e-13);
    /* x = 0: an antinode, zero slope: the vertical offset */
    const dl_launch L0 = {dl_time_make(0.0), 0.0, 30.0, 0.0, 0.0};
    dl_gap_surface(&m, &L0, 0.0, &sf);
    assert_true(sf.psi_x == 0.0);
    assert_true(dl_gap(&m, &L0, 0.0) == dl_gap(&vert, &L0, 0.0));
}

/* The offset's rate along a path is the derivative of the offset there: a
 * central difference with h = 1e-5 T_F is exact to O(h^2) of the third
 * derivative, ~1e-8 of the rate's scale (R* k0 kdot ~ 20 Y/T_F), plus
 * rounding of ~1e-16 R* / h ~ 1e-10; 1e-7 bounds both.  0 without the
 * switch. */
static void test_offset_rate(void **state)
{
    (void)state;
    dl_model m = model_at(1.047);
    assert_true(dl_offset_rate(&m, 0.3, 0.2, 0.5) == 0.0);
    m.normal_offset = 1;
    const double h = 1e-5;
    double worst = 0.0;
    for (int i = 0; i < 50; i++) {
        double tau = 0.037 * i, x = 0.1 + 0.029 * i, vx = -0.6 + 0.025 * i;
        dl_surf a, b;
        dl_surface(&m, tau + h, x + vx * h, &a);
        dl_surface(&m, tau - h, x - vx * h, &b);
        double fd = (dl_radius_offset(&m, a.psi_x) - dl_radius_offset(&m, b.psi_x)) / (2.0 * h);
        double r = dl_offset_rate(&m, tau, x, vx);
        assert_close(r, fd, 1e-7 * fmax(1.0, fabs(fd)));
        worst = fmax(worst, fabs(r));
    }
    assert_true(worst > 1.0); /* not negligible: the laws must include it */
}

/* ---- refusals ------------------------------------------------------------ */

static void test_certified_refuses_variants(void **state)
{
    (void)state;
    dl_model m = model_at(1.047);
    dl_err err;
    dl_sim s;
    dl_event ev;
    m.drag = dl_drag_rate(&m.params);
    dl_sim_start(&s, &m, &dl_solver_certified, 0.2, dl_time_make(0.0));
    assert_int_equal(dl_sim_next(&s, &ev, &err), DL_EINVAL);
    assert_contains(err.msg, "drag");
    assert_contains(err.msg, "needs the paper solver");
    m.drag = 0.0;
    m.normal_offset = 1;
    dl_sim_start(&s, &m, &dl_solver_certified, 0.2, dl_time_make(0.0));
    assert_int_equal(dl_sim_next(&s, &ev, &err), DL_EINVAL);
    assert_contains(err.msg, "normal radius offset");
    /* the scene says so, naming the line */
    dl_scene sc;
    assert_int_equal(dl_scene_load_string("[physics]\ndrag = on\n[numerics]\npreset = exact\n"
                                          "[outputs]\nstatistics = diffusion\n[ensemble]\n"
                                          "starts = 2\nx0_step = 0.5\n",
                                          "d.ini", &sc, &err),
                     DL_EINVAL);
    assert_contains(err.msg, "d.ini:2:");
    assert_contains(err.msg, "paper solver");
    assert_int_equal(dl_scene_load_string("[numerics]\nsolver = certified\n[physics]\n"
                                          "radius_offset = normal\n[outputs]\n"
                                          "statistics = diffusion\n[ensemble]\nstarts = 2\nx0_step = 0.5\n",
                                          "n.ini", &sc, &err),
                     DL_EINVAL);
    assert_contains(err.msg, "n.ini:4:");
    /* the paper solver takes both */
    assert_ok(dl_scene_load_string("[physics]\ndrag = on\nradius_offset = normal\n[outputs]\n"
                                   "statistics = diffusion\n[ensemble]\nstarts = 2\nx0_step = 0.5\n",
                                   "ok.ini", &sc, &err),
              err);
    dl_plan plan;
    assert_ok(dl_plan_compile(&sc, &plan, &err), err);
    assert_true(plan.drag && plan.normal_offset);
    assert_close(plan.drag_rate, dl_drag_rate(&sc.params), 0.0);
}

int main(void)
{
    gsl_set_error_handler_off();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_drag_flight_matches_ode),
        cmocka_unit_test(test_drag_rate_formula),
        cmocka_unit_test(test_drag_phi),
        cmocka_unit_test(test_drag_limit_is_the_parabola),
        cmocka_unit_test(test_off_is_bit_identical),
        cmocka_unit_test(test_tiny_drag_events_near_paper),
        cmocka_unit_test(test_drag_no_impact_below_surface),
        cmocka_unit_test(test_stepper_with_variants),
        cmocka_unit_test(test_sampler_positions),
        cmocka_unit_test(test_normal_offset_flat_bath),
        cmocka_unit_test(test_normal_offset_slope),
        cmocka_unit_test(test_offset_rate),
        cmocka_unit_test(test_certified_refuses_variants),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
