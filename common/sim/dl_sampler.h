/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_SAMPLER_H
#define DROPLAB_DL_SAMPLER_H

/* Positions sampled at uniform times T0 + k dT from a stream of events:
 * feed it every event's launch state in order; it reports each sample time
 * that falls before the event, with x from the flight that covers it. */

#include "dl_sim.h"

typedef void (*dl_sample_fn)(void *user, long k, dl_time T, double x);

typedef struct dl_sampler {
    dl_time T0;
    double dT;        /* sample interval, Faraday periods */
    long k;           /* index of the next sample */
    dl_launch flight; /* the flight in progress */
    const dl_model *m; /* the flight model: NULL (set by init) = the parabola;
                          set it to a model with drag on */
} dl_sampler;

void dl_sampler_init(dl_sampler *s, dl_time T0, double dT, const dl_launch *first_flight);

/* The time of sample k. */
dl_time dl_sampler_time(const dl_sampler *s, long k);

/* Emits the samples strictly before `until` (inclusive if `inclusive`) on
 * the current flight. */
void dl_sampler_advance(dl_sampler *s, dl_time until, int inclusive, dl_sample_fn fn,
                        void *user);

/* Emits the samples before the event, then follows its launch state. */
void dl_sampler_event(dl_sampler *s, const dl_launch *next, dl_sample_fn fn, void *user);

/* What a sampled run reports of each event it keeps (after the samples
 * before it); s is the simulation, for its counters. */
typedef void (*dl_event_fn)(void *user, const dl_sim *s, const dl_event *ev);

/* Run and sample as time goes on, the one loop of every sampled run:
 * *next is the event ahead (from dl_sim_next, or a previous call); every
 * event no later than T_to is fed to the sampler (smp may be NULL: events
 * only), then to on_event (may be NULL), and the one after it fetched into
 * *next, so the flight in progress and the event ahead are known between
 * calls (the live page draws them).  At most *budget events (NULL: no
 * limit; decremented).  At the end, the samples before T_to (up to it
 * inclusive if `inclusive`).  On a failed fetch returns its status (err
 * filled; *next is not an event; the samples after the last event are not
 * emitted). */
dl_status dl_sim_follow(dl_sim *sim, dl_event *next, dl_time T_to, int inclusive, long *budget,
                        dl_sampler *smp, dl_sample_fn fn, void *fn_user, dl_event_fn on_event,
                        void *event_user, dl_err *err);

/* Run and sample every dT: advances `sim` to T_end through dl_sim_follow,
 * the samples up to T_end inclusive (simulate, run, animate, the
 * trajectory figures).  The event after T_end is fetched and dropped. */
dl_status dl_sim_run_sampled(dl_sim *sim, dl_time T_end, dl_sampler *smp, dl_sample_fn fn,
                             void *fn_user, dl_event_fn on_event, void *event_user, dl_err *err);

#endif
