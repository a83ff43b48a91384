/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_CERTIFIED_H
#define DROPLAB_DL_CERTIFIED_H

/* The certified contact search and the sticking loop built on it. */

#include "dl_sim.h"

/* The certified solver (dl_certified_*.c, declared in dl_sim.h): the first contact after a launch
 * with the guarantee that no dip deeper than dl_cert_depth() is skipped
 * (max(m->solver_tol, 1e-12) Y, or the gap's rounding over the window when
 * larger: 2 eps (|y - R*| + |vy| t_end + G t_end^2/2 + M0 (1 + 2 pi (1 + |f|
 * t_end))), M0 the sum of the sinusoids' amplitudes, |f| the largest of their
 * frequencies 1 +- vx, 2 along the path; a launch for which that exceeds 1e-3 Y
 * is refused with DL_ENUMERIC), from Taylor models of the gap with rigorous
 * remainders (the flight is a parabola, the surface three sinusoids along it;
 * Bernstein bounds certify the intervals, a bracketed root is refined to
 * m->solver_tol in time) and, where those do not go through, steps from
 * bounds on its third and fourth derivatives.  Its event loop replaces shadowing by analytic sticking: a settling
 * sequence of impacts is summed as a geometric series, the droplet then rides
 * the surface and lifts off when G + d2Psi/dT2 along its path turns negative
 * (that loop is dl_stick_next, the physics shadowing = stick; on the paper's
 * shadowing the same search computes the dt -> 0 limit, dl_limit_next).
 * The summed bounces scale the tangential velocity relative to the surface by
 * e_T each: with e_T < 1 the droplet rides with v_x = 0 (e_T = 1 keeps v_x),
 * independent of the tolerance.  A rebound into the surface (the paper law's
 * shadowing case, also after the first impact; e_N = 0) sticks at once,
 * keeping v_x; so does a launch on the surface that does not approach it and
 * whose hop cannot be resolved above the gap's rounding.  A launch on the
 * surface moving away from it always flies (however short the hop), so time
 * advances; more than a few events of zero duration in a row are a
 * DL_ENUMERIC "no progress" error, never an endless loop. */
/* The sticking physics (shadowing = stick) on the certified search. */
dl_status dl_stick_next(struct dl_sim *s, struct dl_event *ev, dl_err *err);

/* Deeper than this, Y, the declared threshold says nothing useful (the
 * droplet's own size is R* ~ 7 Y): a launch whose gap rounds worse is
 * refused by every loop on the certified search. */
#define DL_CERTIFIED_DEPTH_REFUSE 1e-3

/* The certified search with explicit settings: the first t in (t_from,
 * t_from + window] where the gap of L is <= 0, no dip deeper than `depth` (Y,
 * raised to the gap's rounding of dl_cert_depth when that is larger)
 * skipped, refined to `tol` (T_F).  *work counts gap evaluations (may be
 * NULL).  A launch already deeper than `depth` below the surface is a hit at
 * t_from.  DL_CONTACT_FAILED for a model with drag or the normal radius
 * offset (its bounds assume neither). */
dl_verdict dl_cert_contact(const dl_model *m, const dl_launch *L, double t_from,
                                double window, double depth, double tol, double *t_hit,
                                long *work);

/* The declared depth threshold of the certified solver for a flight from L
 * over m->max_flight, Y (see dl_solver_certified). */
double dl_cert_depth(const dl_model *m, const dl_launch *L);

#endif
