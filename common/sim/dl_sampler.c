/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_sampler.h"

#include <math.h>

void dl_sampler_init(dl_sampler *s, dl_time T0, double dT, const dl_launch *first_flight)
{
    s->T0 = T0;
    s->dT = dT;
    s->k = 0;
    s->flight = *first_flight;
    s->m = NULL;
}

dl_time dl_sampler_time(const dl_sampler *s, long k)
{
    /* k dT split into whole periods first: the fraction keeps its digits far
     * into a long run (k dT itself rounds to ~1e-16 relative, 2e-9 T_F at
     * T = 1e7: far below any frame period). */
    double span = (double)k * s->dT;
    double w = floor(span);
    dl_time t = s->T0;
    t.whole += (int64_t)w;
    return dl_time_add(t, span - w);
}

void dl_sampler_advance(dl_sampler *s, dl_time until, int inclusive, dl_sample_fn fn, void *user)
{
    if (!(s->dT > 0.0) || !isfinite(s->dT))
        return; /* no sampling interval: nothing to sample (never a loop for ever) */
    for (;;) {
        dl_time T = dl_sampler_time(s, s->k);
        int c = dl_time_cmp(T, until);
        if (c > 0 || (c == 0 && !inclusive))
            return;
        fn(user, s->k, T, dl_launch_position_model(s->m, &s->flight, T));
        s->k++;
    }
}

void dl_sampler_event(dl_sampler *s, const dl_launch *next, dl_sample_fn fn, void *user)
{
    dl_sampler_advance(s, next->T, 0, fn, user);
    s->flight = *next;
}

dl_status dl_sim_follow(dl_sim *sim, dl_event *next, dl_time T_to, int inclusive, long *budget,
                        dl_sampler *smp, dl_sample_fn fn, void *fn_user, dl_event_fn on_event,
                        void *event_user, dl_err *err)
{
    while (dl_time_cmp(next->state.T, T_to) <= 0 && (!budget || *budget > 0)) {
        if (budget)
            --*budget;
        if (smp)
            dl_sampler_event(smp, &next->state, fn, fn_user);
        if (on_event)
            on_event(event_user, sim, next);
        dl_status st = dl_sim_next(sim, next, err);
        if (st != DL_OK)
            return st;
    }
    if (smp)
        dl_sampler_advance(smp, T_to, inclusive, fn, fn_user);
    return DL_OK;
}

dl_status dl_sim_run_sampled(dl_sim *sim, dl_time T_end, dl_sampler *smp, dl_sample_fn fn,
                             void *fn_user, dl_event_fn on_event, void *event_user, dl_err *err)
{
    dl_event ev;
    dl_status st = dl_sim_next(sim, &ev, err);
    if (st != DL_OK)
        return st;
    return dl_sim_follow(sim, &ev, T_end, 1, NULL, smp, fn, fn_user, on_event, event_user, err);
}
