/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_limit.h"
#include "dl_certified.h"
#include "dl_turns.h"
#include "dl_sim_impl.h"

#include <float.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_poly.h>
#include <math.h>
#include <string.h>

/* f(tau) = G + Psi_TT(tau, x) with cx = cos 2 pi x, and its derivative. */
static double vertical_criterion(const dl_model *m, double tau, double cx, double *deriv)
{
    double s1, c1;
    dl_sincos_turns(tau, &s1, &c1);
    const double c4 = c1 * c1 - s1 * s1, s4 = 2.0 * s1 * c1;
    const double c2 = c4 * m->cos_phi + s4 * m->sin_phi;
    const double s2 = s4 * m->cos_phi - c4 * m->sin_phi;
    const double a = DL_TWO_PI * DL_TWO_PI * m->A * cx, b = 4.0 * DL_TWO_PI * DL_TWO_PI * m->gamma;
    if (deriv)
        *deriv = DL_TWO_PI * a * s1 + 2.0 * DL_TWO_PI * b * s2;
    return m->G - a * c1 - b * c2;
}

/* The first tau' >= tau0 (as tau0 + delta, delta in [0, 1)) at which
 * f = G + Psi_TT(., x) turns negative; 0 when f >= 0 over a whole period.
 * With u = tan(pi tau), f (1 + u^2)^2 is a real quartic in u whose real
 * roots are all the zeros of f in a period (tau = 1/2, u = infinity, is
 * checked on its own); each is polished by Newton steps on f itself. */
static int vertical_liftoff(const dl_model *m, double tau0, double cx, double *delta)
{
    if (vertical_criterion(m, tau0, cx, NULL) < 0.0) {
        *delta = 0.0;
        return 1;
    }
    const double a = DL_TWO_PI * DL_TWO_PI * m->A * cx, b = 4.0 * DL_TWO_PI * DL_TWO_PI * m->gamma;
    const double cp = m->cos_phi, sp = m->sin_phi, G = m->G;
    double coef[5] = {G - a - b * cp, -4.0 * b * sp, 2.0 * G + 6.0 * b * cp, 4.0 * b * sp,
                      G + a - b * cp};
    double roots[8 + 1]; /* up to 4 from the quartic, tau = 1/2, spare */
    int n = 0;
    int deg = 4;
    while (deg > 0 && coef[deg] == 0.0)
        deg--;
    if (deg > 0) {
        double z[8];
        gsl_poly_complex_workspace *w = gsl_poly_complex_workspace_alloc((size_t)deg + 1);
        gsl_error_handler_t *old = gsl_set_error_handler_off();
        const int rc = w ? gsl_poly_complex_solve(coef, (size_t)deg + 1, w, z) : GSL_ENOMEM;
        gsl_set_error_handler(old);
        gsl_poly_complex_workspace_free(w);
        if (rc == GSL_SUCCESS)
            for (int i = 0; i < deg; i++) {
                /* a nearly real pair stands for a tangency or two close
                 * roots: keep its real part, Newton and the sign test
                 * below decide */
                if (fabs(z[2 * i + 1]) <= 1e-6 * (1.0 + fabs(z[2 * i])))
                    roots[n++] = atan(z[2 * i]) / M_PI;
            }
    }
    roots[n++] = 0.5;
    int found = 0;
    double best = 2.0;
    for (int i = 0; i < n; i++) {
        double r = roots[i];
        for (int it = 0; it < 8; it++) {
            double d, f = vertical_criterion(m, r, cx, &d);
            if (!(fabs(d) > 0.0))
                break;
            double step = f / d;
            if (!(fabs(step) < 0.05))
                break; /* far from a root: keep r, the sign test decides */
            r -= step;
            if (fabs(step) < 1e-16)
                break;
        }
        double dl = r - tau0;
        dl -= floor(dl);
        if (dl >= 1.0)
            dl = 0.0;
        /* a crossing into f < 0 (a tangency from above is no lift-off) */
        const double probe = 1e-9;
        if (vertical_criterion(m, tau0 + dl + probe, cx, NULL) < 0.0 && dl < best) {
            best = dl;
            found = 1;
        }
    }
    if (found)
        *delta = best;
    return found;
}

int dl_limit_liftoff(const dl_model *m, dl_time T0, double x, double vx, dl_time *T_L)
{
    double sx, cx;
    dl_sincos_turns(x, &sx, &cx);
    /* s(T) = vx Psi_x(T, x) = K cos 2 pi T */
    const double K = -DL_TWO_PI * m->A * vx * sx;
    if (K != 0.0) {
        double s1, c1;
        dl_sincos_turns(T0.frac, &s1, &c1);
        if (K * c1 > 0.0) {
            *T_L = T0;
            return 1;
        }
        /* cos 2 pi T takes the sign of K from frac 3/4 (K > 0) or 1/4 on;
         * these quarter turns are exact, so cos vanishes there exactly */
        const double q = K > 0.0 ? 0.75 : 0.25;
        dl_time t = T0;
        if (T0.frac > q)
            t.whole += 1;
        t.frac = q;
        *T_L = t;
        return 1;
    }
    double delta;
    if (!vertical_liftoff(m, T0.frac, cx, &delta))
        return 0;
    *T_L = dl_time_add(T0, delta);
    return 1;
}

double dl_limit_path_curvature(const dl_model *m, dl_time T, double x, double vx)
{
    double sx, cx, s1, c1;
    dl_sincos_turns(x, &sx, &cx);
    dl_sincos_turns(T.frac, &s1, &c1);
    const double w2 = DL_TWO_PI * DL_TWO_PI;
    const double psi_Tx = w2 * m->A * s1 * sx, psi_xx = -w2 * m->A * c1 * cx;
    return vertical_criterion(m, T.frac, cx, NULL) + 2.0 * vx * psi_Tx + vx * vx * psi_xx;
}

/* The droplet on the surface at T, x frozen, with the kept vx: the ride's
 * state (vx = 0: the position does not move while it rides). */
static dl_launch ride_state(const dl_model *m, dl_time T, double x, double vx, int riding)
{
    dl_surf sf;
    dl_surface(m, T.frac, x, &sf);
    dl_launch n = {.T = T, .x = x, .y = sf.psi + m->R, .vx = riding ? 0.0 : vx};
    n.vy = sf.psi_T + sf.psi_x * vx;
    return n;
}

static dl_status limit_failed(const dl_sim *s, const char *what, dl_err *err)
{
    return dl_fail(err, DL_ENUMERIC,
                   "%s solver (converged paper model): %s after T = %.17g, x = %.17g, y = %.17g, "
                   "vx = %.17g, vy = %.17g",
                   s->solver->name, what, dl_time_to_double(s->cur.T), s->cur.x, s->cur.y,
                   s->cur.vx, s->cur.vy);
}

/* Gap rate (Y/T_F) at t after L: vy - G t - dPsi/dt along the path. */
static double gap_rate(const dl_model *m, const dl_launch *L, double t)
{
    dl_surf sf;
    dl_gap_surface(m, L, t, &sf);
    return L->vy - m->G * t - (sf.psi_T + sf.psi_x * L->vx);
}

/* After an impact: where the new launch goes.  The law's shadowing test
 * compares v_y with the surface's rate along the *incoming* path; the
 * author's first step then looks along the new one.  So the new launch's
 * own rate w = v_y - (Psi_T + Psi_x v_x) decides: w < 0 goes into the
 * surface (a ride if the law said shadow; otherwise the next search meets
 * the surface at its first step and its bisection closes onto dt/2: an
 * impact at once), w > 0 flies (a shadowing that ends at its first step),
 * w = 0 goes by the curvature. */
static dl_phase after_impact(const dl_model *m, const dl_launch *L, int shadow)
{
    const double w = gap_rate(m, L, 0.0);
    const int into = w < 0.0 || (w == 0.0 && dl_limit_path_curvature(m, L->T, L->x, L->vx) > 0.0);
    if (!into)
        return DL_PHASE_FLIGHT;
    return shadow ? DL_PHASE_SHADOW : DL_PHASE_SETTLING;
}

static dl_status impact(dl_sim *s, double t_star, int first, dl_event *ev, dl_err *err)
{
    dl_status st = dl_sim_impact(s, t_star, first, ev, err);
    if (st != DL_OK)
        return st;
    /* the first impact never shadows, but its rebound too may go into the
     * surface along its own path: then an impact at once */
    s->phase = after_impact(s->m, &s->cur, ev->shadow_start);
    return DL_OK;
}

static dl_status limit_step(dl_sim *s, dl_event *ev, dl_err *err)
{
    const dl_model *m = s->m;
    memset(ev, 0, sizeof *ev);
    switch (s->phase) {
    case DL_PHASE_SHADOW: {
        /* the impact's rebound goes into the surface: it rides from here */
        const double vx = s->cur.vx;
        dl_launch n = ride_state(m, s->cur.T, s->cur.x, vx, 1);
        ev->kind = DL_EV_STICK;
        ev->state = n;
        ev->vx_kept = vx;
        s->cur = n;
        s->ex.ride_vx = vx;
        s->phase = DL_PHASE_STUCK;
        s->ex.sticks++;
        return DL_OK;
    }
    case DL_PHASE_STUCK: {
        const double vx = s->ex.ride_vx, x = s->cur.x;
        dl_time T_L;
        if (!dl_limit_liftoff(m, s->cur.T, x, vx, &T_L) ||
            dl_time_diff(T_L, s->cur.T) > m->max_flight) {
            /* still riding after the window: report the ride, go on */
            dl_launch n = ride_state(m, dl_time_add(s->cur.T, m->max_flight), x, vx, 1);
            ev->kind = DL_EV_STICK;
            ev->state = n;
            ev->t_flight = m->max_flight;
            ev->vx_kept = vx;
            s->cur = n;
            return DL_OK;
        }
        dl_launch n = ride_state(m, T_L, x, vx, 0);
        ev->kind = DL_EV_LIFTOFF;
        ev->state = n;
        ev->t_flight = dl_time_diff(T_L, s->cur.T);
        s->cur = n;
        s->ex.liftoffs++;
        /* A tangential launch under a surface that curves up faster than
         * the droplet falls lands at once: a grazing impact.  A lift-off
         * on the vertical criterion (K = 0) has zero curvature by
         * construction, so a margin (1e-9 G, far above its rounding) keeps
         * that one a flight: it separates at third order. */
        s->phase = dl_limit_path_curvature(m, T_L, x, vx) > 1e-9 * m->G ? DL_PHASE_SETTLING
                                                                         : DL_PHASE_FLIGHT;
        s->t_from = 0.0;
        s->ex.lifted = 1;
        return DL_OK;
    }
    case DL_PHASE_SETTLING: /* an impact at once: a graze after a lift-off, or a
                               rebound whose own path goes into the surface */
        s->ex.lifted = 0;
        return impact(s, 0.0, 0, ev, err);
    case DL_PHASE_FIRST:
    case DL_PHASE_FLIGHT:
        break;
    }
    /* A flight: the first contact, exactly (the dt -> 0 limit of the fixed
     * steps and their bisection finds the first crossing). */
    const int first = s->phase == DL_PHASE_FIRST;
    /* the declared depth is max(the solver's floor, the gap's rounding):
     * only a rounding above DL_CERTIFIED_DEPTH_REFUSE refuses the launch, as
     * the certified solver's own loop does */
    const double depth = dl_cert_depth(m, &s->cur);
    if (!(depth <= DL_CERTIFIED_DEPTH_REFUSE || depth <= s->solver->depth_threshold(m)))
        return limit_failed(s, "the launch is too fast for a certified search", err);
    double t_from = s->t_from;
    for (int tries = 0;; tries++) {
        double t_hit;
        long work = 0;
        dl_verdict v = dl_cert_contact(m, &s->cur, t_from, m->max_flight - t_from, depth,
                                            m->solver_tol, &t_hit, &work);
        s->cert.work += work;
        if (v != DL_CONTACT_HIT)
            return limit_failed(s, v == DL_CONTACT_NONE ? "no contact within the flight window"
                                                        : "the contact search failed",
                                err);
        /* After a tangential lift-off the gap starts at zero with zero rate
         * (and curvature <= 0 by the test above): a 'contact' at once
         * without an approach is the launch's own rounding, not a landing. */
        const double w_rnd = 64.0 * DBL_EPSILON *
                             (fabs(s->cur.vy) + m->G * t_hit + (m->A + 4.0 * m->gamma) * 8.0 * M_PI);
        if (!first && s->ex.lifted && t_hit < 1e-6 && !(-gap_rate(m, &s->cur, t_hit) > w_rnd) &&
            tries < 16) {
            t_from = 2.0 * t_hit + 1e-12;
            continue;
        }
        if (first && s->t_from == 0.0 && dl_gap(m, &s->cur, 0.0) < 0.0)
            s->unconverged++; /* a start inside the bath, as paper mode counts it */
        s->ex.lifted = 0;
        return impact(s, t_hit, first, ev, err);
    }
}

/* Events of (next to) zero duration in a row allowed: an impact into the
 * surface, its ride's start and an instant lift-off, a grazing impact, and
 * so on; each graze scales |v_x| by at most C_T <= 0.8, so a cascade ends
 * within a few tens of events.  Flights below 1e-12 T_F count too: a
 * collapse of hops in time would otherwise run on for ever. */
#define MAX_ZERO_RUN 200

dl_status dl_limit_next(dl_sim *s, dl_event *ev, dl_err *err)
{
    const dl_sim_mark keep = dl_sim_mark_save(s); /* unchanged after a failure */
    dl_status st = limit_step(s, ev, err);
    if (st != DL_OK) {
        dl_sim_mark_restore(s, &keep);
        return st;
    }
    if (ev->t_flight > 1e-12) {
        s->ex.zero_run = 0;
    } else if (++s->ex.zero_run > MAX_ZERO_RUN) {
        dl_sim_mark_restore(s, &keep);
        return dl_fail(err, DL_ENUMERIC,
                       "converged paper model: no progress: %d events shorter than 1e-12 T_F in a "
                       "row at "
                       "T = %.17g, x = %.17g",
                       MAX_ZERO_RUN, dl_time_to_double(s->cur.T), s->cur.x);
    }
    return DL_OK;
}
