/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_LIVE_BAND_H
#define DROPLAB_HOST_LIVE_BAND_H

/* `live --follow` on a shaker --hold log: the measured band of
 * gamma/gamma_F and the model's sd and D over it, by the library's own
 * functions (dl_gamma_band_parse, dl_scene_band: the same as `compare
 * --session`), computed in a thread of its own so the droplet on the page
 * never waits for an ensemble.
 *
 * When: the follower keeps a cheap running mean and sd of the readings
 * (live_follow.meas_*).  The band is computed again only when that mean
 * has moved by more than LIVE_BAND_DMEAN since the last computation, its
 * sd by more than LIVE_BAND_DSD of itself, the drive went from held to
 * not held or back; never sooner than LIVE_BAND_MIN_S after the last
 * start; first once LIVE_BAND_FIRST readings are in, and once more at once
 * when the log has ended (read to its end under its final name).
 * LIVE_BAND_DMEAN = 2e-4: a fifth of the spacing of the band's gammas for a
 * loop held to 0.1 % rms (a band about 0.4 % wide sampled at 5 gammas),
 * and eight times the standard error of a 60 s hold's mean (2.5e-5). */

#include <pthread.h>

#include "dl_gamma_band.h"
#include "dl_scene.h"
#include "live_follow.h"

#define LIVE_BAND_DMEAN 2e-4
#define LIVE_BAND_DSD 0.25
#define LIVE_BAND_MIN_S 10.0
#define LIVE_BAND_FIRST 20
#define LIVE_BAND_BOOT 200 /* bootstrap resamples of each interval */

typedef struct live_band {
    pthread_t th;
    pthread_mutex_t mu;
    int started;          /* th to be joined */
    int busy;             /* the thread computes */
    int done;             /* a result waits for live_band_take */
    char path[1100];
    dl_scene sc;
    dl_gamma_band res;
    dl_status st;
    dl_err err;
    /* what the last computation started from (the cue) */
    int computed;
    double last_mean, last_sd, last_start;
    long last_n;
    int last_held;
} live_band;

void live_band_init(live_band *b);

/* 1 when the follower's readings have moved enough for a new band (see
 * above); now: the monotonic clock, s. */
int live_band_due(const live_band *b, const live_follow *fw, double now);

/* Starts computing the band of the log being followed on scene sc (its
 * models, starts and ensemble: the live scene's).  0 when started, -1
 * when one is still running or the thread could not start. */
int live_band_start(live_band *b, const live_follow *fw, const dl_scene *sc, double now);

/* 1 when a computation has ended: its band into *out, its status and
 * message into *st and *err. */
int live_band_take(live_band *b, dl_gamma_band *out, dl_status *st, dl_err *err);

/* Waits for a computation in progress and releases the thread. */
void live_band_finish(live_band *b);

#endif
