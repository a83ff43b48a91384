/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The model for a web page (dl_web.h).  The drawing keys follow droplab
 * live's messages (host/live/live_sim.c), so that the page's views draw a
 * run made here exactly as one streamed by the host. */
#include "dl_web.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_histogram.h>

#include "dl_ensemble.h"
#include "dl_model.h"
#include "dl_params.h"
#include "dl_sampler.h"
#include "dl_sim.h"
#include "dl_stats.h"
#include "live_json.h"

#ifdef __EMSCRIPTEN__
#include <emscripten.h>
#define WEB_API EMSCRIPTEN_KEEPALIVE
#else
#define WEB_API
#endif

/* what the page draws: droplab live's choices (live_sim.h) */
#define WAVE_SPAN 4.0
#define WAVE_SAMPLES 81
#define XT_MAX 512
#define D_LAGS 30
#define D_EVERY 8
#define HIST_BINS 60
#define HIST_CM_S 15.0
#define VEL_RATE_HZ 30.0
#define JSON_MAX (64 * 1024)
/* one dl_web_advance passes at most this many events (a stuck run cannot
 * freeze the page) */
#define MAX_EVENTS_PER_CALL 2000000L

struct dl_web {
    dl_params p;
    int converged;
    dl_model m;
    const dl_solver *solver;
    dl_sim s;           /* the droplet shown (dl_web_advance) */
    int started;
    dl_sim es;          /* the same start as an event stream (dl_web_next) */
    dl_event ev;        /* its last event */
    dl_launch cur;      /* the flight shown now */
    dl_event next;      /* the event that ends it */
    int riding;
    dl_time T;
    double x0;
    long events, seq;
    char notice[256];
    /* the run's statistics */
    dl_sampler vs;
    int have_prev;
    double x_prev;
    dl_moments vel;
    gsl_histogram *hist;
    double xt_t[XT_MAX], xt_x[XT_MAX];
    size_t xt_n;
    long xt_stride, xt_skip;
    double ring[D_LAGS + 1];
    long samples;
    dl_diffusion diff;
    char err[sizeof(((dl_err *)0)->msg)];
    char json[JSON_MAX];
};

static int fail(dl_web *w, const char *msg)
{
    snprintf(w->err, sizeof w->err, "%s", msg);
    return -1;
}

WEB_API dl_web *dl_web_new(void)
{
    dl_web *w = calloc(1, sizeof *w);
    if (!w)
        return NULL;
    dl_params_default(&w->p);
    w->hist = gsl_histogram_alloc(HIST_BINS);
    if (!w->hist) {
        free(w);
        return NULL;
    }
    gsl_histogram_set_ranges_uniform(w->hist, -HIST_CM_S, HIST_CM_S);
    return w;
}

WEB_API void dl_web_free(dl_web *w)
{
    if (!w)
        return;
    gsl_histogram_free(w->hist);
    dl_diffusion_free(&w->diff);
    free(w);
}

WEB_API const char *dl_web_error(const dl_web *w) { return w->err; }

WEB_API const char *dl_web_fields(dl_web *w)
{
    live_json lj;
    if (live_json_open(&lj, w->json, sizeof w->json))
        return "[]";
    size_t n;
    const dl_field *f = dl_fields(&n);
    dl_json_array_begin(&lj.j, "fields");
    for (size_t i = 0; i < n; i++) {
        dl_json_object_begin(&lj.j, NULL);
        dl_json_str(&lj.j, "section", f[i].section);
        dl_json_str(&lj.j, "key", f[i].key);
        dl_json_str(&lj.j, "unit", f[i].unit);
        dl_json_exact(&lj.j, "default", f[i].def);
        dl_json_exact(&lj.j, "min", f[i].min);
        dl_json_exact(&lj.j, "max", f[i].max);
        dl_json_int(&lj.j, "integer", f[i].integer);
        dl_json_str(&lj.j, "doc", f[i].doc);
        dl_json_object_end(&lj.j);
    }
    dl_json_array_end(&lj.j);
    return live_json_close(&lj) ? w->json : "{}";
}

WEB_API int dl_web_set(dl_web *w, const char *section, const char *key, const char *value)
{
    dl_params p = w->p;
    dl_err err;
    if (dl_params_set(&p, section, key, value, "", &err) != DL_OK ||
        dl_params_validate(&p, &err) != DL_OK)
        return fail(w, err.msg);
    w->p = p;
    return 0;
}

WEB_API double dl_web_get(const dl_web *w, const char *section, const char *key)
{
    const dl_field *f = dl_field_find(section, key);
    return f ? dl_field_get(&w->p, f) : (double)NAN;
}

/* ---- the run's statistics (as droplab live samples them) ------------------ */

static void on_sample(void *user, long k, dl_time T, double x)
{
    (void)k;
    dl_web *w = user;
    const dl_params *p = &w->m.params;
    if (w->have_prev) {
        double v = (x - w->x_prev) * p->wavelength_mm / 10.0 * VEL_RATE_HZ; /* cm/s */
        dl_moments_add(&w->vel, v);
        if (v > -HIST_CM_S && v < HIST_CM_S)
            gsl_histogram_increment(w->hist, v);
    }
    w->x_prev = x;
    w->have_prev = 1;
    if (w->xt_skip-- <= 0) {
        if (w->xt_n == XT_MAX) { /* full: halve the resolution */
            for (size_t i = 0; i < XT_MAX / 2; i++) {
                w->xt_t[i] = w->xt_t[2 * i];
                w->xt_x[i] = w->xt_x[2 * i];
            }
            w->xt_n = XT_MAX / 2;
            w->xt_stride *= 2;
        }
        w->xt_t[w->xt_n] = dl_T_to_s(p, dl_time_to_double(T));
        w->xt_x[w->xt_n] = dl_x_to_mm(p, x);
        w->xt_n++;
        w->xt_skip = w->xt_stride - 1;
    }
    memmove(w->ring, w->ring + 1, D_LAGS * sizeof w->ring[0]);
    w->ring[D_LAGS] = x;
    w->samples++;
    if (w->diff.K && w->samples > D_LAGS && w->samples % D_EVERY == 0) {
        double disp[D_LAGS];
        for (int i = 0; i < D_LAGS; i++)
            disp[i] = w->ring[i + 1] - w->ring[0];
        dl_diffusion_add(&w->diff, disp, NULL);
    }
}

static void stats_reset(dl_web *w)
{
    dl_moments_init(&w->vel);
    gsl_histogram_reset(w->hist);
    w->xt_n = 0;
    w->xt_stride = 1;
    w->xt_skip = 0;
    w->samples = 0;
    w->have_prev = 0;
    dl_diffusion_free(&w->diff);
    double T[D_LAGS];
    const double dT = dl_s_to_T(&w->m.params, 1.0 / VEL_RATE_HZ);
    for (int k = 0; k < D_LAGS; k++)
        T[k] = (k + 1) * dT;
    dl_err err;
    if (dl_diffusion_init(&w->diff, D_LAGS, T, &err) != DL_OK)
        memset(&w->diff, 0, sizeof w->diff);
    dl_sampler_init(&w->vs, w->cur.T, dT, &w->cur);
}

/* The event after w->cur; a numerical failure restarts the droplet from
 * rest where it is, and the page says so. */
static void fetch_next(dl_web *w)
{
    dl_err err;
    if (dl_sim_next(&w->s, &w->next, &err) == DL_OK)
        return;
    const double x = dl_launch_position(&w->cur, w->T);
    snprintf(w->notice, sizeof w->notice,
             "the model stopped (%.160s): restarted from rest at x = %.3f", err.msg, x);
    dl_sim_start(&w->s, &w->m, w->solver, x, w->T);
    w->cur = w->s.cur;
    w->riding = 0;
    if (dl_sim_next(&w->s, &w->next, &err) != DL_OK) {
        w->next.state = w->cur;
        w->next.state.T = dl_time_add(w->T, 1e9);
    }
}

/* The model of parameters p in a mode, and its solver. */
static int make_model(dl_web *w, const dl_params *p, int converged, dl_model *m,
                      const dl_solver **solver)
{
    dl_params q = *p;
    if (converged)
        q.solver_tolerance = 1e-12; /* the converged scene's preset = exact */
    dl_err err;
    if (dl_model_init(m, &q, &err) != DL_OK)
        return fail(w, err.msg);
    *solver = converged ? &dl_solver_certified : &dl_solver_paper;
    const dl_refusal r = dl_solver_refuses(*solver, m);
    if (r != DL_COMPUTES)
        return fail(w, dl_refusal_reason(r));
    return 0;
}

static int build(dl_web *w, const dl_params *p, int converged)
{
    dl_model m;
    const dl_solver *solver;
    if (make_model(w, p, converged, &m, &solver))
        return -1;
    w->m = m;
    w->solver = solver;
    w->converged = converged;
    return 0;
}

WEB_API int dl_web_start(dl_web *w, const char *mode, double x0)
{
    int converged;
    if (strcmp(mode, "paper") == 0)
        converged = 0;
    else if (strcmp(mode, "converged") == 0)
        converged = 1;
    else
        return fail(w, "mode: allowed paper, converged");
    if (!isfinite(x0) || fabs(x0) > 1e6)
        return fail(w, "x0: not a finite position within 1e6 wavelengths");
    if (build(w, &w->p, converged))
        return -1;
    w->T = dl_time_make(0.0);
    w->x0 = x0;
    w->events = 0;
    w->notice[0] = '\0';
    dl_sim_start(&w->s, &w->m, w->solver, x0, w->T);
    dl_sim_start(&w->es, &w->m, w->solver, x0, w->T);
    w->cur = w->s.cur;
    w->riding = 0;
    w->started = 1;
    stats_reset(w);
    fetch_next(w);
    return 0;
}

WEB_API int dl_web_set_gamma(dl_web *w, const char *value)
{
    if (dl_web_set(w, "bath", "gamma_ratio", value))
        return -1;
    if (!w->started)
        return 0;
    if (build(w, &w->p, w->converged))
        return -1;
    /* the droplet goes on from its flight under the new model */
    dl_launch L;
    if (w->riding) {
        dl_sim_start(&w->s, &w->m, w->solver, w->cur.x, w->T);
        w->cur = w->s.cur;
    } else {
        dl_flight(&w->m, &w->cur, dl_time_diff(w->T, w->cur.T), &L);
        L.T = w->T;
        dl_sim_start_state(&w->s, &w->m, w->solver, &L);
        w->cur = L;
    }
    w->riding = 0;
    stats_reset(w);
    fetch_next(w);
    return 0;
}

WEB_API int dl_web_next(dl_web *w)
{
    if (!w->started)
        return fail(w, "no run: call dl_web_start first");
    dl_err err;
    if (dl_sim_next(&w->es, &w->ev, &err) != DL_OK)
        return fail(w, err.msg);
    return (int)w->ev.kind;
}

WEB_API double dl_web_event(const dl_web *w, int field)
{
    const dl_launch *L = &w->ev.state;
    switch (field) {
    case 0: return dl_time_to_double(L->T);
    case 1: return L->x;
    case 2: return L->vx;
    case 3: return L->vy;
    case 4: return w->ev.t_flight;
    default: return (double)NAN;
    }
}

WEB_API long dl_web_advance(dl_web *w, double dT)
{
    if (!w->started)
        return fail(w, "no run: call dl_web_start first");
    if (!(dT >= 0.0 && dT <= 1e4))
        return fail(w, "dT: allowed 0 to 1e4 Faraday periods");
    const dl_time target = dl_time_add(w->T, dT);
    long n = 0;
    while (dl_time_cmp(w->next.state.T, target) <= 0 && n < MAX_EVENTS_PER_CALL) {
        w->T = w->next.state.T;
        dl_sampler_event(&w->vs, &w->next.state, on_sample, w);
        w->cur = w->next.state;
        w->riding = w->next.kind == DL_EV_STICK;
        w->events++;
        n++;
        fetch_next(w);
    }
    if (n < MAX_EVENTS_PER_CALL)
        w->T = target;
    dl_sampler_advance(&w->vs, w->T, 0, on_sample, w);
    return n;
}

/* ---- what the page draws ------------------------------------------------------ */

/* The droplet's centre now, never drawn inside the surface (a shadowing
 * step may sit a step below it). */
static void droplet_now(const dl_web *w, double *x, double *y)
{
    dl_launch at = w->cur;
    if (!w->riding)
        dl_flight(&w->m, &w->cur, dl_time_diff(w->T, w->cur.T), &at);
    dl_surf s;
    dl_surface(&w->m, w->T.frac, at.x, &s);
    const double floor_y = s.psi + dl_radius_offset(&w->m, s.psi_x);
    *x = at.x;
    *y = w->riding || at.y < floor_y ? floor_y : at.y;
}

static void numerics_text(const dl_web *w, char *buf, size_t n)
{
    if (w->solver->caps & DL_SOLVER_STEPPED)
        snprintf(buf, n, "paper mode: these statistics depend on dt = %g T_F", w->m.params.dt_TF);
    else
        snprintf(buf, n, "converged model (dt -> 0)");
}

WEB_API const char *dl_web_frame(dl_web *w)
{
    live_json lj;
    if (!w->started || live_json_open(&lj, w->json, sizeof w->json))
        return "{}";
    dl_json *j = &lj.j;
    double x, y;
    droplet_now(w, &x, &y);
    const dl_params *p = &w->m.params;
    dl_json_int(j, "seq", ++w->seq);
    dl_json_num(j, "t_s", dl_T_to_s(p, dl_time_to_double(w->T)));
    dl_json_num(j, "T", dl_time_to_double(w->T));
    dl_json_num(j, "x", x);
    dl_json_num(j, "y", y);
    dl_json_num(j, "x_mm", dl_x_to_mm(p, x));
    dl_json_int(j, "ride", w->riding);
    double u = 2.0 * w->T.frac - w->m.phi; /* the bath's own level, as live draws it */
    u -= floor(u);
    dl_json_num(j, "bath", w->m.gamma * cos(DL_TWO_PI * u));
    const double amp = w->m.A + w->m.gamma;
    dl_json_num(j, "ylo", -amp - 2.0 * w->m.R);
    dl_json_num(j, "yhi", amp + w->m.R + w->m.G / 4.0 + 4.0);
    const double x0 = x - 0.5 * WAVE_SPAN, dx = WAVE_SPAN / (WAVE_SAMPLES - 1);
    dl_json_num(j, "wx0", x0);
    dl_json_num(j, "wdx", dx);
    dl_json_array_begin(j, "psi");
    for (int i = 0; i < WAVE_SAMPLES; i++) {
        dl_surf s;
        dl_surface(&w->m, w->T.frac, x0 + i * dx, &s);
        dl_json_num(j, NULL, s.psi);
    }
    dl_json_array_end(j);
    dl_json_num(j, "angle", fmod(dl_x_to_mm(p, x) / p->channel_radius_mm, DL_TWO_PI));
    dl_json_num(j, "gamma", p->gamma_ratio);
    dl_json_num(j, "f_hz", p->frequency_hz);
    dl_json_num(j, "x0", w->x0);
    dl_json_str(j, "scene", w->converged ? "converged" : "paper");
    char numerics[96];
    numerics_text(w, numerics, sizeof numerics);
    dl_json_str(j, "numerics", numerics);
    dl_json_int(j, "events", w->events);
    dl_json_str(j, "notice", w->notice);
    return live_json_close(&lj) ? w->json : "{}";
}

WEB_API const char *dl_web_stats(dl_web *w)
{
    live_json lj;
    if (!w->started || live_json_open(&lj, w->json, sizeof w->json))
        return "{}";
    dl_json *j = &lj.j;
    const dl_params *p = &w->m.params;
    dl_json_array_begin(j, "xt");
    for (size_t i = 0; i < w->xt_n; i++) {
        dl_json_array_begin(j, NULL);
        dl_json_num(j, NULL, w->xt_t[i]);
        dl_json_num(j, NULL, w->xt_x[i]);
        dl_json_array_end(j);
    }
    dl_json_array_end(j);
    dl_json_object_begin(j, "hist");
    dl_json_num(j, "lo", -HIST_CM_S);
    dl_json_num(j, "hi", HIST_CM_S);
    dl_json_array_begin(j, "counts");
    for (size_t i = 0; i < HIST_BINS; i++)
        dl_json_num(j, NULL, gsl_histogram_get(w->hist, i));
    dl_json_array_end(j);
    dl_json_object_end(j);
    dl_summary su;
    dl_moments_summary(&w->vel, &su);
    dl_json_int(j, "n", su.n);
    dl_json_num(j, "mean", su.mean);
    dl_json_num(j, "sd", su.sd);
    dl_json_num(j, "kurtosis", su.kurtosis);
    dl_json_array_begin(j, "dt");
    for (size_t k = 0; w->diff.K && w->diff.n >= 2 && k < w->diff.K; k++) {
        double d = dl_diffusion_d(&w->diff, DL_DCONV_PAPER, k);
        if (!isfinite(d))
            continue;
        dl_json_array_begin(j, NULL);
        dl_json_num(j, NULL, dl_T_to_s(p, w->diff.T[k]));
        dl_json_num(j, NULL, dl_D_to_mm2_s(p, d));
        dl_json_array_end(j);
    }
    dl_json_array_end(j);
    dl_json_int(j, "windows", (long)w->diff.n);
    return live_json_close(&lj) ? w->json : "{}";
}

WEB_API const char *dl_web_config(dl_web *w)
{
    live_json lj;
    if (live_json_open(&lj, w->json, sizeof w->json))
        return "{}";
    dl_json *j = &lj.j;
    const dl_params *p = &w->p;
    dl_derived d;
    dl_params_derive(p, &d);
    const dl_field *g = dl_field_find("bath", "gamma_ratio");
    dl_json_str(j, "version", DROPLAB_VERSION);
    dl_json_str(j, "mode", "here");
    dl_json_num(j, "gamma_min", g->min);
    dl_json_num(j, "gamma_max", g->max);
    dl_json_num(j, "lambda_mm", p->wavelength_mm);
    dl_json_num(j, "Y_mm", d.Y_mm);
    dl_json_num(j, "T_F_s", d.T_F_s);
    dl_json_num(j, "R_star", d.R_star);
    dl_json_num(j, "R_mm", p->radius_mm);
    dl_json_num(j, "channel_r_mm", p->channel_radius_mm);
    dl_json_num(j, "channel_w_mm", p->channel_width_mm);
    dl_json_array_begin(j, "scenes");
    static const char *const names[2][2] = {{"paper", "paper mode (as published, dt = 1e-3)"},
                                            {"converged", "converged model (dt -> 0)"}};
    for (int i = 0; i < 2; i++) {
        dl_json_object_begin(j, NULL);
        dl_json_str(j, "name", names[i][0]);
        dl_json_str(j, "label", names[i][1]);
        dl_json_object_end(j);
    }
    dl_json_array_end(j);
    return live_json_close(&lj) ? w->json : "{}";
}

/* ---- ensembles ------------------------------------------------------------------------ */

static void ensemble_json(dl_web *w, const dl_model *m, const dl_ens_result *r, const char *rule,
                          live_json *lj)
{
    dl_json *j = &lj->j;
    const dl_params *p = &m->params;
    dl_summary su;
    dl_moments_summary(&r->vel, &su);
    dl_json_num(j, "gamma", p->gamma_ratio);
    dl_json_str(j, "mode", w->converged ? "converged" : "paper");
    dl_json_str(j, "rule", rule);
    dl_json_int(j, "starts", (long)r->n_starts);
    dl_json_num(j, "T_max", r->T_max);
    dl_json_int(j, "impacts", r->impacts);
    dl_json_int(j, "n", su.n);
    dl_json_int(j, "zeros", r->vel_zeros);
    dl_json_num(j, "mean", su.mean);
    dl_json_num(j, "sd", su.sd);
    dl_json_num(j, "kurtosis", su.kurtosis);
    const double D = dl_diffusion_D(&r->diff, DL_DCONV_PAPER, r->tail);
    dl_json_num(j, "D", D);
    dl_json_num(j, "D_mm2_s", dl_D_to_mm2_s(p, D));
    dl_json_array_begin(j, "dT");
    for (size_t k = 0; k < r->diff.K; k++) {
        dl_json_array_begin(j, NULL);
        dl_json_num(j, NULL, r->diff.T[k]);
        dl_json_num(j, NULL, dl_diffusion_d(&r->diff, DL_DCONV_PAPER, k));
        dl_json_array_end(j);
    }
    dl_json_array_end(j);
    gsl_histogram *h = dl_hist_rebin(r->hist, -HIST_CM_S, HIST_CM_S, HIST_BINS);
    dl_json_object_begin(j, "hist");
    dl_json_num(j, "lo", -HIST_CM_S);
    dl_json_num(j, "hi", HIST_CM_S);
    dl_json_array_begin(j, "counts");
    for (size_t i = 0; h && i < HIST_BINS; i++)
        dl_json_num(j, NULL, gsl_histogram_get(h, i));
    dl_json_array_end(j);
    dl_json_object_end(j);
    if (h)
        gsl_histogram_free(h);
    char numerics[96];
    numerics_text(w, numerics, sizeof numerics);
    dl_json_str(j, "numerics", numerics);
}

WEB_API const char *dl_web_ensemble(dl_web *w, const char *rule, int starts, double T_max)
{
    const int hist_rule = strcmp(rule, "histogram") == 0;
    if (!hist_rule && strcmp(rule, "diffusion") != 0)
        return fail(w, "rule: allowed histogram, diffusion"), NULL;
    if (starts < 2 || starts > 2000)
        return fail(w, "starts: allowed 2 to 2000"), NULL;
    if (!(T_max >= 1.0 && T_max <= 2000.0))
        return fail(w, "T_max: allowed 1 to 2000 Faraday periods"), NULL;
    dl_model m;
    const dl_solver *solver;
    dl_err err;
    if (make_model(w, &w->p, w->converged, &m, &solver))
        return NULL;
    double *x0 = malloc((size_t)starts * sizeof *x0);
    if (!x0)
        return fail(w, "out of memory"), NULL;
    (hist_rule ? dl_starts_histogram : dl_starts_diffusion)(x0, (size_t)starts);
    dl_ens_config c;
    dl_ens_config_default(&c, &m.params);
    c.solver = solver;
    c.T_max = T_max;
    c.velocities = 1;
    dl_ens_config_sampling(&c, solver, &m);
    c.threads = 1;
    dl_ens_result r;
    memset(&r, 0, sizeof r);
    const dl_status st = dl_ens_run(&c, &m, 1, x0, (size_t)starts, &r, &err);
    free(x0);
    live_json lj;
    const char *out = NULL;
    if (st != DL_OK)
        fail(w, err.msg);
    else if (live_json_open(&lj, w->json, sizeof w->json))
        fail(w, "out of memory");
    else {
        ensemble_json(w, &m, &r, rule, &lj);
        out = live_json_close(&lj) ? w->json : (fail(w, "result too large"), NULL);
    }
    dl_ens_result_free(&r);
    return out;
}

/* ---- the build's libm, for the bit-identity report -------------------------------------- */

/* The libm functions the model's layers call, by number (docs/web.md):
 * 0 sin, 1 cos, 2 tan, 3 atan, 4 atan2(x, y), 5 exp, 6 expm1, 7 pow(x, y),
 * 8 sqrt, 9 hypot(x, y), 10 log, 11 fmod(x, y). */
WEB_API double dl_web_libm(int fn, double x, double y)
{
    switch (fn) {
    case 0: return sin(x);
    case 1: return cos(x);
    case 2: return tan(x);
    case 3: return atan(x);
    case 4: return atan2(x, y);
    case 5: return exp(x);
    case 6: return expm1(x);
    case 7: return pow(x, y);
    case 8: return sqrt(x);
    case 9: return hypot(x, y);
    case 10: return log(x);
    case 11: return fmod(x, y);
    default: return (double)NAN;
    }
}
