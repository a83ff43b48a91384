/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The paper-mode model: restitution fits, impact law special cases,
 * shadowing, flight invariants and long-time phase keeping. */
#include <stdlib.h>
#include <string.h>

#include "dl_sim.h"
#include "dl_turns.h"
#include "solver_util.h"
#include "test_util.h"

/* The fits evaluated independently at log10 We = L; both clamps reached. */
static void test_restitution_fits(void **state)
{
    (void)state;
    /* L = 0: the constant terms, inside both clamps. */
    assert_close(dl_restitution_normal(1.0), 0.219769978437467, 1e-15);
    assert_close(dl_restitution_tangential(1.0), 0.620909597750850, 1e-15);
    /* L = -0.5: a point inside both ranges, Horner vs the power form. */
    double L = -0.5, We = pow(10.0, L);
    double cn = -0.077877342024652 * L + 0.219769978437467;
    double ct = -0.004433030858978 * pow(L, 4) - 0.045354932949122 * pow(L, 3) -
                0.190613483794666 * L * L - 0.394841202070383 * L + 0.620909597750850;
    assert_true(cn > 0.2 && cn < 0.35 && ct > 0.26 && ct < 0.8);
    assert_close(dl_restitution_normal(We), cn, 1e-14);
    assert_close(dl_restitution_tangential(We), ct, 1e-14);
    /* Large We: C_N and C_T fall to their lower clamps 0.2 and 0.26. */
    assert_true(dl_restitution_normal(10.0) == 0.2);
    assert_true(dl_restitution_tangential(10.0) == 0.26);
    assert_true(dl_restitution_normal(1e6) == 0.2);
    /* Small We: upper clamps 0.35 and 0.8. */
    assert_true(dl_restitution_normal(0.01) == 0.35);
    assert_true(dl_restitution_tangential(0.01) == 0.8);
    assert_true(dl_restitution_normal(1e-12) == 0.35);
    /* Undefined Weber numbers give NaN, never a clamped plausible value. */
    assert_true(isnan(dl_restitution_normal(0.0)));
    assert_true(isnan(dl_restitution_tangential(-1.0)));
    assert_true(isnan(dl_restitution_normal(NAN)));
    assert_true(isnan(dl_restitution_tangential(INFINITY)));
}

/* x0 = 0.1 at gamma/gamma_F = 1.02 starts 1.4 Y inside the bath: the first
 * step's bisection closes onto t = 0 (the author's behaviour). */
static void test_start_below_the_surface(void **state)
{
    (void)state;
    dl_model m = model_at(1.02);
    dl_launch L0 = dl_initial_launch(&m, 0.1, dl_time_make(0.0));
    assert_true(dl_gap(&m, &L0, 0.0) < -1.0);
    dl_sim s;
    dl_sim_start(&s, &m, &dl_solver_paper, 0.1, dl_time_make(0.0));
    dl_event ev;
    dl_err err;
    assert_ok(dl_sim_next(&s, &ev, &err), err);
    assert_int_equal(ev.kind, DL_EV_FIRST_IMPACT);
    assert_true(dl_time_to_double(ev.state.T) < 1e-300);
    assert_int_equal(s.unconverged, 1);
    assert_false(ev.shadow_start); /* the first impact never shadows */
    assert_true(ev.state.vy > 0.0);
}

/* Over an antinode (x0 = 0) or a node (x0 = 0.25... of cos, but sin(2 pi x) = 0
 * only at x = 0, 0.5) the surface is flat: u_t = 0 exactly, alpha_out = pi/2,
 * and the droplet leaves vertically, v_x = 0 exactly. */
static void test_first_impact_on_a_flat_spot(void **state)
{
    (void)state;
    const double x0s[] = {0.0, 0.5};
    for (int i = 0; i < 2; i++) {
        dl_model m = model_at(1.047);
        dl_launch L = dl_initial_launch(&m, x0s[i], dl_time_make(0.0));
        dl_impact imp;
        dl_err err;
        assert_ok(dl_impact_paper(&m, &L, 0.2, 1, &imp, &err), err);
        assert_true(imp.u_t == 0.0);
        assert_true(imp.u_n > 0.0);
        assert_true(imp.out.vx == 0.0);
        assert_true(imp.out.x == x0s[i]);
        /* vertical restitution of the relative speed: v_y = C_N u_n */
        assert_rel_close(imp.out.vy * m.vy_unit, imp.C_N * imp.u_n, 1e-14);
    }
}

/* Away from a flat spot the first impact uses only the vertical relative
 * speed |v_y - G t - Psi_T| (no convective term). */
static void test_first_impact_speed(void **state)
{
    (void)state;
    dl_model m = model_at(1.047);
    dl_launch L = dl_initial_launch(&m, 0.37, dl_time_make(0.0));
    dl_impact imp;
    dl_err err;
    double t = 0.25;
    assert_ok(dl_impact_paper(&m, &L, t, 1, &imp, &err), err);
    dl_surf s;
    dl_surface(&m, t, 0.37, &s);
    double u_in = fabs(-m.G * t - s.psi_T) * m.vy_unit;
    assert_rel_close(hypot(imp.u_n, imp.u_t), u_in, 1e-14);
    assert_rel_close(imp.We, m.weber_per_u2 * imp.u_n * imp.u_n, 1e-14);
    assert_true(imp.out.y == s.psi + m.R);
}

/* Non-finite values never propagate: they are reported. */
static void test_non_finite_is_reported(void **state)
{
    (void)state;
    dl_model m = model_at(1.047);
    dl_launch L = dl_initial_launch(&m, 0.3, dl_time_make(0.0));
    L.vy = NAN;
    dl_impact imp;
    dl_err err;
    assert_int_equal(dl_impact_paper(&m, &L, 0.1, 0, &imp, &err), DL_ENUMERIC);
    assert_contains(err.msg, "We");
    /* a droplet moving with the surface exactly: u_n = 0, We = 0 */
    L = dl_initial_launch(&m, 0.0, dl_time_make(0.0));
    dl_surf s;
    dl_surface(&m, 0.0, 0.0, &s);
    L.vy = s.psi_T;
    assert_int_equal(dl_impact_paper(&m, &L, 0.0, 1, &imp, &err), DL_ENUMERIC);
    assert_contains(err.msg, "Weber");
    /* an ordinary impact at the apex of a vertical flight: atan2(0, 0) */
    L = dl_initial_launch(&m, 0.3, dl_time_make(0.0));
    L.vy = m.G * 0.1;
    assert_int_equal(dl_impact_paper(&m, &L, 0.1, 0, &imp, &err), DL_ENUMERIC);
    assert_contains(err.msg, "atan2(0, 0)");
}

/* Shadowing: an impact with v_y < Psi-dot starts it; each following step on
 * or below the surface snaps onto it at exactly one dt later, with x frozen
 * and v_y the surface's rate; the first step above ends it, and the next
 * impact is an ordinary one more than one step after the last snap. */
static void test_shadowing_entry_and_exit(void **state)
{
    (void)state;
    dl_model m = model_at(1.047);
    dl_sim s;
    dl_sim_start(&s, &m, &dl_solver_paper, 0.25, dl_time_make(0.0));
    dl_err err;
    dl_event ev, prev;
    int episodes = 0;
    memset(&prev, 0, sizeof prev);
    for (int i = 0; i < 20000 && episodes < 20; i++) {
        assert_ok(dl_sim_next(&s, &ev, &err), err);
        if (ev.kind == DL_EV_SNAP) {
            assert_true(prev.kind == DL_EV_SNAP || prev.shadow_start);
            assert_close(dl_time_diff(ev.state.T, prev.state.T), m.params.dt_TF, 1e-12);
            assert_true(ev.state.x == prev.state.x); /* the author's frozen x */
            assert_true(ev.state.vx == prev.state.vx);
            dl_surf sf;
            dl_surface(&m, prev.state.T.frac + m.params.dt_TF, prev.state.x + prev.state.vx * m.params.dt_TF, &sf);
            assert_close(ev.state.y, sf.psi + m.R, 1e-12);
            assert_close(ev.state.vy, sf.psi_T + sf.psi_x * prev.state.vx, 1e-12);
        } else if (prev.kind == DL_EV_SNAP && i > 0) {
            episodes++;
            assert_int_equal(ev.kind, DL_EV_IMPACT);
            assert_true(dl_time_diff(ev.state.T, prev.state.T) > m.params.dt_TF);
        }
        if (ev.kind == DL_EV_IMPACT) {
            /* shadowing starts exactly when v_y < Psi-dot at the impact */
            dl_surf sf;
            dl_surface(&m, prev.state.T.frac + ev.t_flight, ev.state.x, &sf);
            double psidot = sf.psi_T + sf.psi_x * prev.state.vx;
            assert_int_equal(ev.shadow_start, ev.state.vy < psidot);
            if (prev.kind == DL_EV_SNAP) /* it ended: one step after the snap is above */
                assert_true(dl_gap(&m, &prev.state, m.params.dt_TF) > 0.0);
        }
        prev = ev;
    }
    assert_true(episodes >= 20);
}

/* Invariants over many events: v_x is constant in flight (the impact
 * point lies on the launch's straight line); no impact is accepted more
 * than the tolerance below the surface; the surface position is right. */
static void test_flight_invariants(void **state)
{
    (void)state;
    const double gammas[] = {1.005, 1.02, 1.047};
    for (int g = 0; g < 3; g++) {
        dl_model m = model_at(gammas[g]);
        for (int k = 0; k < 10; k++) {
            dl_sim s;
            dl_sim_start(&s, &m, &dl_solver_paper, 0.03 + 0.097 * k, dl_time_make(0.0));
            dl_launch L = s.cur;
            dl_err err;
            dl_event ev;
            long checked = 0;
            while (dl_time_to_double(L.T) < 60.0) {
                long unconverged = s.unconverged;
                assert_ok(dl_sim_next(&s, &ev, &err), err);
                double t = ev.t_flight;
                assert_close(dl_time_diff(ev.state.T, L.T), t, 1e-12);
                if (ev.kind != DL_EV_SNAP && s.unconverged == unconverged) {
                    /* the two-sided test: never more than tol below */
                    double gap = dl_gap(&m, &L, t);
                    assert_true(fabs(gap) < m.tol);
                    /* and every earlier step of the flight was above:
                     * the first step on or below the surface was taken */
                    for (long j = 1; (double)j * m.params.dt_TF < t - 1e-12; j++)
                        assert_true(dl_gap(&m, &L, (double)j * m.params.dt_TF) > 0.0);
                    checked++;
                }
                L = ev.state;
            }
            assert_true(checked > 20);
        }
    }
}

/* The stepper's recurrences stay within the model's declared trust bound,
 * at the defaults and at the far corner of the allowed parameter ranges. */
static void test_stepper_error_within_its_bound(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    for (int corner = 0; corner < 2; corner++) {
        if (corner) { /* A* = 4e5: f = 1000 Hz, a = 100 mm, gamma = 2 x 100 g */
            p.frequency_hz = 1000.0;
            p.wave_coupling_mm = 100.0;
            p.gamma_ratio = 2.0;
            p.threshold_g = 100.0;
        }
        dl_model m;
        assert_ok(dl_model_init(&m, &p, &err), err);
        dl_launch L = {dl_time_make(12345.678), 3.21, 10.0, -0.37, 60.0};
        dl_stepper st;
        dl_stepper_init(&st, &m, &L, m.params.dt_TF, 1);
        double worst = 0.0;
        for (long k = 1; k <= 4000; k++, dl_stepper_advance(&st))
            worst = fmax(worst, fabs(dl_stepper_gap(&st) - dl_gap(&m, &L, (double)k * m.params.dt_TF)));
        if (!(worst < m.stepper_trust)) {
            print_error("corner %d: stepper error %g exceeds its trust bound %g\n", corner, worst,
                        m.stepper_trust);
            fail();
        }
    }
}

/* The reference: the author's loop with an exact gap at every step. */
static dl_verdict exact_paper_contact(const dl_model *m, const dl_launch *L, double *t_hit)
{
    long k_max = (long)floor(m->max_flight / m->params.dt_TF + 1e-9);
    for (long k = 1; k <= k_max; k++) {
        double t = (double)k * m->params.dt_TF;
        if (dl_gap(m, L, t) <= 0.0) {
            double lo = t - m->params.dt_TF, hi = t;
            for (long i = 0; i < m->max_halvings; i++) {
                double mid = 0.5 * (lo + hi), h = dl_gap(m, L, mid);
                if (fabs(h) < m->tol) {
                    *t_hit = mid;
                    return DL_CONTACT_HIT;
                }
                if (mid <= lo || mid >= hi)
                    break;
                *(h > 0.0 ? &lo : &hi) = mid;
            }
            return DL_CONTACT_UNCONVERGED;
        }
    }
    return DL_CONTACT_NONE;
}

/* The recurrence-driven paper solver takes exactly the exact loop's
 * decisions: bit-identical impact times on random launches, grazing ones
 * included, at the defaults and at a large-amplitude corner. */
static void test_paper_solver_equals_exact_loop(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    unsigned seed = 12345;
    for (int corner = 0; corner < 2; corner++) {
        if (corner) {
            p.wave_coupling_mm = 30.0;
            p.gamma_ratio = 1.5;
        }
        dl_model m;
        assert_ok(dl_model_init(&m, &p, &err), err);
        int hits = 0;
        for (int i = 0; i < 3000; i++) {
            seed = seed * 1103515245u + 12345u;
            double u1 = (double)(seed >> 8) / 16777216.0;
            seed = seed * 1103515245u + 12345u;
            double u2 = (double)(seed >> 8) / 16777216.0;
            dl_launch L = {dl_time_make(1000.0 * u1), 10.0 * u2 - 5.0, 0.0, 0.8 * u1 - 0.4,
                           60.0 * u2};
            dl_surf s;
            dl_surface(&m, L.T.frac, L.x, &s);
            L.y = s.psi + m.R + (i % 3 == 0 ? 1e-7 : 0.0); /* some start just above */
            double ta = -1.0, tb = -2.0;
            dl_verdict va = dl_solver_paper.first_contact(&m, &L, 0.0, &ta);
            dl_verdict vb = exact_paper_contact(&m, &L, &tb);
            assert_int_equal(va, vb);
            if (va == DL_CONTACT_HIT) {
                assert_true(ta == tb);
                hits++;
            }
        }
        assert_true(hits > 2500);
    }
}

/* The bath is periodic in T with period 1: a run started a whole number of
 * periods later (1e6, 1e7) gives the same events, the time split into whole
 * periods and a fraction keeping every digit. */
static void test_long_time_shift(void **state)
{
    (void)state;
    dl_model m = model_at(1.047);
    const int64_t shifts[] = {1000000, 10000000};
    for (int j = 0; j < 2; j++) {
        dl_sim a, b;
        dl_time T0 = dl_time_make(0.0), T1 = T0;
        T1.whole += shifts[j];
        dl_sim_start(&a, &m, &dl_solver_paper, 0.37, T0);
        dl_sim_start(&b, &m, &dl_solver_paper, 0.37, T1);
        dl_err err;
        for (int i = 0; i < 3000; i++) {
            dl_event ea, eb;
            assert_ok(dl_sim_next(&a, &ea, &err), err);
            assert_ok(dl_sim_next(&b, &eb, &err), err);
            assert_int_equal(ea.kind, eb.kind);
            assert_true(eb.state.T.whole - ea.state.T.whole == shifts[j]);
            /* identical arithmetic on the fraction: equal to the bit */
            assert_true(ea.state.T.frac == eb.state.T.frac);
            assert_true(ea.state.x == eb.state.x);
            assert_true(ea.state.vy == eb.state.vy);
        }
    }
}

/* A naive double T loses the phase at 1e7: the split time is what keeps it.
 * (Guards the representation itself: frac stays in [0, 1).) */
static void test_time_arithmetic(void **state)
{
    (void)state;
    dl_time t = dl_time_make(1e7 + 0.25);
    assert_true(t.whole == 10000000 && t.frac == 0.25);
    t = dl_time_add(t, 0.875);
    assert_true(t.whole == 10000001 && t.frac == 0.125);
    t = dl_time_add(t, -0.25);
    assert_true(t.whole == 10000000 && t.frac == 0.875);
    dl_time u = dl_time_add(t, 1.0 - 0x1p-53);
    assert_true(u.frac >= 0.0 && u.frac < 1.0);
    assert_close(dl_time_diff(u, t), 1.0, 2e-16);
    assert_int_equal(dl_time_cmp(t, u), -1);
    assert_int_equal(dl_time_cmp(u, t), 1);
    assert_int_equal(dl_time_cmp(t, t), 0);
}

/* dl_floor and dl_sincos_turns reduce without conversions (dl_nearest_small):
 * exact floors at the ties of that rounding (integers), either sign, the
 * ranges' edges; exact quarter turns; and sin, cos of 2 pi u within a few
 * ulps of long double elsewhere, near the reduction's ties too. */
static void test_turn_reduction(void **state)
{
    (void)state;
    const double fl[][2] = {{0.0, 0.0},       {-0.0, 0.0},        {1.0, 1.0},
                            {-1.0, -1.0},     {2.0, 2.0},         {3.0, 3.0},
                            {0.5, 0.0},       {1.5, 1.0},         {2.5, 2.0},
                            {-0.5, -1.0},     {-1.5, -2.0},       {-2.5, -3.0},
                            {0x1p51 - 0.5, 0x1p51 - 1.0},          {-0x1p51 + 0.5, -0x1p51},
                            {0x1p51 + 0.5, 0x1p51},                 {0x1p53, 0x1p53},
                            {nextafter(1.0, 0.0), 0.0},            {nextafter(-1.0, 0.0), -1.0},
                            {-0x1p-1074, -1.0},                    {-0x1p-54, -1.0},
                            {-0x1p-53, -1.0},                      {0x1p-1074, 0.0},
                            {nextafter(-2.0, 0.0), -2.0},          {nextafter(-2.0, -3.0), -3.0},
                            {4503599627370495.5, 4503599627370495.0}};
    for (size_t i = 0; i < sizeof fl / sizeof fl[0]; i++) {
        const double f = dl_floor(fl[i][0]);
        assert_true(f == fl[i][1]);
        assert_false(signbit(f) && f == 0.0); /* never -0 */
    }
    /* quarter turns: exact zeros and ones, with the right signs */
    const double q4[][3] = {{0.0, 0.0, 1.0},   {0.25, 1.0, 0.0},  {0.5, 0.0, -1.0},
                            {0.75, -1.0, 0.0}, {1.0, 0.0, 1.0},   {-0.25, -1.0, 0.0},
                            {-0.5, 0.0, -1.0}, {7.25, 1.0, 0.0},  {-1e9 - 0.75, 1.0, 0.0}};
    for (size_t i = 0; i < sizeof q4 / sizeof q4[0]; i++) {
        double sn, cs;
        dl_sincos_turns(q4[i][0], &sn, &cs);
        assert_true(sn == q4[i][1] && cs == q4[i][2]);
    }
    /* the definition exactly, q = floor(4 frac(u) + 1/2), also at its ties
     * (odd eighths, where either neighbouring quarter would be as accurate
     * but not bit-identical) */
    for (int k = -41; k <= 41; k++) {
        const double us[] = {0.125 * k, nextafter(0.125 * k, 1e300),
                             nextafter(0.125 * k, -1e300)};
        for (size_t j = 0; j < sizeof us / sizeof us[0]; j++) {
            const double r = us[j] - floor(us[j]);
            const int q = (int)floor(4.0 * r + 0.5);
            const double a = 2.0 * M_PI * (r - 0.25 * q), sa = sin(a), ca = cos(a);
            const double want_s[4] = {sa, ca, -sa, -ca}, want_c[4] = {ca, -sa, -ca, sa};
            double sn, cs;
            dl_sincos_turns(us[j], &sn, &cs);
            assert_true(sn == want_s[q & 3] && cs == want_c[q & 3]);
        }
    }
    /* elsewhere: against long double (the reduction is exact, so libm's
     * sin and cos of |a| <= pi/4 and 2 pi rounded to double, ~1e-16 each,
     * bound the error: 4e-16 is a few ulps of 1); the eighth turns are the
     * ties of the quarter selection, probed on both sides */
    const long double w = 2.0L * 3.141592653589793238462643383279502884L;
    for (int k = -40; k <= 40; k++) {
        const double base = 0.125 * k + 3.0 * (k % 3);
        const double us[] = {base, nextafter(base, 1e300), nextafter(base, -1e300),
                             base + 1e-9, base - 1e-9, base + 0.0625};
        for (size_t j = 0; j < sizeof us / sizeof us[0]; j++) {
            double sn, cs;
            dl_sincos_turns(us[j], &sn, &cs);
            const long double r = (long double)us[j] - floorl((long double)us[j]);
            assert_true(fabsl((long double)sn - sinl(w * r)) <= 4e-16L);
            assert_true(fabsl((long double)cs - cosl(w * r)) <= 4e-16L);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_restitution_fits),
        cmocka_unit_test(test_start_below_the_surface),
        cmocka_unit_test(test_first_impact_on_a_flat_spot),
        cmocka_unit_test(test_first_impact_speed),
        cmocka_unit_test(test_non_finite_is_reported),
        cmocka_unit_test(test_shadowing_entry_and_exit),
        cmocka_unit_test(test_flight_invariants),
        cmocka_unit_test(test_stepper_error_within_its_bound),
        cmocka_unit_test(test_paper_solver_equals_exact_loop),
        cmocka_unit_test(test_long_time_shift),
        cmocka_unit_test(test_time_arithmetic),
        cmocka_unit_test(test_turn_reduction),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
