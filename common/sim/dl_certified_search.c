/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The certified contact search.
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
#include "dl_certified_impl.h"

#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* Caps that bound the work per event: steps of one search, iterations of
 * one refinement (bisection alone needs ~60 to reach 1e-14 from 4). */
#define MAX_STEPS 200000L
#define MAX_REFINE 200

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

/* The first point after t_from where F <= 0, skipping no dip deeper than
 * c->depth.  Kept whole (about 200 lines): it is one stepping loop whose
 * every branch updates the same certified state (the step's start a, F and
 * its derivatives o, the trigonometry cs) and ends at the one `hit:` exit;
 * the branches read as the search's cases in order, and split apart each
 * would take and return that state by pointer.  hit_o (may be NULL) receives F and F' at the hit, hit_sc (may
 * be NULL) the hit's trigonometry as trig_at gives it (for the next
 * launch). */
dl_verdict dl_cert_first_crossing(const cpath *P, const crossing *c, double t_from, double t_end,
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
double dl_cert_depth_floor(const dl_model *m)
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
double dl_cert_path_rounding(const cpath *P, double t_end)
{
    const double fmax = P->wmax / DL_TWO_PI;
    const double mag = fabs(P->y_R) + fabs(P->vy) * t_end + 0.5 * P->G * t_end * t_end +
                       P->M[0] * (1.0 + DL_TWO_PI * (1.0 + fmax * t_end));
    return 2.0 * DBL_EPSILON * mag;
}

static double path_depth(const dl_model *m, const cpath *P, double t_end)
{
    const double r = dl_cert_path_rounding(P, t_end), d = dl_cert_depth_floor(m);
    return r > d ? r : d;
}

double dl_cert_depth(const dl_model *m, const dl_launch *L)
{
    cpath P;
    dl_cert_path_init(m, L, &P);
    return path_depth(m, &P, m->max_flight);
}

dl_verdict dl_cert_flight_contact(const cpath *P, double t_from, double t_end, double depth,
                                 double tol, double *t_hit, double hit_o[2], double hit_sc[4],
                                 long *work)
{
    const double hop0 = 8.0 * DBL_EPSILON * (fabs(P->vy) + P->wmax * P->M[0]);
    crossing c = {.fn = dl_cert_gap_eval,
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
    return dl_cert_first_crossing(P, &c, t_from, t_end, t_hit, hit_o, hit_sc, work);
}

dl_verdict dl_cert_contact(const dl_model *m, const dl_launch *L, double t_from,
                                double window, double depth, double tol, double *t_hit,
                                long *work)
{
    long dummy = 0;
    /* the bounds assume the drag-free parabola and the vertical offset R*
     * (dl_sim_next refuses those variants with the certified solver too) */
    if (m->drag != 0.0 || m->normal_offset)
        return DL_CONTACT_FAILED;
    cpath P;
    dl_cert_path_init(m, L, &P);
    const double r = dl_cert_path_rounding(&P, t_from + window);
    return dl_cert_flight_contact(&P, t_from, t_from + window, depth > r ? depth : r, tol, t_hit, NULL,
                          NULL, work ? work : &dummy);
}

static dl_verdict cert_first_contact(const dl_model *m, const dl_launch *L, double t_from,
                                     double *t_hit)
{
    long work = 0;
    cpath P;
    dl_cert_path_init(m, L, &P);
    return dl_cert_flight_contact(&P, t_from, m->max_flight, path_depth(m, &P, m->max_flight),
                          m->solver_tol, t_hit, NULL, NULL, &work);
}

const dl_solver dl_solver_certified = {"certified", cert_first_contact, 0, dl_cert_depth_floor,
                                       DL_SOLVER_EXACT};
