/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_CPATH_H
#define DROPLAB_DL_CPATH_H

/* The certified solver's data of one launch's path (dl_certified_path.c fills
 * and reads it; nothing else should).  dl_sim holds one, so that the path
 * an event computes for its new launch (a rebound, a stick, a lift-off) is
 * the next search's, in place, without a copy. */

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

#endif
