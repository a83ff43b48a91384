/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The sticking event loop (the physics shadowing = stick) on the certified
 * search: settling summed analytically, rides, lift-offs. */
#include "dl_certified_impl.h"
#include "dl_sim_impl.h"

#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* n (its T, x, vx set) placed on the surface, moving with it: y = Psi + R*,
 * vy = dPsi/dt along the path; P its path data (from: see path_init_x). */
static void place_on_surface(const dl_model *m, dl_launch *n, const cpath *from, cpath *P,
                             const double *sc)
{
    dl_cert_path_init_x(m, n, P, from, sc);
    n->y = P->psi0 + m->R;
    n->vy = P->psi1;
    dl_cert_path_motion(m, n, P); /* now the path data of n itself */
}

/* L advanced by t along its horizontal motion and placed on the surface;
 * PL is L's path data, P receives the new launch's (it may be PL); sc (may
 * be NULL): the trigonometry at the new launch (see path_init_x). */
static dl_launch on_surface(const dl_model *m, const dl_launch *L, const cpath *PL, double t,
                            cpath *P, const double *sc)
{
    dl_launch n = *L;
    n.T = dl_time_add(L->T, t);
    n.x = L->x + L->vx * t;
    place_on_surface(m, &n, PL, P, sc);
    return n;
}

static dl_status cert_failed(const dl_sim *s, const char *what, dl_verdict v, dl_err *err)
{
    static const char *const names[] = {"hit", "no event within the window",
                                        "refinement did not converge", "search failed"};
    return dl_fail(err, DL_ENUMERIC,
                   "certified solver: %s: %s after T = %.17g, x = %.17g, y = %.17g, "
                   "vx = %.17g, vy = %.17g (window %g T_F)",
                   what, names[v], dl_time_to_double(s->cur.T), s->cur.x, s->cur.y, s->cur.vx,
                   s->cur.vy, s->m->max_flight);
}

/* Consecutive events of zero duration allowed: a contact at a launch is
 * followed by a stick and possibly a lift-off at once; more means the same
 * state repeats. */
#define MAX_ZERO_RUN 4

/* The stick that ends an accumulation (or a contact that cannot leave the
 * surface): the droplet placed on the surface, riding it; PL is the path
 * data of s->cur, or NULL. */
static void stick_event(dl_sim *s, const cpath *PL, double t, double x, int stop, dl_event *ev)
{
    const dl_model *m = s->m;
    dl_launch n = s->cur;
    n.T = dl_time_add(s->cur.T, t);
    n.x = x;
    if (stop)
        n.vx = 0.0;
    place_on_surface(m, &n, PL, dl_cert_room(s), NULL);
    ev->kind = DL_EV_STICK;
    ev->state = n;
    ev->t_flight = t;
    s->cur = n;
    dl_cert_keep_path(s);
    s->phase = DL_PHASE_STUCK;
    s->t_from = 0.0;
    s->ex.sticks++;
}

/* Riding the surface: the lift-off (the contact force per mass reaching
 * zero), or the ride reported at the end of the search window. */
static dl_status ride_step(dl_sim *s, dl_event *ev, dl_err *err)
{
    const dl_model *m = s->m;
    const double tol = m->solver_tol, window = m->max_flight;
    cpath tmp;
    const cpath *P = dl_cert_cur_path(s, &tmp);
    /* The lift-off depth is fixed, not tied to tol: a dip of the
     * contact force per mass below zero shallower than 1e-9 G, which
     * lasts ~sqrt(1e-9 G / |F''|), would lift the droplet by less than
     * ~1e-9 G t^2 ~ 1e-12 Y: below any declared contact depth. */
    const double lift_depth = 1e-9 * m->G;
    double t_l = 0.0;
    double lift_sc[4]; /* the lift-off's trigonometry, for its launch */
    double o0[4], cs0[CS_N];
    dl_cert_lift_eval(P, 0.0, o0, cs0);
    dl_verdict v;
    if (o0[0] <= -lift_depth) {
        /* the surface decelerates faster than G already (a stick at the
         * instant of an impact, often): the lift-off is now, as the
         * search's first test would find, without its set-up */
        ++s->cert.work;
        memcpy(lift_sc, cs0 + 6, sizeof lift_sc); /* the launch's own */
        v = DL_CONTACT_HIT;
    } else {
        const crossing c = {.fn = dl_cert_lift_eval,
                            .beta = {P->amp[0] * P->w[0] * P->w[0],
                                     P->amp[1] * P->w[1] * P->w[1],
                                     P->amp[2] * P->w[2] * P->w[2]},
                            .rho = P->M[TN + 3] * INV_FACT[TN + 1],
                            .b2 = P->M[4],
                            .b4 = P->M[6],
                            .b3 = P->M[5],
                            .floor2 = -P->M[4],
                            .depth = lift_depth,
                            .tol = tol,
                            .rise = INFINITY};
        v = dl_cert_first_crossing(P, &c, 0.0, window, &t_l, NULL, lift_sc, &s->cert.work);
    }
    if (v == DL_CONTACT_NONE) {
        /* still on the surface after the window: report the ride */
        /* (P may be the kept path itself: on_surface allows that) */
        dl_launch n = on_surface(m, &s->cur, P, window, dl_cert_room(s), NULL);
        ev->kind = DL_EV_STICK;
        ev->state = n;
        ev->t_flight = window;
        s->cur = n;
        dl_cert_keep_path(s);
        return DL_OK;
    }
    if (v != DL_CONTACT_HIT)
        return cert_failed(s, "lift-off search", v, err);
    dl_launch n = on_surface(m, &s->cur, P, t_l, dl_cert_room(s), lift_sc);
    ev->kind = DL_EV_LIFTOFF;
    ev->state = n;
    ev->t_flight = t_l;
    s->cur = n;
    dl_cert_keep_path(s);
    s->phase = DL_PHASE_FLIGHT;
    s->t_from = 0.0;
    s->ex.liftoffs++;
    return DL_OK;
}

static dl_status cert_step(dl_sim *s, dl_event *ev, dl_err *err)
{
    const dl_model *m = s->m;
    const double tol = m->solver_tol, window = m->max_flight;
    memset(ev, 0, sizeof *ev);
    cpath tmp;
    if (s->phase == DL_PHASE_SETTLING) {
        /* the path kept at the impact that began the settling */
        const cpath *PL = dl_cert_kept_path(s);
        stick_event(s, PL, s->t_from, s->ex.settle_x, s->ex.settle_stop, ev);
        return DL_OK;
    }
    if (s->phase == DL_PHASE_STUCK)
        return ride_step(s, ev, err);
    /* Flight (also the fall from rest and a flight after lift-off). */
    const cpath *P = dl_cert_cur_path(s, &tmp);
    const double rounding = dl_cert_path_rounding(P, window), floor_d = dl_cert_depth_floor(m);
    const double depth = rounding > floor_d ? rounding : floor_d; /* path_depth */
    if (!(rounding <= DL_CERTIFIED_DEPTH_REFUSE))
        return dl_fail(err, DL_ENUMERIC,
                       "certified solver: the launch at T = %.17g, x = %.17g (y = %.17g, vx = "
                       "%.17g, vy = %.17g) is too fast for a certified search: the gap's "
                       "rounding over the %g T_F window reaches %.3g Y (> %g Y)",
                       dl_time_to_double(s->cur.T), s->cur.x, s->cur.y, s->cur.vx, s->cur.vy,
                       window, rounding, DL_CERTIFIED_DEPTH_REFUSE);
    if (depth > s->cert.depth_max)
        s->cert.depth_max = depth;
    double t_hit, o[2];
    double hit_sc[4]; /* the contact's trigonometry, for the law */
    dl_verdict v = dl_cert_flight_contact(P, s->t_from, window, depth, tol, &t_hit, o, hit_sc, &s->cert.work);
    if (v != DL_CONTACT_HIT)
        return cert_failed(s, "contact search", v, err);
    const double w_in = -o[1]; /* approach rate, Y/T_F (> 0 for an approach) */
    const int first = s->phase == DL_PHASE_FIRST;
    /* the approach rate's own rounding (vy - G t - dPsi/dt along the path) */
    const double w_rnd = 8.0 * DBL_EPSILON * (fabs(P->vy) + P->G * t_hit + P->wmax * P->M[0]);
    if (!first && !(w_in > w_rnd) && o[0] > -depth) {
        /* A contact without a resolvable approach (a touch after a
         * tangential lift-off: the surface's deceleration equal to G, the
         * gap concave): the collision law would see a normal speed of 0.
         * The droplet rides on. */
        stick_event(s, P, t_hit, s->cur.x + s->cur.vx * t_hit, 0, ev);
        return DL_OK;
    }
    if (!(t_hit > s->t_from) && !(w_in > 0.0) && o[0] > -depth) {
        /* A contact at the launch itself, on the surface, without an
         * approach: no flight can be resolved (the law would hand back the
         * same separating state, for ever).  The droplet sticks. */
        stick_event(s, P, t_hit, s->cur.x + s->cur.vx * t_hit, 0, ev);
        return DL_OK;
    }
    dl_impact imp;
    dl_status st = dl_model_impact_sc(m, &s->cur, t_hit, first, hit_sc, &imp, err);
    if (st != DL_OK)
        return st;
    dl_event_from_impact(ev, &imp, t_hit, first);
    s->cur = imp.out;
    s->impacts++;
    s->phase = DL_PHASE_FLIGHT;
    s->t_from = 0.0;
    /* Settling: the rebound is short and the surface holds the droplet
     * (a0 > 0), so the following flights shrink by e = w_out/w_in each: a
     * geometric series of total t0 / (1 - e), t0 = 2 w_out / a0.  Its error
     * from the change of a0 over the series is ~ M3 Sigma^2 / a0, kept below
     * tol by the bound on Sigma.  e need not stay constant: with the
     * author's Weber fits C_N rises as We falls along the tail, up to its
     * clamp value C_N(We -> 0) (the gap-rate ratio is C_N to first order in
     * the slope), so the total lies in [t0/(1-e), t0/(1-e_max)]: the
     * midpoint is taken, and only when that interval is within 2 tol.
     * Each bounce also scales the tangential velocity relative to the
     * surface by e_T: with e_T < 1 (the fits never exceed DL_CT_MAX) the summed
     * bounces stop it, and the droplet rides with v_x = 0 (the surface
     * moves vertically only), from x advanced by the series
     * sum vx t0 (e e_T)^k = vx t0 / (1 - e e_T).  e_T = 1 keeps v_x. */
    /* the next search's path, if the rebound flies (P is no longer used:
     * it may be this very data) */
    dl_cert_path_init_x(m, &s->cur, dl_cert_room(s), NULL, imp.sc); /* the law's phases at this contact */
    dl_cert_keep_path(s);
    const double w_out = dl_cert_room(s)->w0, a0q = dl_cert_room(s)->a0, M3q = dl_cert_room(s)->M[3];
    if (!(w_out > 0.0)) {
        /* leaves into the surface: sticks at once (a single impact: v_x
         * as the law left it) */
        s->phase = DL_PHASE_SETTLING;
        s->ex.settle_x = s->cur.x;
        s->ex.settle_stop = 0;
        ev->shadow_start = 1;
    } else if (a0q > 0.0 && w_in > 0.0 && w_out < w_in) {
        const double e = w_out / w_in;
        const int fits = m->law == NULL || m->law == &dl_law_paper || m->e_normal < 0.0;
        const double cn_max = fits ? DL_CN_MAX : e;
        const double e_max = e > cn_max ? e : cn_max;
        const double t0 = 2.0 * w_out / a0q;
        const double s_lo = t0 / (1.0 - e), s_hi = t0 / (1.0 - e_max);
        const double sigma = 0.5 * (s_lo + s_hi);
        double sigma_max = M3q > 0.0 ? sqrt(tol * a0q / M3q) : window;
        if (sigma_max > 1e-2 && M3q > 0.0)
            sigma_max = 1e-2;
        if (e_max < 1.0 && sigma <= sigma_max && s_hi - s_lo <= 2.0 * tol) {
            const double e_t = imp.C_T;
            s->phase = DL_PHASE_SETTLING;
            s->t_from = sigma;
            s->ex.settle_stop = e_t < 1.0;
            s->ex.settle_x = s->cur.x + s->cur.vx * (e_t < 1.0 ? t0 / (1.0 - e * e_t) : sigma);
            ev->shadow_start = 1;
        }
    }
    return DL_OK;
}

dl_status dl_stick_next(dl_sim *s, dl_event *ev, dl_err *err)
{
    const dl_sim_mark keep = dl_sim_mark_save(s); /* unchanged after a failure */
    dl_status st = cert_step(s, ev, err);
    if (st != DL_OK)
        return st;
    if (ev->t_flight > 0.0) {
        s->ex.zero_run = 0;
    } else if (++s->ex.zero_run > MAX_ZERO_RUN) {
        const int run = s->ex.zero_run;
        dl_sim_mark_restore(s, &keep);
        return dl_fail(err, DL_ENUMERIC,
                       "certified solver: no progress: %d events of zero duration in a row at "
                       "T = %.17g, x = %.17g, y = %.17g, vx = %.17g, vy = %.17g",
                       run, dl_time_to_double(s->cur.T), s->cur.x, s->cur.y, s->cur.vx,
                       s->cur.vy);
    }
    return DL_OK;
}
