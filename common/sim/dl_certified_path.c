/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The certified solver's path data of one launch and the gap's evaluators
 * along it (see dl_certified_impl.h for the module's parts). */
#include "dl_certified_impl.h"

#include <stddef.h>
#include <stdint.h>
#include <string.h>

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
void dl_cert_path_motion(const dl_model *m, const dl_launch *L, cpath *P)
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
void dl_cert_path_init_x(const dl_model *m, const dl_launch *L, cpath *P, const cpath *from,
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
            dl_cert_path_motion(m, L, P); /* the phases and Psi at t = 0 are from's */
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
    dl_cert_path_motion(m, L, P);
}

void dl_cert_path_init(const dl_model *m, const dl_launch *L, cpath *P)
{
    dl_cert_path_init_x(m, L, P, NULL, NULL);
}

static int launch_same(const dl_launch *a, const dl_launch *b)
{
    return a->T.whole == b->T.whole && a->T.frac == b->T.frac && a->x == b->x &&
           a->y == b->y && a->vx == b->vx && a->vy == b->vy;
}

const cpath *dl_cert_kept_path(const dl_sim *s)
{
    return s->cert.path_ok && launch_same(&s->cert.path_key, &s->cur) ? dl_cert_room_c(s) : NULL;
}

const cpath *dl_cert_cur_path(const dl_sim *s, cpath *tmp)
{
    const cpath *kept = dl_cert_kept_path(s);
    if (kept)
        return kept;
    dl_cert_path_init(s->m, &s->cur, tmp);
    return tmp;
}

/* s's kept path (dl_cert_room), just filled, is the path of s->cur. */
void dl_cert_keep_path(dl_sim *s)
{
    s->cert.path_key = s->cur;
    s->cert.path_ok = 1;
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
void dl_cert_gap_eval(const cpath *P, double t, double o[4], double cs[CS_N])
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
void dl_cert_lift_eval(const cpath *P, double t, double o[4], double cs[CS_N])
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
