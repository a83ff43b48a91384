/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The certified contact solver and its event loop with analytic sticking.
 *
 * Along a flight from (tau, x) with horizontal speed vx the surface is
 *     Psi(t) = A/2 cos 2pi(p1 + (1+vx) t) + A/2 cos 2pi(p2 + (1-vx) t)
 *            + gamma cos 2pi(p3 + 2 t),
 * p1 = tau + x, p2 = tau - x, p3 = 2 tau - phi, so the k-th time derivative
 * of Psi is bounded by M_k = sum amp_i |w_i|^k.  From a point a the gap h
 * obeys h'' >= h''(a) - M_3 S on [a, a + S] (and h'' >= -G - M_2 anywhere),
 * so the quadratic lower bound h(a) + h'(a) s + c s^2/2 certifies h > -depth
 * up to its first crossing of -depth: the step.  The cubic bound with
 * h''' >= h'''(a) - M_4 S is valid too, and the longer of the two steps is
 * taken (it matters near tangencies, where h'' ~ 0).  A step that lands on
 * h <= 0 brackets the contact, which a safeguarded Newton iteration refines
 * (Newton steps inside the bracket, bisection otherwise).  Steps grow
 * geometrically away from a tangency, so a droplet leaving the surface
 * tangentially costs O(log) steps, not a crawl. */
#include "dl_sim.h"

#include <float.h>
#include <math.h>
#include <string.h>

#define TWO_PI (2.0 * M_PI)
/* Caps that bound the work per event: steps of one search, iterations of
 * one refinement (bisection alone needs ~60 to reach 1e-14 from 4). */
#define MAX_STEPS 200000L
#define MAX_REFINE 200
/* The remainder (Taylor-around-launch) form of the gap is used while every
 * phase advance w_i t is below this, radians: beyond, the direct form is as
 * accurate and the remainder's terms would cancel. */
#define U_SWITCH 2.0

typedef struct cpath {
    double amp[3];      /* amplitudes of the three sinusoids, Y */
    double f[3];        /* their frequencies along the path, 1/T_F */
    double w[3];        /* 2 pi f, rad/T_F */
    double p[3];        /* phases at t = 0, turns in [0, 1) */
    double c0[3], s0[3];/* cos, sin of 2 pi p */
    double psi0, psi1, psi2; /* Psi, dPsi/dt, d2Psi/dt2 along the path at t = 0 */
    double d0;          /* gap at t = 0, Y (0 for a launch on the surface) */
    double w0;          /* gap rate at t = 0, Y/T_F */
    double a0;          /* G + psi2: minus the gap's curvature at t = 0, Y/T_F^2 */
    double y_R;         /* y - R*, Y */
    double vy;          /* Y/T_F */
    double G;
    double wmax;        /* largest |w_i| with amp_i != 0, rad/T_F */
    double M[7];        /* M[k] = sum amp_i |w_i|^k */
} cpath;

static double frac1(double v) { return v - floor(v); }

static void path_init(const dl_model *m, const dl_launch *L, cpath *P)
{
    memset(P, 0, sizeof *P);
    const double tau = L->T.frac;
    const double xr = L->x - floor(L->x);
    P->amp[0] = P->amp[1] = 0.5 * m->A;
    P->amp[2] = m->gamma;
    P->f[0] = 1.0 + L->vx;
    P->f[1] = 1.0 - L->vx;
    P->f[2] = 2.0;
    P->p[0] = frac1(tau + xr);
    P->p[1] = frac1(tau - xr);
    P->p[2] = frac1(2.0 * tau - m->phi);
    for (int i = 0; i < 3; i++) {
        const double w = TWO_PI * P->f[i], a = P->amp[i];
        P->w[i] = w;
        P->c0[i] = cos(TWO_PI * P->p[i]);
        P->s0[i] = sin(TWO_PI * P->p[i]);
        P->psi0 += a * P->c0[i];
        P->psi1 -= a * w * P->s0[i];
        P->psi2 -= a * w * w * P->c0[i];
        const double aw = fabs(w);
        double pk = 1.0;
        for (int k = 0; k < 7; k++, pk *= aw)
            P->M[k] += a * pk;
        if (a != 0.0 && aw > P->wmax)
            P->wmax = aw;
    }
    P->y_R = L->y - m->R;
    P->vy = L->vy;
    P->G = m->G;
    P->d0 = P->y_R - P->psi0;
    /* a launch placed on the surface differs from it by rounding only:
     * make it exact, so that the gap near t = 0 is the motion alone */
    if (fabs(P->d0) <= 16.0 * DBL_EPSILON * (fabs(L->y) + m->R + fabs(P->psi0)))
        P->d0 = 0.0;
    P->w0 = P->vy - P->psi1;
    P->a0 = P->G + P->psi2;
}

/* sin u, cos u - 1, sin u - u, cos u - 1 + u^2/2 without cancellation. */
static void small_trig(double u, double *sn, double *c1, double *s1, double *c2)
{
    const double sh = sin(0.5 * u), ch = cos(0.5 * u);
    const double u2 = u * u;
    *c1 = -2.0 * sh * sh;
    *sn = 2.0 * sh * ch;
    if (fabs(u) < 0.5) {
        /* Taylor series; the first omitted term is below 1e-16 relative */
        *s1 = -u * u2 / 6.0 *
              (1.0 - u2 / 20.0 * (1.0 - u2 / 42.0 * (1.0 - u2 / 72.0 *
              (1.0 - u2 / 110.0 * (1.0 - u2 / 156.0)))));
        *c2 = u2 * u2 / 24.0 *
              (1.0 - u2 / 30.0 * (1.0 - u2 / 56.0 * (1.0 - u2 / 90.0 *
              (1.0 - u2 / 132.0 * (1.0 - u2 / 182.0)))));
    } else {
        *s1 = *sn - u;
        *c2 = *c1 + 0.5 * u2;
    }
}

/* The gap h and its first two derivatives at t after launch.  Near the
 * launch it is written as its Taylor polynomial (d0, w0, a0) plus the
 * sinusoids' remainders, so a gap of 1e-20 after a tangential lift-off keeps
 * its sign and digits. */
static void gap_eval(const cpath *P, double t, double o[4])
{
    if (P->wmax * t <= U_SWITCH) {
        double h = P->d0 + t * (P->w0 - 0.5 * P->a0 * t);
        double h1 = P->w0 - P->a0 * t, h2 = -P->a0, h3 = 0.0;
        for (int i = 0; i < 3; i++) {
            const double a = P->amp[i];
            if (a == 0.0)
                continue;
            const double w = P->w[i];
            double sn, c1, s1, c2;
            small_trig(w * t, &sn, &c1, &s1, &c2);
            h -= a * (P->c0[i] * c2 - P->s0[i] * s1);
            h1 += a * w * (P->c0[i] * s1 + P->s0[i] * c1);
            h2 += a * w * w * (P->c0[i] * c1 - P->s0[i] * sn);
            h3 -= a * w * w * w * (P->s0[i] * (1.0 + c1) + P->c0[i] * sn);
        }
        o[0] = h;
        o[1] = h1;
        o[2] = h2;
        o[3] = h3;
        return;
    }
    double psi = 0.0, psi1 = 0.0, psi2 = 0.0, psi3 = 0.0;
    for (int i = 0; i < 3; i++) {
        const double a = P->amp[i];
        if (a == 0.0)
            continue;
        const double ang = TWO_PI * frac1(P->p[i] + P->f[i] * t), w = P->w[i];
        const double c = cos(ang), s = sin(ang);
        psi += a * c;
        psi1 -= a * w * s;
        psi2 -= a * w * w * c;
        psi3 += a * w * w * w * s;
    }
    o[0] = (P->y_R + P->vy * t - 0.5 * P->G * t * t) - psi;
    o[1] = P->vy - P->G * t - psi1;
    o[2] = -P->G - psi2;
    o[3] = -psi3;
}

/* G + d2Psi/dt2 along the path (the contact force per mass while riding) and
 * its first two derivatives. */
static void lift_eval(const cpath *P, double t, double o[4])
{
    double f = P->G, f1 = 0.0, f2 = 0.0, f3 = 0.0;
    for (int i = 0; i < 3; i++) {
        const double a = P->amp[i];
        if (a == 0.0)
            continue;
        const double ang = TWO_PI * frac1(P->p[i] + P->f[i] * t), w = P->w[i], w2 = w * w;
        const double c = cos(ang), s = sin(ang);
        f -= a * w2 * c;
        f1 += a * w2 * w * s;
        f2 += a * w2 * w2 * c;
        f3 -= a * w2 * w2 * w * s;
    }
    o[0] = f;
    o[1] = f1;
    o[2] = f2;
    o[3] = f3;
}

typedef struct crossing {
    void (*fn)(const cpath *P, double t, double o[4]); /* F, F', F'', F''' */
    double b4;     /* bound on |F''''| */
    double b3;     /* bound on |F'''| */
    double floor2; /* global lower bound on F'' */
    double depth;  /* dips of F shallower than this may be skipped */
    double tol;    /* on the crossing time */
} crossing;

/* First s in (0, S] where H + d s + c s^2/2 = 0 (H > 0), or S if none. */
static double step_len(double H, double d, double c, double S)
{
    double s;
    if (c < 0.0) {
        const double r = sqrt(d * d - 2.0 * c * H);
        s = d >= 0.0 ? (d + r) / (-c) : 2.0 * H / (r - d);
    } else if (d < 0.0) {
        const double D = d * d - 2.0 * c * H;
        if (D < 0.0)
            return S;
        s = 2.0 * H / (sqrt(D) - d);
    } else {
        return S;
    }
    return s < S ? s : S;
}

/* A lower bound on the first s in (0, S] where H + d s + e s^2/2 + c s^3/6
 * = 0 (H > 0), or S if none: the cubic is split at its turning points into
 * monotone pieces; in the first piece that ends at or below zero, 16
 * bisections keep the end still above zero. */
static double step_cubic(double H, double d, double e, double c, double S)
{
#define CUBIC(s) (H + (s) * (d + (s) * (0.5 * e + (s) * (c / 6.0))))
    double cuts[3];
    int n = 0;
    /* P'(s) = d + e s + c s^2/2 */
    if (c != 0.0) {
        const double D = e * e - 2.0 * c * d;
        if (D > 0.0) {
            const double r = sqrt(D), q = -0.5 * (e + (e >= 0.0 ? r : -r));
            double r1 = q / (0.5 * c), r2 = q != 0.0 ? d / q : r1;
            if (r1 > r2) {
                const double t = r1;
                r1 = r2;
                r2 = t;
            }
            if (r1 > 0.0 && r1 < S)
                cuts[n++] = r1;
            if (r2 > 0.0 && r2 < S && r2 != r1)
                cuts[n++] = r2;
        }
    } else if (e != 0.0) {
        const double r1 = -d / e;
        if (r1 > 0.0 && r1 < S)
            cuts[n++] = r1;
    }
    cuts[n++] = S;
    double lo = 0.0;
    for (int i = 0; i < n; i++) {
        double hi = cuts[i];
        if (CUBIC(hi) > 0.0) {
            lo = hi;
            continue;
        }
        for (int it = 0; it < 16; it++) {
            const double mid = 0.5 * (lo + hi);
            if (CUBIC(mid) > 0.0)
                lo = mid;
            else
                hi = mid;
        }
        return lo;
    }
    return S;
#undef CUBIC
}

/* F(lo) > 0 >= F(hi): Newton inside the bracket, bisection when Newton
 * leaves it or does not halve the step. */
static dl_verdict refine(const cpath *P, const crossing *c, double lo, double hi, double Flo,
                         double Fhi, double *t_hit, long *work)
{
    double t = lo + (hi - lo) * (Flo / (Flo - Fhi));
    if (!(t > lo && t < hi))
        t = 0.5 * (lo + hi);
    double dx_old = hi - lo, o[4];
    for (int it = 0; it < MAX_REFINE; it++) {
        c->fn(P, t, o);
        ++*work;
        if (o[0] == 0.0) {
            *t_hit = t;
            return DL_CONTACT_HIT;
        }
        if (o[0] > 0.0)
            lo = t;
        else
            hi = t;
        double tn = t, dx = 0.0;
        int newton = o[1] < 0.0 && isfinite(o[1]);
        if (newton) {
            dx = o[0] / o[1];
            tn = t - dx;
            newton = tn > lo && tn < hi && fabs(dx) <= 0.5 * dx_old;
        }
        if (!newton) {
            tn = 0.5 * (lo + hi);
            dx = t - tn;
        }
        dx_old = fabs(dx);
        if (hi - lo <= c->tol) {
            *t_hit = tn < lo ? lo : (tn > hi ? hi : tn);
            return DL_CONTACT_HIT;
        }
        if (fabs(tn - t) <= 0.25 * c->tol) {
            /* A small Newton step is no proof by itself: confirm it by
             * bracketing tn within tol (two evaluations), else go on. */
            const double pl = tn - 0.5 * c->tol, ph = tn + 0.5 * c->tol;
            if (pl > lo) {
                c->fn(P, pl, o);
                ++*work;
                if (o[0] > 0.0)
                    lo = pl;
                else
                    hi = pl;
            }
            if (ph < hi) {
                c->fn(P, ph, o);
                ++*work;
                if (o[0] > 0.0)
                    lo = ph;
                else
                    hi = ph;
            }
            if (hi - lo <= c->tol) {
                *t_hit = tn < lo ? lo : (tn > hi ? hi : tn);
                return DL_CONTACT_HIT;
            }
        }
        if (!(tn > lo && tn < hi))
            tn = 0.5 * (lo + hi);
        t = tn;
    }
    *t_hit = 0.5 * (lo + hi);
    return DL_CONTACT_UNCONVERGED;
}

static dl_verdict first_crossing(const cpath *P, const crossing *c, double t_from, double t_end,
                                 double *t_hit, long *work)
{
    double a = t_from, o[4], ob[4];
    c->fn(P, a, o);
    ++*work;
    if (!isfinite(o[0]) || !isfinite(o[1]) || !isfinite(o[2]))
        return DL_CONTACT_FAILED;
    if (o[0] <= -c->depth) { /* already deep below: a contact at once */
        *t_hit = a;
        return DL_CONTACT_HIT;
    }
    double S = 1.0 / 64.0;
    for (long n = 0; n < MAX_STEPS; n++) {
        if (a >= t_end)
            return DL_CONTACT_NONE;
        if (S > t_end - a)
            S = t_end - a;
        const double H = o[0] + c->depth; /* > 0 */
        double cc = o[2] - c->b3 * S;
        if (cc < c->floor2)
            cc = c->floor2;
        double s = step_len(H, o[1], cc, S);
        /* the cubic bound (F''' >= F'''(a) - b4 S) is valid too: the
         * longer of the two certified steps */
        double c3 = o[3] - c->b4 * S;
        if (c3 < -c->b3)
            c3 = -c->b3;
        if (s < S) {
            const double s3 = step_cubic(H, o[1], o[2], c3, S);
            if (s3 > s)
                s = s3;
        }
        double b = a + s;
        if (!(b > a))
            return DL_CONTACT_FAILED; /* no progress at this magnitude of t */
        c->fn(P, b, ob);
        ++*work;
        if (!isfinite(ob[0]) || !isfinite(ob[1]) || !isfinite(ob[2]))
            return DL_CONTACT_FAILED;
        if (ob[0] <= 0.0 && o[0] <= 0.0) {
            /* Started on the surface (a launch, within depth of it): the
             * motion decides, not the step length.  Into the surface (or
             * along it with the curvature pointing into it): a contact at
             * once.  Away from it: a hop, however short, is a flight; its
             * highest point is near the apex w0/a0 of the local parabola,
             * then halvings (the gap ~ w0 t is positive for small t). */
            const int into = o[1] < 0.0 ||
                             (o[1] == 0.0 && (o[2] < 0.0 || (o[2] == 0.0 && !(o[3] > 0.0))));
            if (into) {
                *t_hit = a;
                return DL_CONTACT_HIT;
            }
            if (o[1] > 0.0 && o[2] < 0.0 && -o[1] / o[2] < s)
                s = -o[1] / o[2];
            b = a + s;
            c->fn(P, b, ob);
            ++*work;
            for (int j = 0; j < 64 && !(ob[0] > 0.0) && a + 0.5 * s > a; j++) {
                s *= 0.5;
                b = a + s;
                c->fn(P, b, ob);
                ++*work;
            }
            if (!(ob[0] > 0.0)) {
                /* the rise stays below the gap's rounding: the droplet
                 * cannot be told apart from the surface (the event loop
                 * makes this a stick) */
                *t_hit = a;
                return DL_CONTACT_HIT;
            }
            if (!isfinite(ob[1]) || !isfinite(ob[2]))
                return DL_CONTACT_FAILED;
        } else if (ob[0] <= 0.0) {
            return refine(P, c, a, b, o[0], ob[0], t_hit, work);
        }
        S = s >= S ? 2.0 * S : 2.0 * s;
        a = b;
        memcpy(o, ob, sizeof o);
    }
    return DL_CONTACT_FAILED;
}

/* The floor of the declared depth: below ~1e-12 Y the guarantee would be
 * hollow even for a slow launch near the surface. */
static double cert_depth(const dl_model *m)
{
    return m->solver_tol > 1e-12 ? m->solver_tol : 1e-12;
}

/* The declared depth for one launch: the floor, or the gap's own rounding
 * over the window, whichever is larger.  The direct form of the gap rounds
 * by ~eps per term: |y - R*| + |vy| t + G t^2/2 for the parabola, and each
 * sinusoid's phase 2 pi (p + f t) by 2 pi eps (1 + |f| t) turns, times its
 * amplitude; 2 eps of all that at t = t_end bounds what the search can
 * resolve.  A huge |vx| (|f| t_end ~ 1/eps) makes it large: cert_next then
 * refuses the launch rather than declare a meaningless threshold. */
static double path_rounding(const cpath *P, double t_end)
{
    const double fmax = P->wmax / TWO_PI;
    const double mag = fabs(P->y_R) + fabs(P->vy) * t_end + 0.5 * P->G * t_end * t_end +
                       P->M[0] * (1.0 + TWO_PI * (1.0 + fmax * t_end));
    return 2.0 * DBL_EPSILON * mag;
}

static double path_depth(const dl_model *m, const cpath *P, double t_end)
{
    const double r = path_rounding(P, t_end), d = cert_depth(m);
    return r > d ? r : d;
}

double dl_certified_depth(const dl_model *m, const dl_launch *L)
{
    cpath P;
    path_init(m, L, &P);
    return path_depth(m, &P, m->max_flight);
}

/* Deeper than this the declared threshold says nothing useful (the
 * droplet's own size is ~R* ~ 1 Y): the launch is refused. */
#define DEPTH_REFUSE 1e-3

static dl_verdict flight_contact(const cpath *P, double t_from, double t_end, double depth,
                                 double tol, double *t_hit, long *work)
{
    crossing c = {gap_eval, P->M[4], P->M[3], -(P->G + P->M[2]), depth, tol};
    return first_crossing(P, &c, t_from, t_end, t_hit, work);
}

dl_verdict dl_certified_contact(const dl_model *m, const dl_launch *L, double t_from,
                                double window, double depth, double tol, double *t_hit,
                                long *work)
{
    long dummy = 0;
    cpath P;
    path_init(m, L, &P);
    const double r = path_rounding(&P, t_from + window);
    return flight_contact(&P, t_from, t_from + window, depth > r ? depth : r, tol, t_hit,
                          work ? work : &dummy);
}

static dl_verdict cert_first_contact(const dl_model *m, const dl_launch *L, double t_from,
                                     double *t_hit)
{
    long work = 0;
    cpath P;
    path_init(m, L, &P);
    return flight_contact(&P, t_from, m->max_flight, path_depth(m, &P, m->max_flight),
                          m->solver_tol, t_hit, &work);
}

/* L advanced by t along its horizontal motion and placed on the surface,
 * moving with it (y = Psi + R*, vy = dPsi/dt along the path). */
static dl_launch on_surface(const dl_model *m, const dl_launch *L, double t)
{
    dl_launch n = *L;
    n.T = dl_time_add(L->T, t);
    n.x = L->x + L->vx * t;
    cpath P;
    path_init(m, &n, &P);
    n.y = P.psi0 + m->R;
    n.vy = P.psi1;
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
 * surface): the droplet placed on the surface, riding it. */
static void stick_event(dl_sim *s, double t, double x, int stop, dl_event *ev)
{
    const dl_model *m = s->m;
    dl_launch n = s->cur;
    n.T = dl_time_add(s->cur.T, t);
    n.x = x;
    if (stop)
        n.vx = 0.0;
    cpath P;
    path_init(m, &n, &P);
    n.y = P.psi0 + m->R;
    n.vy = P.psi1;
    ev->kind = DL_EV_STICK;
    ev->state = n;
    ev->t_flight = t;
    s->cur = n;
    s->phase = DL_PHASE_STUCK;
    s->t_from = 0.0;
    s->sticks++;
}

static dl_status cert_step(dl_sim *s, dl_event *ev, dl_err *err)
{
    const dl_model *m = s->m;
    const double tol = m->solver_tol, window = m->max_flight;
    memset(ev, 0, sizeof *ev);
    cpath P;
    if (s->phase == DL_PHASE_SETTLING) {
        stick_event(s, s->t_from, s->settle_x, s->settle_stop, ev);
        return DL_OK;
    }
    if (s->phase == DL_PHASE_STUCK) {
        path_init(m, &s->cur, &P);
        /* The lift-off depth is fixed, not tied to tol: a dip of the
         * contact force per mass below zero shallower than 1e-9 G, which
         * lasts ~sqrt(1e-9 G / |F''|), would lift the droplet by less than
         * ~1e-9 G t^2 ~ 1e-12 Y: below any declared contact depth. */
        crossing c = {lift_eval, P.M[6], P.M[5], -P.M[4], 1e-9 * m->G, tol};
        double t_l;
        dl_verdict v = first_crossing(&P, &c, 0.0, window, &t_l, &s->work);
        if (v == DL_CONTACT_NONE) {
            /* still on the surface after the window: report the ride */
            dl_launch n = on_surface(m, &s->cur, window);
            ev->kind = DL_EV_STICK;
            ev->state = n;
            ev->t_flight = window;
            s->cur = n;
            return DL_OK;
        }
        if (v != DL_CONTACT_HIT)
            return cert_failed(s, "lift-off search", v, err);
        dl_launch n = on_surface(m, &s->cur, t_l);
        ev->kind = DL_EV_LIFTOFF;
        ev->state = n;
        ev->t_flight = t_l;
        s->cur = n;
        s->phase = DL_PHASE_FLIGHT;
        s->t_from = 0.0;
        s->liftoffs++;
        return DL_OK;
    }
    /* Flight (also the fall from rest and a flight after lift-off). */
    path_init(m, &s->cur, &P);
    const double depth = path_depth(m, &P, window);
    if (!(path_rounding(&P, window) <= DEPTH_REFUSE))
        return dl_fail(err, DL_ENUMERIC,
                       "certified solver: the launch at T = %.17g, x = %.17g (y = %.17g, vx = "
                       "%.17g, vy = %.17g) is too fast for a certified search: the gap's "
                       "rounding over the %g T_F window reaches %.3g Y (> %g Y)",
                       dl_time_to_double(s->cur.T), s->cur.x, s->cur.y, s->cur.vx, s->cur.vy,
                       window, path_rounding(&P, window), DEPTH_REFUSE);
    if (depth > s->depth_max)
        s->depth_max = depth;
    double t_hit;
    dl_verdict v = flight_contact(&P, s->t_from, window, depth, tol, &t_hit, &s->work);
    if (v != DL_CONTACT_HIT)
        return cert_failed(s, "contact search", v, err);
    double o[4];
    gap_eval(&P, t_hit, o);
    const double w_in = -o[1]; /* approach rate, Y/T_F (> 0 for an approach) */
    const int first = s->phase == DL_PHASE_FIRST;
    if (!(t_hit > s->t_from) && !(w_in > 0.0) && o[0] > -depth) {
        /* A contact at the launch itself, on the surface, without an
         * approach: no flight can be resolved (the law would hand back the
         * same separating state, for ever).  The droplet sticks. */
        stick_event(s, t_hit, s->cur.x + s->cur.vx * t_hit, 0, ev);
        return DL_OK;
    }
    dl_impact imp;
    dl_status st = dl_model_impact(m, &s->cur, t_hit, first, &imp, err);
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
     * surface by e_T: with e_T < 1 (the fits never exceed 0.8) the summed
     * bounces stop it, and the droplet rides with v_x = 0 (the surface
     * moves vertically only), from x advanced by the series
     * sum vx t0 (e e_T)^k = vx t0 / (1 - e e_T).  e_T = 1 keeps v_x. */
    cpath Q;
    path_init(m, &s->cur, &Q);
    const double w_out = Q.w0;
    if (!(w_out > 0.0)) {
        /* leaves into the surface: sticks at once (a single impact: v_x
         * as the law left it) */
        s->phase = DL_PHASE_SETTLING;
        s->settle_x = s->cur.x;
        s->settle_stop = 0;
        ev->shadow_start = 1;
    } else if (Q.a0 > 0.0 && w_in > 0.0 && w_out < w_in) {
        const double e = w_out / w_in;
        const int fits = m->law == NULL || m->law == &dl_law_paper || m->e_normal < 0.0;
        const double cn_max = fits ? dl_restitution_normal(DBL_MIN) : e;
        const double e_max = e > cn_max ? e : cn_max;
        const double t0 = 2.0 * w_out / Q.a0;
        const double s_lo = t0 / (1.0 - e), s_hi = t0 / (1.0 - e_max);
        const double sigma = 0.5 * (s_lo + s_hi);
        double sigma_max = Q.M[3] > 0.0 ? sqrt(tol * Q.a0 / Q.M[3]) : window;
        if (sigma_max > 1e-2 && Q.M[3] > 0.0)
            sigma_max = 1e-2;
        if (e_max < 1.0 && sigma <= sigma_max && s_hi - s_lo <= 2.0 * tol) {
            const double e_t = imp.C_T;
            s->phase = DL_PHASE_SETTLING;
            s->t_from = sigma;
            s->settle_stop = e_t < 1.0;
            s->settle_x = s->cur.x + s->cur.vx * (e_t < 1.0 ? t0 / (1.0 - e * e_t) : sigma);
            ev->shadow_start = 1;
        }
    }
    return DL_OK;
}

static dl_status cert_next(dl_sim *s, dl_event *ev, dl_err *err)
{
    const dl_sim keep = *s;
    dl_status st = cert_step(s, ev, err);
    if (st != DL_OK)
        return st;
    if (ev->t_flight > 0.0) {
        s->zero_run = 0;
    } else if (++s->zero_run > MAX_ZERO_RUN) {
        const int run = s->zero_run;
        *s = keep;
        return dl_fail(err, DL_ENUMERIC,
                       "certified solver: no progress: %d events of zero duration in a row at "
                       "T = %.17g, x = %.17g, y = %.17g, vx = %.17g, vy = %.17g",
                       run, dl_time_to_double(s->cur.T), s->cur.x, s->cur.y, s->cur.vx,
                       s->cur.vy);
    }
    return DL_OK;
}

const dl_solver dl_solver_certified = {"certified", cert_first_contact, 0, cert_depth, cert_next};
