/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_CERTIFIED_IMPL_H
#define DROPLAB_DL_CERTIFIED_IMPL_H

/* Private to the certified solver's files (the GSL roots/ pattern):
 *   dl_certified_path.c    a launch's path data and the gap's evaluators
 *   dl_certified_search.c  the certified first-crossing search, the solver
 *   dl_certified_stick.c   the sticking event loop (shadowing = stick)
 * The public interface is dl_certified.h; docs/solvers.md has the method. */

#include <float.h>
#include <math.h>

#include "dl_certified.h"
#include "dl_turns.h"

/* The certified solver's data of one launch's path (dl_certified_path.c fills
 * and reads it).  dl_sim holds one in its opaque room (dl_sim.h:
 * dl_cpath_room), so that the path an event computes for its new launch (a
 * rebound, a stick, a lift-off) is the next search's, in place, without a
 * copy.  Doubles only: the room is an array of doubles of the same size. */

/* Degree of the certified search's Taylor models. */
#define DL_CPATH_TN 8

typedef struct dl_cpath {
    double amp[3];      /* amplitudes of the three sinusoids, Y */
    double w[3];        /* their angular frequencies along the path, 2 pi (1 +- vx), 4 pi,
                           rad/T_F */
    double c0[3], s0[3];/* cos, sin of their phases at the launch */
    double tau, xr, vx; /* launch phase and position (turns, wavelengths), speed */
    double x0;          /* the launch's x as stored (later events store x0 + vx t, rounded) */
    double cphi, sphi;  /* cos, sin of 2 pi phi* */
    double sx0, cx0;    /* sin, cos of 2 pi x at the launch (0, 1 on a flat bath) */
    double st0, ct0;    /* sin, cos of 2 pi tau at the launch */
    double psi0, psi1, psi2; /* Psi, dPsi/dt, d2Psi/dt2 along the path at t = 0 */
    double d0;          /* gap at t = 0, Y (0 for a launch on the surface) */
    double w0;          /* gap rate at t = 0, Y/T_F */
    double a0;          /* G + psi2: minus the gap's curvature at t = 0, Y/T_F^2 */
    double y_R;         /* y - R*, Y */
    double vy;          /* Y/T_F */
    double G;           /* 16 pi^2 (the model's, kept here for the evaluators) */
    double wmax;        /* largest |w_i| with amp_i != 0, rad/T_F */
    double M[DL_CPATH_TN + 4];   /* M[k] = sum amp_i |w_i|^k (only the k used are set) */
    double wk[3][DL_CPATH_TN - 3]; /* w_i^k / k!, k = 4..TN at [k - 4], for the Taylor models */
} dl_cpath;

_Static_assert(sizeof(dl_cpath) == sizeof(dl_cpath_room),
               "dl_cpath must fill dl_sim.h's dl_cpath_room exactly: set DL_CPATH_DOUBLES");

/* The path kept in s (its room, as the solver's type). */
static inline dl_cpath *dl_cert_room(dl_sim *s)
{
    return (dl_cpath *)(void *)s->cert.path.opaque;
}

static inline const dl_cpath *dl_cert_room_c(const dl_sim *s)
{
    return (const dl_cpath *)(const void *)s->cert.path.opaque;
}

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

/* ---- path data and evaluators (dl_certified_path.c) ---- */

void dl_cert_path_motion(const dl_model *m, const dl_launch *L, cpath *P);
void dl_cert_path_init_x(const dl_model *m, const dl_launch *L, cpath *P, const cpath *from,
                        const double *sc);
void dl_cert_path_init(const dl_model *m, const dl_launch *L, cpath *P);
/* s's kept path data when it is that of s->cur, else NULL. */
const cpath *dl_cert_kept_path(const dl_sim *s);
/* The path data of s->cur: s's own, kept from the event that made it, or
 * new in *tmp. */
const cpath *dl_cert_cur_path(const dl_sim *s, cpath *tmp);
/* s's kept path (dl_cert_room), just filled, is the path of s->cur. */
void dl_cert_keep_path(dl_sim *s);
void dl_cert_gap_eval(const cpath *P, double t, double o[4], double cs[CS_N]);
void dl_cert_lift_eval(const cpath *P, double t, double o[4], double cs[CS_N]);

/* ---- the search (dl_certified_search.c) ---- */

dl_verdict dl_cert_first_crossing(const cpath *P, const crossing *c, double t_from, double t_end,
                                 double *t_hit, double hit_o[2], double hit_sc[4], long *work);
double dl_cert_depth_floor(const dl_model *m);
double dl_cert_path_rounding(const cpath *P, double t_end);
dl_verdict dl_cert_flight_contact(const cpath *P, double t_from, double t_end, double depth,
                                 double tol, double *t_hit, double hit_o[2], double hit_sc[4],
                                 long *work);

/* ---- the event's trigonometry, inline: the search's hit and the loop's launches ---- */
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

static inline void trig_at(const cpath *P, const double cs[CS_N], double b, double d, double sc[4])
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

#endif
