/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The A* = 0 limit: a ball on a sinusoidally vibrating plate with the
 * classic law and constant restitution e, against its analytic orbits.
 *
 * Plate: s(T) = gamma cos(theta), theta = 2 pi (2T - phi), so omega = 4 pi
 * and G = omega^2: gamma_s is the classic Gamma.  A period-n orbit (flight of
 * n plate periods, t_f = n/2) needs v+ = G t_f/2 and a plate velocity
 * u_s = v+ (1-e)/(1+e) at impact, i.e. sin theta_s = -Gamma_n/gamma with
 * Gamma_n = pi n (1-e)/(1+e): it exists for gamma >= Gamma_n.  Linearising
 * the impact map (T_k, v_k) -> (T_k+1, v_k+1) about it gives
 *     J = [[1, (1+e)/G], [(1+e) a_s, ((1+e) a_s + e G)(1+e)/G - e]],
 * det J = e^2, tr J = 1 + e^2 + (1+e)^2 a_s/G with a_s = -G gamma cos theta_s:
 * stable for cos theta_s > 0 up to the period doubling tr J = -(1 + e^2),
 * gamma_PD = sqrt(Gamma_n^2 + (2 (1+e^2)/(1+e)^2)^2). */
#include <stdlib.h>

#include "solver_util.h"

#define E_REST 0.5

typedef struct orbit {
    double Gamma_n, theta, T_star, v_star, a_over_G, lambda1;
    int real_eigen;
} orbit;

static orbit orbit_of(const dl_model *m, int n, double e)
{
    orbit o;
    o.Gamma_n = M_PI * n * (1.0 - e) / (1.0 + e);
    const double g = m->gamma;
    o.theta = -asin(o.Gamma_n / g); /* the stable branch: cos theta* > 0 */
    double T = 0.5 * (m->phi + o.theta / (2.0 * M_PI));
    while (T < 0.0)
        T += 0.5;
    o.T_star = T;
    o.v_star = 4.0 * M_PI * M_PI * n; /* G t_f / 2 */
    o.a_over_G = -g * cos(o.theta);
    const double tr = 1.0 + e * e + (1.0 + e) * (1.0 + e) * o.a_over_G, det = e * e;
    const double disc = tr * tr - 4.0 * det;
    o.real_eigen = disc > 0.0;
    o.lambda1 = o.real_eigen ? (tr < 0.0 ? 0.5 * (tr - sqrt(disc)) : 0.5 * (tr + sqrt(disc)))
                             : sqrt(det);
    return o;
}

static double gamma_pd(int n, double e)
{
    const double G1 = M_PI * n * (1.0 - e) / (1.0 + e), q = 2.0 * (1.0 + e * e) / ((1.0 + e) * (1.0 + e));
    return sqrt(G1 * G1 + q * q);
}

static void start_on(dl_sim *s, const dl_model *m, const orbit *o, double dv)
{
    dl_launch L;
    L.T = dl_time_make(o->T_star);
    L.x = 0.3;
    L.y = m->gamma * cos(o->theta) + m->R;
    L.vx = 0.0;
    L.vy = o->v_star + dv;
    dl_sim_start_state(s, m, &dl_solver_certified, &L);
}

/* On the orbit the solver repeats it: impact k at T* + k n/2 with v*.  The
 * orbit is stable, so the solver's errors (tol 1e-12) do not grow: 1e-9. */
static void check_on_orbit(double g_star, int n)
{
    dl_model m;
    model_ball(&m, g_star, E_REST, 1e-12);
    orbit o = orbit_of(&m, n, E_REST);
    dl_sim s;
    dl_event ev;
    start_on(&s, &m, &o, 0.0);
    for (int k = 1; k <= 40; k++) {
        next_impact(&s, &ev);
        assert_close_msg(T_of(&ev), o.T_star + 0.5 * n * k, 1e-9, "impact time on the orbit");
        assert_close_msg(ev.state.vy, o.v_star, 1e-9 * o.v_star, "launch speed on the orbit");
        assert_true(ev.state.vx == 0.0); /* flat plate: no horizontal kick at all */
    }
}

/* The growth of a small perturbation per impact is the Jacobian's dominant
 * eigenvalue: measured from delta_{k+1}/delta_k after 20 impacts.  1e-3
 * relative covers: the subdominant eigenvalue's share (lambda2/lambda1 =
 * e^2/lambda1^2 <= 0.4, 0.4^19 ~ 3e-8); the map's nonlinearity, relative
 * O(delta/v*) with delta/v* <= 1.6e-4 at the end (the growing cases); the
 * solver's rounding, G tol / delta ~ 1.6e-11 / 1.3e-7 ~ 1e-4 in the
 * decaying case.  Measured: 4e-5, 4e-6 and 3.3e-4. */
static double perturbation_ratio(double g_star, int n, int K, double *d_end, double *d_0)
{
    dl_model m;
    model_ball(&m, g_star, E_REST, 1e-13);
    orbit o = orbit_of(&m, n, E_REST);
    dl_sim s;
    dl_event ev;
    const double dv = 1e-7 * o.v_star;
    start_on(&s, &m, &o, dv);
    double prev = dv, cur = dv;
    for (int k = 1; k <= K; k++) {
        next_impact(&s, &ev);
        prev = cur;
        cur = ev.state.vy - o.v_star;
    }
    *d_end = cur;
    *d_0 = dv;
    if (getenv("VERBOSE_SOLVER"))
        fprintf(stderr, "gamma %.6g n %d: ratio %.9g lambda1 %.9g rel %.2g d_end %.3g\n", g_star,
                n, cur / prev, o.lambda1, cur / prev / o.lambda1 - 1.0, cur);
    return cur / prev;
}

static void test_period1_exists_and_stable(void **state)
{
    (void)state;
    const double G1 = M_PI * (1.0 - E_REST) / (1.0 + E_REST);
    check_on_orbit(1.03 * G1, 1);      /* just above the existence threshold */
    check_on_orbit(1.30, 1);           /* mid-range */
    check_on_orbit(0.97 * gamma_pd(1, E_REST), 1); /* just below period doubling */
}

static void test_period1_below_existence(void **state)
{
    (void)state;
    /* Below Gamma_1 no plate phase gives the needed velocity: started at the
     * best one (largest plate velocity) with v*, the flights drift off n/2. */
    dl_model m;
    const double G1 = M_PI * (1.0 - E_REST) / (1.0 + E_REST);
    model_ball(&m, 0.97 * G1, E_REST, 1e-12);
    orbit o = orbit_of(&m, 1, E_REST);
    o.theta = -M_PI / 2.0;
    o.T_star = 0.5 * (m.phi - 0.25) + 0.5;
    dl_sim s;
    dl_event ev;
    start_on(&s, &m, &o, 0.0);
    double worst = 0.0;
    for (int k = 0; k < 30; k++) {
        next_ok(&s, &ev);
        if (ev.kind != DL_EV_IMPACT)
            worst = 1.0; /* sticking: certainly off the orbit */
        else if (fabs(ev.t_flight - 0.5) > worst)
            worst = fabs(ev.t_flight - 0.5);
    }
    if (!(worst > 1e-2))
        fail_msg("below the existence threshold the flights stayed within %g of 1/2", worst);
}

/* The same below the period-2 threshold Gamma_2 (flights of one T_F). */
static void test_period2_below_existence(void **state)
{
    (void)state;
    dl_model m;
    const double G2 = 2.0 * M_PI * (1.0 - E_REST) / (1.0 + E_REST);
    model_ball(&m, 0.97 * G2, E_REST, 1e-12);
    orbit o = orbit_of(&m, 1, E_REST); /* asin(Gamma_1/gamma) exists here */
    o.theta = -M_PI / 2.0;             /* the largest upward plate velocity */
    o.T_star = 0.5 * (m.phi - 0.25) + 0.5;
    o.v_star = 4.0 * M_PI * M_PI * 2.0; /* the period-2 launch speed */
    dl_sim s;
    dl_event ev;
    start_on(&s, &m, &o, 0.0);
    double worst = 0.0;
    for (int k = 0; k < 30; k++) {
        next_ok(&s, &ev);
        if (ev.kind != DL_EV_IMPACT)
            worst = 1.0;
        else if (fabs(ev.t_flight - 1.0) > worst)
            worst = fabs(ev.t_flight - 1.0);
    }
    if (!(worst > 1e-2))
        fail_msg("below Gamma_2 the flights stayed within %g of 1 T_F", worst);
}

static void test_period_doubling_eigenvalue(void **state)
{
    (void)state;
    const double gpd = gamma_pd(1, E_REST);
    double d_end, d0;
    dl_model m;
    /* below: decays at the rate lambda1 (-0.79) */
    model_ball(&m, 0.97 * gpd, E_REST, 1e-13);
    orbit o = orbit_of(&m, 1, E_REST);
    assert_true(o.real_eigen && fabs(o.lambda1) < 1.0);
    double r = perturbation_ratio(0.97 * gpd, 1, 20, &d_end, &d0);
    assert_close_msg(r, o.lambda1, 1e-3 * fabs(o.lambda1), "perturbation ratio below gamma_PD");
    assert_true(fabs(d_end) < fabs(d0));
    /* above: grows at lambda1 (-1.18): the period-1 orbit is lost */
    model_ball(&m, 1.03 * gpd, E_REST, 1e-13);
    o = orbit_of(&m, 1, E_REST);
    assert_true(o.real_eigen && fabs(o.lambda1) > 1.0);
    r = perturbation_ratio(1.03 * gpd, 1, 20, &d_end, &d0);
    assert_close_msg(r, o.lambda1, 1e-3 * fabs(o.lambda1), "perturbation ratio above gamma_PD");
    assert_true(fabs(d_end) > 10.0 * fabs(d0));
}

static void test_period2(void **state)
{
    (void)state;
    const double G2 = 2.0 * M_PI * (1.0 - E_REST) / (1.0 + E_REST);
    check_on_orbit(1.04 * G2, 2);
    check_on_orbit(0.98 * gamma_pd(2, E_REST), 2);
    double d_end, d0;
    dl_model m;
    const double g_above = 1.03 * gamma_pd(2, E_REST);
    model_ball(&m, g_above, E_REST, 1e-13);
    orbit o = orbit_of(&m, 2, E_REST);
    double r = perturbation_ratio(g_above, 2, 20, &d_end, &d0);
    assert_close_msg(r, o.lambda1, 1e-3 * fabs(o.lambda1),
                     "period-2 perturbation ratio above its gamma_PD");
}

/* e = 0: the ball sticks at its first impact and rides the plate until the
 * plate decelerates faster than G: gamma cos theta = 1 with sin theta < 0
 * (the contact force G (1 - gamma cos theta) falling through zero). */
static void test_liftoff_phase(void **state)
{
    (void)state;
    dl_model m;
    const double g = 1.3;
    model_ball(&m, g, 0.0, 1e-12);
    dl_launch L;
    L.T = dl_time_make(0.5 * (m.phi + 0.5)); /* theta = pi: the plate at rest, lowest */
    L.x = 0.1;
    L.y = -g + m.R + 0.01;
    L.vx = L.vy = 0.0;
    dl_sim s;
    dl_event ev;
    dl_sim_start_state(&s, &m, &dl_solver_certified, &L);
    const double theta_L = 2.0 * M_PI - acos(1.0 / g);
    int liftoffs = 0, after_liftoff = 0;
    for (int k = 0; k < 30 && liftoffs < 4; k++) {
        const long w0 = s.cert.work;
        next_ok(&s, &ev);
        if (after_liftoff) {
            /* the flight that leaves the surface tangentially (gap ~ t^3)
             * is neither a spurious contact at once nor a crawl: steps grow
             * geometrically (a fixed 1e-6 step would take ~1e5) */
            assert_int_equal(ev.kind, DL_EV_IMPACT);
            assert_true(ev.t_flight > 1e-3);
            if (!(s.cert.work - w0 < 100))
                fail_msg("flight after lift-off: %ld gap evaluations", s.cert.work - w0);
        }
        after_liftoff = ev.kind == DL_EV_LIFTOFF;
        if (ev.kind != DL_EV_LIFTOFF)
            continue;
        liftoffs++;
        /* phase of the plate at lift-off, turns in [0, 1) */
        double turns = 2.0 * ev.state.T.frac - m.phi;
        turns -= floor(turns);
        /* 1e-9 turns: the lift-off time is refined to 1e-12 T_F */
        assert_close_msg(turns, theta_L / (2.0 * M_PI), 1e-9, "lift-off phase (turns)");
        assert_close_msg(ev.state.vy, -4.0 * M_PI * g * sin(theta_L), 1e-8,
                         "lift-off vertical velocity = plate velocity");
    }
    assert_int_equal(liftoffs, 4);
    assert_true(s.ex.sticks >= 4);
}

/* A static floor (gamma* = 0): from height h at rest, impact after
 * t1 = sqrt(2h/G) at v = G t1; the flights 2 e^k v/G sum to 2 e v/(G (1-e)). */
static void test_accumulation_static(void **state)
{
    (void)state;
    dl_model m;
    model_ball(&m, 0.0, E_REST, 1e-12);
    const double h = 10.0, T0 = 0.2;
    dl_launch L = {dl_time_make(T0), 0.0, m.R + h, 0.0, 0.0};
    dl_sim s;
    dl_event ev;
    dl_sim_start_state(&s, &m, &dl_solver_certified, &L);
    const double t1 = sqrt(2.0 * h / m.G), v = m.G * t1;
    const double T_stick = T0 + t1 + 2.0 * E_REST * v / (m.G * (1.0 - E_REST));
    int impacts = 0;
    do {
        next_ok(&s, &ev);
        impacts += ev.kind == DL_EV_IMPACT;
        assert_true(impacts < 100);
    } while (ev.kind != DL_EV_STICK);
    /* 1e-11: root tolerance 1e-12 on each of the few explicit flights */
    assert_close_msg(T_of(&ev), T_stick, 1e-11, "stick time (geometric series)");
    assert_close_msg(ev.state.y, m.R, 1e-12, "resting on the floor");
    /* the floor never decelerates: the droplet stays, reported each window */
    next_ok(&s, &ev);
    assert_int_equal(ev.kind, DL_EV_STICK);
    assert_close_msg(T_of(&ev), T_stick + m.max_flight, 1e-9, "still resting one window later");
}

/* The static floor with the author's Weber fits: C_N rises from bounce to
 * bounce as We falls, up to its clamp 0.35, so the tail is not geometric
 * with the first ratio.  The exact series (parabolas on a flat floor:
 * flights 2 w_k/G, w_k+1 = C_N(We(w_k)) w_k) summed to w < 1e-15 is the
 * oracle; the certified stick must match it to a few tol. */
static void test_accumulation_weber_fits(void **state)
{
    (void)state;
    const double tols[] = {1e-6, 1e-9, 1e-12};
    for (int k = 0; k < 3; k++) {
        dl_model m;
        model_ball(&m, 0.0, 0.5, tols[k]);
        m.e_normal = m.e_tangential = -1.0; /* the fits */
        const double h = 10.0, T0 = 0.2;
        dl_launch L = {dl_time_make(T0), 0.0, m.R + h, 0.0, 0.0};
        double w = sqrt(2.0 * h * m.G), T = T0 + w / m.G, e_first = 0.0;
        for (int n = 0; w > 1e-15 && n < 10000; n++) {
            const double un = w * m.vy_unit; /* mm/s */
            const double e = dl_restitution_normal(m.weber_per_u2 * un * un);
            if (n == 0)
                e_first = e;
            w *= e;
            T += 2.0 * w / m.G;
        }
        assert_true(e_first < 0.34); /* the fits do vary over this tail */
        dl_sim s;
        dl_event ev;
        dl_sim_start_state(&s, &m, &dl_solver_certified, &L);
        do {
            next_ok(&s, &ev);
            assert_true(s.impacts < 1000);
        } while (ev.kind != DL_EV_STICK);
        /* the summed tail's interval [t0/(1-e), t0/(1-e_max)] is within
         * 2 tol and its midpoint is taken; the explicit flights are exact
         * to tol each: 4 tol + 1e-12 (the stick time's rounding) */
        assert_close_msg(T_of(&ev), T, 4.0 * tols[k] + 1e-12,
                         "stick time with the Weber fits vs the exact series");
    }
}

/* The same floor with a sideways launch: each bounce scales v_x by e_T, so
 * the explicit flights and the summed tail carry the droplet a distance
 * vx (t1 + (2 v/G) e e_T / (1 - e e_T)) and it rides off with v_x = 0; with
 * e_T = 1 it keeps v_x exactly (the floor is flat: the law's tangential
 * part is v_x itself).  Both independent of the tolerance. */
static void test_stick_tangential(void **state)
{
    (void)state;
    const double tols[] = {1e-6, 1e-9, 1e-13};
    const double h = 10.0, T0 = 0.2, vx = 0.3;
    for (int et = 0; et < 2; et++) {
        for (int k = 0; k < 3; k++) {
            dl_model m;
            model_ball(&m, 0.0, E_REST, tols[k]);
            m.e_tangential = et ? 1.0 : E_REST;
            dl_launch L = {dl_time_make(T0), 0.1, m.R + h, vx, 0.0};
            dl_sim s;
            dl_event ev;
            dl_sim_start_state(&s, &m, &dl_solver_certified, &L);
            do {
                next_ok(&s, &ev);
                assert_true(s.impacts < 100);
            } while (ev.kind != DL_EV_STICK);
            const double t1 = sqrt(2.0 * h / m.G), v = m.G * t1, e = E_REST;
            const double e_t = m.e_tangential;
            if (et) {
                assert_true(ev.state.vx == vx);
                continue;
            }
            assert_true(ev.state.vx == 0.0);
            /* x: exact in the summed tail; the explicit flights end within
             * ~tol (on the time of each of the few impacts) of the series,
             * 1e-12 + 10 vx tol */
            const double x_stick = 0.1 + vx * (t1 + 2.0 * v / m.G * e * e_t / (1.0 - e * e_t));
            assert_close_msg(ev.state.x, x_stick, 1e-12 + 10.0 * vx * tols[k], "x at the stick");
            /* riding: the next events keep x and v_x = 0 */
            next_ok(&s, &ev);
            assert_true(ev.state.vx == 0.0);
            assert_close_msg(ev.state.x, x_stick, 1e-12 + 10.0 * vx * tols[k], "x while riding");
        }
    }
}

/* The accumulation on the vibrating plate, independently: the bounces one
 * by one in long double (plate s(T) = gamma cos 2 pi (2T - phi), flat: the
 * law is w_out = -e w_in relative to the plate), each flight's root found
 * by a scan at 1/64 of the parabola's estimate 2 w/a0 and bisection, until
 * a flight is shorter than 5e-8 T_F; the rest of the series (t e/(1 - e))
 * is added.  Returns the stick time, T_F. */
static long double plate_ld(const dl_model *m, long double T, int deriv)
{
    const long double w = 4.0L * 3.141592653589793238462643383279502884L;
    const long double th = w * T - 0.5L * w * (long double)m->phi;
    return deriv == 0 ? m->gamma * cosl(th)
                      : deriv == 1 ? -w * m->gamma * sinl(th) : -w * w * m->gamma * cosl(th);
}

static long double series_stick(const dl_model *m, const dl_launch *L0, double e)
{
    long double T = (long double)dl_time_to_double(L0->T), y = L0->y - m->R, v = L0->vy;
    for (int k = 0; k < 5000; k++) {
        /* gap of the flight from (T, y, v) */
#define GAP(t) (y + v * (t) - 0.5L * m->G * (t) * (t) - plate_ld(m, T + (t), 0))
        const long double w = v - plate_ld(m, T, 1), a0 = m->G + plate_ld(m, T, 2);
        long double est = k == 0 ? 0.05L : 2.0L * w / a0;
        if (!(est > 0.0L))
            fail_msg("series: the plate does not hold the ball (a0 = %Lg)", a0);
        const long double h = est / 64.0L;
        long double lo = h, hi = 0.0L;
        int it = 0;
        while (GAP(lo) > 0.0L && it++ < 64 * 64)
            lo += h;
        hi = lo;
        lo -= h;
        if (GAP(hi) > 0.0L)
            fail_msg("series: no contact found after T = %Lg", T);
        for (int b = 0; b < 100; b++) {
            const long double mid = 0.5L * (lo + hi);
            if (GAP(mid) > 0.0L)
                lo = mid;
            else
                hi = mid;
        }
        const long double t = 0.5L * (lo + hi);
#undef GAP
        const long double vin = v - m->G * t, u = plate_ld(m, T + t, 1);
        T += t;
        y = plate_ld(m, T, 0);
        v = u - e * (vin - u);
        /* stop at 5e-8 T_F, where the two errors balance: a root's
         * rounding (the gap rounds by ~2e-19 Y at |y| ~ 1, over the slope
         * w ~ a0 t/2) is ~4e-21/t per flight, the geometric tail's error
         * from the change of a0 over it ~ M3 Sigma^2 / a0 ~ 26 t^2: both
         * ~1e-13 T_F here */
        if (k > 0 && t < 5e-8L)
            return T + t * e / (1.0L - e);
    }
    fail_msg("series: no accumulation in 5000 bounces");
    return 0.0L;
}

/* On the vibrating plate the series is summed once the rest of it is short
 * (its error ~ M3 Sigma^2 / a0 is kept below the tolerance): finishing it at
 * tol 1e-8 and 1e-13 (more explicit bounces) gives the same stick time to
 * 1e-7, with finite work either way. */
static double settle_time(double tol, long *impacts)
{
    dl_model m;
    model_ball(&m, 1.3, E_REST, tol);
    dl_launch L = {dl_time_make(0.5 * (m.phi + 0.5)), 0.2, -1.3 + m.R + 0.01, 0.0, 0.0};
    dl_sim s;
    dl_event ev;
    dl_sim_start_state(&s, &m, &dl_solver_certified, &L);
    do {
        next_ok(&s, &ev);
        assert_true(s.impacts < 500);
    } while (ev.kind != DL_EV_STICK);
    *impacts = s.impacts;
    return T_of(&ev);
}

static void test_accumulation_vibrating(void **state)
{
    (void)state;
    long n_coarse, n_fine;
    double a = settle_time(1e-8, &n_coarse), b = settle_time(1e-13, &n_fine);
    dl_model m;
    model_ball(&m, 1.3, E_REST, 1e-13);
    dl_launch L = {dl_time_make(0.5 * (m.phi + 0.5)), 0.2, -1.3 + m.R + 0.01, 0.0, 0.0};
    const double ref = (double)series_stick(&m, &L, E_REST);
    if (getenv("VERBOSE_SOLVER"))
        fprintf(stderr, "stick: series %.17g, tol 1e-8 %.17g (%ld impacts), tol 1e-13 %.17g (%ld)\n",
                ref, a, n_coarse, b, n_fine);
    /* each explicit impact is refined to tol and the summed tail is within
     * tol (by construction); the impact times' errors add up over the ~18
     * explicit impacts (measured: 1.7e-13 at tol 1e-13 by the last one), so
     * 4 tol + 1e-12 covers them and the series' own error (~1e-13) */
    assert_close_msg(a, ref, 4e-8, "stick time at tol 1e-8 vs the bounce-by-bounce series");
    assert_close_msg(b, ref, 4e-13 + 1e-12,
                     "stick time at tol 1e-13 vs the bounce-by-bounce series");
    assert_true(n_fine > n_coarse);
    assert_true(n_coarse >= 3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_period1_exists_and_stable),
        cmocka_unit_test(test_period1_below_existence),
        cmocka_unit_test(test_period_doubling_eigenvalue),
        cmocka_unit_test(test_period2),
        cmocka_unit_test(test_period2_below_existence),
        cmocka_unit_test(test_liftoff_phase),
        cmocka_unit_test(test_accumulation_static),
        cmocka_unit_test(test_accumulation_vibrating),
        cmocka_unit_test(test_stick_tangential),
        cmocka_unit_test(test_accumulation_weber_fits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
