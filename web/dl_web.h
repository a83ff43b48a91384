/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_WEB_DL_WEB_H
#define DROPLAB_WEB_DL_WEB_H

/* The model for a web page: the C API the WebAssembly build exports
 * (web/droplab.js wraps it for JavaScript).  All physics is the library's
 * (dl_model, dl_sim, dl_sampler, dl_stats, dl_ensemble); the page only
 * draws what these functions return.
 *
 *   dl_web *w = dl_web_new();
 *   dl_web_set(w, "bath", "gamma_ratio", "1.03");   parameters through the registry
 *   dl_web_start(w, "converged", 0.25);             paper | converged, x0 in lambda_F
 *   dl_web_advance(w, 0.5);                          the instant shown, + T_F
 *   dl_web_frame(w), dl_web_stats(w)                 JSON, as droplab live streams it
 *   dl_web_ensemble(w, "diffusion", 30, 80.0)        starts x T_max: sd, D, d(T), histogram
 *
 * Each call that can fail returns 0 or -1 and leaves the reason in
 * dl_web_error(w).  Strings returned stay valid until the next call of the
 * same kind on the same dl_web.  Not thread-safe (a page has one thread). */

#include <stddef.h>

typedef struct dl_web dl_web;

dl_web *dl_web_new(void);
void dl_web_free(dl_web *w);
const char *dl_web_error(const dl_web *w);

/* The parameter registry as JSON: [{section, key, unit, default, min, max,
 * integer, doc}, ...]. */
const char *dl_web_fields(dl_web *w);
/* Sets one parameter from text (dl_params_set: the registry's range), then
 * checks the whole set (dl_params_validate); a refusal leaves it unchanged.
 * The change applies at the next dl_web_start, or to the running droplet
 * with dl_web_set_gamma. */
int dl_web_set(dl_web *w, const char *section, const char *key, const char *value);
double dl_web_get(const dl_web *w, const char *section, const char *key);

/* Builds the model of the parameters in a mode ("paper": the author's
 * numerics, dt = [numerics] dt_TF; "converged": the certified solver at
 * 1e-12 on the paper's shadowing, the dt -> 0 limit) and starts the
 * droplet from rest above x0 (lambda_F) at T = 0.  The statistics restart. */
int dl_web_start(dl_web *w, const char *mode, double x0);
/* gamma/gamma_F on the running droplet: it goes on from its flight (as on
 * a shaker turned up); the statistics restart. */
int dl_web_set_gamma(dl_web *w, const char *value);

/* One event of the trajectory (as dl_sim_next gives it): its kind
 * (dl_event_kind: 0 first impact, 1 impact, 2 snap, 3 stick, 4 lift-off)
 * or -1; dl_web_event(w, i) then gives its launch state: 0 T, 1 x, 2 v_x,
 * 3 v_y (T_F, lambda_F, lambda_F/T_F, Y/T_F), 4 the flight time before it.
 * The stream is separate from the droplet shown: both start at dl_web_start. */
int dl_web_next(dl_web *w);
double dl_web_event(const dl_web *w, int field);

/* Moves the instant shown on by dT Faraday periods (>= 0, at most 1e4),
 * through every event before it, sampling the statistics at 30 Hz;
 * returns the events passed, or -1. */
long dl_web_advance(dl_web *w, double dT);

/* The instant shown and the statistics of this run, as JSON with the keys
 * of droplab live's frame and stats messages (the same views draw both);
 * the configuration (units, ranges, modes). */
const char *dl_web_frame(dl_web *w);
const char *dl_web_stats(dl_web *w);
const char *dl_web_config(dl_web *w);

/* An ensemble of the model in force: `starts` starts by the paper's rule
 * ("histogram": x0 = k/(N+1); "diffusion": x0 = k/N), each run to T_max,
 * by dl_ens_run as `droplab histogram` and `droplab diffusion` run
 * them.  JSON: velocity samples, mean, sd, kurtosis (cm/s), D (paper
 * convention, lambda_F^2/T_F and mm^2/s), d(T), the histogram in 60 bins
 * over +-15 cm/s, impacts, the numerics.  starts 2..2000, T_max 1..2000. */
const char *dl_web_ensemble(dl_web *w, const char *rule, int starts, double T_max);

/* The build's libm on (x, y): fn 0 sin, 1 cos, 2 tan, 3 atan, 4 atan2, 5 exp,
 * 6 expm1, 7 pow, 8 sqrt, 9 hypot, 10 log, 11 fmod (NaN for another fn).  For
 * the report of where the WebAssembly build differs from native in bits. */
double dl_web_libm(int fn, double x, double y);

#endif
