/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_LIMIT_H
#define DROPLAB_DL_LIMIT_H

/* The paper's physics solved exactly: the limit dt -> 0 of the author's
 * shadowing (docs/model.md, "The converged model", has the derivation).
 *
 * While shadowing, the author's code re-places the droplet on the surface
 * at x_e = x_n + v_x dt with v_y = Psi_T + v_x Psi_x there, keeping x_n; so
 * every step after the first looks at the same point x_e, and the gap after
 * one step is v_x Psi_x dt - (G + Psi_TT) dt^2 / 2 + O(dt^3).  As dt -> 0
 * the droplet rides the surface at a frozen x_s, and leaves it at the first
 * instant at which s(T) = v_x Psi_x(T, x_s) > 0 (s = K cos 2 pi T: a quarter
 * period), or, where s vanishes identically (v_x = 0, a node of sin 2 pi x),
 * at the first instant at which G + Psi_TT(T, x_s) < 0.  It then flies from
 * (T_L, x_s, Psi + R*, v_x, Psi_T + s).  Where the surface along the moving
 * path then curves up faster than the droplet falls (G + d2Psi/dT2 along
 * the path > 0) the flight has zero length: a grazing impact at once, with
 * the author's law at zero relative normal speed (paper mode shows it as an
 * impact O(dt) after the shadowing ends, at a small Weber number). */

#include "dl_sim.h"

/* The lift-off instant of a ride that starts at T0 at x with the kept
 * horizontal velocity vx: 1 with *T_L set (possibly T0 itself), or 0 when
 * the droplet never leaves (no lift-off within one bath period: the
 * criterion is periodic in T with period 1). */
int dl_limit_liftoff(const dl_model *m, dl_time T0, double x, double vx, dl_time *T_L);

/* G + d2Psi/dT2 along the path x + vx t at (T, x): > 0 where the surface
 * curves up faster than gravity pulls the droplet down (a tangential
 * launch there lands at once). */
double dl_limit_path_curvature(const dl_model *m, dl_time T, double x, double vx);

/* The event loop of the converged model (dl_sim_next calls it for the
 * paper's shadowing with a solver of DL_SOLVER_EXACT). */
dl_status dl_limit_next(dl_sim *s, dl_event *ev, dl_err *err);

#endif
