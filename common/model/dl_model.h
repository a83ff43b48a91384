/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_MODEL_H
#define DROPLAB_DL_MODEL_H

/* The droplet model of docs/model.md in dimensionless units:
 * time in Faraday periods T_F, x in wavelengths lambda_F, y in Y = g/(2 pi f)^2.
 * A dl_model is compiled once from dl_params and is read-only afterwards, so
 * one model can serve many threads. */

#include "dl_error.h"
#include "dl_params.h"
#include "dl_time.h"

#include <math.h>
#include <stddef.h>

typedef enum dl_shadow_kind {
    DL_SHADOW_PAPER,  /* the author's remedy, horizontal position frozen */
    DL_SHADOW_MOVING, /* the same, the droplet keeps moving horizontally */
    DL_SHADOW_STICK   /* analytic sticking and lift-off (certified solver) */
} dl_shadow_kind;

typedef struct dl_model {
    /* the dimensionless set */
    double A;        /* A*, wave amplitude */
    double gamma;    /* gamma*, bath acceleration */
    double R;        /* R*, droplet radius (a pure gauge in paper mode) */
    double G;        /* 16 pi^2 */
    double phi;      /* frac(phi*) */
    double cos_phi, sin_phi; /* of 2 pi phi, for the second harmonic */
    /* scales for the impact law, which works in physical units */
    double vx_unit;  /* lambda_F/T_F, mm/s */
    double vy_unit;  /* Y/T_F, mm/s */
    double Y_over_lambda; /* Y/lambda_F: slopes in physical units, 1 */
    double weber_per_u2;  /* We per (mm/s)^2 of normal speed: rho R / sigma, s^2/mm^2 */
    /* paper-mode numerics */
    double tol;         /* bisection stop |gap| < tol, Y */
    double max_flight;  /* longest flight searched, T_F */
    long max_halvings;  /* bisection halvings at most */
    double stepper_trust; /* bound on the stepper's gap error, Y */
    double solver_tol; /* impact-time tolerance of the non-paper solvers */
    /* the contact physics after an impact into the surface: the paper's
     * shadowing (x frozen; default), the variant that keeps x moving, or
     * analytic sticking; every solver computes it or refuses (dl_sim.h) */
    dl_shadow_kind shadowing;
    /* variant: Stokes drag in flight, the dimensionless rate nu* = nu T_F with
     * nu = 9 mu_a / (2 rho R^2) (dl_drag_rate); 0 = off (paper mode: the
     * flight is then the parabola, evaluated exactly as without the switch) */
    double drag;
    /* variant: contact when the centre is R* from the surface along its
     * normal (dl_radius_offset); 0 = the paper's vertical offset R* */
    int normal_offset;
    /* collision law (dl_law below); NULL or &dl_law_paper = the author's law */
    const struct dl_law *law;
    /* constant restitution coefficients of the classic law, 1; a negative
     * value (the default, -1) selects the author's Weber-number fits */
    double e_normal;
    double e_tangential;
    /* what it was built from, for output headers */
    dl_params params;
    dl_derived derived;
} dl_model;

dl_status dl_model_init(dl_model *m, const dl_params *p, dl_err *err);

/* The contact physics by name (paper, moving, stick): 0 and *out set, or -1. */
int dl_shadow_parse(const char *name, dl_shadow_kind *out);
const char *dl_shadow_name(dl_shadow_kind k);
/* 1 when m is the paper's physics (its law, its shadowing, no drag, the
 * vertical radius offset): what the converged model is derived for. */
int dl_model_paper_physics(const dl_model *m);

/* Bath surface and its partial derivatives at time T = whole + tau (only tau
 * matters; |tau| up to a few periods keeps full precision) and position x. */
typedef struct dl_surf {
    double psi;   /* Psi */
    double psi_x; /* dPsi/dx */
    double psi_T; /* dPsi/dT */
} dl_surf;

void dl_surface(const dl_model *m, double tau, double x, dl_surf *out);
/* 2 pi, for the phases in turns (model, certified solver) */
#define DL_TWO_PI 6.28318530717958647692528676655900577 /* 2 pi: the double 2 (double) pi */

/* A launch: the state just after an impact (or the start), from which the
 * flight is the parabola xi(t) = x + vx t, eta(t) = y + vy t - G t^2/2, or
 * with Stokes drag (m->drag = nu* > 0) its exponential closed form below. */
typedef struct dl_launch {
    dl_time T;       /* launch time, T_F */
    double x, y;     /* position: lambda_F, Y */
    double vx, vy;   /* velocity: lambda_F/T_F, Y/T_F */
} dl_launch;

/* ---- Stokes drag in flight ------------------------------------------------
 * dv/dt = -nu v - G e_y has, with s = nu t,
 *     vx(t) = vx e^-s,             x(t)  = x + vx t phi1(s),
 *     vy(t) = vy e^-s - G t phi1(s), eta(t) = y + vy t phi1(s) - G t^2 phi2(s),
 * phi1(s) = (1 - e^-s)/s and phi2(s) = (e^-s - 1 + s)/s^2, the spec's
 * (vy + G/nu)(1 - e^-s)/nu - G t/nu rearranged so that nothing cancels for
 * small s: phi1 from expm1, phi2 from its Taylor series below s = 1/2.
 * As nu -> 0 they tend to 1 and 1/2: the parabola. */

/* nu* = nu T_F, nu = 9 mu_a / (2 rho R^2) (Stokes: 6 pi mu_a R v over the
 * mass 4/3 pi R^3 rho), from [air] air_viscosity_kg_mm_s, [oil]
 * density_kg_mm3, [droplet] radius_mm; 1.  The defaults give 0.0278. */
double dl_drag_rate(const dl_params *p);
/* phi1(s) = (1 - e^-s)/s and phi2(s) = (e^-s - 1 + s)/s^2, s >= 0 (1 and
 * 1/2 at s = 0), to a few ulps. */
void dl_drag_phi(double s, double *phi1, double *phi2);

/* The flight at time t after launch with drag on; the state's T is not set. */
void dl_flight_drag(const dl_model *m, const dl_launch *L, double t, dl_launch *at);

/* Height of the droplet's centre at time t after launch. */
static inline double dl_eta(const dl_model *m, const dl_launch *L, double t)
{
    if (m->drag != 0.0) {
        dl_launch a;
        dl_flight_drag(m, L, t, &a);
        return a.y;
    }
    return L->y + L->vy * t - 0.5 * m->G * t * t;
}

/* Horizontal position at time t after launch. */
static inline double dl_xi(const dl_model *m, const dl_launch *L, double t)
{
    if (m->drag != 0.0) {
        double p1, p2;
        dl_drag_phi(m->drag * t, &p1, &p2);
        return L->x + L->vx * t * p1;
    }
    return L->x + L->vx * t;
}

/* Position and velocity at time t after launch (x, y, vx, vy of *at; T is
 * not set): the parabola, or the drag flight. */
static inline void dl_flight(const dl_model *m, const dl_launch *L, double t, dl_launch *at)
{
    if (m->drag != 0.0) {
        dl_flight_drag(m, L, t, at);
        return;
    }
    at->x = L->x + L->vx * t;
    at->y = L->y + L->vy * t - 0.5 * m->G * t * t;
    at->vx = L->vx;
    at->vy = L->vy - m->G * t;
}

/* The vertical distance from the surface to the centre at contact, Y: R*
 * (the paper), or with m->normal_offset R* sqrt(1 + (psi_x Y/lambda_F)^2),
 * i.e. R* / cos(phi_s): the centre R* from the surface along its normal.
 * This is the plane approximation: it treats the surface as its tangent
 * plane at the point below the centre.  On a surface of curvature kappa
 * (1/mm) the true normal foot lies about R sin(phi_s) to the side, where the
 * surface has left the plane by ~kappa R^2 sin^2(phi_s)/2: the relative
 * error of the offset is ~kappa R sin^2(phi_s)/2, at most 1.6% of R* for
 * A = 0.5 mm (gamma/gamma_F = 1.047: kappa R <= 0.245, slope <= 0.66; slope
 * and curvature peak half a node apart, so their product stays small). */
static inline double dl_radius_offset(const dl_model *m, double psi_x)
{
    if (m->normal_offset) {
        double k = psi_x * m->Y_over_lambda;
        return m->R * sqrt(1.0 + k * k);
    }
    return m->R;
}

/* The rate of the offset along a path at (tau, x) with horizontal velocity
 * vx, Y/T_F: d/dt R* sqrt(1 + k^2) = R* k (dk/dt) / sqrt(1 + k^2), k =
 * psi_x Y/lambda_F, dk/dt = (Psi_xT + Psi_xx vx) Y/lambda_F.  0 without the
 * normal offset.  The contact surface Psi + offset moves at psidot + this
 * rate: the laws use it for the relative speed and the shadowing test, the
 * shadowing snaps for the new vertical velocity (the offset plane is
 * parallel to the surface: same slope). */
double dl_offset_rate(const dl_model *m, double tau, double x, double vx);

/* eta - Psi - offset at time t after launch (negative below the surface;
 * offset = dl_radius_offset). */
double dl_gap(const dl_model *m, const dl_launch *L, double t);
/* The same, also returning the surface there (may be NULL). */
double dl_gap_surface(const dl_model *m, const dl_launch *L, double t, dl_surf *surf);

/* The gap at the steps t = k dt of one flight, by rotation recurrences: three
 * complex multiplications a step instead of six trigonometric calls.  It is
 * resynchronised with exact evaluations every DL_STEPPER_SYNC steps, so its
 * error stays below m->stepper_trust (in Y, scaled with A* + gamma*); a caller
 * that decides on the sign of a gap closer to zero than that re-evaluates it
 * with dl_gap(), so that every decision is the exact evaluation's. */
#define DL_STEPPER_SYNC 64

typedef struct dl_stepper {
    const dl_model *m;
    const dl_launch *L;
    double dt;
    long k;               /* current step index */
    double c1, s1;        /* cos, sin of 2 pi tau */
    double c2, s2;        /* cos, sin of 2 pi (2 tau - phi) */
    double cx, sx;        /* cos, sin of 2 pi x */
    double r1c, r1s, r2c, r2s, rxc, rxs; /* rotations by one step */
} dl_stepper;

void dl_stepper_init(dl_stepper *st, const dl_model *m, const dl_launch *L, double dt, long k);
double dl_stepper_gap(const dl_stepper *st);
void dl_stepper_advance(dl_stepper *st);

/* The author's fits of the restitution coefficients against the Weber
 * number, clamped to C_N in [DL_CN_MIN, DL_CN_MAX] and C_T in [DL_CT_MIN,
 * DL_CT_MAX].  We must be positive and finite (NaN otherwise).  C_N falls
 * with We, so DL_CN_MAX is its value as We -> 0. */
#define DL_CN_MIN 0.2
#define DL_CN_MAX 0.35
#define DL_CT_MIN 0.26
#define DL_CT_MAX 0.8
double dl_restitution_normal(double We);
double dl_restitution_tangential(double We);

/* The outcome of one impact. */
typedef struct dl_impact {
    dl_launch out;   /* the new launch state */
    double We, C_N, C_T;
    double u_n, u_t; /* normal and tangential speed relative to the surface, mm/s */
    double psidot;   /* rate of the surface along the path, Y/T_F */
    int shadow;      /* the droplet starts shadowing the surface */
    /* sin, cos of 2 pi tau and of 2 pi x at the contact (0, 1 for x on a
     * flat bath), as the law evaluated them: the new launch's phases */
    double sc[4];
} dl_impact;

/* The author's impact law at time t_star after launch L.  `first` selects
 * the first-impact form (from rest: theta_in = -pi/2, no horizontal or
 * convective term, never shadowing).  Fails with DL_ENUMERIC, naming the
 * quantity, on any non-finite value or a zero Weber number. */
dl_status dl_impact_paper(const dl_model *m, const dl_launch *L, double t_star,
                          int first, dl_impact *out, dl_err *err);

/* Collision laws as a const strategy table (GSL style).  `impact` has the
 * contract of dl_impact_paper: the launch state after a contact at t_star
 * after launch L, DL_ENUMERIC on any non-finite value. */
typedef struct dl_law {
    const char *name;
    dl_status (*impact)(const dl_model *m, const dl_launch *L, double t_star, int first,
                        const double *known, dl_impact *out, dl_err *err);
} dl_law;

/* The author's law (dl_impact_paper). */
extern const dl_law dl_law_paper;
/* The classic bouncing-ball law, in physical units: the droplet velocity
 * relative to the surface point (which moves vertically at Psi_T) is split
 * along the surface normal and tangent (slope Psi_x Y/lambda_F); the normal
 * part is reversed and scaled by e_N, the tangential part scaled by e_T, and
 * the surface velocity added back.  e_N, e_T are m->e_normal/e_tangential
 * when >= 0, else the author's fits C_N(We), C_T(We) with We from the
 * relative normal speed.  Mirror-symmetric in x; the new gap rate is exactly
 * -e_N times the old one.  `first` has no special form (frame-invariant). */
extern const dl_law dl_law_classic;

const dl_law *dl_law_find(const char *name);
/* The known law names, comma separated, into buf. */
void dl_law_list(char *buf, size_t size);

/* The model's law (m->law, or the paper law when NULL). */
dl_status dl_model_impact(const dl_model *m, const dl_launch *L, double t_star, int first,
                          dl_impact *out, dl_err *err);

/* For the contact searches (sim): the surface and the laws taking or giving
 * the trigonometry a caller already has (dl_turns.h computes it). */

/* dl_surface, also giving sin, cos of 2 pi tau and of 2 pi x (0, 1 when
 * A* = 0) in sc. */
void dl_surface_sc(const dl_model *m, double tau, double x, dl_surf *out, double sc[4]);
/* dl_surface with sin and cos of 2 pi x given (a point visited repeatedly). */
void dl_surface_at_x(const dl_model *m, double tau, double sx, double cx, dl_surf *out);

/* The contact both laws start from: the incoming state *in at t_star after
 * L (the drag flight or the parabola), the surface s under it and sc as
 * dl_surface_sc gives them, or from `known` (may be NULL): sin, cos of 2 pi
 * tau and of 2 pi x there already (the certified search's, to rounding);
 * returns tau = L's phase + t_star, turns. */
double dl_contact_point(const dl_model *m, const dl_launch *L, double t_star,
                        const double *known, dl_launch *in, dl_surf *s, double sc[4]);

/* The paper law's impact with the contact's trigonometry known (see
 * dl_contact_point). */
dl_status dl_impact_paper_sc(const dl_model *m, const dl_launch *L, double t_star, int first,
                             const double *known, dl_impact *out, dl_err *err);

/* dl_model_impact with the contact's trigonometry known (see
 * dl_contact_point). */
dl_status dl_model_impact_sc(const dl_model *m, const dl_launch *L, double t_star, int first,
                             const double *known, dl_impact *out, dl_err *err);

/* The paper's initial condition: at rest at height 1.1 (A* + 1) above x0. */
dl_launch dl_initial_launch(const dl_model *m, double x0, dl_time T0);

#endif
