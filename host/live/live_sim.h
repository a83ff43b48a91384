/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_LIVE_SIM_H
#define DROPLAB_HOST_LIVE_SIM_H

/* The simulation behind `droplab live`: one droplet of a scene's model,
 * advanced against a clock (real time, slow motion, strobe-matched), drawn
 * at any instant from its current flight, and the statistics a class sees
 * grow: x(t), the velocity histogram with its normal fit, d(t).  All
 * physics is the library's (dl_sim, dl_surface); this file only samples it
 * and writes what the page draws as JSON.  Not thread-safe: one thread owns
 * a live_sim (cmd_live.c's loop, or the export). */

#include <stddef.h>

#include <gsl/gsl_histogram.h>

#include "dl_gamma_band.h"
#include "dl_model.h"
#include "dl_params.h"
#include "dl_scene.h"
#include "dl_sim.h"
#include "dl_sampler.h"
#include "dl_stats.h"
#include "live_req.h"

/* Samples of the side view's wave profile, over LIVE_WAVE_SPAN wavelengths
 * centred on the droplet (20 a wavelength: a cosine drawn as a polyline
 * from them is within 1.2 % of its amplitude). */
#define LIVE_WAVE_SPAN 4.0
#define LIVE_WAVE_SAMPLES 81
/* x(t) keeps at most this many points (halving its resolution when full:
 * memory stays flat however long the run). */
#define LIVE_XT_MAX 512
/* d(t): lags 1..LIVE_D_LAGS velocity samples; a window starts every
 * LIVE_D_EVERY samples. */
#define LIVE_D_LAGS 30
#define LIVE_D_EVERY 8
#define LIVE_HIST_BINS 60
#define LIVE_HIST_CM_S 15.0 /* the histogram spans +-15 cm/s */
/* Velocity sampling rate, Hz: the paper's histogram scene's. */
#define LIVE_VEL_RATE_HZ 30.0

/* The layers of live's scene (docs/scenes.md): the page's scene (a
 * built-in scene and its [physics] variant) < --scene FILE < --lab FILE <
 * the options; NULL = not given.  The strings must outlive the live_sim. */
typedef struct live_layers {
    const char *file, *lab;
    const char *gamma, *dt, *solver, *tol, *starts, *T_max;
} live_layers;

typedef struct live_sim {
    live_layers ly;
    const live_scene_def *scene;
    dl_scene sc_base;        /* the scene's layers, before gamma and f (rebuilt on a new scene) */
    dl_scene sc;             /* the scene in force (gamma, f applied) */
    dl_model m;
    const dl_solver *solver;
    dl_sim s;
    dl_launch cur;           /* the flight shown now */
    int riding;              /* the last event was a stick: the droplet rides the surface */
    dl_event next;           /* the event that ends it */
    dl_time T;               /* the instant shown, T_F */
    double gamma;            /* gamma/gamma_F in force */
    double f_hz;             /* f in force */
    int paused;
    live_speed speed;
    double strobe_hz;        /* D of the strobe at f/2 - D */
    double x0;               /* the start of this run, wavelengths */
    unsigned long rng;
    long events;
    long restarts;           /* runs restarted after a numerical failure */
    char notice[256];        /* the last thing the page should say, or "" */
    double driven_gamma;     /* gamma set by the followed shaker log, NaN if none */
    /* a followed hold log's measured band and the model over it (live_band.h):
     * band_state 0 none, 1 the first being computed, 2 shown (and maybe
     * being computed again) */
    int band_state;
    int band_busy;
    dl_gamma_band band;
    char band_text[1536];
    /* statistics of this run */
    dl_sampler vs;
    int have_prev;
    double x_prev;
    dl_moments vel;          /* cm/s */
    gsl_histogram *hist;
    double xt_t[LIVE_XT_MAX], xt_x[LIVE_XT_MAX]; /* s, mm */
    size_t xt_n;
    long xt_stride, xt_skip;
    double ring[LIVE_D_LAGS + 1]; /* the last positions, wavelengths */
    long samples;
    dl_diffusion diff;
} live_sim;

/* The scene (live_scene_find name) under the layers ly (may be NULL: none),
 * x0 (NaN: random, from seed).  gamma/gamma_F and f are the scene's. */
dl_status live_sim_init(live_sim *ls, const live_layers *ly, const char *scene, double x0,
                        unsigned long seed, double strobe_hz, dl_err *err);
void live_sim_free(live_sim *ls);

/* Changes the model; the droplet goes on from its current flight (gamma,
 * f: what a shaker does to a bouncing droplet) or starts anew (scene,
 * restart).  The statistics restart with the model. */
dl_status live_sim_set_gamma(live_sim *ls, double gamma, dl_err *err);
dl_status live_sim_set_frequency(live_sim *ls, double f_hz, dl_err *err);
dl_status live_sim_set_scene(live_sim *ls, const char *scene, dl_err *err);
dl_status live_sim_restart(live_sim *ls, double x0, dl_err *err);

/* Faraday periods of simulation per wall-clock second at the speed in force. */
double live_sim_rate(const live_sim *ls);

/* Advances the instant shown by wall_s seconds of wall clock (nothing when
 * paused).  A numerical failure of the model restarts the droplet at its
 * position from rest, with a notice. */
void live_sim_advance(live_sim *ls, double wall_s);

/* JSON texts for the page; each returns its length, or 0 if buf is too
 * small.  frame: the instant (droplet, wave, bath); stats: the plots;
 * config: units, ranges, choices. */
size_t live_sim_frame_json(const live_sim *ls, long seq, char *buf, size_t size);
size_t live_sim_stats_json(const live_sim *ls, char *buf, size_t size);
size_t live_sim_config_json(const live_sim *ls, const char *mode, char *buf, size_t size);

#endif
