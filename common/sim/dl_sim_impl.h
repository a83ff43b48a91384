/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_SIM_IMPL_H
#define DROPLAB_DL_SIM_IMPL_H

/* Private to the event loops (dl_sim.c, dl_limit.c, dl_certified_stick.c). */

#include "dl_sim.h"

/* What one event changes: everything but the certified search's path
 * cache (never used stale: it is keyed by the launch), so that an exact
 * loop that fails leaves the simulation as it was, at the cost of a few
 * words rather than a copy of the cache. */
typedef struct dl_sim_mark {
    dl_launch cur;
    dl_phase phase;
    double t_from;
    long impacts, snaps, unconverged;
    dl_sim_exact ex;
    long work;
    double depth_max;
} dl_sim_mark;

static inline dl_sim_mark dl_sim_mark_save(const dl_sim *s)
{
    dl_sim_mark k = {s->cur, s->phase, s->t_from, s->impacts, s->snaps, s->unconverged, s->ex,
                     s->cert.work, s->cert.depth_max};
    return k;
}

static inline void dl_sim_mark_restore(dl_sim *s, const dl_sim_mark *k)
{
    s->cur = k->cur;
    s->phase = k->phase;
    s->t_from = k->t_from;
    s->impacts = k->impacts;
    s->snaps = k->snaps;
    s->unconverged = k->unconverged;
    s->ex = k->ex;
    s->cert.work = k->work;
    s->cert.depth_max = k->depth_max;
}

#endif
