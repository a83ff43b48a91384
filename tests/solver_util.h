/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_TESTS_SOLVER_UTIL_H
#define DROPLAB_TESTS_SOLVER_UTIL_H

/* Helpers shared by the model and solver tests (static: each test is one
 * program). */

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <cmocka.h>

#include "dl_sim.h"
#include "test_util.h"

/* The default model at gamma/gamma_F = ratio (A* = 0 at or below 1). */
static inline dl_model model_at(double ratio)
{
    dl_params p;
    dl_err err;
    dl_params_default(&p);
    p.gamma_ratio = ratio;
    dl_model m;
    if (dl_model_init(&m, &p, &err) != DL_OK)
        fail_msg("model: %s", err.msg);
    return m;
}

/* The same with the certified solver's tolerance, on the sticking physics
 * (shadowing = stick) that the certified solver's own tests exercise; the
 * converged paper model (shadowing = paper) has tests of its own. */
static inline void model_ratio(dl_model *m, double ratio, double solver_tol)
{
    dl_params p;
    dl_err err;
    dl_params_default(&p);
    p.gamma_ratio = ratio;
    p.solver_tolerance = solver_tol;
    if (dl_model_init(m, &p, &err) != DL_OK)
        fail_msg("model: %s", err.msg);
    m->shadowing = DL_SHADOW_STICK;
}

/* A* = 0 and gamma* = g_star: the bouncing ball on a vibrating plate. */
static inline void model_ball(dl_model *m, double g_star, double e, double solver_tol)
{
    model_ratio(m, g_star / 4.29, solver_tol);
    m->law = &dl_law_classic;
    m->e_normal = e;
    m->e_tangential = e;
}

static inline void next_ok(dl_sim *s, dl_event *ev)
{
    dl_err err;
    dl_status st = dl_sim_next(s, ev, &err);
    if (st != DL_OK)
        fail_msg("dl_sim_next: %s", err.msg);
}

/* The next impact (skipping stick and lift-off events). */
static inline void next_impact(dl_sim *s, dl_event *ev)
{
    do
        next_ok(s, ev);
    while (ev->kind != DL_EV_IMPACT && ev->kind != DL_EV_FIRST_IMPACT);
}

static inline double T_of(const dl_event *ev) { return dl_time_to_double(ev->state.T); }

#endif
