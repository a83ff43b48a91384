/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_LIVE_SWEEP_H
#define DROPLAB_HOST_LIVE_SWEEP_H

/* The class sweep of droplab live (docs/web.md): the server hands each
 * phone a gamma/gamma_F of a grid (round robin), the phone runs the
 * converged model there itself (WebAssembly) and posts its D back; the
 * projected page draws D(gamma) filling in.  No token (phones have none),
 * so every post is checked: the form is exactly gamma=G&D=V, G one of the
 * grid's values (inside the registry's range), V a finite D within
 * [0, LIVE_SWEEP_D_MAX]; at most LIVE_SWEEP_PER_GAMMA results a gamma;
 * one post per client every LIVE_SWEEP_INTERVAL_S.  Functions on buffers,
 * not thread-safe: the server holds its lock around them. */

#include <stddef.h>

#include "dl_params.h"

#define LIVE_SWEEP_MAX_GAMMA 100
#define LIVE_SWEEP_PER_GAMMA 16
/* lambda_F^2/T_F: the paper's D is about 0.06; a run cannot spread faster
 * than its flights carry it (|v_x| < 1 lambda_F/T_F), D < 1 by far */
#define LIVE_SWEEP_D_MAX 5.0
#define LIVE_SWEEP_INTERVAL_S 1.0
#define LIVE_SWEEP_CLIENTS 256
#define LIVE_SWEEP_BODY_MAX 128
/* what each phone runs: starts x T_max of the converged model (diffusion starts) */
#define LIVE_SWEEP_STARTS 30
#define LIVE_SWEEP_T_MAX ((double)DL_PAPER_T_MAX)

typedef struct live_sweep {
    int n;                        /* grid values */
    double gamma[LIVE_SWEEP_MAX_GAMMA];
    int count[LIVE_SWEEP_MAX_GAMMA];
    double sum[LIVE_SWEEP_MAX_GAMMA], sum2[LIVE_SWEEP_MAX_GAMMA];
    int next;                     /* the next task, round robin */
    long accepted, refused, limited;
    struct {
        char key[48];
        double last;
    } client[LIVE_SWEEP_CLIENTS];
} live_sweep;

/* The grid FROM:TO:STEP (dl_gamma_count's rule), inside the registry's
 * range; -1 and the reason otherwise. */
int live_sweep_init(live_sweep *s, double from, double to, double step, char *why, size_t n);
/* The next grid value to hand out. */
double live_sweep_task(live_sweep *s);
/* A phone's post at time now_s from client key (its address): 0 and
 * recorded, 1 rate-limited (retry later), -1 refused with the reason. */
int live_sweep_post(live_sweep *s, const char *key, double now_s, const char *body, size_t len,
                    char *why, size_t n);
/* The grid, the results (gamma, mean D, count, standard error) and the
 * counters as JSON; its length, 0 if buf is too small. */
size_t live_sweep_json(const live_sweep *s, char *buf, size_t size);

#endif
