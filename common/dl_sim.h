/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_SIM_H
#define DROPLAB_DL_SIM_H

/* One trajectory as a sequence of events.  The caller owns the loop:
 *
 *     dl_sim s; dl_event ev;
 *     dl_sim_start(&s, &model, x0, dl_time_make(0));
 *     while (dl_sim_next(&s, &ev, &err) == DL_OK && dl_time_to_double(ev.state.T) < T_max)
 *         ...
 *
 * Between two events the droplet flies on the parabola of the earlier
 * event's launch state (dl_launch_position() gives x at any time of it). */

#include "dl_model.h"

/* Contact search strategies (GSL-style const tables). */
typedef enum dl_verdict {
    DL_CONTACT_HIT,    /* a contact at *t_hit */
    DL_CONTACT_NONE,   /* no contact within the flight window */
    DL_CONTACT_UNCONVERGED, /* the refinement stopped short of its tolerance; *t_hit
                               is its last point */
    DL_CONTACT_FAILED  /* no usable answer */
} dl_verdict;

typedef struct dl_solver {
    const char *name;
    /* The first contact after t_from (> t_from; t_from = 0 at a launch). */
    dl_verdict (*first_contact)(const dl_model *m, const dl_launch *L, double t_from,
                                double *t_hit);
    /* Paper mode keeps an unconverged bisection's last point, as the
     * author's code did; other solvers treat it as a failure. */
    int accepts_unconverged;
} dl_solver;

/* The author's numerics: fixed steps of m->dt; at the first step on or below
 * the surface, bisection on [t - dt, t] until |gap| < m->tol.  Can miss a
 * contact that dips below and back within one step, by design.  A bisection
 * that exhausts m->max_halvings (both ends below the surface: a start inside
 * the bath) keeps its last midpoint, as the author's code did. */
extern const dl_solver dl_solver_paper;

const dl_solver *dl_solver_find(const char *name);
/* The known solver names, comma separated, into buf. */
void dl_solver_list(char *buf, size_t size);

typedef enum dl_event_kind {
    DL_EV_FIRST_IMPACT, /* the first impact, from rest */
    DL_EV_IMPACT,       /* an ordinary impact (a row of the author's output) */
    DL_EV_SNAP          /* shadowing: placed back onto the surface */
} dl_event_kind;

typedef struct dl_event {
    dl_event_kind kind;
    dl_launch state;    /* the launch state after the event */
    double t_flight;    /* time since the previous launch */
    double We, C_N, C_T;/* impacts only (0 for snaps) */
    int shadow_start;   /* this impact starts shadowing */
} dl_event;

typedef enum dl_phase {
    DL_PHASE_FIRST,  /* falling from rest towards the first impact */
    DL_PHASE_FLIGHT, /* flying after an impact (or after shadowing ended) */
    DL_PHASE_SHADOW  /* shadowing the surface */
} dl_phase;

typedef struct dl_sim {
    const dl_model *m;
    const dl_solver *solver;
    dl_launch cur;    /* current launch state */
    dl_phase phase;
    double t_from;    /* the search resumes after this time since launch */
    long impacts;
    long snaps;
    long unconverged; /* paper-mode bisections that kept their last point */
    /* cache: sin/cos of the frozen x of a shadowing chain */
    double shadow_x, shadow_sx, shadow_cx;
    int shadow_x_valid;
} dl_sim;

/* The paper's start: rest at 1.1 (A* + 1) above x0, at time T0. */
void dl_sim_start(dl_sim *s, const dl_model *m, const dl_solver *solver, double x0,
                  dl_time T0);

/* Advances to the next event.  DL_ENUMERIC with a message when the search
 * finds no contact within max_flight, fails to converge, or the impact law
 * meets a non-finite value; the state is then unchanged. */
dl_status dl_sim_next(dl_sim *s, dl_event *ev, dl_err *err);

/* Horizontal position at time T during the flight of launch L. */
static inline double dl_launch_position(const dl_launch *L, dl_time T)
{
    return L->x + L->vx * dl_time_diff(T, L->T);
}

#endif
