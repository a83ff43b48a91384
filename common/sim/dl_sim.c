/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_sim.h"
#include "dl_certified.h"
#include "dl_turns.h"

#include "dl_limit.h"
#include "dl_named.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static dl_verdict paper_bisect(const dl_model *m, const dl_launch *L, double lo, double hi,
                               double *t_hit)
{
    for (long i = 0; i < m->max_halvings; i++) {
        double mid = 0.5 * (lo + hi);
        double h = dl_gap(m, L, mid);
        if (fabs(h) < m->tol) {
            *t_hit = mid;
            return DL_CONTACT_HIT;
        }
        /* Once the midpoint stops moving, further halvings repeat it: the
         * author's loop would run out its halvings and keep this point. */
        if (mid <= lo || mid >= hi) {
            *t_hit = mid;
            return DL_CONTACT_UNCONVERGED;
        }
        if (h > 0.0)
            lo = mid;
        else
            hi = mid;
    }
    *t_hit = 0.5 * (lo + hi);
    return DL_CONTACT_UNCONVERGED;
}

static dl_verdict paper_first_contact(const dl_model *m, const dl_launch *L, double t_from,
                                      double *t_hit)
{
    /* Steps are k dt (not a running sum), as the author's t = 0:dt:4. */
    long k = lround(t_from / m->params.dt_TF) + 1;
    long k_max = (long)floor(m->max_flight / m->params.dt_TF + 1e-9);
    dl_stepper st;
    dl_stepper_init(&st, m, L, m->params.dt_TF, k);
    for (; k <= k_max; k++, dl_stepper_advance(&st)) {
        double t = (double)k * m->params.dt_TF;
        double g = dl_stepper_gap(&st);
        if (fabs(g) < m->stepper_trust) /* too close to call by recurrence */
            g = dl_gap(m, L, t);
        if (isnan(g)) /* a non-finite launch: a failure, not "no contact" */
            return DL_CONTACT_FAILED;
        if (g <= 0.0)
            return paper_bisect(m, L, t - m->params.dt_TF, t, t_hit);
    }
    return DL_CONTACT_NONE;
}

const dl_solver dl_solver_paper = {"paper", paper_first_contact, 1, NULL,
                                   DL_SOLVER_STEPPED | DL_SOLVER_VARIANTS};

static const dl_solver *const solvers[] = {&dl_solver_paper, &dl_solver_certified};

const dl_solver *dl_solver_find(const char *name)
{
    return dl_named_find((const void *const *)solvers, sizeof solvers / sizeof solvers[0], name);
}

void dl_solver_list(char *buf, size_t size)
{
    dl_named_list((const void *const *)solvers, sizeof solvers / sizeof solvers[0], buf, size);
}

void dl_sim_start(dl_sim *s, const dl_model *m, const dl_solver *solver, double x0, dl_time T0)
{
    memset(s, 0, sizeof *s);
    s->m = m;
    s->solver = solver ? solver : &dl_solver_paper;
    s->cur = dl_initial_launch(m, x0, T0);
    s->phase = DL_PHASE_FIRST;
    s->t_from = 0.0;
    s->refusal = dl_solver_refuses(s->solver, m);
}

void dl_sim_start_state(dl_sim *s, const dl_model *m, const dl_solver *solver,
                        const dl_launch *L)
{
    memset(s, 0, sizeof *s);
    s->m = m;
    s->solver = solver ? solver : &dl_solver_paper;
    s->cur = *L;
    s->phase = DL_PHASE_FLIGHT;
    s->t_from = 0.0;
    s->refusal = dl_solver_refuses(s->solver, m);
}

static dl_status search_failed(const dl_sim *s, dl_verdict v, dl_err *err)
{
    return dl_fail(err, DL_ENUMERIC,
                   "%s solver: %s after the launch at T = %.17g, x = %.17g, y = %.17g, "
                   "vx = %.17g, vy = %.17g",
                   s->solver->name,
                   v == DL_CONTACT_NONE ? "no contact within the flight window"
                   : v == DL_CONTACT_UNCONVERGED
                       ? "the bisection did not reach |gap| < tolerance_Y within max_halvings "
                         "(raise [numerics] tolerance_Y)"
                       : "the contact search failed",
                   dl_time_to_double(s->cur.T), s->cur.x, s->cur.y, s->cur.vx, s->cur.vy);
}

void dl_event_from_impact(dl_event *ev, const dl_impact *imp, double t_flight, int first)
{
    ev->kind = first ? DL_EV_FIRST_IMPACT : DL_EV_IMPACT;
    ev->state = imp->out;
    ev->t_flight = t_flight;
    ev->We = imp->We;
    ev->C_N = imp->C_N;
    ev->C_T = imp->C_T;
}

dl_status dl_sim_impact(dl_sim *s, double t_star, int first, dl_event *ev, dl_err *err)
{
    dl_impact imp;
    dl_status st = dl_model_impact(s->m, &s->cur, t_star, first, &imp, err);
    if (st != DL_OK)
        return st;
    dl_event_from_impact(ev, &imp, t_star, first);
    ev->shadow_start = imp.shadow;
    s->cur = imp.out;
    s->phase = imp.shadow ? DL_PHASE_SHADOW : DL_PHASE_FLIGHT;
    s->t_from = 0.0;
    s->impacts++;
    return DL_OK;
}

dl_refusal dl_solver_refusal(unsigned caps, dl_shadow_kind shadowing, int paper_law,
                             unsigned variant)
{
    /* The exact searches' bounds assume the parabola and the vertical offset:
     * refuse rather than certify the wrong flight. */
    if (!(caps & DL_SOLVER_VARIANTS) && (variant & DL_VARIANT_DRAG))
        return DL_REFUSE_DRAG;
    if (!(caps & DL_SOLVER_VARIANTS) && (variant & DL_VARIANT_OFFSET))
        return DL_REFUSE_OFFSET;
    switch (shadowing) {
    case DL_SHADOW_STICK:
        return caps & DL_SOLVER_EXACT ? DL_COMPUTES : DL_REFUSE_STICK_EXACT;
    case DL_SHADOW_MOVING:
        return caps & DL_SOLVER_STEPPED ? DL_COMPUTES : DL_REFUSE_MOVING_STEPPED;
    case DL_SHADOW_PAPER:
        /* The converged model is derived for the author's law, whose
         * rebounds into the surface shadow.  The classic law never shadows:
         * its chatter is an inelastic collapse (infinitely many hops in a
         * finite time) whose dt -> 0 limit is the summed settling of
         * shadowing = stick. */
        return (caps & DL_SOLVER_STEPPED) || paper_law ? DL_COMPUTES : DL_REFUSE_CONVERGED_LAW;
    }
    return DL_COMPUTES;
}

dl_refusal dl_solver_refuses(const dl_solver *solver, const dl_model *m)
{
    return dl_solver_refusal(solver->caps, m->shadowing, !m->law || m->law == &dl_law_paper,
                             (m->drag != 0.0 ? DL_VARIANT_DRAG : 0u) |
                                 (m->normal_offset ? DL_VARIANT_OFFSET : 0u));
}

const char *dl_refusal_reason(dl_refusal r)
{
    switch (r) {
    case DL_COMPUTES:
        return "";
    case DL_REFUSE_DRAG:
        return "Stokes drag in flight needs the paper solver (the certified search's bounds "
               "assume the drag-free parabola)";
    case DL_REFUSE_OFFSET:
        return "the normal radius offset needs the paper solver (the certified search's bounds "
               "assume the vertical offset)";
    case DL_REFUSE_STICK_EXACT:
        return "shadowing = stick (analytic sticking) needs an exact contact search (the "
               "certified solver)";
    case DL_REFUSE_MOVING_STEPPED:
        return "shadowing = moving is computed step by step only (its dt -> 0 limit is not "
               "implemented)";
    case DL_REFUSE_CONVERGED_LAW:
        return "the certified solver on shadowing = paper computes the converged paper model, "
               "derived for the paper law; with the classic law its dt -> 0 limit is the "
               "summed settling of shadowing = stick";
    }
    return "";
}

int dl_refusal_wants_stepped(dl_refusal r)
{
    return r == DL_REFUSE_DRAG || r == DL_REFUSE_OFFSET || r == DL_REFUSE_MOVING_STEPPED ||
           r == DL_REFUSE_CONVERGED_LAW;
}

dl_status dl_sim_next(dl_sim *s, dl_event *ev, dl_err *err)
{
    const dl_refusal r = s->refusal; /* the model is read-only while it runs */
    if (r != DL_COMPUTES)
        return dl_fail(err, DL_EINVAL, "%s solver: %s: use %s", s->solver->name,
                       dl_refusal_reason(r),
                       r == DL_REFUSE_CONVERGED_LAW
                           ? "shadowing = stick, or the paper solver"
                           : dl_refusal_wants_stepped(r) ? "the paper solver" : "the certified solver");
    switch (s->m->shadowing) {
    case DL_SHADOW_STICK:
        return dl_stick_next(s, ev, err);
    case DL_SHADOW_MOVING:
        break;
    case DL_SHADOW_PAPER:
        if (!(s->solver->caps & DL_SOLVER_STEPPED))
            return dl_limit_next(s, ev, err);
        break;
    }
    const dl_model *m = s->m;
    memset(ev, 0, sizeof *ev);
    for (;;) {
        if (s->phase == DL_PHASE_SHADOW) {
            /* The author's chattering remedy: one step; on or below the
             * surface, snap onto it with its vertical rate, keeping vx and
             * (a quirk of the code) the horizontal position. */
            const double t = m->params.dt_TF;
            /* x is frozen along a chain of snaps: its sin/cos are cached. */
            const double xe = dl_xi(m, &s->cur, t);
            if (!s->shadow_x_valid || xe != s->shadow_x) {
                dl_sincos_turns(xe, &s->shadow_sx, &s->shadow_cx);
                s->shadow_x = xe;
                s->shadow_x_valid = 1;
            }
            dl_surf sf;
            dl_surface_at_x(m, s->cur.T.frac + t, s->shadow_sx, s->shadow_cx, &sf);
            const double off = dl_radius_offset(m, sf.psi_x);
            if (dl_eta(m, &s->cur, t) - sf.psi - off <= 0.0) {
                dl_launch n = s->cur;
                n.T = dl_time_add(s->cur.T, t);
                if (m->shadowing == DL_SHADOW_MOVING)
                    n.x = xe; /* variant: the droplet rides on sideways */
                if (m->drag != 0.0)
                    n.vx = s->cur.vx * exp(-m->drag * t); /* drag acted over the step */
                /* With the normal offset the height follows Psi + R* / cos(phi_s),
                 * and the rate adds the offset's (dl_offset_rate) along the path. */
                n.y = sf.psi + off;
                n.vy = sf.psi_T + sf.psi_x * n.vx;
                if (m->normal_offset)
                    n.vy += dl_offset_rate(m, s->cur.T.frac + t, xe, n.vx);
                if (!isfinite(n.y) || !isfinite(n.vy))
                    return dl_fail(err, DL_ENUMERIC, "non-finite surface state while shadowing at T = %.17g",
                                   dl_time_to_double(n.T));
                ev->kind = DL_EV_SNAP;
                ev->state = n;
                ev->t_flight = t;
                s->cur = n;
                s->snaps++;
                return DL_OK;
            }
            s->phase = DL_PHASE_FLIGHT;
            s->t_from = t;
            continue;
        }
        /* No test at t = 0: like the author's code, a start below the
         * surface is found by the first step, whose bisection then closes
         * onto t = 0 without meeting the tolerance. */
        double t_hit;
        dl_verdict v = s->solver->first_contact(m, &s->cur, s->t_from, &t_hit);
        /* Paper mode keeps an unconverged bisection only where the author's
         * code meets one: a start inside the bath.  Anywhere else it means
         * a tolerance below the gap's rounding: an error, not a guess. */
        if (v == DL_CONTACT_UNCONVERGED && s->solver->accepts_unconverged &&
            s->phase == DL_PHASE_FIRST && dl_gap(m, &s->cur, 0.0) < 0.0)
            s->unconverged++;
        else if (v != DL_CONTACT_HIT)
            return search_failed(s, v, err);
        else if (s->phase != DL_PHASE_FIRST && !(t_hit > 0.0))
            return dl_fail(err, DL_ENUMERIC,
                           "%s solver: a contact at t = %g after the launch at T = %.17g: no "
                           "progress (tolerance below the gap's rounding?)",
                           s->solver->name, t_hit, dl_time_to_double(s->cur.T));
        return dl_sim_impact(s, t_hit, s->phase == DL_PHASE_FIRST, ev, err);
    }
}
