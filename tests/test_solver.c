/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The certified solver and the classic law: invariants at the extremes of
 * the parameter space, symmetries, long runs, random states, the grazing
 * set, and paper mode left intact. */
#include <gsl/gsl_errno.h>
#include <gsl/gsl_roots.h>
#include <gsl/gsl_rng.h>
#include <float.h>
#include <stdlib.h>
#include <string.h>

#include "solver_util.h"
#include "dl_certified.h"

/* ---- paper mode is untouched by the law table and the solver hook ---- */

static void test_paper_vectors(void **state)
{
    (void)state;
    FILE *fp = fopen("tests/model-vectors.txt", "r");
    assert_non_null(fp);
    char line[512];
    dl_model m;
    dl_sim s;
    int blocks = 0, rows = 0;
    while (fgets(line, sizeof line, fp)) {
        double x0, ratio;
        int n;
        if (sscanf(line, "# x0=%lf gamma/gammaF=%lf impacts=%d", &x0, &ratio, &n) == 3) {
            model_ratio(&m, ratio, 1e-10);
            m.shadowing = DL_SHADOW_PAPER;
            dl_sim_start(&s, &m, &dl_solver_paper, x0, dl_time_make(0.0));
            blocks++;
            continue;
        }
        double T, x, vx, vy;
        if (line[0] == '#' || sscanf(line, "%lf %lf %lf %lf", &T, &x, &vx, &vy) != 4)
            continue;
        dl_event ev;
        do
            next_ok(&s, &ev);
        while (ev.kind == DL_EV_SNAP);
        /* 1e-6: the conformance requirement (the file has 10 decimals) */
        assert_close_msg(T_of(&ev), T, 1e-6, "paper T");
        assert_close_msg(ev.state.x, x, 1e-6, "paper x");
        assert_close_msg(ev.state.vx, vx, 1e-6, "paper vx");
        assert_close_msg(ev.state.vy, vy, 1e-6, "paper vy");
        rows++;
    }
    fclose(fp);
    assert_int_equal(blocks, 5);
    assert_true(rows > 30);
}

/* ---- invariants on every event ---- */

/* The gap in long double on the product form of model.md (independent of
 * the solver's three-sinusoid form and of dl_gap). */
static long double gap_l(const dl_model *m, const dl_launch *L, long double t)
{
    const long double w = 2.0L * 3.141592653589793238462643383279502884L;
    const long double tau = (long double)L->T.frac + t, X = (long double)L->x + L->vx * t;
    const long double psi = m->A * cosl(w * tau) * cosl(w * X) +
                            m->gamma * cosl(w * (2.0L * tau - (long double)m->phi));
    return (long double)L->y + L->vy * t - 0.5L * m->G * t * t - psi - m->R;
}

/* The lowest value of the gap of L over (0, t_end): 400 samples, and every
 * local minimum among them polished by a golden-section search in long
 * double.  A dip is a smooth local minimum whose quadratic part spans
 * ~3 h2/h3 ~ 0.1 T_F (h2 ~ 1e3, h3 ~ 1e4 Y/T_F^3), far wider than the 1/400
 * spacing, so it shows as a sampled local minimum. */
static long double lowest_gap(const dl_model *m, const dl_launch *L, double t_end)
{
    enum { N = 400 };
    long double g[N + 1], low = 1e300L;
    for (int j = 0; j <= N; j++)
        g[j] = gap_l(m, L, (long double)t_end * j / N);
    for (int j = 1; j < N; j++) {
        if (!(g[j] <= g[j - 1] && g[j] <= g[j + 1]))
            continue;
        long double a = (long double)t_end * (j - 1) / N, b = (long double)t_end * (j + 1) / N;
        const long double r = 0.6180339887498948482L;
        long double c = b - r * (b - a), d = a + r * (b - a);
        long double gc = gap_l(m, L, c), gd = gap_l(m, L, d);
        for (int it = 0; it < 80; it++) {
            if (gc < gd) {
                b = d;
                d = c;
                gd = gc;
                c = b - r * (b - a);
                gc = gap_l(m, L, c);
            } else {
                a = c;
                c = d;
                gc = gd;
                d = a + r * (b - a);
                gd = gap_l(m, L, d);
            }
        }
        const long double v = gc < gd ? gc : gd;
        if (v < low)
            low = v;
        if (g[j] < low)
            low = g[j];
    }
    return low;
}

/* Runs `n` certified events from s and checks: finite states, time never
 * decreasing, every impact on the surface, and no contact skipped: the
 * previous flight's lowest gap (lowest_gap, long double) never dips below
 * the declared depth by more than 1e-13 Y (the solver's own double gap
 * rounds by ~1e-14 at these magnitudes; the long-double one by ~1e-16). */
static void run_checked(dl_sim *s, int n)
{
    const dl_model *m = s->m;
    dl_event ev;
    for (int k = 0; k < n; k++) {
        const dl_launch prev = s->cur;
        const dl_phase phase = s->phase;
        const double depth = dl_cert_depth(m, &prev);
        next_ok(s, &ev);
        const dl_launch *L = &ev.state;
        assert_true(isfinite(L->x) && isfinite(L->y) && isfinite(L->vx) && isfinite(L->vy) &&
                    isfinite(L->T.frac));
        assert_true(dl_time_diff(L->T, prev.T) >= 0.0);
        if (ev.kind != DL_EV_IMPACT && ev.kind != DL_EV_FIRST_IMPACT)
            continue;
        if ((phase != DL_PHASE_FLIGHT && phase != DL_PHASE_FIRST) || ev.t_flight == 0.0)
            continue; /* a start inside the bath is a contact at once */
        const double t = ev.t_flight;
        /* on the surface to the time tolerance: |gap| <= |gap rate| tol
         * (the rate by a central difference), plus 1e-12 for the rounding
         * of the solver's double gap at |y| + G t^2/2 ~ 1e3 */
        const double h = (double)gap_l(m, &prev, t);
        const double rate = (dl_gap(m, &prev, t + 1e-6) - dl_gap(m, &prev, t - 1e-6)) / 2e-6;
        if (!(fabs(h) <= 2.0 * fabs(rate) * m->solver_tol + 1e-12))
            fail_msg("impact %d off the surface: gap %g at t = %.17g (rate %g)", k, h, t, rate);
        const long double low = lowest_gap(m, &prev, t);
        if (low < -(long double)depth - 1e-13L)
            fail_msg("event %d: contact skipped: the gap dips to %.3Lg before the impact found "
                     "at t = %.17g (depth %g)",
                     k, low, t, depth);
    }
}

static void extremes(double ratio, double coupling_mm, const dl_law *law)
{
    dl_params p;
    dl_err err;
    dl_params_default(&p);
    p.gamma_ratio = ratio;
    if (coupling_mm > 0.0)
        p.wave_coupling_mm = coupling_mm;
    dl_model m;
    assert_int_equal(dl_model_init(&m, &p, &err), DL_OK);
    m.law = law;
    static const double x0s[] = {0.0, 0.25, 0.5, 0.37, 0.9};
    /* both physics of the certified solver for the paper law (sticking and
     * the converged paper model); the classic law's is sticking */
    for (int ph = 0; ph < (law == &dl_law_paper ? 2 : 1); ph++) {
        m.shadowing = ph ? DL_SHADOW_PAPER : DL_SHADOW_STICK;
        for (size_t i = 0; i < sizeof x0s / sizeof x0s[0]; i++) {
            dl_sim s;
            dl_sim_start(&s, &m, &dl_solver_certified, x0s[i], dl_time_make(0.0));
            run_checked(&s, 120);
        }
    }
}

static void test_extremes(void **state)
{
    (void)state;
    /* A* = 13 at gamma/gamma_F = 1.047 */
    dl_params p;
    dl_params_default(&p);
    dl_derived d;
    dl_params_derive(&p, &d);
    const double a13 = p.wave_coupling_mm * 13.0 / d.A_star;
    const double ends[] = {1.0, 4.5 / 4.29}; /* gamma* = 4.29 (A* = 0) and 4.5 (A* = 13.0) */
    const dl_law *laws[] = {&dl_law_paper, &dl_law_classic};
    for (int l = 0; l < 2; l++) {
        extremes(1.047, a13, laws[l]);
        extremes(ends[0], 0.0, laws[l]);
        extremes(ends[1], 0.0, laws[l]);
    }
}

/* ---- nodes and antinodes ---- */

static void test_antinode_stays(void **state)
{
    (void)state;
    /* At x = 0 (an antinode of cos 2 pi x) the slope Psi_x vanishes exactly,
     * so a vertical launch gets no horizontal kick under either law. */
    const dl_law *laws[] = {&dl_law_paper, &dl_law_classic};
    for (int l = 0; l < 2; l++) {
        dl_model m;
        model_ratio(&m, 1.047, 1e-10);
        m.law = laws[l];
        dl_sim s;
        dl_event ev;
        dl_sim_start(&s, &m, &dl_solver_certified, 0.0, dl_time_make(0.0));
        for (int k = 0; k < 100; k++) {
            next_ok(&s, &ev);
            assert_true(ev.state.x == 0.0);
            assert_true(ev.state.vx == 0.0);
        }
        assert_true(s.impacts > 10);
        /* x = 1/2 is an antinode too, but sin(pi) rounds to 1.2e-16: the
         * kicks are of that order and must stay so (no drift), 1e-12 */
        dl_sim_start(&s, &m, &dl_solver_certified, 0.5, dl_time_make(0.0));
        for (int k = 0; k < 300; k++) {
            next_ok(&s, &ev);
            assert_close_msg(ev.state.x, 0.5, 1e-12, "droplet at the antinode x = 1/2");
        }
    }
}

static void test_node_moves_mirror(void **state)
{
    (void)state;
    /* At a node (x = 1/4) the slope is largest: the first impact kicks the
     * droplet sideways, and the mirror node x = -1/4 kicks it the other way
     * with the same speed. */
    dl_model m;
    model_ratio(&m, 1.047, 1e-12);
    m.law = &dl_law_classic;
    dl_sim a, b;
    dl_event ea, eb;
    dl_sim_start(&a, &m, &dl_solver_certified, 0.25, dl_time_make(0.0));
    dl_sim_start(&b, &m, &dl_solver_certified, -0.25, dl_time_make(0.0));
    next_impact(&a, &ea);
    next_impact(&b, &eb);
    assert_true(fabs(ea.state.vx) > 1e-3);
    assert_close_msg(eb.state.vx, -ea.state.vx, 1e-12, "mirror node: vx");
    /* and the droplet actually leaves the node: after 60 more events it is
     * more than 0.01 lambda_F away (a kick of 1e-3 lambda_F/T_F alone moves
     * it ~0.02 in 20 T_F; the walker at 1.047 moves much further) */
    for (int k = 0; k < 60; k++)
        next_ok(&a, &ea);
    if (!(fabs(ea.state.x - 0.25) > 1e-2))
        fail_msg("a start on the node x = 1/4 stayed at x = %.17g", ea.state.x);
}

/* ---- symmetries: the same events ---- */

typedef dl_launch (*image_fn)(dl_launch L);

static dl_launch mirror(dl_launch L)
{
    L.x = -L.x;
    L.vx = -L.vx;
    return L;
}
static dl_launch shift1(dl_launch L)
{
    L.x += 1.0;
    return L;
}
static dl_launch shift_half(dl_launch L)
{
    L.x += 0.5;
    L.T = dl_time_add(L.T, 0.5);
    return L;
}

/* Events of a launch and of its image agree (mapped back) for 25 events,
 * to rounding: the images are exact in exact arithmetic, but x + 1, -x and
 * T + 1/2 round differently (1e-16 in x, T), and the dynamics spread the
 * differences by about e per T_F over the ~10 T_F of 25 events: 1e-8. */
static void compare_images(const dl_model *m, const dl_solver *solver, dl_launch L, image_fn img,
                           int sx)
{
    dl_sim a, b;
    dl_event ea, eb;
    dl_launch Li = img(L);
    dl_sim_start_state(&a, m, solver, &L);
    dl_sim_start_state(&b, m, solver, &Li);
    for (int k = 0; k < 25; k++) {
        next_ok(&a, &ea);
        next_ok(&b, &eb);
        assert_int_equal(ea.kind, eb.kind);
        dl_launch back = ea.state;
        dl_launch want = img(back);
        if (getenv("VERBOSE_SOLVER"))
            fprintf(stderr, "%s %s k=%d T=%.17g vy %.17g %.17g\n", solver->name, m->law->name, k,
                    T_of(&ea), want.vy, eb.state.vy);
        assert_close_msg(dl_time_diff(eb.state.T, want.T), 0.0, 1e-8, "image T");
        assert_close_msg(eb.state.x, want.x, 1e-8, "image x");
        assert_close_msg(eb.state.vx, want.vx, 1e-8 * (1.0 + fabs(want.vx)), "image vx");
        assert_close_msg(eb.state.vy, want.vy, 1e-8 * (1.0 + fabs(want.vy)), "image vy");
        (void)sx;
    }
}

static void test_symmetries(void **state)
{
    (void)state;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 12345);
    dl_model m;
    model_ratio(&m, 1.047, 1e-14);
    for (int i = 0; i < 6; i++) {
        dl_launch L;
        L.T = dl_time_make(gsl_rng_uniform(r));
        L.x = gsl_rng_uniform(r) - 0.5;
        L.vx = 0.6 * (gsl_rng_uniform(r) - 0.5);
        L.vy = 20.0 + 30.0 * gsl_rng_uniform(r);
        dl_surf sf;
        dl_surface(&m, L.T.frac, L.x, &sf);
        L.y = sf.psi + m.R + 0.5;
        /* sticking, both laws (the classic one mirror-symmetric too) */
        m.shadowing = DL_SHADOW_STICK;
        m.law = &dl_law_classic;
        compare_images(&m, &dl_solver_certified, L, mirror, -1);
        for (int l = 0; l < 2; l++) {
            m.law = l ? &dl_law_classic : &dl_law_paper;
            compare_images(&m, &dl_solver_certified, L, shift1, 1);
            compare_images(&m, &dl_solver_certified, L, shift_half, 1);
        }
        /* the paper's shadowing: the converged model (the paper law's) and
         * the paper solver (both laws) */
        m.shadowing = DL_SHADOW_PAPER;
        m.law = &dl_law_paper;
        compare_images(&m, &dl_solver_certified, L, shift1, 1);
        compare_images(&m, &dl_solver_certified, L, shift_half, 1);
        compare_images(&m, &dl_solver_paper, L, shift1, 1);
        m.law = &dl_law_classic;
        compare_images(&m, &dl_solver_paper, L, shift1, 1);
    }
    gsl_rng_free(r);
}

/* ---- long runs: only the fraction of T enters the arithmetic ---- */

static void test_long_run_phase(void **state)
{
    (void)state;
    dl_model m;
    model_ratio(&m, 1.047, 1e-12);
    dl_launch L = {{0, 0.3}, 0.12, 0.0, 0.05, 30.0};
    dl_surf sf;
    dl_surface(&m, L.T.frac, L.x, &sf);
    L.y = sf.psi + m.R + 1.0;
    dl_launch Lf = L;
    Lf.T.whole = 10000000; /* T = 1e7 + 0.3 */
    dl_sim a, b;
    dl_event ea, eb;
    dl_sim_start_state(&a, &m, &dl_solver_certified, &L);
    dl_sim_start_state(&b, &m, &dl_solver_certified, &Lf);
    for (int k = 0; k < 200; k++) {
        next_ok(&a, &ea);
        next_ok(&b, &eb);
        /* identical arithmetic: identical events, bit for bit */
        assert_true(eb.state.T.whole - ea.state.T.whole == 10000000);
        assert_true(eb.state.T.frac == ea.state.T.frac);
        assert_true(eb.state.x == ea.state.x && eb.state.vy == ea.state.vy);
    }
    /* and the period-1 ball orbit started at T = 1e7 keeps its phase over
     * 4000 impacts (2000 T_F) to 1e-9 turns of the plate.  The orbit is
     * stable, so this checks the time arithmetic at large T (whole periods
     * plus a fraction), not the growth of errors: on a chaotic trajectory
     * no single long run can be compared; the bit-identical check above
     * (gamma/gamma_F = 1.047, a walker) covers that case. */
    dl_model mb;
    model_ball(&mb, 1.3, 0.5, 1e-12);
    const double G1 = M_PI / 3.0, theta = -asin(G1 / 1.3);
    double Ts = 0.5 * (mb.phi + theta / (2.0 * M_PI));
    if (Ts < 0.0)
        Ts += 0.5;
    dl_launch Lb = {{10000000, Ts}, 0.0, 1.3 * cos(theta) + mb.R, 0.0, 4.0 * M_PI * M_PI};
    dl_sim_start_state(&a, &mb, &dl_solver_certified, &Lb);
    for (int k = 1; k <= 4000; k++) {
        next_impact(&a, &ea);
        if (k % 500 == 0) {
            double turns = 2.0 * ea.state.T.frac - mb.phi - theta / (2.0 * M_PI);
            turns -= floor(turns + 0.5);
            assert_close_msg(turns, 0.0, 1e-9, "impact phase after a long run (turns)");
            assert_true(ea.state.T.whole >= 10000000 + k / 2 - 1);
        }
    }
}

/* ---- random states: never NaN, never endless ---- */

/* 30 events from L: each ends in DL_OK with a finite state, or in
 * DL_ENUMERIC/DL_EINVAL with a message (then the run stops).  Time never
 * goes back, and at most 4 events in a row have zero duration (a contact at
 * a launch, its stick, its lift-off): the loop cannot repeat one state.
 * Returns 1 when the run ended in an error. */
static int random_run(const dl_model *m, const dl_launch *L, long *ok)
{
    dl_sim s;
    dl_sim_start_state(&s, m, &dl_solver_certified, L);
    int zero = 0;
    for (int k = 0; k < 30; k++) {
        dl_event ev;
        dl_err err;
        const long w0 = s.cert.work;
        const dl_launch prev = s.cur;
        dl_status st = dl_sim_next(&s, &ev, &err);
        /* bounded work per event: one search and one refinement at most
         * (the caps of dl_certified.c: 2e5 steps + 64 probes, 200
         * iterations + 2 confirmations) */
        assert_true(s.cert.work - w0 <= 200000 + 64 + 400);
        if (st != DL_OK) {
            if (getenv("VERBOSE_SOLVER"))
                fprintf(stderr, "%s\n", err.msg);
            assert_true(st == DL_ENUMERIC || st == DL_EINVAL);
            assert_true(strlen(err.msg) > 10);
            /* 1: the flight outlasts the 4 T_F window (energy pumped in
             * above the Faraday threshold) or the launch is refused; 2:
             * anything else (a failed or unconverged search) */
            return strstr(err.msg, "no event within the window") || strstr(err.msg, "too fast")
                       ? 1 : 2;
        }
        assert_true(isfinite(ev.state.x) && isfinite(ev.state.y) && isfinite(ev.state.vx) &&
                    isfinite(ev.state.vy) && isfinite(ev.state.T.frac));
        const double dT = dl_time_diff(ev.state.T, prev.T);
        assert_true(dT >= 0.0);
        zero = dT > 0.0 ? 0 : zero + 1;
        if (zero > 4)
            fail_msg("no progress: %d zero-length events in a row at T = %.17g", zero,
                     T_of(&ev));
        ++*ok;
    }
    return 0;
}

static void test_random_states(void **state)
{
    (void)state;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 777);
    long ok = 0, failed = 0;
    const int runs = 1200;
    for (int i = 0; i < runs; i++) {
        dl_model m;
        /* tolerances 1e-14 to 1e-2 T_F (log-uniform) */
        model_ratio(&m, 2.0 * gsl_rng_uniform(r), pow(10.0, -14.0 + 12.0 * gsl_rng_uniform(r)));
        m.law = gsl_rng_uniform(r) < 0.5 ? &dl_law_paper : &dl_law_classic;
        if (m.law == &dl_law_classic && gsl_rng_uniform(r) < 0.5) {
            m.e_normal = gsl_rng_uniform(r);
            m.e_tangential = gsl_rng_uniform(r);
        }
        dl_launch L;
        L.T.whole = (int64_t)gsl_rng_uniform_int(r, 10000000);
        L.T.frac = gsl_rng_uniform(r);
        L.x = 200.0 * (gsl_rng_uniform(r) - 0.5);
        L.vx = 10.0 * (gsl_rng_uniform(r) - 0.5);
        L.vy = 400.0 * (gsl_rng_uniform(r) - 0.5); /* flights within the 4 T_F window */
        dl_surf sf;
        dl_surface(&m, L.T.frac, L.x, &sf);
        const double u = gsl_rng_uniform(r);
        if (u < 0.3) {
            /* on the surface (to rounding), leaving it slowly: hops that
             * return within ~tol, the case that once looped for ever */
            L.y = sf.psi + m.R;
            L.vy = sf.psi_T + sf.psi_x * L.vx + 2.0 * gsl_rng_uniform(r);
        } else {
            L.y = 150.0 * gsl_rng_uniform(r) - 50.0;
        }
        const int rc = random_run(&m, &L, &ok);
        failed += rc != 0;
        if (rc == 2)
            fail_msg("run %d: the certified search itself failed (see VERBOSE_SOLVER=1)", i);
    }
    /* the hop-within-tol launch of the regression report, at its tolerance */
    {
        dl_model m;
        model_ratio(&m, 0.17580276820808649, 0.00600805);
        m.law = &dl_law_classic;
        m.e_normal = 0.81732;
        m.e_tangential = 0.981666;
        dl_launch L = {dl_time_make(12.153632354563742), -122.00889010876762,
                       6.7439229874998841, -0.047337161131611363, 7.9439360689166412};
        long ok1 = 0;
        assert_int_equal(random_run(&m, &L, &ok1), 0);
        assert_int_equal(ok1, 30);
    }
    /* non-finite and huge inputs: a clear error (or a finite answer), never
     * NaN, never a hang */
    static const double bad[] = {NAN, INFINITY, -INFINITY, 1e300, -1e300, 1e20, 1e15};
    const size_t n_nonfinite = 3; /* the first three */
    long bad_failed = 0, bad_runs = 0, nonfinite_failed = 0;
    for (size_t b = 0; b < sizeof bad / sizeof bad[0]; b++) {
        for (int field = 0; field < 4; field++) {
            dl_model m;
            model_ratio(&m, 1.047, 1e-10);
            dl_launch L = {dl_time_make(0.25), 0.3, 2.0 + m.R + m.A + m.gamma, 0.1, 5.0};
            double *f[] = {&L.x, &L.y, &L.vx, &L.vy};
            *f[field] = bad[b];
            long ok2 = 0;
            const int failed_run = random_run(&m, &L, &ok2) != 0;
            bad_failed += failed_run;
            nonfinite_failed += b < n_nonfinite && failed_run;
            bad_runs++;
        }
    }
    gsl_rng_free(r);
    if (getenv("VERBOSE_SOLVER"))
        fprintf(stderr, "random states: %ld events, %ld of %d runs failed; bad inputs: %ld of %ld "
                        "failed\n", ok, failed, runs, bad_failed, bad_runs);
    /* most random states simply bounce; the runs that end in an error end
     * with a flight longer than the 4 T_F window: gamma/gamma_F up to 2
     * pumps energy in, and ~1/3 of the runs (32% measured) reach
     * vy > 2 G within 30 events; half would mean a broken search */
    assert_true(ok > (long)runs * 18);
    assert_true(failed <= runs / 2);
    /* every non-finite input is refused (a NaN/inf in any of the 4 fields);
     * the huge finite ones may fail or fly, but never loop or give NaN */
    assert_int_equal(nonfinite_failed, (long)n_nonfinite * 4);
    assert_true(bad_failed >= nonfinite_failed);
}

/* ---- the declared depth covers the gap's rounding ---- */

static void test_depth_scaling(void **state)
{
    (void)state;
    dl_model m;
    model_ratio(&m, 1.047, 1e-12);
    /* a launch near the surface: the floor max(tol, 1e-12) (the rounding
     * bound 2 eps (|y| + |vy| t + G t^2/2 + M0 (1 + 2 pi (1 + f t))) at
     * t = 4 is ~1e-12 for these magnitudes) */
    dl_launch L = {dl_time_make(0.3), 0.2, m.R + 1.0, 0.1, 5.0};
    const double d0 = dl_cert_depth(&m, &L);
    assert_true(d0 >= 1e-12 && d0 < 1e-11);
    /* a launch 1e6 Y up: its height alone rounds by 1e6 eps = 2.2e-10 Y,
     * and the declared depth must say so */
    L.y = 1e6;
    const double d1 = dl_cert_depth(&m, &L);
    assert_true(d1 >= 2.0 * DBL_EPSILON * 1e6);
    assert_true(d1 < 1e-8);
    /* |vx| = 1e13: the phases 2 pi (1 + vx) t round by ~1e-2 turns: the
     * launch is refused with a message, not searched */
    L.y = m.R + 1.0;
    L.vx = 1e13;
    assert_true(dl_cert_depth(&m, &L) > 1e-3);
    dl_sim s;
    dl_event ev;
    dl_err err;
    dl_sim_start_state(&s, &m, &dl_solver_certified, &L);
    assert_int_equal(dl_sim_next(&s, &ev, &err), DL_ENUMERIC);
    assert_non_null(strstr(err.msg, "too fast"));
    assert_true(s.cur.vx == 1e13); /* the state is unchanged */
    /* a tolerance above the rounding is the declared depth */
    model_ratio(&m, 1.047, 1e-6);
    L.vx = 0.1;
    assert_true(dl_cert_depth(&m, &L) == 1e-6);
}

/* ---- the grazing set ---- */

/* Psi along the path X = x + vx t and its time derivatives, from the product
 * form of model.md (independent of the solver's three-sinusoid form). */
static void path_derivs(const dl_model *m, double tau, double x, double vx, double d[3])
{
    const double w = 2.0 * M_PI, c1 = cos(w * tau), s1 = sin(w * tau), cx = cos(w * x),
                 sx = sin(w * x), a2 = w * (2.0 * tau - m->phi), c2 = cos(a2), s2 = sin(a2);
    const double psi = m->A * c1 * cx + m->gamma * c2;
    const double pT = -w * m->A * s1 * cx - 2.0 * w * m->gamma * s2;
    const double px = -w * m->A * c1 * sx;
    const double pTT = -w * w * m->A * c1 * cx - 4.0 * w * w * m->gamma * c2;
    const double pTx = w * w * m->A * s1 * sx;
    const double pxx = -w * w * m->A * c1 * cx;
    d[0] = psi;
    d[1] = pT + vx * px;
    d[2] = pTT + 2.0 * vx * pTx + vx * vx * pxx;
}

typedef struct gctx {
    const dl_model *m;
    const dl_launch *L;
} gctx;

static double gap_fn(double t, void *p)
{
    const gctx *c = p;
    return dl_gap(c->m, c->L, t);
}

/* A launch whose gap has a minimum of -dip at t_g, with no earlier contact;
 * *t_ref is its first root (GSL Brent on dl_gap), *slope |h'| there. */
static int grazing_launch(gsl_rng *r, dl_model *m, double dip, dl_launch *L, double *t_ref,
                          double *slope)
{
    for (int attempt = 0; attempt < 1000; attempt++) {
        m->A = 13.0 * gsl_rng_uniform(r);
        m->gamma = 4.29 + 0.21 * gsl_rng_uniform(r);
        L->T = dl_time_make(gsl_rng_uniform(r));
        L->x = gsl_rng_uniform(r);
        L->vx = gsl_rng_uniform(r) - 0.5;
        const double tg = 0.05 + 0.5 * gsl_rng_uniform(r);
        double d[3];
        path_derivs(m, L->T.frac + tg, L->x + L->vx * tg, L->vx, d);
        const double curv = -m->G - d[2];
        if (curv < 5.0)
            continue; /* not a clear minimum of the gap */
        L->vy = d[1] + m->G * tg;
        L->y = d[0] + m->R - dip - L->vy * tg + 0.5 * m->G * tg * tg;
        double lo = tg - 3.0 * sqrt(2.0 * dip / curv);
        if (lo <= 0.0 || dl_gap(m, L, lo) <= 0.0)
            continue;
        int clear = 1;
        for (int j = 0; j <= 4000 && clear; j++) {
            const double t = lo * j / 4000.0, g = dl_gap(m, L, t);
            clear = g > 0.0 && (t > tg - 0.05 || g > 1e-3);
        }
        if (!clear)
            continue;
        gctx c = {m, L};
        gsl_function F = {gap_fn, &c};
        gsl_root_fsolver *s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
        gsl_root_fsolver_set(s, &F, lo, tg);
        int st = GSL_CONTINUE;
        for (int it = 0; it < 200 && st == GSL_CONTINUE; it++) {
            gsl_root_fsolver_iterate(s);
            st = gsl_root_test_interval(gsl_root_fsolver_x_lower(s), gsl_root_fsolver_x_upper(s),
                                        1e-15, 0.0);
        }
        *t_ref = gsl_root_fsolver_root(s);
        gsl_root_fsolver_free(s);
        *slope = sqrt(2.0 * dip * curv);
        return 1;
    }
    return 0;
}

static void test_grazing_set(void **state)
{
    (void)state;
    gsl_set_error_handler_off();
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 2026);
    dl_model m;
    /* the model's own tolerance (1e-4) must not leak into the explicit
     * depth and tol of dl_cert_contact (it once did: dips below 1e-4
     * were skipped) */
    model_ratio(&m, 1.047, 1e-4);
    const double tols[] = {1e-6, 1e-9, 1e-12};
    long paper_missed = 0, shallow = 0;
    for (int e = -12; e <= -2; e++) {
        for (int i = 0; i < 30; i++) {
            const double dip = 2.0 * pow(10.0, e) * (1.0 + gsl_rng_uniform(r));
            dl_launch L;
            double t_ref = 0.0, slope = 1.0;
            assert_true(grazing_launch(r, &m, dip, &L, &t_ref, &slope));
            for (int k = 0; k < 3; k++) {
                /* as declared: the tolerance, 1e-12 or the gap's rounding */
                dl_model mk = m;
                mk.solver_tol = tols[k];
                const double dr = dl_cert_depth(&mk, &L);
                const double depth = tols[k] > dr ? tols[k] : dr;
                double t;
                dl_verdict v = dl_cert_contact(&m, &L, 0.0, 4.0, depth, tols[k], &t, NULL);
                if (dip <= depth)
                    continue; /* may be skipped by contract */
                if (v != DL_CONTACT_HIT || fabs(t - t_ref) > 1e-3)
                    fail_msg("certified (tol %g) skipped a dip of %.3g: verdict %d, t = %.17g, "
                             "contact at %.17g", tols[k], dip, (int)v, t, t_ref);
                /* the reference itself is uncertain by dl_gap's rounding
                 * (~1e-14 Y) over the slope at the root */
                const double allow = tols[k] + 2e-14 / slope;
                assert_close_msg(t, t_ref, allow, "certified contact time vs the reference");
                /* the refinement's contract: the root bracketed within tol
                 * around t (the gap above the surface tol before it, at or
                 * below it tol after, to the gap's rounding 1e-14 Y) */
                if (dl_gap(&m, &L, t - tols[k]) < -1e-14 || dl_gap(&m, &L, t + tols[k]) > 1e-14)
                    fail_msg("tol %g: the contact at %.17g is not bracketed within tol", tols[k],
                             t);
            }
            /* paper mode at dt = 1e-3: its misses are counted (a miss is a
             * contact found far from the dip, later) */
            double tp;
            m.params.dt_TF = 1e-3;
            dl_verdict vp = dl_solver_paper.first_contact(&m, &L, 0.0, &tp);
            if (vp == DL_CONTACT_NONE || fabs(tp - t_ref) > 1e-2)
                paper_missed++;
            shallow += dip < 1e-6;
        }
    }
    gsl_rng_free(r);
    /* the harness detects misses: paper mode skips most dips below 1e-6 Y
     * (a dip of depth d lasts ~2 sqrt(2 d / h'') << 1e-3) */
    assert_true(paper_missed > shallow / 2);
}

/* A random launch from the surface (phase, x in [0, 1), vx in [-0.5, 0.5])
 * leaving it at a rate drawn in [rise_lo, rise_hi] Y/T_F. */
static dl_launch surface_launch(gsl_rng *r, const dl_model *m, double rise_lo, double rise_hi)
{
    dl_launch L;
    L.T = dl_time_make(gsl_rng_uniform(r));
    L.x = gsl_rng_uniform(r);
    L.vx = gsl_rng_uniform(r) - 0.5;
    dl_surf sf;
    dl_surface(m, L.T.frac, L.x, &sf);
    L.y = sf.psi + m->R;
    L.vy = sf.psi_T + sf.psi_x * L.vx + rise_lo + (rise_hi - rise_lo) * gsl_rng_uniform(r);
    return L;
}

/* ---- the Taylor-model fast path does the work ----
 * Work counts, not times: on launches from the surface at gamma/gamma_F =
 * 1.047 (A* = 12.9) the fast path needs ~3 gap evaluations per search
 * (measured 3.05 at tol 1e-10); the cubic-bound steps alone needed 10-12.
 * More than 5 on average means the fast path silently falls back.  The
 * contacts must still be the reference's (the grazing set checks misses). */
static void test_fast_path_work(void **state)
{
    (void)state;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 4242);
    dl_model m;
    model_ratio(&m, 1.047, 1e-10);
    const int n = 2000;
    long work = 0, hits = 0;
    for (int i = 0; i < n; i++) {
        const dl_launch L = surface_launch(r, &m, 1.0, 60.0);
        double t;
        const double depth = dl_cert_depth(&m, &L);
        hits += dl_cert_contact(&m, &L, 0.0, 4.0, depth, 1e-10, &t, &work) == DL_CONTACT_HIT;
    }
    gsl_rng_free(r);
    if (getenv("VERBOSE_SOLVER"))
        fprintf(stderr, "fast path: %.2f evaluations per search, %ld of %d hit\n",
                (double)work / n, hits, n);
    assert_true(hits > n * 9 / 10);
    assert_true((double)work / n <= 5.0);
}

/* ---- cases from the review of the fast path ---- */

/* The first sign change of dl_gap on a grid of step h from 0 (a reference
 * sharing no code with the solver's search), or -1. */
static double first_sign_change(const dl_model *m, const dl_launch *L, double h, double t_max)
{
    double prev = dl_gap(m, L, 0.0);
    for (double t = h; t <= t_max; t += h) {
        const double g = dl_gap(m, L, t);
        if (prev > 0.0 && g <= 0.0)
            return t;
        prev = g;
    }
    return -1.0;
}

static void test_review_cases(void **state)
{
    (void)state;
    /* (1) The bath accelerating at exactly g (gamma* = 1, A* = 0): G +
     * Psi'' touches 0 once a bath period without going below, the gap after
     * such a "lift-off" is concave and its computed value +1e-33 Y.  That
     * once became a hop and a landing with zero normal speed, a "Weber
     * number 0" error; the droplet must ride on instead. */
    {
        dl_params p;
        dl_err err;
        dl_params_default(&p);
        p.threshold_g = 1.0;
        p.gamma_ratio = 1.0;
        dl_model m;
        assert_int_equal(dl_model_init(&m, &p, &err), DL_OK);
        assert_true(m.A == 0.0 && fabs(m.gamma - 1.0) < 1e-15);
        dl_sim s;
        dl_event ev;
        dl_sim_start(&s, &m, &dl_solver_certified, 0.37, dl_time_make(0.0));
        dl_status st;
        while ((st = dl_sim_next(&s, &ev, &err)) == DL_OK && dl_time_to_double(ev.state.T) < 80.0)
            ;
        if (st != DL_OK)
            fail_msg("gamma* = 1: %s", err.msg);
    }
    /* (2) Launches on the surface whose computed rate into it (-6.5e-13 and
     * -3.6e-15 Y/T_F) is rounding: the gap first rises (to 3.5e-12 Y),
     * then its first root at 3.78e-5 (1.05e-4) T_F starts a real contact.
     * They were once reported at t = 0. */
    {
        static const double cases[2][7] = {
            {10.451834679348394, 4.4574893182679078, 0.21477342808107289, -0.023876898922026157,
             9.923217081403152, -1.3309094691649079, -10.479687542023228},
            {3.8049988064449281, 4.3516139568435026, 0.77784307322831903, 2.3984254114329815,
             10.066867122008468, -1.6823490262031555, 19.592120695022771}};
        for (int i = 0; i < 2; i++) {
            dl_model m;
            model_ratio(&m, 1.047, 1e-6);
            m.A = cases[i][0];
            m.gamma = cases[i][1];
            dl_launch L = {dl_time_make(cases[i][2]), cases[i][3], cases[i][4], cases[i][5],
                           cases[i][6]};
            const double h = 5e-8; /* the grid: its step bounds the reference's error */
            const double t_ref = first_sign_change(&m, &L, h, 2e-3);
            assert_true(t_ref > 1e-5);
            const double dr = dl_cert_depth(&m, &L), depth = dr > 1e-6 ? dr : 1e-6;
            double t;
            assert_int_equal(dl_cert_contact(&m, &L, 0.0, 4.0, depth, 1e-6, &t, NULL),
                             DL_CONTACT_HIT);
            assert_close_msg(t, t_ref, 1e-6 + h,
                             "first root after a launch within rounding of the surface");
        }
    }
    /* (3) The search's bounds assume the drag-free parabola and the
     * vertical offset: with either variant it refuses rather than answer. */
    {
        dl_model m;
        model_ratio(&m, 1.047, 1e-10);
        dl_launch L = {dl_time_make(0.25), 0.3, 2.0 + m.R + m.A + m.gamma, 0.1, 5.0};
        double t;
        m.drag = 0.0278;
        assert_int_equal(dl_cert_contact(&m, &L, 0.0, 4.0, 1e-10, 1e-10, &t, NULL),
                         DL_CONTACT_FAILED);
        m.drag = 0.0;
        m.normal_offset = 1;
        assert_int_equal(dl_cert_contact(&m, &L, 0.0, 4.0, 1e-10, 1e-10, &t, NULL),
                         DL_CONTACT_FAILED);
        m.normal_offset = 0;
        assert_int_equal(dl_cert_contact(&m, &L, 0.0, 4.0, 1e-10, 1e-10, &t, NULL),
                         DL_CONTACT_HIT);
        /* paper mode on a non-finite launch: a failure, once "no contact" */
        L.x = NAN;
        assert_int_equal(dl_solver_paper.first_contact(&m, &L, 0.0, &t), DL_CONTACT_FAILED);
    }
}

/* A short hop off the surface (rising at 1-3 Y/T_F, landing within 0.05
 * T_F) is predicted from the launch's own model: the launch and one probe,
 * or the launch alone when its model finishes the root (1.84 evaluations a
 * search on this set; 2.40 before the prediction, when a step came first).
 * Each contact is checked against the first sign change of dl_gap on a
 * 1e-5 T_F grid. */
static void test_short_hop_work(void **state)
{
    (void)state;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 977);
    dl_model m;
    model_ratio(&m, 1.047, 1e-10);
    const int n = 300;
    const double h = 1e-5;
    long work = 0;
    int done = 0;
    while (done < n) {
        const dl_launch L = surface_launch(r, &m, 1.0, 3.0);
        const double ts = first_sign_change(&m, &L, h, 0.05);
        if (ts < 0.0)
            continue; /* a longer flight: not a short hop */
        double t;
        long w1 = 0;
        const double depth = dl_cert_depth(&m, &L);
        assert_int_equal(dl_cert_contact(&m, &L, 0.0, 4.0, depth, 1e-10, &t, &w1),
                         DL_CONTACT_HIT);
        /* in the grid interval before the sign change, to the solver's
         * tolerance 1e-10 and a margin for the grid's own rounding */
        assert_true(t > ts - h - 1e-9 && t <= ts + 1e-9);
        work += w1;
        done++;
    }
    gsl_rng_free(r);
    if (getenv("VERBOSE_SOLVER"))
        fprintf(stderr, "short hops: %.2f evaluations per search\n", (double)work / n);
    assert_true((double)work / n <= 2.2);
}

/* Each event's new launch takes the trigonometry its search evaluated
 * (rotated to the event's stored time and x) instead of evaluating it
 * again.  Along certified trajectories every impact must equal the law
 * evaluated afresh from the previous launch, and every stick and lift-off
 * sit on the surface moving with it, also a million wavelengths out, where
 * the stored x's own rounding (1e-10) would show if the phase followed the
 * exact path instead.  The carried phases differ from fresh ones by
 * rounding (~1e-16 relative), which the law maps to ~1e-13 at most here;
 * 1e-10 is far below what a wrong rotation would give (the phase moves
 * ~1e-3 over a probe's offset). */
static void test_carried_trigonometry(void **state)
{
    (void)state;
    const double ratios[] = {1.0, 1.047, 1.2};
    long impacts = 0, rides = 0;
    for (size_t g = 0; g < sizeof ratios / sizeof ratios[0]; g++) {
        dl_model m;
        model_ratio(&m, ratios[g], 1e-10);
        for (int k = 0; k < 6; k++) {
            dl_sim s;
            dl_event ev;
            dl_err err;
            /* half of the starts a million wavelengths out */
            const double x0 = 0.13 + 0.17 * k + (k % 2 ? 1e6 : 0.0);
            dl_sim_start(&s, &m, &dl_solver_certified, x0, dl_time_make(0.0));
            dl_launch prev = s.cur;
            while (dl_sim_next(&s, &ev, &err) == DL_OK &&
                   dl_time_to_double(ev.state.T) < 60.0) {
                if (ev.kind == DL_EV_IMPACT || ev.kind == DL_EV_FIRST_IMPACT) {
                    dl_impact imp;
                    assert_int_equal(dl_model_impact(&m, &prev, ev.t_flight,
                                                     ev.kind == DL_EV_FIRST_IMPACT, &imp, &err),
                                     DL_OK);
                    assert_true(fabs(imp.out.vx - ev.state.vx) <= 1e-10 * (1.0 + fabs(imp.out.vx)));
                    assert_true(fabs(imp.out.vy - ev.state.vy) <= 1e-10 * (1.0 + fabs(imp.out.vy)));
                    assert_true(fabs(imp.out.y - ev.state.y) <= 1e-10 * (1.0 + fabs(imp.out.y)));
                    impacts++;
                } else if (ev.kind == DL_EV_STICK || ev.kind == DL_EV_LIFTOFF) {
                    dl_surf sf;
                    dl_surface(&m, ev.state.T.frac, ev.state.x, &sf);
                    assert_true(fabs(ev.state.y - (sf.psi + m.R)) <= 1e-10);
                    assert_true(fabs(ev.state.vy - (sf.psi_T + sf.psi_x * ev.state.vx)) <= 1e-10);
                    rides++;
                }
                prev = ev.state;
            }
        }
    }
    assert_true(impacts > 500 && rides > 300);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_paper_vectors),
        cmocka_unit_test(test_extremes),
        cmocka_unit_test(test_antinode_stays),
        cmocka_unit_test(test_node_moves_mirror),
        cmocka_unit_test(test_symmetries),
        cmocka_unit_test(test_long_run_phase),
        cmocka_unit_test(test_random_states),
        cmocka_unit_test(test_depth_scaling),
        cmocka_unit_test(test_grazing_set),
        cmocka_unit_test(test_fast_path_work),
        cmocka_unit_test(test_short_hop_work),
        cmocka_unit_test(test_carried_trigonometry),
        cmocka_unit_test(test_review_cases),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
