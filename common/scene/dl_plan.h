/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_PLAN_H
#define DROPLAB_DL_PLAN_H

/* A scene compiled into the cheapest model that computes its outputs:
 * which parts of the physics are evaluated, and what is recorded.  Every
 * reduction here is exact (it drops terms that are zero, or records that no
 * output reads), so a reduced run equals the full one to rounding. */

#include <stdio.h>

#include "dl_model.h"
#include "dl_scene.h"

typedef struct dl_plan {
    /* physics */
    int wave;           /* the Faraday wave term is evaluated (A* > 0) */
    int horizontal;     /* horizontal motion is computed (it can arise) */
    int drag;           /* closed-form Stokes flight instead of the parabola */
    double drag_rate;   /* its nu* = nu T_F (dl_drag_rate), 1; 0 when off */
    int normal_offset;  /* the radius offset along the surface normal (variant) */
    dl_shadow_kind shadowing; /* the contact physics (dl_model.shadowing) */
    /* what is recorded, per start */
    int paths;          /* every event (figures of x(t), impacts) */
    int samples;        /* positions at velocity_rate_hz (velocity statistics) */
    int displacements;  /* x(T) - x0 at the sample times (d(t), D) */
    int residence;      /* residence times near sites (regimes) */
    double sample_rate_hz;
    double ring_wavelengths; /* > 0: positions wrapped on a ring of this many wavelengths */
} dl_plan;

dl_status dl_plan_compile(const dl_scene *sc, dl_plan *plan, dl_err *err);

/* Applies the plan's physics switches to a model built from sc->params. */
void dl_plan_apply(const dl_plan *plan, dl_model *m);

/* What was modelled and what was left out, for `droplab run --explain`. */
void dl_plan_explain(const dl_scene *sc, const dl_plan *plan, FILE *fp);

#endif
