/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The certified contact solver and its event loop with analytic sticking.
 *
 * Along a flight from (tau, x) with horizontal speed vx the surface is
 *     Psi(t) = A/2 cos 2pi(p1 + (1+vx) t) + A/2 cos 2pi(p2 + (1-vx) t)
 *            + gamma cos 2pi(p3 + 2 t),
 * p1 = tau + x, p2 = tau - x, p3 = 2 tau - phi, so the k-th time derivative
 * of Psi is bounded by M_k = sum amp_i |w_i|^k, and at any evaluated point
 * every derivative of the gap is known in closed form.
 *
 * The search (first_crossing) certifies "gap > -depth" over intervals:
 *  - the fast path (tm_try): the degree-8 Taylor model of the gap at the
 *    point with its rigorous remainder M_9 |u|^9 / 9!; the lower bound is a
 *    polynomial whose Bernstein coefficients on [0, s] bound it (all above
 *    the margin: certified); approaching, Newton on the model predicts the
 *    root, the model brackets it (a single root: F decreasing), and one
 *    exact evaluation there (the probe) finishes it with its cubic and a
 *    fourth-derivative bound; a short hop's landing is predicted from the
 *    launch's own model.  Typically 2-3 evaluations a flight;
 *  - where the parabola stays above every surface point (the envelope), no
 *    evaluation at all;
 *  - the fallback, whenever a certificate above does not go through: from a
 *    point a, h'' >= h''(a) - M_3 S on [a, a + S] (and h'' >= -G - M_2), so
 *    the quadratic lower bound certifies h > -depth up to its first
 *    crossing of -depth: the step; the cubic bound with h''' >= h'''(a) -
 *    M_4 S too, the longer taken.  A step that lands on h <= 0 brackets the
 *    contact, refined by safeguarded Newton (bisection otherwise).
 * Near the launch the gap is evaluated as its Taylor polynomial plus the
 * sinusoids' remainders, so a tangential lift-off (gap ~ t^3) keeps its
 * digits and its sign.  Root certificates are exact for the computed gap;
 * against the true one they carry its rounding (~1e-14 Y over the slope),
 * which the declared depth covers. */
#include "dl_sim.h"
#include "dl_model_impl.h"

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* Caps that bound the work per event: steps of one search, iterations of
 * one refinement (bisection alone needs ~60 to reach 1e-14 from 4). */
#define MAX_STEPS 200000L
#define MAX_REFINE 200
/* The remainder (Taylor-around-launch) form of the gap is used while every
 * phase advance w_i t is below this, radians: beyond, the direct form is as
 * accurate and the remainder's terms would cancel. */
#define U_SWITCH 2.0
/* Degree of the Taylor models of the fast path (see tm_try); root9 and
 * BERN_W below are written for it. */
#define TN DL_CPATH_TN
/* 1/k!, k = 0..TN+1 */
static const double INV_FACT[TN + 2] = {1.0,         1.0,          1.0 / 2.0,     1.0 / 6.0,
                                        1.0 / 24.0,  1.0 / 120.0,  1.0 / 720.0,   1.0 / 5040.0,
                                        1.0 / 40320.0, 1.0 / 362880.0};

typedef dl_cpath cpath;

/* An evaluation's trigonometry: cs[0..5] cos, sin of the three phases;
 * cs[6..9] sin, cos of 2 pi (tau + t) and of 2 pi (x + vx t) (0, 1 on a flat
 * bath), from which the next event's launch takes its own. */
#define CS_N 10

/* The three phases (cos, sin) from sin, cos of 2 pi (tau + t) and of 2 pi (x
 * + vx t): their sum and difference, and the double angle of the first less
 * 2 pi phi*; each a few ulps. */
static void phases(const cpath *P, double sa, double ca, double sb, double cb, double cs[CS_N])
{
    cs[0] = ca * cb - sa * sb;
    cs[1] = sa * cb + ca * sb;
    cs[2] = ca * cb + sa * sb;
    cs[3] = sa * cb - ca * sb;
    const double c4 = ca * ca - sa * sa, s4 = 2.0 * sa * ca;
    cs[4] = c4 * P->cphi + s4 * P->sphi;
    cs[5] = s4 * P->cphi - c4 * P->sphi;
}

/* cs at t after the launch (see CS_N), from two sincos (one at rest in x). */
static void path_trig(const cpath *P, double t, double cs[CS_N])
{
    double sa, ca, sb = P->sx0, cb = P->cx0;
    dl_sincos_turns(P->tau + t, &sa, &ca);
    /* at the launch, and at rest in x (riding, after a lift-off): kept */
    if (P->amp[0] != 0.0 && P->vx != 0.0 && t != 0.0)
        dl_sincos_turns(P->xr + P->vx * t, &sb, &cb);
    phases(P, sa, ca, sb, cb, cs);
    cs[6] = sa;
    cs[7] = ca;
    cs[8] = sb;
    cs[9] = cb;
}

/* cs[6..9] at t = 0: the launch's own */
static void launch_trig(const cpath *P, double cs[CS_N])
{
    for (int i = 0; i < 3; i++) {
        cs[2 * i] = P->c0[i];
        cs[2 * i + 1] = P->s0[i];
    }
    cs[6] = P->st0;
    cs[7] = P->ct0;
    cs[8] = P->sx0;
    cs[9] = P->cx0;
}

/* The parts of the path data that depend on the launch height and vertical
 * speed (the rest depends on T, x and vx only). */
static void path_motion(const dl_model *m, const dl_launch *L, cpath *P)
{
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

/* The parts that depend on the model and vx only: frequencies, derivative
 * bounds M_k = sum amp |w|^k (the ones used: 0, 2-6, TN+1, TN+3) and the
 * Taylor factors w^k/k! (k = 4..TN). */
static void path_speed(const dl_model *m, double vx, cpath *P)
{
    P->amp[0] = P->amp[1] = 0.5 * m->A;
    P->amp[2] = m->gamma;
    const double freq[3] = {1.0 + vx, 1.0 - vx, 2.0}; /* 1/T_F */
    P->vx = vx;
    double M0 = 0.0, M2 = 0.0, M3 = 0.0, M4 = 0.0, M5 = 0.0, M6 = 0.0, M9 = 0.0, M11 = 0.0,
           wmax = 0.0;
    for (int i = 0; i < 3; i++) {
        const double w = DL_TWO_PI * freq[i], a = P->amp[i];
        P->w[i] = w;
        /* straight-line powers: this runs at every event */
        const double aw = fabs(w), w2 = aw * aw, w3 = w2 * aw, w4 = w2 * w2, w5 = w4 * aw,
                     w6 = w3 * w3, w7 = w6 * aw, w8 = w4 * w4, w9 = w8 * aw, w11 = w9 * w2;
        M0 += a;
        M2 += a * w2;
        M3 += a * w3;
        M4 += a * w4;
        M5 += a * w5;
        M6 += a * w6;
        M9 += a * w9;
        M11 += a * w11;
        const double sg = w < 0.0 ? -1.0 : 1.0; /* odd powers keep the sign of w */
        double *wk = P->wk[i]; /* w^k / k! at [k - 4] */
        wk[0] = w4 * INV_FACT[4];
        wk[1] = sg * w5 * INV_FACT[5];
        wk[2] = w6 * INV_FACT[6];
        wk[3] = sg * w7 * INV_FACT[7];
        wk[4] = w8 * INV_FACT[8];
        if (a != 0.0 && aw > wmax)
            wmax = aw;
    }
    P->M[0] = M0;
    P->M[2] = M2;
    P->M[3] = M3;
    P->M[4] = M4;
    P->M[5] = M5;
    P->M[6] = M6;
    P->M[TN + 1] = M9;
    P->M[TN + 3] = M11;
    P->wmax = wmax;
}

/* from (may be NULL, or P itself: a path moved on in place): the path data
 * of an earlier launch of the same model, whose parts are taken over where
 * they agree: the speed part at the same vx, the sin and cos of 2 pi x at
 * the same x, everything but the motion at the same phase too (a stick at
 * the instant of its impact); sc (may be NULL): sin, cos of 2 pi tau and of
 * 2 pi x of the launch, known already (from the impact law at this
 * contact). */
static void path_init_x(const dl_model *m, const dl_launch *L, cpath *P, const cpath *from,
                        const double *sc)
{
    const double tau = L->T.frac;
    const double xr = L->x - dl_floor(L->x);
    const int same_v = from && from->vx == L->vx, same_x = from && from->xr == xr;
    double sx0 = 0.0, cx0 = 1.0;
    if (same_x) { /* read before P (maybe from) is written */
        sx0 = from->sx0;
        cx0 = from->cx0;
    }
    if (same_v) {
        if (P != from)
            memcpy(P, from, sizeof *P); /* the speed part; the rest is set below */
        if (same_x && from->tau == tau) {
            P->x0 = L->x; /* from's may differ by whole wavelengths */
            path_motion(m, L, P); /* the phases and Psi at t = 0 are from's */
            return;
        }
    } else {
        path_speed(m, L->vx, P);
    }
    P->tau = tau;
    P->xr = xr;
    P->x0 = L->x;
    P->cphi = m->cos_phi;
    P->sphi = m->sin_phi;
    double cs[CS_N];
    if (sc) {
        sx0 = 0.0;
        cx0 = 1.0;
        if (P->amp[0] != 0.0) {
            sx0 = sc[2];
            cx0 = sc[3];
        }
        P->sx0 = sx0;
        P->cx0 = cx0;
        P->st0 = sc[0];
        P->ct0 = sc[1];
        phases(P, sc[0], sc[1], sx0, cx0, cs);
    } else {
        if (!same_x && P->amp[0] != 0.0)
            dl_sincos_turns(xr, &sx0, &cx0);
        P->sx0 = sx0;
        P->cx0 = cx0;
        path_trig(P, 0.0, cs);
        P->st0 = cs[6];
        P->ct0 = cs[7];
    }
    double psi0 = 0.0, psi1 = 0.0, psi2 = 0.0;
    for (int i = 0; i < 3; i++) {
        const double w = P->w[i], a = P->amp[i];
        P->c0[i] = cs[2 * i];
        P->s0[i] = cs[2 * i + 1];
        psi0 += a * P->c0[i];
        psi1 -= a * w * P->s0[i];
        psi2 -= a * w * w * P->c0[i];
    }
    P->psi0 = psi0;
    P->psi1 = psi1;
    P->psi2 = psi2;
    path_motion(m, L, P);
}

static void path_init(const dl_model *m, const dl_launch *L, cpath *P)
{
    path_init_x(m, L, P, NULL, NULL);
}

static int launch_same(const dl_launch *a, const dl_launch *b)
{
    return a->T.whole == b->T.whole && a->T.frac == b->T.frac && a->x == b->x &&
           a->y == b->y && a->vx == b->vx && a->vy == b->vy;
}

/* The path data of s->cur: s's own, kept from the event that made it, or
 * new in *tmp. */
static const cpath *cur_path(const dl_sim *s, cpath *tmp)
{
    if (s->cert_path_ok && launch_same(&s->cert_path_key, &s->cur))
        return &s->cert_path;
    path_init(s->m, &s->cur, tmp);
    return tmp;
}

/* s->cert_path, just filled, is the path of s->cur. */
static void keep_path(dl_sim *s)
{
    s->cert_path_key = s->cur;
    s->cert_path_ok = 1;
}

/* sin u, cos u - 1, sin u - u, cos u - 1 + u^2/2 without cancellation, from
 * sh, ch = sin, cos of u/2. */
static void small_trig(double u, double sh, double ch, double *sn, double *c1, double *s1,
                       double *c2)
{
    const double u2 = u * u;
    *c1 = -2.0 * sh * sh;
    *sn = 2.0 * sh * ch;
    if (fabs(u) < 0.5) {
        /* Taylor series; the first omitted term is below 1e-16 relative */
        /* (reciprocal constants: a division each would cost more than
         * the whole series) */
        *s1 = -u * u2 * (1.0 / 6.0) *
              (1.0 - u2 * (1.0 / 20.0) * (1.0 - u2 * (1.0 / 42.0) * (1.0 - u2 * (1.0 / 72.0) *
              (1.0 - u2 * (1.0 / 110.0) * (1.0 - u2 * (1.0 / 156.0))))));
        *c2 = u2 * u2 * (1.0 / 24.0) *
              (1.0 - u2 * (1.0 / 30.0) * (1.0 - u2 * (1.0 / 56.0) * (1.0 - u2 * (1.0 / 90.0) *
              (1.0 - u2 * (1.0 / 132.0) * (1.0 - u2 * (1.0 / 182.0))))));
    } else {
        *s1 = *sn - u;
        *c2 = *c1 + 0.5 * u2;
    }
}

/* The gap h and its first two derivatives at t after launch.  Near the
 * launch it is written as its Taylor polynomial (d0, w0, a0) plus the
 * sinusoids' remainders, so a gap of 1e-20 after a tangential lift-off keeps
 * its sign and digits. */
static void gap_eval(const cpath *P, double t, double o[4], double cs[CS_N])
{
    if (t == 0.0) { /* the launch: all of it is in the path's data */
        double h3 = 0.0;
        launch_trig(P, cs);
        for (int i = 0; i < 3; i++)
            h3 -= P->amp[i] * P->w[i] * P->w[i] * P->w[i] * P->s0[i];
        o[0] = P->d0;
        o[1] = P->w0;
        o[2] = -P->a0;
        o[3] = h3;
        return;
    }
    if (P->wmax * t <= U_SWITCH) {
        double h = P->d0 + t * (P->w0 - 0.5 * P->a0 * t);
        double h1 = P->w0 - P->a0 * t, h2 = -P->a0, h3 = 0.0;
        /* the half angles w_i t / 2 = pi t +- pi vx t and 2 pi t, from two
         * sincos (absolute errors of a few ulps, as from sin itself) */
        double s0h, c0h, sxh = 0.0, cxh = 1.0, sh[3], ch[3];
        dl_sincos_turns(0.5 * t, &s0h, &c0h);
        if (P->amp[0] != 0.0 && P->vx != 0.0)
            dl_sincos_turns(0.5 * P->vx * t, &sxh, &cxh);
        sh[0] = s0h * cxh + c0h * sxh;
        ch[0] = c0h * cxh - s0h * sxh;
        sh[1] = s0h * cxh - c0h * sxh;
        ch[1] = c0h * cxh + s0h * sxh;
        sh[2] = 2.0 * s0h * c0h;
        ch[2] = c0h * c0h - s0h * s0h;
        {
            /* tau + t and x + vx t: the launch's rotated by 2 pi t and 2 pi
             * vx t (sin = 2 sh ch, cos = 1 - 2 sh^2 of the half angles) */
            const double st = sh[2], ct = 1.0 - 2.0 * s0h * s0h;
            const double sv = 2.0 * sxh * cxh, cv = 1.0 - 2.0 * sxh * sxh;
            cs[6] = P->st0 * ct + P->ct0 * st;
            cs[7] = P->ct0 * ct - P->st0 * st;
            cs[8] = P->sx0 * cv + P->cx0 * sv;
            cs[9] = P->cx0 * cv - P->sx0 * sv;
        }
        for (int i = 0; i < 3; i++) {
            const double a = P->amp[i];
            if (a == 0.0)
                continue;
            const double w = P->w[i];
            double sn, c1, s1, c2;
            small_trig(w * t, sh[i], ch[i], &sn, &c1, &s1, &c2);
            cs[2 * i] = P->c0[i] + (P->c0[i] * c1 - P->s0[i] * sn);
            cs[2 * i + 1] = P->s0[i] + (P->s0[i] * c1 + P->c0[i] * sn);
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
    path_trig(P, t, cs);
    for (int i = 0; i < 3; i++) {
        const double a = P->amp[i];
        if (a == 0.0)
            continue;
        const double w = P->w[i], c = cs[2 * i], s = cs[2 * i + 1];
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
static void lift_eval(const cpath *P, double t, double o[4], double cs[CS_N])
{
    double f = P->G, f1 = 0.0, f2 = 0.0, f3 = 0.0;
    if (t == 0.0) { /* the start of the ride: the launch's own phases */
        launch_trig(P, cs);
    } else {
        path_trig(P, t, cs);
    }
    for (int i = 0; i < 3; i++) {
        const double a = P->amp[i];
        if (a == 0.0)
            continue;
        const double w = P->w[i], w2 = w * w, c = cs[2 * i], s = cs[2 * i + 1];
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
    /* F, F', F'', F''' at t, and cos, sin of the three phases there */
    void (*fn)(const cpath *P, double t, double o[4], double cs[CS_N]);
    double beta[3]; /* F = polynomial - sum beta_i cos(phase_i): its sinusoids */
    double rho;     /* |F^(TN+1)| / (TN+1)! <= rho: the Taylor remainder's factor */
    double b2;      /* bound on |F''| */
    double b4;     /* bound on |F''''| */
    double b3;     /* bound on |F'''| */
    double floor2; /* global lower bound on F'' */
    double depth;  /* dips of F shallower than this may be skipped */
    double tol;    /* on the crossing time */
    /* [env_lo, env_hi]: where F > -depth is known without evaluating it
     * (the parabola above every surface point); empty when env_lo >= env_hi */
    double env_lo, env_hi;
    /* the computed F near a start on the surface is trusted above
     * hop[0] t + hop[1] t^2 + hop[2] t^3 + hop[3] t^4 (its rounding there);
     * all 0: above 0 */
    double hop[4];
    /* a rate F' above this at a start on the surface is a resolved rise
     * (64 times the rounding of F' there, hop[0]), whose landing the
     * start's own model may predict; INFINITY: never (the lift-off search,
     * where such a "landing" would be a dip of the contact force too
     * shallow to count, which the windows skip) */
    double rise;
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
#define CUBIC(s) (H + (s) * (d + (s) * (0.5 * e + (s) * (c * (1.0 / 6.0)))))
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
    double dx_old = hi - lo, o[4], cs[CS_N];
    for (int it = 0; it < MAX_REFINE; it++) {
        c->fn(P, t, o, cs);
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
                c->fn(P, pl, o, cs);
                ++*work;
                if (o[0] > 0.0)
                    lo = pl;
                else
                    hi = pl;
            }
            if (ph < hi) {
                c->fn(P, ph, o, cs);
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

/* ---- The fast path: Taylor models with a rigorous remainder --------------
 * At an evaluated point a the derivatives of F of every order are known in
 * closed form (the sinusoids' cos and sin there), so F(a + u) = T(u) + r(u)
 * with T the degree-TN Taylor polynomial and |r(u)| <= rho |u|^(TN+1),
 * rho = sum beta_i |w_i|^(TN+1) / (TN+1)!.  The lower bound
 * L(u) = T(u) - rho u^(TN+1) + depth is a polynomial: its Bernstein
 * coefficients on [0, s] bound it from below (convex hull), so all of them
 * positive certifies F > -depth on [a, a + s].  Near a contact the same
 * model brackets the root from both sides (T -+ rho u^(TN+1)), and a second
 * model at the predicted root refines it to rounding.  A typical flight
 * costs 3-5 evaluations instead of 10-15 with the cubic bounds, which stay
 * as the fallback whenever a certificate here does not go through. */
typedef struct tmodel {
    double a[TN + 1]; /* F^(k)(t)/k! at the base point */
} tmodel;

static void tm_build(const cpath *P, const crossing *c, const double o[4], const double cs[CS_N],
                     tmodel *tm)
{
    /* d^k/dt^k of -b cos(theta) = -b w^k cos(theta + k pi/2): the signs
     * of cos, sin cycle -c, +s, +c, -s from k = 4 */
    double a4 = 0.0, a5 = 0.0, a6 = 0.0, a7 = 0.0, a8 = 0.0;
    for (int i = 0; i < 3; i++) {
        const double b = c->beta[i];
        if (b == 0.0)
            continue;
        const double bc = b * cs[2 * i], bs = b * cs[2 * i + 1];
        const double *wk = P->wk[i]; /* w^k / k! at [k - 4] */
        a4 -= bc * wk[0];
        a5 += bs * wk[1];
        a6 += bc * wk[2];
        a7 -= bs * wk[3];
        a8 -= bc * wk[4];
    }
    tm->a[0] = o[0];
    tm->a[1] = o[1];
    tm->a[2] = 0.5 * o[2];
    tm->a[3] = o[3] * INV_FACT[3];
    tm->a[4] = a4;
    tm->a[5] = a5;
    tm->a[6] = a6;
    tm->a[7] = a7;
    tm->a[8] = a8;
}

/* T(u) and T'(u), and a bound on the rounding of T(u).  Estrin's scheme:
 * the products pair up, so the chain of dependent operations is 4 deep
 * instead of Horner's 8 (without fused multiply-adds each link costs a
 * multiplication and an addition); its rounding is within the same
 * 4 (TN + 2) eps sum |a_k u^k|. */
static inline double tm_eval(const tmodel *tm, double u, double *d1, double *rnd)
{
    _Static_assert(TN == 8, "tm_eval is written for degree 8");
    const double *a = tm->a;
    const double u2 = u * u, u4 = u2 * u2, u8 = u4 * u4;
    const double f = ((a[0] + a[1] * u) + (a[2] + a[3] * u) * u2) +
                     ((a[4] + a[5] * u) + (a[6] + a[7] * u) * u2) * u4 + a[8] * u8;
    if (d1)
        *d1 = ((a[1] + 2.0 * a[2] * u) + (3.0 * a[3] + 4.0 * a[4] * u) * u2) +
              ((5.0 * a[5] + 6.0 * a[6] * u) + (7.0 * a[7] + 8.0 * a[8] * u) * u2) * u4;
    if (rnd) {
        const double v = fabs(u), v2 = v * v, v4 = v2 * v2, v8 = v4 * v4;
        const double m =
            ((fabs(a[0]) + fabs(a[1]) * v) + (fabs(a[2]) + fabs(a[3]) * v) * v2) +
            ((fabs(a[4]) + fabs(a[5]) * v) + (fabs(a[6]) + fabs(a[7]) * v) * v2) * v4 +
            fabs(a[8]) * v8;
        *rnd = 4.0 * (TN + 2) * DBL_EPSILON * m;
    }
    return f;
}

/* x^(1/n) to a few per cent (x > 0 finite, not subnormal), p2n[r] =
 * 2^(r/n): window sizes, not bounds, so the binary exponent does instead of
 * pow(): x = 2^e (1 + f) from the representation (IEEE binary64), x^(1/n) =
 * 2^(e/n) (1 + f)^(1/n) ~ 2^(e/n) (1 + f/n), within 3 % for n >= 8. */
static double root_n(double x, int n, const double *p2n)
{
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    const int e = (int)((bits >> 52) & 0x7ff) - 1023;
    const double f = (double)(bits & 0xfffffffffffffULL) * 0x1p-52;
    int k = e / n, r = e % n;
    if (r < 0) {
        r += n;
        k -= 1;
    }
    const uint64_t pk = (uint64_t)(k + 1023) << 52;
    double p2;
    memcpy(&p2, &pk, sizeof p2);
    return p2 * p2n[r] * (1.0 + f / (double)n);
}

static double root9(double x)
{
    static const double P2_9[9] = {1.0, 1.080059738892306, 1.166529039576117,
                                   1.259921049894873, 1.360790000174377, 1.469734492275599,
                                   1.587401051968199, 1.714487965706146, 1.851749424574581};
    return root_n(x, 9, P2_9);
}

static double root8(double x)
{
    static const double P2_8[8] = {1.0, 1.090507732665258, 1.189207115002721,
                                   1.296839554651010, 1.414213562373095, 1.542210825407941,
                                   1.681792830507429, 1.834008086409342};
    return root_n(x, 8, P2_8);
}

static inline double pow_tn1(double u) /* |u|^(TN+1) = |u|^9 */
{
    const double v = fabs(u), v2 = v * v, v4 = v2 * v2;
    return v4 * v4 * v;
}

/* Whether L(u) = T(u) - rho u^(TN+1) + margin > 0 on all of [0, s]: the
 * Bernstein coefficients of L(s v), v in [0, 1], degree TN + 1, exceed
 * their rounding. */

static int tm_positive(const tmodel *tm, double rho, double margin, double s)
{
    /* the coefficients of L(s v) over C(9, k), in registers */
    const double s2 = s * s, s3 = s2 * s, s4 = s2 * s2, s5 = s4 * s, s6 = s3 * s3,
                 s7 = s6 * s, s8 = s4 * s4, s9 = s8 * s;
    const double c0 = tm->a[0] + margin, c1 = tm->a[1] * s, c2 = tm->a[2] * s2,
                 c3 = tm->a[3] * s3, c4 = tm->a[4] * s4, c5 = tm->a[5] * s5,
                 c6 = tm->a[6] * s6, c7 = tm->a[7] * s7, c8 = tm->a[8] * s8, c9 = -rho * s9;
    const double mag = fabs(tm->a[0]) + fabs(margin) + fabs(c1) + fabs(c2) + fabs(c3) +
                       fabs(c4) + fabs(c5) + fabs(c6) + fabs(c7) + fabs(c8) + fabs(c9);
    /* every partial sum below is bounded by mag (C(j, k) <= C(9, k)) */
    const double rnd = 4.0 * (TN + 3) * DBL_EPSILON * mag;
    double d0 = c0, d1 = c1 * (1.0 / 9.0), d2 = c2 * (1.0 / 36.0), d3 = c3 * (1.0 / 84.0),
           d4 = c4 * (1.0 / 126.0), d5 = c5 * (1.0 / 126.0), d6 = c6 * (1.0 / 84.0),
           d7 = c7 * (1.0 / 36.0), d8 = c8 * (1.0 / 9.0), d9 = c9;
    /* b_j = sum_k C(j, k) d_k by Pascal's rule: after pass i, d_i = b_i */
#define PASS_FROM(i)                                                                          \
    do {                                                                                      \
        if ((i) <= 9) d9 += d8;                                                               \
        if ((i) <= 8) d8 += d7;                                                               \
        if ((i) <= 7) d7 += d6;                                                               \
        if ((i) <= 6) d6 += d5;                                                               \
        if ((i) <= 5) d5 += d4;                                                               \
        if ((i) <= 4) d4 += d3;                                                               \
        if ((i) <= 3) d3 += d2;                                                               \
        if ((i) <= 2) d2 += d1;                                                               \
        if ((i) <= 1) d1 += d0;                                                               \
    } while (0)
    if (!(d0 > rnd))
        return 0;
    PASS_FROM(1);
    if (!(d1 > rnd))
        return 0;
    PASS_FROM(2);
    if (!(d2 > rnd))
        return 0;
    PASS_FROM(3);
    if (!(d3 > rnd))
        return 0;
    PASS_FROM(4);
    if (!(d4 > rnd))
        return 0;
    PASS_FROM(5);
    if (!(d5 > rnd))
        return 0;
    PASS_FROM(6);
    if (!(d6 > rnd))
        return 0;
    PASS_FROM(7);
    if (!(d7 > rnd))
        return 0;
    PASS_FROM(8);
    if (!(d8 > rnd))
        return 0;
    PASS_FROM(9);
#undef PASS_FROM
    return d9 > rnd;
}

/* Whether the model at a shows a single root of F in [a + um, a + up]:
 * F(a + um) > 0 > F(a + up) and F' < 0 in between (F' <= T'(um) + (TN+1)
 * rho up^TN + |F''| (up - um)). */
static int tm_bracket(const tmodel *tm, const crossing *c, double um, double up)
{
    double rm, rp, dm;
    const double rho = c->rho;
    const double fm = tm_eval(tm, um, &dm, &rm) - rho * pow_tn1(um) - rm;
    const double fp = tm_eval(tm, up, NULL, &rp) + rho * pow_tn1(up) + rp;
    const double slope = dm + (TN + 1) * rho * pow_tn1(up) / up + c->b2 * (up - um);
    return fm > 0.0 && fp < 0.0 && slope < 0.0;
}

typedef enum tm_action { TM_FAIL, TM_STEP, TM_HIT, TM_PROBE } tm_action;

/* The first root of F predicted by Newton on T from u (while within 2 s of
 * the base, s the model's window), bracketed from the model: TM_HIT,
 * TM_STEP or TM_PROBE as in tm_try; TM_FAIL when the prediction does not go
 * through (the caller tries certified windows instead). */
static tm_action tm_predict(const tmodel *tm, const crossing *c, double u, double s,
                            double s_cap, double *u_out, double *lo_out, double *hi_out,
                            double hit_o[2])
{
    const double rho = c->rho, depth = c->depth;
    double d1 = tm->a[1], du = 0.0, rT = 0.0;
    int ok = 0;
    for (int it = 0; it < 12; it++) {
        if (!(u > 0.0 && u <= 2.0 * s))
            break;
        const double f = tm_eval(tm, u, &d1, &rT);
        if (!(d1 < 0.0))
            break;
        du = f / d1;
        u -= du;
        if (fabs(du) <= 1e-5 * u) { /* the probe finishes it */
            ok = u > 0.0;
            break;
        }
    }
    if (!ok)
        return TM_FAIL;
    /* the root of F lies within delta of u: the remainder and the
     * rounding over the slope, and the last Newton step */
    const double delta = 2.0 * (rho * pow_tn1(1.5 * u) + rT) / -d1 + 2.0 * fabs(du) +
                         8.0 * DBL_EPSILON * u;
    const double um = u - delta, up = u + delta;
    if (!(um > 0.0 && up < s_cap && tm_positive(tm, rho, depth, um)))
        return TM_FAIL;
    if (up - um <= c->tol) {
        /* narrow already: certify it from this model */
        if (tm_bracket(tm, c, um, up)) {
            *u_out = u;
            if (hit_o)
                hit_o[0] = tm_eval(tm, u, &hit_o[1], NULL);
            return TM_HIT;
        }
        *u_out = um; /* certified that far */
        return TM_STEP;
    }
    *u_out = u;
    *lo_out = um;
    *hi_out = up;
    return TM_PROBE;
}

/* What the model at a allows: TM_STEP, F > -depth certified on [a, a + *u];
 * TM_HIT, F > -depth on [a, a + u - tol/2] and a single root within tol/2
 * of a + *u; TM_PROBE, F > -depth on [a, a + *lo], F(a + *lo) > 0 > F(a +
 * *hi) with F decreasing in between (a single root), *u the predicted root;
 * TM_FAIL, nothing certified (the cubic-bound step takes over). */
static tm_action tm_try(const tmodel *tm, const crossing *c, double s_cap, double *u_out,
                        double *lo_out, double *hi_out, double hit_o[2])
{
    const double a0 = tm->a[0], a1 = tm->a[1], rho = c->rho, depth = c->depth;
    if (!(a0 > -depth) || !(s_cap > 0.0))
        return TM_FAIL;
    /* The window: the remainder at its end at most half the margin.  On
     * the surface (a launch: a0 = 0) the margin is the motion's own: the
     * window where the remainder stays below the gap's first-order growth. */
    const double q = a0 > 0.0 ? 0.5 * (a0 + depth) : 0.5 * depth;
    double s = rho > 0.0 && q / rho < 1.0 ? root9(q / rho) : 1.0;
    if (a0 <= 0.0 && a1 > 0.0 && rho > 0.0) {
        /* rho u^9 = a1 u / 4: the remainder a quarter of the rise */
        const double s1 = root8(0.25 * a1 / rho);
        if (s1 > s)
            s = s1;
    }
    if (!(s <= 1.0))
        s = 1.0;
    if (s > s_cap)
        s = s_cap;
    if (a0 <= 0.0 && a1 > c->rise && tm->a[2] < 0.0) {
        /* leaving the surface, with the landing maybe within the model's
         * reach (a short hop): predicted from a1 + a2 u = 0 and bracketed
         * from the launch's own model, without a step in between */
        const tm_action act = tm_predict(tm, c, -a1 / tm->a[2], s, s_cap, u_out, lo_out,
                                         hi_out, hit_o);
        if (act != TM_FAIL)
            return act;
    }
    if (a0 <= 0.0) {
        /* on the surface: the gap grows from its first non-zero derivative
         * on, which the window estimate cannot see: longer windows first */
        for (double w = 0.3; w > s; w *= 0.5)
            if (w < s_cap && tm_positive(tm, rho, depth, w)) {
                *u_out = w;
                return TM_STEP;
            }
    }
    /* the window's far end first: L(s) is the last Bernstein coefficient */
    const double Ls = tm_eval(tm, s, NULL, NULL) - rho * pow_tn1(s) + depth;
    if (Ls > 0.0 && !(a1 < 0.0 && a0 + a1 * s < 0.0) && tm_positive(tm, rho, depth, s)) {
        *u_out = s;
        return TM_STEP;
    }
    if (a0 <= 0.0) {
        for (int h = 0; h < 4; h++) {
            s *= 0.5;
            if (tm_positive(tm, rho, depth, s)) {
                *u_out = s;
                return TM_STEP;
            }
        }
        return TM_FAIL;
    }
    if (a1 < 0.0) {
        /* approaching: the first root of T by Newton from the near side,
         * from the near root of a0 + a1 u + a2 u^2; the probe at it only
         * needs to land close (its own model finishes the root) */
        const double a2 = tm->a[2], disc = a1 * a1 - 4.0 * a0 * a2;
        const double u0 = disc > 0.0 ? 2.0 * a0 / (-a1 + sqrt(disc)) : -a0 / a1;
        const tm_action act = tm_predict(tm, c, u0, s, s_cap, u_out, lo_out, hi_out, hit_o);
        if (act != TM_FAIL)
            return act;
    }
    /* no usable prediction: a shorter certified window */
    for (int h = 0; h < 3; h++) {
        s *= 0.6;
        if (tm_positive(tm, rho, depth, s)) {
            *u_out = s;
            return TM_STEP;
        }
    }
    return TM_FAIL;
}

/* The root in (lo, hi) (relative to the model's base; F(lo) > 0 > F(hi),
 * F decreasing) by Newton on the model, certified within tol/4 by the signs
 * of T -+ the remainder on both sides.  0 if that does not go through. */
static int tm_polish(const tmodel *tm, const crossing *c, double lo, double hi, double *r_out,
                     double hit_o[2])
{
    double r = 0.0, d1;
    for (int it = 0; it < 10; it++) {
        const double f = tm_eval(tm, r, &d1, NULL);
        if (!(d1 < 0.0))
            return 0;
        const double dr = f / d1;
        r -= dr;
        if (!(r > lo && r < hi))
            return 0;
        if (fabs(dr) <= 0.0625 * c->tol)
            break;
    }
    const double e = 0.25 * c->tol;
    const double l = r - e > lo ? r - e : lo, h = r + e < hi ? r + e : hi;
    double rl, rh;
    if (l > lo && !(tm_eval(tm, l, NULL, &rl) - c->rho * pow_tn1(l) - rl > 0.0))
        return 0;
    if (h < hi && !(tm_eval(tm, h, NULL, &rh) + c->rho * pow_tn1(h) + rh < 0.0))
        return 0;
    *r_out = r;
    if (hit_o)
        hit_o[0] = tm_eval(tm, r, &hit_o[1], NULL);
    return 1;
}

/* The root near a probe from its exact F, F', F'', F''' (o): the quadratic
 * root and a Newton step on the cubic, certified within tol/4 by the cubic
 * with its remainder |F''''| |v|^4 / 24 <= b4 |v|^4 / 24 on both sides, F
 * decreasing over all of (lo, hi) (relative to the probe).  0 when the
 * bound is too coarse there (the probe's full model takes over). */
static int probe_polish(const double o[4], const crossing *c, double lo, double hi,
                        double *r_out, double hit_o[2])
{
    const double W = fabs(lo) > fabs(hi) ? fabs(lo) : fabs(hi);
    /* F' <= o1 + |o2| W + |o3| W^2/2 + b4 W^3/6 on the bracket */
    if (!(o[1] + fabs(o[2]) * W + 0.5 * fabs(o[3]) * W * W + c->b4 * W * W * W * (1.0 / 6.0) < 0.0))
        return 0;
    const double disc = o[1] * o[1] - 2.0 * o[0] * o[2];
    if (!(disc >= 0.0))
        return 0;
    double v = 2.0 * o[0] / (sqrt(disc) - o[1]);
#define CUB(w) (o[0] + (w) * (o[1] + (w) * (0.5 * o[2] + (w) * (o[3] * (1.0 / 6.0)))))
#define CUB_ERR(w)                                                                            \
    (c->b4 * (w) * (w) * (w) * (w) * (1.0 / 24.0) +                                           \
     8.0 * DBL_EPSILON * (fabs(o[0]) + fabs(o[1] * (w)) + fabs(o[2] * (w) * (w))))
    v -= CUB(v) / (o[1] + v * (o[2] + 0.5 * v * o[3]));
    const double e = 0.25 * c->tol;
    const double l = v - e > lo ? v - e : lo, h = v + e < hi ? v + e : hi;
    if (!(l < h) || !(CUB(l) - CUB_ERR(l) > 0.0) || !(CUB(h) + CUB_ERR(h) < 0.0))
        return 0;
    *r_out = v < l ? l : (v > h ? h : v);
    if (hit_o) {
        hit_o[0] = CUB(*r_out);
        hit_o[1] = o[1] + *r_out * (o[2] + 0.5 * *r_out * o[3]);
    }
#undef CUB
#undef CUB_ERR
    return 1;
}

/* The rounding error of s = a + b (computed): a + b = s + err exactly
 * (Knuth's TwoSum; no fused operations, -ffp-contract=off). */
static inline double two_sum_err(double a, double b, double s)
{
    const double bb = s - a;
    return (a - (s - bb)) + (b - bb);
}

/* sin, cos of 2 pi (tau + t) and of 2 pi (x + vx t) (0, 1 on a flat bath)
 * at t = b + d, for the event there, from an evaluation's cs at b.  The
 * phases are those of the event's stored state: its time frac(tau + t)
 * and its x = x0 + vx t, both rounded (dl_time_add, dl_flight), whose
 * rounding errors TwoSum gives exactly; at |x| ~ 1e6 that of x alone is
 * 1e-10 wavelengths, far above the gap's own rounding.  For angles up to
 * 0.05 the rotation of cs's by them (their series to e^9 and e^10, whose
 * next terms are below 2e-22: exact to rounding), else anew. */
static inline void small_sincos(double e, double *s, double *c)
{
    const double e2 = e * e;
    *s = e * (1.0 - e2 * (1.0 / 6.0) * (1.0 - e2 * (1.0 / 20.0) * (1.0 - e2 * (1.0 / 42.0) *
              (1.0 - e2 * (1.0 / 72.0)))));
    *c = 1.0 - 0.5 * e2 * (1.0 - e2 * (1.0 / 12.0) * (1.0 - e2 * (1.0 / 30.0) *
                   (1.0 - e2 * (1.0 / 56.0) * (1.0 - e2 * (1.0 / 90.0)))));
}

static void trig_at(const cpath *P, const double cs[CS_N], double b, double d, double sc[4])
{
    const double t = b + d; /* the event's time after the launch, as its caller has it */
    const double ft = P->tau + t, p = P->vx * t, fx = P->x0 + p;
    const int with_x = P->amp[0] != 0.0;
    /* from cs's phases (tau + b, x + vx b) to the stored ft and fx */
    const double e = DL_TWO_PI * ((t - b) - two_sum_err(P->tau, t, ft));
    const double ex = with_x ? DL_TWO_PI * ((p - P->vx * b) - two_sum_err(P->x0, p, fx)) : 0.0;
    if (fabs(e) <= 0.05 && fabs(ex) <= 0.05) {
        double se, ce, sx, cx;
        small_sincos(e, &se, &ce);
        small_sincos(ex, &sx, &cx);
        sc[0] = cs[6] * ce + cs[7] * se;
        sc[1] = cs[7] * ce - cs[6] * se;
        sc[2] = cs[8] * cx + cs[9] * sx;
        sc[3] = cs[9] * cx - cs[8] * sx;
        return;
    }
    dl_sincos_turns(ft, &sc[0], &sc[1]);
    sc[2] = 0.0;
    sc[3] = 1.0;
    if (with_x)
        dl_sincos_turns(fx, &sc[2], &sc[3]);
}

/* The first point after t_from where F <= 0, skipping no dip deeper than
 * c->depth.  hit_o (may be NULL) receives F and F' at the hit, hit_sc (may
 * be NULL) the hit's trigonometry as trig_at gives it (for the next
 * launch). */
static dl_verdict first_crossing(const cpath *P, const crossing *c, double t_from, double t_end,
                                 double *t_hit, double hit_o[2], double hit_sc[4], long *work)
{
    double a = t_from, o[4], ob[4], cs[CS_N], csb[CS_N];
    dl_verdict v;
    c->fn(P, a, o, cs);
    ++*work;
    if (!isfinite(o[0]) || !isfinite(o[1]) || !isfinite(o[2]))
        return DL_CONTACT_FAILED;
    if (o[0] <= -c->depth) { /* already deep below: a contact at once */
        *t_hit = a;
        goto hit;
    }
    double S = 1.0 / 64.0;
    for (long n = 0; n < MAX_STEPS; n++) {
        if (a >= t_end)
            return DL_CONTACT_NONE;
        if (o[0] > -c->depth) {
            tmodel tm;
            double u = 0.0, lo = 0.0, hi = 0.0;
            tm_build(P, c, o, cs, &tm);
            const tm_action act = tm_try(&tm, c, t_end - a, &u, &lo, &hi, hit_o);
            if (act == TM_HIT) {
                *t_hit = a + u;
                if (hit_sc)
                    trig_at(P, cs, a, u, hit_sc);
                return DL_CONTACT_HIT;
            }
            if (act == TM_PROBE) {
                /* a second model at the predicted root refines it */
                const double b = a + u;
                c->fn(P, b, ob, csb);
                ++*work;
                if (!isfinite(ob[0]) || !isfinite(ob[1]) || !isfinite(ob[2]))
                    return DL_CONTACT_FAILED;
                tmodel tb;
                double r;
                if (probe_polish(ob, c, lo - u, hi - u, &r, hit_o)) {
                    *t_hit = b + r;
                    if (hit_sc)
                        trig_at(P, csb, b, r, hit_sc);
                    return DL_CONTACT_HIT;
                }
                if (!tm_bracket(&tm, c, lo, hi)) {
                    /* no single root shown in [lo, hi]: only [a, a + lo]
                     * is certified; go on from there (or, below the
                     * surface there already, refine the certified
                     * bracket) */
                    const double Fa = o[0];
                    c->fn(P, a + lo, ob, csb);
                    ++*work;
                    if (!isfinite(ob[0]) || !isfinite(ob[1]) || !isfinite(ob[2]))
                        return DL_CONTACT_FAILED;
                    if (ob[0] <= 0.0 && Fa > 0.0) {
                        v = refine(P, c, a, a + lo, Fa, ob[0], t_hit, work);
                        if (v != DL_CONTACT_HIT)
                            return v;
                        goto hit;
                    }
                    a += lo;
                    memcpy(o, ob, sizeof o);
                    memcpy(cs, csb, sizeof cs);
                    continue;
                }
                tm_build(P, c, ob, csb, &tb);
                if (tm_polish(&tb, c, lo - u, hi - u, &r, hit_o)) {
                    *t_hit = b + r;
                    if (hit_sc)
                        trig_at(P, csb, b, r, hit_sc);
                    return DL_CONTACT_HIT;
                }
                /* the bracket (a single root) stands: refine it by evaluations */
                if (ob[0] > 0.0)
                    v = refine(P, c, b, a + hi, ob[0], -1.0, t_hit, work);
                else if (ob[0] < 0.0)
                    v = refine(P, c, a + lo, b, 1.0, ob[0], t_hit, work);
                else {
                    *t_hit = b;
                    v = DL_CONTACT_HIT;
                }
                if (v != DL_CONTACT_HIT)
                    return v;
                goto hit;
            }
            if (act == TM_STEP && a + u > a) {
                double b = a + u;
                if (b >= c->env_lo && a < c->env_hi) {
                    /* the envelope certifies the rest up to env_hi */
                    if (c->env_hi >= t_end)
                        return DL_CONTACT_NONE;
                    b = c->env_hi > b ? c->env_hi : b;
                }
                c->fn(P, b, ob, csb);
                ++*work;
                if (!isfinite(ob[0]) || !isfinite(ob[1]) || !isfinite(ob[2]))
                    return DL_CONTACT_FAILED;
                if (ob[0] <= 0.0) {
                    v = refine(P, c, a, b, o[0], ob[0], t_hit, work);
                    if (v != DL_CONTACT_HIT)
                        return v;
                    goto hit;
                }
                S = b - a;
                a = b;
                memcpy(o, ob, sizeof o);
                memcpy(cs, csb, sizeof cs);
                continue;
            }
        }
        /* the cubic-bound step */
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
        if (b >= c->env_lo && a < c->env_hi && o[0] > 0.0) {
            if (c->env_hi >= t_end)
                return DL_CONTACT_NONE;
            b = c->env_hi > b ? c->env_hi : b;
            s = b - a;
        }
        c->fn(P, b, ob, csb);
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
            /* A rate within its rounding (|vy - dPsi/dt|, a few hundred
             * ulps of the terms) says nothing: the curvature decides. */
            const double w0 = fabs(o[1]) <= 8.0 * c->hop[0] ? 0.0 : o[1];
            const int into = w0 < 0.0 ||
                             (w0 == 0.0 && (o[2] < 0.0 || (o[2] == 0.0 && !(o[3] > 0.0))));
            if (into) {
                *t_hit = a;
                goto hit;
            }
            if (w0 > 0.0 && o[2] < 0.0 && -w0 / o[2] < s)
                s = -w0 / o[2];
            b = a + s;
            c->fn(P, b, ob, csb);
            ++*work;
            /* a hop counts once the computed F is above its own rounding
             * there (a touch of the surface computes as +1e-33 Y) */
#define HOP_RND(t) ((t) * (c->hop[0] + (t) * (c->hop[1] + (t) * (c->hop[2] + (t) * c->hop[3]))))
            for (int j = 0; j < 64 && !(ob[0] > HOP_RND(s)) && a + 0.5 * s > a; j++) {
                s *= 0.5;
                b = a + s;
                c->fn(P, b, ob, csb);
                ++*work;
            }
            if (!(ob[0] > HOP_RND(s))) {
#undef HOP_RND
                /* the rise stays below the gap's rounding: the droplet
                 * cannot be told apart from the surface (the event loop
                 * makes this a stick) */
                *t_hit = a;
                goto hit;
            }
            if (!isfinite(ob[1]) || !isfinite(ob[2]))
                return DL_CONTACT_FAILED;
        } else if (ob[0] <= 0.0) {
            v = refine(P, c, a, b, o[0], ob[0], t_hit, work);
            if (v != DL_CONTACT_HIT)
                return v;
            goto hit;
        }
        S = s >= S ? 2.0 * S : 2.0 * s;
        a = b;
        memcpy(o, ob, sizeof o);
        memcpy(cs, csb, sizeof cs);
    }
    return DL_CONTACT_FAILED;
hit:
    if (hit_o || hit_sc) {
        c->fn(P, *t_hit, ob, csb);
        if (hit_o) {
            hit_o[0] = ob[0];
            hit_o[1] = ob[1];
        }
        if (hit_sc)
            trig_at(P, csb, *t_hit, 0.0, hit_sc);
    }
    return DL_CONTACT_HIT;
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
    const double fmax = P->wmax / DL_TWO_PI;
    const double mag = fabs(P->y_R) + fabs(P->vy) * t_end + 0.5 * P->G * t_end * t_end +
                       P->M[0] * (1.0 + DL_TWO_PI * (1.0 + fmax * t_end));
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

#define DEPTH_REFUSE DL_CERTIFIED_DEPTH_REFUSE

static dl_verdict flight_contact(const cpath *P, double t_from, double t_end, double depth,
                                 double tol, double *t_hit, double hit_o[2], double hit_sc[4],
                                 long *work)
{
    const double hop0 = 8.0 * DBL_EPSILON * (fabs(P->vy) + P->wmax * P->M[0]);
    crossing c = {.fn = gap_eval,
                        .beta = {P->amp[0], P->amp[1], P->amp[2]},
                        .rho = P->M[TN + 1] * INV_FACT[TN + 1],
                        .b2 = P->G + P->M[2],
                        .b4 = P->M[4],
                        .b3 = P->M[3],
                        .floor2 = -(P->G + P->M[2]),
                        .depth = depth,
                        .tol = tol,
                        .env_lo = 0.0,
                        .env_hi = 0.0,
                        /* the near-launch form's rounding: ~eps per term of
                         * d0 + w0 t - a0 t^2/2 - sum a (c0 c2(u) - s0 s1(u)) */
                        .hop = {hop0, 8.0 * DBL_EPSILON * 0.5 * (P->G + P->M[2]),
                                8.0 * DBL_EPSILON * P->M[3] / 6.0,
                                8.0 * DBL_EPSILON * P->M[4] / 24.0},
                        .rise = 64.0 * hop0};
    /* Where the parabola y_R + vy t - G t^2/2 stays above M0 = sum of the
     * amplitudes >= Psi, the gap is positive whatever the phases: the roots
     * of the parabola at M0, each endpoint checked (the parabola is concave,
     * so the interval between two checked points is above them). */
    /* at rest in x the wave term's amplitude is A |cos 2 pi x| exactly */
    const double M0 = P->vx == 0.0 ? 2.0 * P->amp[0] * fabs(P->cx0) + P->amp[2] : P->M[0];
    const double D = P->vy * P->vy - 2.0 * P->G * (M0 - P->y_R);
    if (D > 0.0) {
        const double r = sqrt(D), q = P->vy + (P->vy >= 0.0 ? r : -r);
        double t1 = q / P->G, t2 = q != 0.0 ? 2.0 * (M0 - P->y_R) / q : t1;
        if (t1 > t2) {
            const double x = t1;
            t1 = t2;
            t2 = x;
        }
        t1 += 1e-12 * (1.0 + fabs(t1));
        t2 -= 1e-12 * (1.0 + fabs(t2));
        if (t1 < 0.0)
            t1 = 0.0;
        if (t2 > t1 && P->y_R + P->vy * t1 - 0.5 * P->G * t1 * t1 > M0 &&
            P->y_R + P->vy * t2 - 0.5 * P->G * t2 * t2 > M0) {
            c.env_lo = t1;
            c.env_hi = t2;
        }
    }
    return first_crossing(P, &c, t_from, t_end, t_hit, hit_o, hit_sc, work);
}

dl_verdict dl_certified_contact(const dl_model *m, const dl_launch *L, double t_from,
                                double window, double depth, double tol, double *t_hit,
                                long *work)
{
    long dummy = 0;
    /* the bounds assume the drag-free parabola and the vertical offset R*
     * (dl_sim_next refuses those variants with the certified solver too) */
    if (m->drag != 0.0 || m->normal_offset)
        return DL_CONTACT_FAILED;
    cpath P;
    path_init(m, L, &P);
    const double r = path_rounding(&P, t_from + window);
    return flight_contact(&P, t_from, t_from + window, depth > r ? depth : r, tol, t_hit, NULL,
                          NULL, work ? work : &dummy);
}

static dl_verdict cert_first_contact(const dl_model *m, const dl_launch *L, double t_from,
                                     double *t_hit)
{
    long work = 0;
    cpath P;
    path_init(m, L, &P);
    return flight_contact(&P, t_from, m->max_flight, path_depth(m, &P, m->max_flight),
                          m->solver_tol, t_hit, NULL, NULL, &work);
}

/* n (its T, x, vx set) placed on the surface, moving with it: y = Psi + R*,
 * vy = dPsi/dt along the path; P its path data (from: see path_init_x). */
static void place_on_surface(const dl_model *m, dl_launch *n, const cpath *from, cpath *P,
                             const double *sc)
{
    path_init_x(m, n, P, from, sc);
    n->y = P->psi0 + m->R;
    n->vy = P->psi1;
    path_motion(m, n, P); /* now the path data of n itself */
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
    place_on_surface(m, &n, PL, &s->cert_path, NULL);
    ev->kind = DL_EV_STICK;
    ev->state = n;
    ev->t_flight = t;
    s->cur = n;
    keep_path(s);
    s->phase = DL_PHASE_STUCK;
    s->t_from = 0.0;
    s->sticks++;
}

static dl_status cert_step(dl_sim *s, dl_event *ev, dl_err *err)
{
    const dl_model *m = s->m;
    const double tol = m->solver_tol, window = m->max_flight;
    memset(ev, 0, sizeof *ev);
    cpath tmp;
    if (s->phase == DL_PHASE_SETTLING) {
        /* the path kept at the impact that began the settling */
        const cpath *PL =
            s->cert_path_ok && launch_same(&s->cert_path_key, &s->cur) ? &s->cert_path : NULL;
        stick_event(s, PL, s->t_from, s->settle_x, s->settle_stop, ev);
        return DL_OK;
    }
    if (s->phase == DL_PHASE_STUCK) {
        const cpath *P = cur_path(s, &tmp);
        /* The lift-off depth is fixed, not tied to tol: a dip of the
         * contact force per mass below zero shallower than 1e-9 G, which
         * lasts ~sqrt(1e-9 G / |F''|), would lift the droplet by less than
         * ~1e-9 G t^2 ~ 1e-12 Y: below any declared contact depth. */
        const double lift_depth = 1e-9 * m->G;
        double t_l = 0.0;
        double lift_sc[4]; /* the lift-off's trigonometry, for its launch */
        double o0[4], cs0[CS_N];
        lift_eval(P, 0.0, o0, cs0);
        dl_verdict v;
        if (o0[0] <= -lift_depth) {
            /* the surface decelerates faster than G already (a stick at the
             * instant of an impact, often): the lift-off is now, as the
             * search's first test would find, without its set-up */
            ++s->work;
            memcpy(lift_sc, cs0 + 6, sizeof lift_sc); /* the launch's own */
            v = DL_CONTACT_HIT;
        } else {
            const crossing c = {.fn = lift_eval,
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
            v = first_crossing(P, &c, 0.0, window, &t_l, NULL, lift_sc, &s->work);
        }
        if (v == DL_CONTACT_NONE) {
            /* still on the surface after the window: report the ride */
            /* (P may be s->cert_path itself: on_surface allows that) */
            dl_launch n = on_surface(m, &s->cur, P, window, &s->cert_path, NULL);
            ev->kind = DL_EV_STICK;
            ev->state = n;
            ev->t_flight = window;
            s->cur = n;
            keep_path(s);
            return DL_OK;
        }
        if (v != DL_CONTACT_HIT)
            return cert_failed(s, "lift-off search", v, err);
        dl_launch n = on_surface(m, &s->cur, P, t_l, &s->cert_path, lift_sc);
        ev->kind = DL_EV_LIFTOFF;
        ev->state = n;
        ev->t_flight = t_l;
        s->cur = n;
        keep_path(s);
        s->phase = DL_PHASE_FLIGHT;
        s->t_from = 0.0;
        s->liftoffs++;
        return DL_OK;
    }
    /* Flight (also the fall from rest and a flight after lift-off). */
    const cpath *P = cur_path(s, &tmp);
    const double rounding = path_rounding(P, window), floor_d = cert_depth(m);
    const double depth = rounding > floor_d ? rounding : floor_d; /* path_depth */
    if (!(rounding <= DEPTH_REFUSE))
        return dl_fail(err, DL_ENUMERIC,
                       "certified solver: the launch at T = %.17g, x = %.17g (y = %.17g, vx = "
                       "%.17g, vy = %.17g) is too fast for a certified search: the gap's "
                       "rounding over the %g T_F window reaches %.3g Y (> %g Y)",
                       dl_time_to_double(s->cur.T), s->cur.x, s->cur.y, s->cur.vx, s->cur.vy,
                       window, rounding, DEPTH_REFUSE);
    if (depth > s->depth_max)
        s->depth_max = depth;
    double t_hit, o[2];
    double hit_sc[4]; /* the contact's trigonometry, for the law */
    dl_verdict v = flight_contact(P, s->t_from, window, depth, tol, &t_hit, o, hit_sc, &s->work);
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
    path_init_x(m, &s->cur, &s->cert_path, NULL, imp.sc); /* the law's phases at this contact */
    keep_path(s);
    const double w_out = s->cert_path.w0, a0q = s->cert_path.a0, M3q = s->cert_path.M[3];
    if (!(w_out > 0.0)) {
        /* leaves into the surface: sticks at once (a single impact: v_x
         * as the law left it) */
        s->phase = DL_PHASE_SETTLING;
        s->settle_x = s->cur.x;
        s->settle_stop = 0;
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
            s->settle_stop = e_t < 1.0;
            s->settle_x = s->cur.x + s->cur.vx * (e_t < 1.0 ? t0 / (1.0 - e * e_t) : sigma);
            ev->shadow_start = 1;
        }
    }
    return DL_OK;
}

dl_status dl_stick_next(dl_sim *s, dl_event *ev, dl_err *err)
{
    /* the undo copy leaves out the kept path data (a stale one is never
     * used: it is checked against the launch) */
    dl_sim keep;
    memcpy(&keep, s, offsetof(dl_sim, cert_path_ok));
    dl_status st = cert_step(s, ev, err);
    if (st != DL_OK)
        return st;
    if (ev->t_flight > 0.0) {
        s->zero_run = 0;
    } else if (++s->zero_run > MAX_ZERO_RUN) {
        const int run = s->zero_run;
        memcpy(s, &keep, offsetof(dl_sim, cert_path_ok));
        return dl_fail(err, DL_ENUMERIC,
                       "certified solver: no progress: %d events of zero duration in a row at "
                       "T = %.17g, x = %.17g, y = %.17g, vx = %.17g, vy = %.17g",
                       run, dl_time_to_double(s->cur.T), s->cur.x, s->cur.y, s->cur.vx,
                       s->cur.vy);
    }
    return DL_OK;
}

const dl_solver dl_solver_certified = {"certified", cert_first_contact, 0, cert_depth,
                                       DL_SOLVER_EXACT};
