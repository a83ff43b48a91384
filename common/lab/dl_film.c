/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_film.h"

#include <math.h>
#include <stdlib.h>

#include "dl_params.h"

static void keep(void *user, long k, dl_time T, double x)
{
    (void)T;
    dl_film *f = user;
    if (k < f->cap) {
        f->x[k] = x;
        if (k + 1 > f->n)
            f->n = k + 1;
    }
}

dl_status dl_film_run(dl_film *f, const dl_model *m, const dl_solver *solver, double x0,
                      double t_end_s, dl_event_fn on_event, void *event_user, dl_err *err)
{
    *f = (dl_film){0};
    if (!(t_end_s >= 0) || !isfinite(t_end_s))
        return dl_fail(err, DL_EINVAL, "a film of %g s: the duration must be a finite number of seconds, 0 or more", t_end_s);
    f->dt_s = 1.0 / DL_FILM_RATE_HZ;
    f->cap = (long)ceil(t_end_s / f->dt_s) + 2;
    f->x = malloc((size_t)f->cap * sizeof *f->x);
    if (!f->x)
        return dl_fail(err, DL_ENOMEM, "out of memory for %.4g s of trajectory", t_end_s);
    const dl_params *p = &m->params;
    dl_sim s;
    dl_sim_start(&s, m, solver, x0, dl_time_make(0));
    dl_sampler smp;
    dl_sampler_init(&smp, dl_time_make(0), dl_s_to_T(p, f->dt_s), &s.cur);
    dl_status st = dl_sim_run_sampled(&s, dl_time_make(dl_s_to_T(p, t_end_s)), &smp, keep, f,
                                      on_event, event_user, err);
    if (st != DL_OK)
        dl_film_free(f);
    return st;
}

void dl_film_free(dl_film *f)
{
    free(f->x);
    f->x = NULL;
    f->n = f->cap = 0;
}

double dl_film_at(const dl_film *f, double t_s)
{
    double u = t_s / f->dt_s;
    long i = (long)floor(u);
    if (i < 0)
        return f->x[0];
    if (i >= f->n - 1)
        return f->x[f->n - 1];
    double w = u - (double)i;
    return f->x[i] * (1 - w) + f->x[i + 1] * w;
}

int64_t dl_film_frame_pts(long k, double fps, double vfr, unsigned long long *state, int tb_num,
                          int tb_den)
{
    double tk = (double)k / fps;
    if (vfr > 0) {
        unsigned long long *js = state;
        *js ^= *js >> 12;
        *js ^= *js << 25;
        *js ^= *js >> 27;
        double u = (double)((*js * 2685821657736338717ull) >> 11) / 9007199254740992.0 - 0.5;
        tk += vfr * u / fps;
    }
    return k == 0 ? 0 : llround(tk * tb_den / tb_num);
}

int dl_film_exposure(const dl_film *f, double t_s, double exposure, double fps,
                     double wavelength_mm, double s_mm[DL_FILM_SUBFRAMES])
{
    int ns = exposure > 0 ? DL_FILM_SUBFRAMES : 1;
    for (int i = 0; i < ns; i++) {
        double dt = ns > 1 ? exposure / fps * ((i + 0.5) / ns - 0.5) : 0;
        s_mm[i] = dl_film_at(f, t_s + dt) * wavelength_mm;
    }
    return ns;
}
