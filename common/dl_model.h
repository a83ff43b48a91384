/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_MODEL_H
#define DROPLAB_DL_MODEL_H

/* The droplet model of ../shared/spec/model.md in dimensionless units:
 * time in Faraday periods T_F, x in wavelengths lambda_F, y in Y = g/(2 pi f)^2.
 * A dl_model is compiled once from dl_params and is read-only afterwards, so
 * one model can serve many threads. */

#include "dl_error.h"
#include "dl_params.h"
#include "dl_time.h"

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
    double dt;          /* search step, T_F */
    double tol;         /* bisection stop |gap| < tol, Y */
    double max_flight;  /* longest flight searched, T_F */
    long max_halvings;  /* bisection halvings at most */
    double stepper_trust; /* bound on the stepper's gap error, Y */
    double solver_tol; /* impact-time tolerance of the non-paper solvers */
    /* variant: the droplet keeps moving horizontally while shadowing (the
     * paper freezes x); 0 in paper mode */
    int shadow_moving;
    /* what it was built from, for output headers */
    dl_params params;
    dl_derived derived;
} dl_model;

dl_status dl_model_init(dl_model *m, const dl_params *p, dl_err *err);

/* Bath surface and its partial derivatives at time T = whole + tau (only tau
 * matters; |tau| up to a few periods keeps full precision) and position x. */
typedef struct dl_surf {
    double psi;   /* Psi */
    double psi_x; /* dPsi/dx */
    double psi_T; /* dPsi/dT */
} dl_surf;

void dl_surface(const dl_model *m, double tau, double x, dl_surf *out);
/* The same with sin and cos of 2 pi x given (a point visited repeatedly). */
void dl_surface_at_x(const dl_model *m, double tau, double sx, double cx, dl_surf *out);
/* sin and cos of 2 pi u, u in turns, reduced exactly to the nearest quarter
 * turn (multiples of a quarter turn give exact zeros). */
void dl_sincos_turns(double u, double *s, double *c);

/* A launch: the state just after an impact (or the start), from which the
 * flight is the parabola xi(t) = x + vx t, eta(t) = y + vy t - G t^2/2. */
typedef struct dl_launch {
    dl_time T;       /* launch time, T_F */
    double x, y;     /* position: lambda_F, Y */
    double vx, vy;   /* velocity: lambda_F/T_F, Y/T_F */
} dl_launch;

/* Height of the droplet's centre at time t after launch. */
static inline double dl_eta(const dl_model *m, const dl_launch *L, double t)
{
    return L->y + L->vy * t - 0.5 * m->G * t * t;
}

/* eta - Psi - R* at time t after launch (negative below the surface). */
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
 * number, clamped to C_N in [0.2, 0.35] and C_T in [0.26, 0.8].  We must be
 * positive and finite (NaN otherwise). */
double dl_restitution_normal(double We);
double dl_restitution_tangential(double We);

/* The outcome of one impact. */
typedef struct dl_impact {
    dl_launch out;   /* the new launch state */
    double We, C_N, C_T;
    double u_n, u_t; /* normal and tangential speed relative to the surface, mm/s */
    double psidot;   /* rate of the surface along the path, Y/T_F */
    int shadow;      /* the droplet starts shadowing the surface */
} dl_impact;

/* The author's impact law at time t_star after launch L.  `first` selects
 * the first-impact form (from rest: theta_in = -pi/2, no horizontal or
 * convective term, never shadowing).  Fails with DL_ENUMERIC, naming the
 * quantity, on any non-finite value or a zero Weber number. */
dl_status dl_impact_paper(const dl_model *m, const dl_launch *L, double t_star,
                          int first, dl_impact *out, dl_err *err);

/* The paper's initial condition: at rest at height 1.1 (A* + 1) above x0. */
dl_launch dl_initial_launch(const dl_model *m, double x0, dl_time T0);

#endif
