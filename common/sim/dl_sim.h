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
 * Between two events the droplet flies on the parabola (or the drag flight)
 * of the earlier event's launch state (dl_launch_position() gives x at any
 * time of the parabola, dl_launch_position_model() of the model's flight). */

#include "dl_model.h"

struct dl_sim;
struct dl_event;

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
    /* The declared depth threshold, Y: no contact whose gap dips deeper than
     * this below the surface is ever skipped.  NULL: no guarantee (paper). */
    double (*depth_threshold)(const dl_model *m);
    /* What the solver can do (DL_SOLVER_*): dl_sim_next picks the event
     * loop from the model's physics (m->shadowing) and these flags. */
    unsigned caps;
} dl_solver;

/* Capabilities of a contact search.  A solver is numerics only: the contact
 * physics (shadowing as the paper does it, moving, sticking) is the model's,
 * and a solver either computes it or the run is refused, never replaced. */
enum {
    /* fixed steps of m->params.dt_TF: shadowing is computed step by step, as the
     * author's code does (the step is part of the answer) */
    DL_SOLVER_STEPPED = 1u << 0,
    /* contacts found with a guarantee (no dip deeper than the declared
     * depth skipped): the dt -> 0 limit of the paper's shadowing
     * (dl_limit.h) and analytic sticking are computed with it */
    DL_SOLVER_EXACT = 1u << 1,
    /* Stokes drag and the normal radius offset */
    DL_SOLVER_VARIANTS = 1u << 2
};

/* The author's numerics: fixed steps of m->params.dt_TF; at the first step on or below
 * the surface, bisection on [t - dt, t] until |gap| < m->tol.  Can miss a
 * contact that dips below and back within one step, by design.  A bisection
 * that exhausts m->max_halvings (both ends below the surface: a start inside
 * the bath) keeps its last midpoint, as the author's code did. */
extern const dl_solver dl_solver_paper;

/* The certified solver: contacts found with a guarantee (dl_certified.h
 * has its contract, its event loop and its search with explicit settings). */
extern const dl_solver dl_solver_certified;

const dl_solver *dl_solver_find(const char *name);
/* The known solver names, comma separated, into buf. */
void dl_solver_list(char *buf, size_t size);

typedef enum dl_event_kind {
    DL_EV_FIRST_IMPACT, /* the first impact, from rest */
    DL_EV_IMPACT,       /* an ordinary impact (a row of the author's output) */
    DL_EV_SNAP,         /* shadowing: placed back onto the surface */
    DL_EV_STICK,        /* certified: impacts accumulated, the droplet rides the surface
                           (also repeated every max_flight while it stays on it) */
    DL_EV_LIFTOFF       /* certified: the droplet leaves the surface tangentially */
} dl_event_kind;

typedef struct dl_event {
    dl_event_kind kind;
    dl_launch state;    /* the launch state after the event */
    double t_flight;    /* time since the previous launch */
    double We, C_N, C_T;/* impacts only (0 for snaps) */
    int shadow_start;   /* this impact starts shadowing (certified: a stick follows) */
    /* converged paper model, a ride (DL_EV_STICK): the droplet's x is frozen
     * (state.vx = 0 describes the motion) but it keeps this v_x for its
     * lift-off and the flight after it, as the author's shadowing does */
    double vx_kept;
} dl_event;

typedef enum dl_phase {
    DL_PHASE_FIRST,  /* falling from rest towards the first impact */
    DL_PHASE_FLIGHT, /* flying after an impact (or after shadowing ended) */
    DL_PHASE_SHADOW, /* shadowing the surface */
    DL_PHASE_SETTLING, /* certified: the accumulation ends (stick) t_from after cur;
                          converged paper model: a grazing impact at cur */
    DL_PHASE_STUCK   /* certified: riding the surface from cur */
} dl_phase;

/* Whether a solver computes a physics: the one rule set that scenes, the
 * command line and dl_sim_next apply (a solver is never swapped for another
 * physics behind the user's back). */
typedef enum dl_refusal {
    DL_COMPUTES = 0,
    DL_REFUSE_DRAG,             /* Stokes drag on an exact search */
    DL_REFUSE_OFFSET,           /* the normal radius offset on an exact search */
    DL_REFUSE_STICK_EXACT,      /* shadowing = stick needs an exact search */
    DL_REFUSE_MOVING_STEPPED,   /* shadowing = moving exists step by step only */
    DL_REFUSE_CONVERGED_LAW     /* the converged model is the paper law's */
} dl_refusal;

/* Variants of the flight and contact (bits of dl_solver_refusal's `variant`). */
enum { DL_VARIANT_DRAG = 1, DL_VARIANT_OFFSET = 2 };
/* The verdict for a solver's capabilities on a physics: the shadowing, the
 * paper law or another, the variants (DL_VARIANT_* bits). */
dl_refusal dl_solver_refusal(unsigned caps, dl_shadow_kind shadowing, int paper_law,
                             unsigned variant);
/* The same for a solver on a built model. */
dl_refusal dl_solver_refuses(const dl_solver *solver, const dl_model *m);
/* The reason, one sentence without a remedy (each front end names its own:
 * a command-line option, a scene key); "" for DL_COMPUTES. */
const char *dl_refusal_reason(dl_refusal r);
/* 1 when the remedy is the stepped (paper) solver, 0 when an exact one. */
int dl_refusal_wants_stepped(dl_refusal r);

/* The state of the exact event loops (dl_stick_next, dl_limit_next), in
 * the manner of REBOUND's integrator sub-structs: untouched by the stepped
 * loop. */
typedef struct dl_sim_exact {
    long sticks;      /* accumulations finished analytically (rides begun) */
    long liftoffs;
    int zero_run;     /* consecutive events of zero duration (a cap turns an
                         endless repetition into DL_ENUMERIC) */
    double settle_x;  /* settling: x at the stick, lambda_F */
    int settle_stop;  /* settling: 1 when the summed bounces stop the
                         tangential motion (e_T < 1) */
    double ride_vx;   /* converged paper model: the v_x kept while riding */
    int lifted;       /* converged paper model: the flight began at a tangential lift-off */
} dl_sim_exact;

/* Room for the certified search's path data of one launch (its layout is
 * the solver's own: dl_certified_impl.h, checked there to fill it): only
 * the solver's files read or write it. */
#define DL_CPATH_DOUBLES 59
typedef struct dl_cpath_room {
    double opaque[DL_CPATH_DOUBLES];
} dl_cpath_room;

/* The certified search's state: its cost and threshold so far, and the path
 * data of a launch kept from one event to the next (an impact's rebound, a
 * stick, a lift-off are each looked at twice); opaque outside the solver's
 * files, valid while path_key equals the simulation's cur. */
typedef struct dl_sim_cert {
    long work;        /* gap evaluations so far (bounded work per event) */
    double depth_max; /* the largest depth threshold used so far, Y */
    int path_ok;
    dl_launch path_key;
    dl_cpath_room path;
} dl_sim_cert;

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
    dl_refusal refusal; /* whether the solver computes the model's physics (at the start) */
    dl_sim_exact ex;  /* the exact event loops' state (stick, converged model) */
    /* last: the certified search's cache, which the loops' undo may keep */
    dl_sim_cert cert;
} dl_sim;

/* Fills an impact event (kind, launch state, flight time, We, C_N, C_T)
 * from the impact law's outcome; shadow_start is left to the caller. */
void dl_event_from_impact(dl_event *ev, const dl_impact *imp, double t_flight, int first);

/* For the event loops: the model's law at t_star after s->cur, the event
 * filled, s->cur the new launch, the phase SHADOW when the law says so
 * (FLIGHT otherwise), the search from the launch again. */
dl_status dl_sim_impact(dl_sim *s, double t_star, int first, dl_event *ev, dl_err *err);

/* The paper's start: rest at 1.1 (A* + 1) above x0, at time T0. */
void dl_sim_start(dl_sim *s, const dl_model *m, const dl_solver *solver, double x0,
                  dl_time T0);

/* An explicit launch state: the droplet flies from L (an ordinary flight:
 * its next contact is an ordinary impact, not the first-impact form). */
void dl_sim_start_state(dl_sim *s, const dl_model *m, const dl_solver *solver,
                        const dl_launch *L);

/* Advances to the next event.  DL_ENUMERIC with a message when the search
 * finds no contact within max_flight, fails to converge, or the impact law
 * meets a non-finite value; the state is then unchanged. */
dl_status dl_sim_next(dl_sim *s, dl_event *ev, dl_err *err);

/* Horizontal position at time T during the flight of launch L. */
static inline double dl_launch_position(const dl_launch *L, dl_time T)
{
    return L->x + L->vx * dl_time_diff(T, L->T);
}

/* The same for the model's flight (with Stokes drag when m->drag > 0; m
 * NULL or drag off: dl_launch_position, bit for bit). */
static inline double dl_launch_position_model(const dl_model *m, const dl_launch *L, dl_time T)
{
    if (!m || m->drag == 0.0)
        return dl_launch_position(L, T);
    return dl_xi(m, L, dl_time_diff(T, L->T));
}

#endif
