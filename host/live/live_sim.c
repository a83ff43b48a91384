/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "live_sim.h"

#include "dl_scene_run.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dl_plan.h"
#include "live_json.h"

/* A run that fails this often in a row is not restarted again this tick. */
#define MAX_EVENTS_PER_ADVANCE 2000000L

static double next_random(live_sim *ls)
{
    /* xorshift64*: a start position, nothing statistical rides on it */
    unsigned long long x = ls->rng ? ls->rng : 0x9E3779B97F4A7C15ull;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    ls->rng = (unsigned long)x;
    return (double)((x * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

static void stats_reset(live_sim *ls)
{
    dl_moments_init(&ls->vel);
    if (ls->hist)
        gsl_histogram_reset(ls->hist);
    ls->xt_n = 0;
    ls->xt_stride = 1;
    ls->xt_skip = 0;
    ls->samples = 0;
    ls->have_prev = 0;
    dl_diffusion_free(&ls->diff);
    double T[LIVE_D_LAGS];
    const double dT = dl_s_to_T(&ls->m.params, 1.0 / LIVE_VEL_RATE_HZ);
    for (int k = 0; k < LIVE_D_LAGS; k++)
        T[k] = (k + 1) * dT;
    dl_err err;
    if (dl_diffusion_init(&ls->diff, LIVE_D_LAGS, T, &err) != DL_OK)
        memset(&ls->diff, 0, sizeof ls->diff);
    dl_sampler_init(&ls->vs, ls->cur.T, dT, &ls->cur);
    ls->vs.m = ls->m.drag != 0.0 ? &ls->m : NULL;
}

static void on_sample(void *user, long k, dl_time T, double x)
{
    (void)k;
    live_sim *ls = user;
    const dl_params *p = &ls->m.params;
    if (ls->have_prev) {
        double v = (x - ls->x_prev) * p->wavelength_mm / 10.0 * LIVE_VEL_RATE_HZ; /* cm/s */
        dl_moments_add(&ls->vel, v);
        if (ls->hist && v > -LIVE_HIST_CM_S && v < LIVE_HIST_CM_S)
            gsl_histogram_increment(ls->hist, v);
    }
    ls->x_prev = x;
    ls->have_prev = 1;
    /* x(t), decimated by halving when full */
    if (ls->xt_skip-- <= 0) {
        if (ls->xt_n == LIVE_XT_MAX) {
            for (size_t i = 0; i < LIVE_XT_MAX / 2; i++) {
                ls->xt_t[i] = ls->xt_t[2 * i];
                ls->xt_x[i] = ls->xt_x[2 * i];
            }
            ls->xt_n = LIVE_XT_MAX / 2;
            ls->xt_stride *= 2;
        }
        ls->xt_t[ls->xt_n] = dl_T_to_s(p, dl_time_to_double(T));
        ls->xt_x[ls->xt_n] = dl_x_to_mm(p, x);
        ls->xt_n++;
        ls->xt_skip = ls->xt_stride - 1;
    }
    /* d(t): the window of the last LIVE_D_LAGS + 1 positions */
    memmove(ls->ring, ls->ring + 1, LIVE_D_LAGS * sizeof ls->ring[0]);
    ls->ring[LIVE_D_LAGS] = x;
    ls->samples++;
    if (ls->diff.K && ls->samples > LIVE_D_LAGS && ls->samples % LIVE_D_EVERY == 0) {
        double disp[LIVE_D_LAGS];
        for (int i = 0; i < LIVE_D_LAGS; i++)
            disp[i] = ls->ring[i + 1] - ls->ring[0];
        dl_diffusion_add(&ls->diff, disp, NULL);
    }
}

/* A failed event: the droplet starts again from rest where it is (the
 * page says so), its next event fetched. */
static void restart(live_sim *ls, const dl_err *err)
{
    double x = dl_launch_position_model(&ls->m, &ls->cur, ls->T);
    snprintf(ls->notice, sizeof ls->notice, "the model stopped (%.160s): restarted from rest at x = %.3f",
             err->msg, x);
    ls->restarts++;
    dl_sim_start(&ls->s, &ls->m, ls->solver, x, ls->T);
    ls->cur = ls->s.cur;
    ls->riding = 0;
    dl_err again;
    if (dl_sim_next(&ls->s, &ls->next, &again) != DL_OK) {
        /* from rest a first impact always exists; keep the droplet still */
        ls->next.state = ls->cur;
        ls->next.state.T = dl_time_add(ls->T, 1e9);
    }
}

/* The next event after ls->cur (restarted on failure). */
static void fetch_next(live_sim *ls)
{
    dl_err err;
    if (dl_sim_next(&ls->s, &ls->next, &err) != DL_OK)
        restart(ls, &err);
}

/* The layers of def's scene (live_layers), every option a scene key. */
static dl_status open_scene(const live_sim *ls, const live_scene_def *def, dl_scene *sc,
                            dl_err *err)
{
    const live_layers *ly = &ls->ly;
    if (dl_scene_open(def->builtin, ly->file, ly->lab, sc, err) != DL_OK)
        return DL_EINVAL;
    /* the page's variant: "key = value" lines of [physics] */
    for (const char *p = def->physics; *p;) {
        size_t n = strcspn(p, "\n");
        char line[128], key[64], val[64];
        snprintf(line, sizeof line, "%.*s", (int)(n < 127 ? n : 127), p);
        p += n + (p[n] == '\n');
        if (sscanf(line, " %63[a-z_] = %63s", key, val) == 2 &&
            dl_scene_set(sc, "physics", key, val, def->name, err) != DL_OK)
            return DL_EINVAL;
    }
    const struct { const char *v, *opt, *sec, *key; } o[] = {
        {ly->gamma, "--gamma: ", "bath", "gamma_ratio"},
        {ly->dt, "--dt: ", "numerics", "dt_TF"},
        {ly->solver, "--solver: ", "numerics", "solver"},
        {ly->tol, "--tol: ", "numerics", "solver_tolerance"},
        {ly->starts, "--starts: ", "ensemble", "starts"},
        {ly->T_max, "--T-max: ", "ensemble", "T_max"},
    };
    for (size_t i = 0; i < sizeof o / sizeof o[0]; i++)
        if (o[i].v && dl_scene_set(sc, o[i].sec, o[i].key, o[i].v, o[i].opt, err) != DL_OK)
            return DL_EINVAL;
    return DL_OK;
}

/* The model of the scene's layers at the gamma and f in force. */
static dl_status build_model(live_sim *ls, const live_scene_def *def, dl_err *err)
{
    dl_scene sc = ls->sc_base;
    if (def != ls->scene && open_scene(ls, def, &sc, err) != DL_OK)
        return DL_EINVAL;
    const dl_scene base = sc;
    sc.params.gamma_ratio = ls->gamma;
    sc.params.frequency_hz = ls->f_hz;
    if (dl_params_validate(&sc.params, err) != DL_OK)
        return DL_EINVAL;
    dl_plan plan;
    if (dl_scene_check(&sc, err) != DL_OK || dl_plan_compile(&sc, &plan, err) != DL_OK)
        return DL_EINVAL;
    dl_model m; /* the ensembles' own scene -> model path */
    if (dl_scene_models_at(&sc, &plan, &sc.params.gamma_ratio, 1, &m, err) != DL_OK)
        return DL_EINVAL;
    const dl_solver *solver = dl_solver_find(sc.solver);
    if (!solver)
        return dl_fail(err, DL_EINVAL, "scene %s: no solver '%s'", def->name, sc.solver);
    ls->sc_base = base;
    ls->sc = sc;
    ls->m = m;
    ls->solver = solver;
    ls->scene = def;
    return DL_OK;
}

/* The model changed under a flying droplet: it goes on from its flight. */
static void continue_flight(live_sim *ls)
{
    dl_launch L;
    const double t = dl_time_diff(ls->T, ls->cur.T);
    if (ls->riding) {
        /* on the surface: start from rest on it (its own speed is the surface's) */
        L = dl_initial_launch(&ls->m, ls->cur.x, ls->T);
        dl_sim_start(&ls->s, &ls->m, ls->solver, ls->cur.x, ls->T);
        ls->cur = ls->s.cur;
    } else {
        dl_flight(&ls->m, &ls->cur, t, &L);
        L.T = ls->T;
        dl_sim_start_state(&ls->s, &ls->m, ls->solver, &L);
        ls->cur = L;
    }
    ls->riding = 0;
    stats_reset(ls);
    fetch_next(ls);
}

static void start_at(live_sim *ls, double x0)
{
    if (isnan(x0))
        x0 = next_random(ls);
    ls->x0 = x0;
    dl_sim_start(&ls->s, &ls->m, ls->solver, x0, ls->T);
    ls->cur = ls->s.cur;
    ls->riding = 0;
    stats_reset(ls);
    fetch_next(ls);
}

dl_status live_sim_init(live_sim *ls, const live_layers *ly, const char *scene, double x0,
                        unsigned long seed, double strobe_hz, dl_err *err)
{
    memset(ls, 0, sizeof *ls);
    if (ly)
        ls->ly = *ly;
    ls->strobe_hz = strobe_hz;
    ls->rng = seed;
    ls->driven_gamma = NAN;
    ls->T = dl_time_make(0.0);
    const live_scene_def *def = live_scene_find(scene);
    if (!def)
        return dl_fail(err, DL_EINVAL,
                       "scene '%s': allowed paper, converged, moving, classic, drag", scene);
    if (open_scene(ls, def, &ls->sc_base, err) != DL_OK)
        return DL_EINVAL;
    ls->gamma = ls->sc_base.params.gamma_ratio;
    ls->f_hz = ls->sc_base.params.frequency_hz;
    ls->scene = def;
    if (build_model(ls, def, err) != DL_OK)
        return DL_EINVAL;
    ls->hist = gsl_histogram_alloc(LIVE_HIST_BINS);
    if (!ls->hist)
        return dl_fail(err, DL_ENOMEM, "out of memory for the histogram");
    gsl_histogram_set_ranges_uniform(ls->hist, -LIVE_HIST_CM_S, LIVE_HIST_CM_S);
    start_at(ls, x0);
    return DL_OK;
}

void live_sim_free(live_sim *ls)
{
    if (ls->hist)
        gsl_histogram_free(ls->hist);
    ls->hist = NULL;
    dl_diffusion_free(&ls->diff);
}

static dl_status rebuild(live_sim *ls, const live_scene_def *def, double gamma, double f,
                         dl_err *err)
{
    const double g0 = ls->gamma, f0 = ls->f_hz;
    ls->gamma = gamma;
    ls->f_hz = f;
    if (build_model(ls, def, err) != DL_OK) {
        ls->gamma = g0;
        ls->f_hz = f0;
        return DL_EINVAL;
    }
    return DL_OK;
}

dl_status live_sim_set_gamma(live_sim *ls, double gamma, dl_err *err)
{
    if (gamma == ls->gamma)
        return DL_OK;
    if (rebuild(ls, ls->scene, gamma, ls->f_hz, err) != DL_OK)
        return DL_EINVAL;
    continue_flight(ls);
    return DL_OK;
}

dl_status live_sim_set_frequency(live_sim *ls, double f_hz, dl_err *err)
{
    if (f_hz == ls->f_hz)
        return DL_OK;
    /* the instant shown is kept in seconds: T_F changes with f */
    const double t_s = dl_T_to_s(&ls->m.params, dl_time_to_double(ls->T));
    const double x = dl_launch_position_model(&ls->m, &ls->cur, ls->T);
    if (rebuild(ls, ls->scene, ls->gamma, f_hz, err) != DL_OK)
        return DL_EINVAL;
    /* lengths in wavelengths and heights in Y change scale: start from rest
     * at the same place (mm) */
    ls->T = dl_time_make(dl_s_to_T(&ls->m.params, t_s));
    start_at(ls, x);
    return DL_OK;
}

dl_status live_sim_set_scene(live_sim *ls, const char *scene, dl_err *err)
{
    const live_scene_def *def = live_scene_find(scene);
    if (!def)
        return dl_fail(err, DL_EINVAL, "scene '%s' unknown", scene);
    if (rebuild(ls, def, ls->gamma, ls->f_hz, err) != DL_OK)
        return DL_EINVAL;
    start_at(ls, ls->x0);
    return DL_OK;
}

dl_status live_sim_restart(live_sim *ls, double x0, dl_err *err)
{
    (void)err;
    start_at(ls, x0);
    return DL_OK;
}

double live_sim_rate(const live_sim *ls)
{
    const double real = 1.0 / ls->m.derived.T_F_s; /* T_F per second */
    switch (ls->speed) {
    case LIVE_SPEED_SLOW10: return real / 10.0;
    case LIVE_SPEED_SLOW100: return real / 100.0;
    /* a strobe at f/2 - D samples the period-doubled bounce (period 2/f)
     * once a flash: it appears to go round at D Hz, so one T_F of the model
     * takes 1/D seconds */
    case LIVE_SPEED_STROBE: return ls->strobe_hz;
    case LIVE_SPEED_REAL:
    case LIVE_SPEED_COUNT: break;
    }
    return real;
}

/* An event reached: the droplet's flight from it is the one drawn. */
static void on_event(void *user, const dl_sim *s, const dl_event *ev)
{
    (void)s;
    live_sim *ls = user;
    ls->T = ev->state.T;
    ls->cur = ev->state;
    ls->riding = ev->kind == DL_EV_STICK;
    ls->events++;
}

void live_sim_advance(live_sim *ls, double wall_s)
{
    if (ls->paused || !(wall_s > 0.0))
        return;
    dl_time target = dl_time_add(ls->T, wall_s * live_sim_rate(ls));
    long budget = MAX_EVENTS_PER_ADVANCE;
    dl_err err;
    while (dl_sim_follow(&ls->s, &ls->next, target, 0, &budget, &ls->vs, on_sample, ls, on_event,
                         ls, &err) != DL_OK)
        restart(ls, &err);
    ls->T = target;
}

/* ---- what the page draws ------------------------------------------------ */

/* The droplet's centre now: its flight, or the surface it rides; never
 * drawn inside the surface (a shadowing step may sit a step below it). */
static void droplet_now(const live_sim *ls, double *x, double *y, double *surf)
{
    const double t = dl_time_diff(ls->T, ls->cur.T);
    dl_launch at;
    if (ls->riding) {
        at = ls->cur;
    } else {
        dl_flight(&ls->m, &ls->cur, t, &at);
    }
    dl_surf s;
    dl_surface(&ls->m, ls->T.frac, at.x, &s);
    const double floor_y = s.psi + dl_radius_offset(&ls->m, s.psi_x);
    *x = at.x;
    *y = ls->riding || at.y < floor_y ? floor_y : at.y;
    *surf = s.psi;
}

/* The bath's own vertical motion, Y: the term gamma* cos(2 pi (2T - phi*))
 * of Psi (docs/model.md). */
static double bath_level(const live_sim *ls)
{
    /* the phase reduced to a turn before cos(): T.frac and phi* are in
     * [0, 1), so the argument stays within 2 pi (precision for drawing) */
    double u = 2.0 * ls->T.frac - ls->m.phi;
    u -= floor(u);
    return ls->m.gamma * cos(DL_TWO_PI * u);
}

/* The measured band, numbers only (the text goes with the statistics);
 * no key without one (a recording's frames stay as they were). */
static void band_json(dl_json *j, const live_sim *ls)
{
    const dl_gamma_band *b = &ls->band;
    if (ls->band_state == 0)
        return;
    dl_json_object_begin(j, "band");
    dl_json_int(j, "computing", ls->band_busy);
    dl_json_int(j, "ready", ls->band_state == 2);
    if (ls->band_state == 2) {
        dl_json_int(j, "held", b->held);
        dl_json_int(j, "readings", (long)b->used);
        dl_json_num(j, "held_s", b->held_s);
        dl_json_num(j, "running_s", b->run_s);
        dl_json_num(j, "gamma_mean", b->mean);
        dl_json_num(j, "gamma_se", b->se);
        dl_json_num(j, "gamma_sd", b->sd);
        dl_json_num(j, "gamma_lo", b->lo);
        dl_json_num(j, "gamma_hi", b->hi);
        dl_json_int(j, "gammas", (long)b->n_model);
        dl_json_int(j, "starts", ls->sc.starts);
        dl_json_str(j, "solver", ls->sc.solver);
        dl_json_num(j, "sd_min_cm_s", b->sd_min);
        dl_json_num(j, "sd_max_cm_s", b->sd_max);
        dl_json_num(j, "D_min_lambda2_TF", b->D_min);
        dl_json_num(j, "D_max_lambda2_TF", b->D_max);
    }
    dl_json_object_end(j);
}

size_t live_sim_frame_json(const live_sim *ls, long seq, char *buf, size_t size)
{
    live_json lj;
    if (live_json_open(&lj, buf, size))
        return 0;
    dl_json *j = &lj.j;
    double x, y, surf;
    droplet_now(ls, &x, &y, &surf);
    const dl_params *p = &ls->m.params;
    const double amp = ls->m.A + ls->m.gamma;
    dl_json_int(j, "seq", seq);
    dl_json_num(j, "t_s", dl_T_to_s(p, dl_time_to_double(ls->T)));
    dl_json_num(j, "T", dl_time_to_double(ls->T));
    dl_json_num(j, "x", x);
    dl_json_num(j, "y", y);
    dl_json_num(j, "x_mm", dl_x_to_mm(p, x));
    dl_json_int(j, "ride", ls->riding);
    dl_json_num(j, "bath", bath_level(ls));
    /* the side view: heights in Y, from below the lowest trough to a
     * flight's height above the highest crest: G/4 Y, twice a one-period
     * hop's (the erratic regime's highest flights, measured over 30 s of
     * paper mode at 1.047, reach 63 Y, under this 68) */
    dl_json_num(j, "ylo", -amp - 2.0 * ls->m.R);
    dl_json_num(j, "yhi", amp + ls->m.R + ls->m.G / 4.0 + 4.0);
    const double x0 = x - 0.5 * LIVE_WAVE_SPAN, dx = LIVE_WAVE_SPAN / (LIVE_WAVE_SAMPLES - 1);
    dl_json_num(j, "wx0", x0);
    dl_json_num(j, "wdx", dx);
    dl_json_array_begin(j, "psi");
    for (int i = 0; i < LIVE_WAVE_SAMPLES; i++) {
        dl_surf s;
        dl_surface(&ls->m, ls->T.frac, x0 + i * dx, &s);
        dl_json_num(j, NULL, s.psi);
    }
    dl_json_array_end(j);
    dl_json_num(j, "angle", fmod(dl_x_to_mm(p, x) / p->channel_radius_mm, DL_TWO_PI));
    dl_json_num(j, "gamma", ls->gamma);
    dl_json_num(j, "f_hz", ls->f_hz);
    dl_json_num(j, "driven", ls->driven_gamma);
    dl_json_int(j, "paused", ls->paused);
    dl_json_str(j, "speed", live_speed_name(ls->speed));
    dl_json_num(j, "rate", live_sim_rate(ls));
    dl_json_str(j, "scene", ls->scene->name);
    /* the statistics on the page are a stepped solver's numerics or the
     * converged model's: the page says which (docs/findings.md) */
    char numerics[96];
    if (ls->solver->caps & DL_SOLVER_STEPPED)
        snprintf(numerics, sizeof numerics, "paper mode: these statistics depend on dt = %g T_F",
                 ls->m.params.dt_TF);
    else
        snprintf(numerics, sizeof numerics, "converged model (dt -> 0)");
    dl_json_str(j, "numerics", numerics);
    dl_json_int(j, "events", ls->events);
    dl_json_str(j, "notice", ls->notice);
    band_json(j, ls);
    return live_json_close(&lj);
}

size_t live_sim_stats_json(const live_sim *ls, char *buf, size_t size)
{
    live_json lj;
    if (live_json_open(&lj, buf, size))
        return 0;
    dl_json *j = &lj.j;
    const dl_params *p = &ls->m.params;
    dl_json_array_begin(j, "xt");
    for (size_t i = 0; i < ls->xt_n; i++) {
        dl_json_array_begin(j, NULL);
        dl_json_num(j, NULL, ls->xt_t[i]);
        dl_json_num(j, NULL, ls->xt_x[i]);
        dl_json_array_end(j);
    }
    dl_json_array_end(j);
    dl_json_object_begin(j, "hist");
    dl_json_num(j, "lo", -LIVE_HIST_CM_S);
    dl_json_num(j, "hi", LIVE_HIST_CM_S);
    dl_json_array_begin(j, "counts");
    for (size_t i = 0; ls->hist && i < LIVE_HIST_BINS; i++)
        dl_json_num(j, NULL, gsl_histogram_get(ls->hist, i));
    dl_json_array_end(j);
    dl_json_object_end(j);
    dl_summary su;
    dl_moments_summary(&ls->vel, &su);
    dl_json_int(j, "n", su.n);
    dl_json_num(j, "mean", su.mean);
    dl_json_num(j, "sd", su.sd);
    dl_json_num(j, "kurtosis", su.kurtosis);
    dl_json_array_begin(j, "dt");
    for (size_t k = 0; ls->diff.K && ls->diff.n >= 2 && k < ls->diff.K; k++) {
        double d = dl_diffusion_d(&ls->diff, DL_DCONV_PAPER, k);
        if (!isfinite(d))
            continue;
        dl_json_array_begin(j, NULL);
        dl_json_num(j, NULL, dl_T_to_s(p, ls->diff.T[k]));
        dl_json_num(j, NULL, dl_D_to_mm2_s(p, d));
        dl_json_array_end(j);
    }
    dl_json_array_end(j);
    dl_json_int(j, "windows", ls->diff.n);
    if (ls->band_state)
        dl_json_str(j, "band_text", ls->band_state == 2 ? ls->band_text : "");
    return live_json_close(&lj);
}

size_t live_sim_config_json(const live_sim *ls, const char *mode, char *buf, size_t size)
{
    live_json lj;
    if (live_json_open(&lj, buf, size))
        return 0;
    dl_json *j = &lj.j;
    const dl_params *p = &ls->m.params;
    const dl_field *g = dl_field_find("bath", "gamma_ratio");
    dl_json_str(j, "version", DROPLAB_VERSION);
    dl_json_str(j, "mode", mode);
    dl_json_num(j, "gamma_min", g->min);
    dl_json_num(j, "gamma_max", g->max);
    dl_json_num(j, "lambda_mm", p->wavelength_mm);
    dl_json_num(j, "Y_mm", ls->m.derived.Y_mm);
    dl_json_num(j, "T_F_s", ls->m.derived.T_F_s);
    dl_json_num(j, "R_star", ls->m.R);
    dl_json_num(j, "R_mm", p->radius_mm);
    dl_json_num(j, "channel_r_mm", p->channel_radius_mm);
    dl_json_num(j, "channel_w_mm", p->channel_width_mm);
    dl_json_num(j, "strobe_hz", ls->strobe_hz);
    dl_json_array_begin(j, "scenes");
    size_t n;
    const live_scene_def *s = live_scenes(&n);
    for (size_t i = 0; i < n; i++) {
        dl_json_object_begin(j, NULL);
        dl_json_str(j, "name", s[i].name);
        dl_json_str(j, "label", s[i].label);
        dl_json_object_end(j);
    }
    dl_json_array_end(j);
    dl_json_array_begin(j, "speeds");
    for (int i = 0; i < LIVE_SPEED_COUNT; i++)
        dl_json_str(j, NULL, live_speed_name((live_speed)i));
    dl_json_array_end(j);
    return live_json_close(&lj);
}
