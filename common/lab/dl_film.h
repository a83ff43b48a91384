/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_FILM_H
#define DROPLAB_DL_FILM_H

/* A model run as a camera films it (droplab animate): the trajectory run
 * once and sampled at 4 kHz (about 100 samples a Faraday period: the
 * droplet flies straight between impacts, so linear interpolation is exact
 * but at the impacts), each frame's time stamp in the container's time
 * base (jittered for a variable frame rate), and the positions the shutter
 * sees while it is open (for motion blur, dl_render_frame). */

#include <stdint.h>

#include "dl_sampler.h"

typedef struct dl_film {
    double *x;   /* position, wavelengths, at i * dt_s */
    long n, cap;
    double dt_s; /* sample interval, s */
} dl_film;

#define DL_FILM_RATE_HZ 4000.0
/* positions averaged over an open shutter (dl_film_exposure) */
#define DL_FILM_SUBFRAMES 8

/* Runs m with solver from x0 (wavelengths) for t_end_s seconds and keeps
 * its positions; on_event(event_user, ...) sees every event (progress).
 * On error nothing is kept (f->x is NULL) and err says why. */
dl_status dl_film_run(dl_film *f, const dl_model *m, const dl_solver *solver, double x0,
                      double t_end_s, dl_event_fn on_event, void *event_user, dl_err *err);
void dl_film_free(dl_film *f);

/* The position (wavelengths) at t_s seconds, linearly interpolated; held at
 * the ends. */
double dl_film_at(const dl_film *f, double t_s);

/* Frame k's time stamp in a time base of tb_num / tb_den s: k / fps,
 * jittered by up to vfr / 2 frames (xorshift64* on *state) for a variable
 * rate; frame 0 at 0. */
int64_t dl_film_frame_pts(long k, double fps, double vfr, unsigned long long *state, int tb_num,
                          int tb_den);

/* The droplet's positions along the centreline (mm) while a shutter open for
 * `exposure` of a frame at fps is centred on t_s: DL_FILM_SUBFRAMES of them
 * in s_mm (1 for an instantaneous shutter); returns how many. */
int dl_film_exposure(const dl_film *f, double t_s, double exposure, double fps,
                     double wavelength_mm, double s_mm[DL_FILM_SUBFRAMES]);

#endif
