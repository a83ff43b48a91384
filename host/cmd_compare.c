/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* droplab compare --observed FILE: a tracked droplet against the model at
 * the same gamma/gamma_F (see dl_compare.h for the method). */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_histogram.h>

#include "commands.h"
#include "dl_compare.h"
#include "dl_gamma_band.h"
#include "dl_json.h"
#include "dl_scene_band.h"
#include "dl_scene_run.h"
#include "dl_sim.h"
#include "dl_text.h"
#include "dl_params.h"
#include "dl_lab.h"
#include "dl_observe.h"
#include "dl_table.h"
#include "plot.h"
#include "scene_cli.h"

static void help(void)
{
    printf("usage: droplab compare --observed FILE [--session LOG | --gamma R] [--lab FILE]\n"
           "                       [--scene FILE] [--dt T] [--starts N] [--T-max T] [--solver S]\n"
           "                       [--sims N] [--max-sims N] [--level A] [--noise-mm S]\n"
           "                       [--seed N] [--json] [--figures PREFIX] [observe options]\n"
           "       droplab compare --plan [--fps F] [--level A] [--lab FILE] [--sims N]\n\n"
           "Is the tracked droplet consistent with the model?  Simulates N recordings like\n"
           "the observed one (same duration, frame rate, unmarked frames, tracking noise)\n"
           "at the same gamma/gamma_F and lab parameters, computes the same statistics on\n"
           "all of them with the same code (velocities between frames at the recording's\n"
           "own rate, d(tau) over the windows it allows, D) and tests the observation\n"
           "against them: each statistic's rank p, (k + 1)/(M + 1), and Holm's rule over\n"
           "them at the level, for paper mode and for the converged model.  Ends with a\n"
           "conclusion naming the first cause (geometry before dynamics).  --plan says how\n"
           "long to film before a class does.\n\n"
           "  --observed FILE  the track: anything 'droplab observe' reads, or its output\n"
           "  --session LOG    the experiment's parameters: a shaker session log (gamma/gamma_F\n"
           "                   while running), a drive WAV (its comment string), or any\n"
           "                   droplab file ('# section.key = value' header lines).  A\n"
           "                   shaker --hold log gives the measured gamma/gamma_F: its mean\n"
           "                   is compared, its 2.5-97.5 %% band runs the model (sd and D\n"
           "                   over the band), and a track consistent with some gamma of\n"
           "                   the band is no disagreement; a drive not held is said so\n"
           "  --gamma R        gamma/gamma_F of the experiment\n"
           "  --lab FILE       lab file (applied over --scene, before --session and --gamma)\n"
           "  --scene FILE     a scene file under the lab file (docs/scenes.md)\n"
           "  --dt T           paper mode's step, T_F (default 0.001)\n"
           "  --starts N, --T-max T, --solver NAME  the ensemble the measured band's model is\n"
           "                   run with (default the histogram scene's: 299 starts, 80 T_F,\n"
           "                   paper)\n"
           "  --sims N         simulated recordings to start with (default 100, 20 to 100000)\n"
           "  --max-sims N     at most this many when a decision is close (default 4 x --sims)\n"
           "  --level A        family-wise level of Holm's rule (default 0.05)\n"
           "  --plan           how long to film at --fps (default 30) to tell gamma/gamma_F\n"
           "                   1.005 from 1.047, 1.040 from 1.047 and paper mode from the\n"
           "                   converged model, with 80 %% power at the level\n"
           "  --noise-mm S     tracking noise added to the simulated positions, mm (default 0)\n"
           "  --transient S    simulated time discarded after the start from rest, s (default 2)\n"
           "  --seed N         seed of the simulated starts and noise (default 1)\n"
           "  --json           the result as one JSON object on standard output\n"
           "  --figures PREFIX PREFIX-velocity.png/.svg and PREFIX-diffusion.png/.svg\n"
           "  observe options: --fps F --px-per-mm S --centre X,Y --radius MM\n"
           "                   --length-unit mm|cm|m|px --angle-unit deg|rad\n"
           "                   --track NAME --particle N (see 'droplab observe --help');\n"
           "                   --fps F puts a track's times on that frame rate (default:\n"
           "                   the rate from the whole span and the frame numbers)\n"
           "  --help           this text\n");
}

/* The session's parameters on top of p; a shaker --hold log's measured band
 * into *band (band->used = 0: none), its mean the gamma compared. */
static int apply_session(const char *path, dl_params *p, dl_gamma_band *band)
{
    dl_err err;
    char note[300];
    if (dl_compare_session(path, p, note, sizeof note, &err) != DL_OK) {
        cli_error("compare", "--session %s", err.msg);
        return 1;
    }
    dl_status st = dl_gamma_band_read(path, band, &err);
    if (st != DL_OK && band->hold_log) {
        cli_error("compare", "--session %s", err.msg);
        return 1;
    }
    if (st != DL_OK || band->used == 0) {
        int hold = band->hold_log;
        band->used = 0;
        if (note[0])
            fprintf(stderr, "droplab compare: note: %s\n", note);
        if (hold) {
            char t[1024];
            dl_gamma_band_text(band, t, sizeof t);
            fprintf(stderr, "droplab compare: note: %s\n", t);
        }
        return 0;
    }
    p->gamma_ratio = band->mean;
    return 0;
}

static const char *const stat_keys[] = {"velocity_sd_cm_per_s", "velocity_mean_cm_per_s",
                                         "D_lambda2_per_TF", "ks_distance"};

/* Numbers are written exactly (the shortest text that reads back). */
static void print_json_model(dl_json *j, const dl_compare_result *r)
{
    dl_json_str(j, "verdict", dl_compare_verdict_name(r->verdict));
    dl_json_str(j, "verdict_text", r->verdict_text);
    dl_json_str(j, "decision_rule", "Holm over the statistics tested, on their rank p");
    dl_json_exact(j, "level", r->alpha);
    dl_json_int(j, "simulated_recordings", (long)r->M);
    dl_json_int(j, "simulated_recordings_at_start", (long)r->M_start);
    dl_json_bool(j, "settled", r->settled);
    dl_json_int(j, "bootstrap_block_velocities", (long)r->block_len);
    dl_json_exact(j, "sd_scatter", r->sd_cv);
    for (int k = 0; k < DL_COMPARE_NSTATS; k++) {
        const dl_compare_stat *s = &r->stat[k];
        dl_json_object_begin(j, stat_keys[k]);
        dl_json_exact(j, "observed", s->obs);
        dl_json_exact(j, "observed_lo95_block_bootstrap", s->obs_lo);
        dl_json_exact(j, "observed_hi95_block_bootstrap", s->obs_hi);
        dl_json_exact(j, "model_median", s->sim_median);
        dl_json_exact(j, "model_lo95", s->sim_lo);
        dl_json_exact(j, "model_hi95", s->sim_hi);
        if (r->band) {
            dl_json_exact(j, "model_lo95_over_band", s->band_lo);
            dl_json_exact(j, "model_hi95_over_band", s->band_hi);
            dl_json_exact(j, "band_ratio_tested", s->band);
        }
        dl_json_exact(j, "z", s->z);
        dl_json_int(j, "beyond", (long)s->beyond);
        dl_json_int(j, "M", (long)s->M);
        dl_json_exact(j, "p_rank", s->p_emp);
        dl_json_bool(j, "p_rank_at_floor", isfinite(s->p_emp) && s->beyond == 0);
        dl_json_exact(j, "normality_p", s->normal_p);
        dl_json_exact(j, "p_parametric", s->p);
        dl_json_bool(j, "rejected", s->reject);
        dl_json_object_end(j);
    }
}

/* The d(lag) rows of r, with the observed value when `observed`. */
static void print_json_d(dl_json *j, const dl_compare_result *r, int observed)
{
    dl_json_array_begin(j, "d");
    for (size_t k = 0; k < r->obs.K; k++) {
        dl_json_object_begin(j, NULL);
        dl_json_exact(j, "lag_s", r->obs.lag_s[k]);
        if (observed)
            dl_json_exact(j, "observed", r->obs.d[k]);
        dl_json_exact(j, "model_median", r->d_sim_median[k]);
        dl_json_exact(j, "model_lo95", r->d_sim_lo[k]);
        dl_json_exact(j, "model_hi95", r->d_sim_hi[k]);
        dl_json_object_end(j);
    }
    dl_json_array_end(j);
}

/* The model at each gamma of the band and its range over them: key,
 * key_sd_min_cm_per_s ... */
static void band_models_json(dl_json *j, const char *key, const dl_gamma_band *b)
{
    char k[96];
    dl_json_array_begin(j, key);
    for (size_t i = 0; i < b->n_model; i++) {
        const dl_band_model *m = &b->model[i];
        dl_json_object_begin(j, NULL);
        dl_json_exact(j, "gamma_ratio", m->gamma);
        dl_json_exact(j, "velocity_sd_cm_per_s", m->sd.estimate);
        dl_json_exact(j, "velocity_sd_lo95_cm_per_s", m->sd.lo);
        dl_json_exact(j, "velocity_sd_hi95_cm_per_s", m->sd.hi);
        dl_json_exact(j, "D_lambda2_per_TF", m->D.estimate);
        dl_json_exact(j, "D_lo95_lambda2_per_TF", m->D.lo);
        dl_json_exact(j, "D_hi95_lambda2_per_TF", m->D.hi);
        dl_json_object_end(j);
    }
    dl_json_array_end(j);
    const struct { const char *name; double v; } r[] = {
        {"sd_min_cm_per_s", b->sd_min}, {"sd_max_cm_per_s", b->sd_max},
        {"D_min_lambda2_per_TF", b->D_min}, {"D_max_lambda2_per_TF", b->D_max}};
    for (size_t i = 0; i < sizeof r / sizeof r[0]; i++) {
        snprintf(k, sizeof k, "%s_%s", key, r[i].name);
        dl_json_exact(j, k, r[i].v);
    }
}

/* b: the band with the scene's model over it, bc: with the converged model
 * (NULL: the same) */
static void print_json_band(dl_json *j, const dl_gamma_band *b, const dl_gamma_band *bc,
                            const dl_scene *sc)
{
    char t[2048];
    dl_gamma_band_text(b, t, sizeof t);
    dl_json_object_begin(j, "measured_band");
    dl_json_str(j, "text", t);
    dl_json_bool(j, "held", b->held);
    dl_json_exact(j, "gamma_mean", b->mean);
    dl_json_exact(j, "gamma_se", b->se);
    dl_json_exact(j, "gamma_sd", b->sd);
    dl_json_exact(j, "gamma_lo", b->lo);
    dl_json_exact(j, "gamma_hi", b->hi);
    dl_json_int(j, "readings", (long)b->used);
    dl_json_exact(j, "held_s", b->held_s);
    dl_json_exact(j, "running_s", b->run_s);
    dl_json_int(j, "left_out_open_loop", (long)b->out_open);
    dl_json_int(j, "left_out_settling", (long)b->out_settling);
    dl_json_int(j, "left_out_fault", (long)b->out_fault);
    dl_json_int(j, "left_out_paused", (long)b->out_paused);
    dl_json_int(j, "left_out_sensor", (long)b->out_sensor);
    dl_json_int(j, "left_out_earlier_target", (long)b->out_target);
    dl_json_bool(j, "sensor_scale_cancels", b->scale_cancels);
    dl_json_str(j, "model_solver", sc->solver);
    dl_json_int(j, "model_starts", sc->starts);
    dl_json_exact(j, "model_T_max_TF", sc->T_max);
    band_models_json(j, "model", b);
    if (bc)
        band_models_json(j, "model_converged", bc);
    dl_json_object_end(j);
}

/* r: against paper mode (as published); rc: against the converged model,
 * or NULL; b: the measured band or NULL. */
static void print_json(const dl_compare_result *r, const dl_compare_result *rc, double dt,
                       const char *how, dl_compare_cause cause, const char *conclusion,
                       const dl_gamma_band *b, const dl_gamma_band *bc, const dl_scene *sc)
{
    dl_json j;
    dl_json_begin(&j, stdout);
    dl_json_str(&j, "read", how);
    if (b)
        print_json_band(&j, b, bc, sc);
    dl_json_str(&j, "conclusion", conclusion);
    dl_json_str(&j, "cause", dl_compare_cause_name(cause));
    dl_json_bool(&j, "cautions", strstr(how, "CAUTION") != NULL);
    dl_json_exact(&j, "gamma_ratio", r->gamma_ratio);
    dl_json_str(&j, "model", "paper mode (fixed steps dt: its statistics depend on dt)");
    dl_json_exact(&j, "dt_TF", dt);
    dl_json_int(&j, "frames", (long)r->obs.n_frames);
    dl_json_int(&j, "velocities", (long)r->obs.n_v);
    dl_json_exact(&j, "frame_rate_hz", 1 / r->obs.frame_dt_s);
    dl_json_exact(&j, "ks_p_asymptotic", r->ks_p_asymptotic);
    print_json_model(&j, r);
    if (rc) {
        dl_json_object_begin(&j, "converged");
        dl_json_str(&j, "model", "the converged model (dt -> 0)");
        print_json_model(&j, rc);
        print_json_d(&j, rc, 0);
        dl_json_object_end(&j);
    }
    print_json_d(&j, r, 1);
    dl_json_end(&j);
}

/* "< 1/(M+1)" when no simulated recording is as far out */
static void fmt_rank_p(char *buf, size_t size, const dl_compare_stat *s)
{
    if (!isfinite(s->p_emp))
        snprintf(buf, size, "-");
    else if (s->beyond == 0)
        snprintf(buf, size, "<%.2g", 1.0 / (double)(s->M + 1));
    else
        snprintf(buf, size, "%.2g", s->p_emp);
}

static void print_table(const dl_compare_result *r)
{
    printf("  %-24s %10s %22s %10s %22s %9s %9s %6s\n", "statistic", "observed",
           "obs. 95 % (bootstrap)", "model", "95 % of recordings", "p (rank)", "p (normal)",
           "Holm");
    for (int k = 0; k < DL_COMPARE_NSTATS; k++) {
        const dl_compare_stat *s = &r->stat[k];
        char name[64], range[64], ci[64], pr[32], pn[32];
        snprintf(name, sizeof name, "%s%s%s%s", s->name, s->unit[0] ? " (" : "", s->unit,
                 s->unit[0] ? ")" : "");
        if (isfinite(s->obs_lo))
            snprintf(ci, sizeof ci, "%.4g .. %.4g", s->obs_lo, s->obs_hi);
        else
            snprintf(ci, sizeof ci, "-");
        snprintf(range, sizeof range, "%.4g .. %.4g", s->sim_lo, s->sim_hi);
        fmt_rank_p(pr, sizeof pr, s);
        if (!isfinite(s->p))
            snprintf(pn, sizeof pn, "-");
        else if (s->p <= 1.0 / (double)(s->M + 1))
            snprintf(pn, sizeof pn, "<%.2g", 1.0 / (double)(s->M + 1));
        else
            snprintf(pn, sizeof pn, "%.2g", s->p);
        printf("  %-24s %10.4g %22s %10.4g %22s %9s %9s %6s\n", name, s->obs, ci, s->sim_median,
               range, pr, pn, !isfinite(s->p_emp) ? "-" : s->reject ? "reject" : "keep");
    }
    printf("  M = %zu simulated recordings (began with %zu%s); Holm's rule at %.3g over the %s\n",
           r->M, r->M_start,
           r->settled ? ", enough for the decision"
                      : ", at the maximum: a p is close to its threshold",
           r->alpha, "statistics tested");
}

static void print_text(const char *path, const dl_compare_result *r,
                       const dl_compare_result *rc, double dt, const char *how,
                       const char *conclusion, const dl_gamma_band *b,
                       const dl_gamma_band *bc)
{
    const dl_compare_recording *o = &r->obs;
    printf("droplab compare: %s against the model at gamma/gamma_F = %.6g\n", path, r->gamma_ratio);
    printf("  read: %s\n", how);
    if (b) {
        char t[2048];
        dl_gamma_band_text(b, t, sizeof t);
        printf("  measured: %s\n", t);
        for (int k = 0; k < 2; k++) {
            const dl_gamma_band *m = k ? bc : b;
            for (size_t i = 0; m && i < m->n_model; i++)
                printf("    %s at %.6g: sd %.4g cm/s (%.4g .. %.4g), D %.4g lambda_F^2/T_F (%.4g "
                       ".. %.4g)\n",
                       k ? "converged" : "model", m->model[i].gamma, m->model[i].sd.estimate,
                       m->model[i].sd.lo, m->model[i].sd.hi, m->model[i].D.estimate,
                       m->model[i].D.lo, m->model[i].D.hi);
        }
    }
    printf("  recording: %zu frames at %.5g Hz (%.4g s), %zu marked, %zu velocities "
           "(correlated over ~%.1f frames)\n\n",
           o->n_frames, 1 / o->frame_dt_s, (double)o->n_frames * o->frame_dt_s, o->n_marked,
           o->n_v, o->vel_tau);
    printf("  the model as published (paper mode, dt = %g T_F; its statistics depend on dt):\n",
           dt);
    print_table(r);
    printf(
    "  (observed: this track's value; obs. 95 %%: a block bootstrap of this track alone\n"
    "  (blocks of %zu velocities, from its autocorrelation), bounded statistics stay in\n"
    "  their bounds; model: the median and the range of 95 %% of the simulated\n"
    "  recordings like it; p (rank): (k + 1)/(M + 1), k of them at least as far out,\n"
    "  \"<\" when none is; p (normal): Student-t predictive, shown only where the\n"
    "  simulated values pass a normality check, never below 1/(M + 1), not used in the\n"
    "  decision.  For reference only: the KS test's asymptotic p with an effective\n"
    "  sample size, %.2g)\n\n",
           r->block_len, r->ks_p_asymptotic);
    if (o->K > 0) {
        printf("  %-10s %14s %14s %24s%s   (d in lambda_F^2/T_F)\n", "lag (s)", "d observed",
               "d model", "model 95 % range", rc ? "   d converged" : "");
        for (size_t k = 0; k < o->K; k++) {
            printf("  %-10.4g %14.4g %14.4g %11.4g .. %-10.4g", o->lag_s[k], o->d[k],
                   r->d_sim_median[k], r->d_sim_lo[k], r->d_sim_hi[k]);
            if (rc)
                printf("   %.4g", rc->d_sim_median[k]);
            printf("\n");
        }
        printf("\n");
    }
    printf("  verdict (as published): %s\n", r->verdict_text);
    if (rc) {
        printf("\n  the converged model (dt -> 0, the certified solver on the same physics):\n");
        print_table(rc);
        printf("\n  verdict (converged): %s\n", rc->verdict_text);
    }
    printf("\n  conclusion: %s\n", conclusion);
}

/* the density of sorted velocities v[0..n) on BINS bins of [lo, hi) */
enum { BINS = 40 };
static int density(const double *v, size_t n, double lo, double hi, double *xc, double *y)
{
    gsl_histogram *h = gsl_histogram_alloc(BINS);
    if (!h)
        return -1;
    gsl_histogram_set_ranges_uniform(h, lo, hi * (1 + 1e-12) + 1e-12);
    for (size_t i = 0; i < n; i++)
        gsl_histogram_increment(h, v[i]);
    double w = (hi - lo) / BINS;
    for (size_t b = 0; b < BINS; b++) {
        double a, c;
        gsl_histogram_get_range(h, b, &a, &c);
        xc[b] = 0.5 * (a + c);
        y[b] = n ? gsl_histogram_get(h, b) / ((double)n * w) : 0.0;
    }
    gsl_histogram_free(h);
    return 0;
}

#define RGB(i) {plot_colours[i][0], plot_colours[i][1], plot_colours[i][2]}

/* Both answers of the model beside the observation: r paper mode, rc the
 * converged model. */
static int figures(const char *prefix, const dl_compare_result *r, const dl_compare_result *rc)
{
    dl_err err;
    int rc_ = 0;
    char png[1100], svg[1100], title[160];
    double lo = fmin(fmin(r->obs.v_cm_s[0], r->pool_v[0]), rc->pool_v[0]);
    double hi = fmax(fmax(r->obs.v_cm_s[r->obs.n_v - 1], r->pool_v[r->n_pool - 1]),
                     rc->pool_v[rc->n_pool - 1]);
    if (!(hi > lo))
        hi = lo + 1;
    double xc[BINS], yo[BINS], yp[BINS], yc[BINS], w = (hi - lo) / BINS;
    if (density(r->obs.v_cm_s, r->obs.n_v, lo, hi, xc, yo) ||
        density(r->pool_v, r->n_pool, lo, hi, xc, yp) ||
        density(rc->pool_v, rc->n_pool, lo, hi, xc, yc)) {
        cli_error("compare", "out of memory");
        return 1;
    }
    plot pl;
    snprintf(title, sizeof title, "velocities: observed vs model at γ/γ_F = %.4g",
             r->gamma_ratio);
    plot_init(&pl, title, "v (cm/s)", "probability density (s/cm)");
    pl.legend = 1;
    plot_series sb = {.style = PLOT_BARS, .label = "observed", .x = xc, .y = yo, .n = BINS,
                      .rgb = RGB(0), .alpha = 0.6, .bar_width = w};
    plot_series sp = {.style = PLOT_LINE, .label = "paper mode (simulated recordings)", .x = xc,
                      .y = yp, .n = BINS, .rgb = RGB(1), .width = 2};
    plot_series sc = {.style = PLOT_LINE, .label = "converged model (simulated recordings)",
                      .x = xc, .y = yc, .n = BINS, .rgb = RGB(2), .width = 2};
    snprintf(png, sizeof png, "%s-velocity.png", prefix);
    snprintf(svg, sizeof svg, "%s-velocity.svg", prefix);
    if (plot_add(&pl, &sb, &err) != DL_OK || plot_add(&pl, &sp, &err) != DL_OK ||
        plot_add(&pl, &sc, &err) != DL_OK || plot_write(&pl, png, svg, &err) != DL_OK) {
        cli_error("compare", "%s", err.msg);
        rc_ = 1;
    }
    plot_free(&pl);
    if (!rc_ && r->obs.K >= 2) {
        plot_init(&pl, "d(τ): observed vs model", "lag τ (s)", "d(τ) (λ_F²/T_F)");
        pl.legend = 1;
        const size_t K = r->obs.K;
        plot_series bp = {.style = PLOT_BAND, .label = "paper mode, 95 % of recordings",
                          .x = r->obs.lag_s, .y = r->d_sim_lo, .y2 = r->d_sim_hi, .n = K,
                          .rgb = RGB(1), .alpha = 0.25};
        plot_series mp = {.style = PLOT_LINE, .label = "paper mode median", .x = r->obs.lag_s,
                          .y = r->d_sim_median, .n = K, .rgb = RGB(1)};
        plot_series bc = {.style = PLOT_BAND, .label = "converged model, 95 % of recordings",
                          .x = r->obs.lag_s, .y = rc->d_sim_lo, .y2 = rc->d_sim_hi, .n = K,
                          .rgb = RGB(2), .alpha = 0.2};
        plot_series mc = {.style = PLOT_LINE, .label = "converged model median",
                          .x = r->obs.lag_s, .y = rc->d_sim_median, .n = K, .rgb = RGB(2)};
        plot_series ob = {.style = PLOT_POINTS, .label = "observed", .x = r->obs.lag_s,
                          .y = r->obs.d, .n = K, .rgb = RGB(0)};
        snprintf(png, sizeof png, "%s-diffusion.png", prefix);
        snprintf(svg, sizeof svg, "%s-diffusion.svg", prefix);
        if (plot_add(&pl, &bp, &err) != DL_OK || plot_add(&pl, &mp, &err) != DL_OK ||
            plot_add(&pl, &bc, &err) != DL_OK || plot_add(&pl, &mc, &err) != DL_OK ||
            plot_add(&pl, &ob, &err) != DL_OK || plot_write(&pl, png, svg, &err) != DL_OK) {
            cli_error("compare", "%s", err.msg);
            rc_ = 1;
        }
        plot_free(&pl);
    }
    plot_shutdown();
    return rc_;
}

/* The model a recording is compared with: the scene's physics and
 * parameters (built-in < scene file < lab file < session < options) at
 * gamma, built as every scene's models are (dl_scene_models_at); the solver
 * (paper mode, then the converged model) is the comparison's numerics. */
static dl_status compare_model(const dl_scene *scene, double gamma, dl_model *m, dl_err *err)
{
    dl_scene sc = *scene;
    sc.outputs = DL_OUT_VELOCITY | DL_OUT_DIFFUSION;
    sc.velocity_rate_hz = 30.0;
    dl_plan plan;
    dl_status st = dl_plan_compile(&sc, &plan, err);
    return st == DL_OK ? dl_scene_models_at(&sc, &plan, &gamma, 1, m, err) : st;
}

/* compare --plan: the three questions a class asks, each the shortest film
 * with 80 % power at the level, from simulated recordings. */
static int run_plan(const dl_scene *sc, double fps, const dl_compare_config *cc, int json)
{
    static const struct { const char *name; double truth, hyp; int conv_truth; } q[] = {
        {"gamma/gamma_F 1.005 from 1.047", 1.005, 1.047, 0},
        {"gamma/gamma_F 1.040 from 1.047", 1.040, 1.047, 0},
        {"paper mode from the converged model (1.047)", 1.047, 1.047, 1},
    };
    enum { REPS = 100 };
    const double target = 0.8, t_min = 5, t_max = 640;
    dl_err err;
    /* Holm's first threshold is alpha/4: a rank p can reach it only when
     * 1/(M + 1) does (compare itself raises M; --plan keeps it fixed) */
    if (1.0 / (double)(cc->n_sims + 1) > cc->alpha / DL_COMPARE_NSTATS) {
        cli_error("compare", "--plan with --sims %zu: no film could be rejected at level %g "
                             "(1/(M+1) is above %g); give --sims %.0f or more",
                  cc->n_sims, cc->alpha, cc->alpha / DL_COMPARE_NSTATS,
                  ceil(DL_COMPARE_NSTATS / cc->alpha));
        return 2;
    }
    dl_json j;
    if (json) {
        dl_json_begin(&j, stdout);
        dl_json_exact(&j, "fps", fps);
        dl_json_exact(&j, "level", cc->alpha);
        dl_json_exact(&j, "power", target);
        dl_json_int(&j, "simulated_recordings", (long)cc->n_sims);
        dl_json_int(&j, "films_per_length", REPS);
        dl_json_array_begin(&j, "plans");
    } else {
        printf("droplab compare --plan: how long to film at %g frames/s for %.0f %% power at "
               "level %g\n  (Holm's rule over the four statistics, M = %zu simulated "
               "recordings of the model, %d simulated films per length tried)\n\n",
               fps, 100 * target, cc->alpha, cc->n_sims, REPS);
    }
    cli_progress pg;
    cli_progress_start(&pg, "compare --plan", (double)(sizeof q / sizeof q[0]));
    for (size_t i = 0; i < sizeof q / sizeof q[0]; i++) {
        dl_model mt, mh;
        if (compare_model(sc, q[i].truth, &mt, &err) != DL_OK ||
            compare_model(sc, q[i].hyp, &mh, &err) != DL_OK) {
            cli_progress_end(&pg);
            cli_error("compare", "%s", err.msg);
            return 1;
        }
        /* the film: the droplet at the truth (a real droplet is the
         * converged model); the comparison: the model in paper mode */
        dl_compare_plan_case pc = {q[i].name, &mt, q[i].conv_truth ? &dl_solver_certified : NULL,
                                   &mh, NULL};
        cli_progress_update(&pg, (double)i);
        double secs, pw;
        if (dl_compare_plan(&pc, fps, t_min, t_max, target, REPS, cc, &secs, &pw, &err) !=
            DL_OK) {
            cli_progress_end(&pg);
            cli_error("compare", "--plan, %s: %s", q[i].name, err.msg);
            return 1;
        }
        if (json) {
            dl_json_object_begin(&j, NULL);
            dl_json_str(&j, "question", q[i].name);
            dl_json_exact(&j, "film_s", secs);
            dl_json_exact(&j, "power_at_film", pw);
            dl_json_object_end(&j);
        } else if (isfinite(secs)) {
            printf("  %-46s film %6.0f s (%.1f min, %.0f frames): power %.2f\n", q[i].name, secs,
                   secs / 60, ceil(secs * fps), pw);
        } else {
            printf("  %-46s more than %.0f s: not told apart in a class's film\n", q[i].name,
                   t_max);
        }
    }
    cli_progress_end(&pg);
    if (json) {
        dl_json_array_end(&j);
        dl_json_end(&j);
    } else {
        printf("\n  (lengths tried double from %.0f s, then are bisected to 10 %%; every frame "
               "marked; the\n  power is the share of simulated films the comparison rejects; "
               "add the frames a\n  tracker loses)\n",
               t_min);
    }
    return 0;
}

/* The model over the measured band, in the scene's numerics (band) and
 * converged (bc), and the ratios each comparison is tested against. */
static int band_models(const dl_scene *sc, dl_gamma_band *band, dl_gamma_band *bc,
                       dl_compare_config *cc, dl_compare_config *conv)
{
    dl_err err;
    dl_scene sconv = *sc;
    *bc = *band;
    if (dl_scene_band(sc, band, DL_DEFAULT_BOOTSTRAP, cc->threads, &err) != DL_OK ||
        dl_scene_set(&sconv, "numerics", "solver", "certified", "compare: ", &err) != DL_OK ||
        dl_scene_check(&sconv, &err) != DL_OK ||
        dl_scene_band(&sconv, bc, DL_DEFAULT_BOOTSTRAP, cc->threads, &err) != DL_OK) {
        cli_error("compare", "%s", err.msg);
        return 1;
    }
    dl_gamma_band_ratio(band, 1, &cc->band_sd_lo, &cc->band_sd_hi);
    dl_gamma_band_ratio(band, 0, &cc->band_D_lo, &cc->band_D_hi);
    dl_gamma_band_ratio(bc, 1, &conv->band_sd_lo, &conv->band_sd_hi);
    dl_gamma_band_ratio(bc, 0, &conv->band_D_lo, &conv->band_D_hi);
    return 0;
}

/* The track read, put on its frame grid and compared with both answers of
 * the model; the tables, the conclusion and the figures. */
static int compare_track(const char *observed, const dl_scene *sc, dl_gamma_band *band,
                         dl_obs_opts *oo, double radius, dl_compare_config *cc, int json,
                         const char *prefix)
{
    dl_err err;
    const dl_params *p = &sc->params;
    /* the model over the measured band first: the comparison tests against it */
    static dl_gamma_band bconv; /* the converged model over the same band */
    dl_compare_config conv = *cc;
    conv.solver = &dl_solver_certified;
    if (band && band_models(sc, band, &bconv, cc, &conv))
        return 1;
    oo->radius_mm = radius > 0 ? radius : p->channel_radius_mm;
    oo->wavelength_mm = p->wavelength_mm;
    dl_obs obs;
    if (dl_obs_read(observed, oo, &obs, &err) != DL_OK) {
        cli_error("compare", "%s", err.msg);
        return 1;
    }
    double *xg;
    unsigned char *mk;
    size_t nf;
    double dt;
    dl_status st = dl_compare_frames(obs.t_s, obs.x_mm, obs.n, oo->fps, obs.t_round_s, &xg, &mk,
                                     &nf, &dt, &err);
    /* what observe says about the track, its cautions above all: the
     * comparison is only as good as the reading (on standard error with
     * --json, where standard output holds the object alone) */
    char how[sizeof obs.how];
    snprintf(how, sizeof how, "%s", obs.how);
    dl_compare_geometry geo;
    dl_compare_geometry_unknown(&geo);
    geo.channel_radius_mm = oo->radius_mm;
    geo.channel_width_mm = p->channel_width_mm;
    if (band) {
        geo.gamma_lo = band->lo;
        geo.gamma_hi = band->hi;
        geo.gamma_held = band->held;
    }
    if (obs.have_radius) {
        geo.radius_median_mm = obs.radius_median_mm;
        geo.radius_p05_mm = obs.radius_p05_mm;
        geo.radius_p95_mm = obs.radius_p95_mm;
    }
    dl_obs_free(&obs);
    if (strstr(how, "CAUTION") && (json || st != DL_OK))
        fprintf(stderr, "droplab compare: reading %s: %s\n", observed, how);
    if (st != DL_OK) {
        cli_error("compare", "%s: %s", observed, err.msg);
        return 1;
    }
    /* both answers of the model: paper mode as published and the converged
     * model (the same starts and noise: the same seed) */
    dl_compare_result r, rconv;
    dl_model model;
    st = compare_model(sc, p->gamma_ratio, &model, &err);
    if (st == DL_OK)
        st = dl_compare_run(xg, mk, nf, dt, &model, cc, &r, &err);
    if (st == DL_OK) {
        st = dl_compare_run(xg, mk, nf, dt, &model, &conv, &rconv, &err);
        if (st != DL_OK)
            dl_compare_free(&r);
    }
    free(xg);
    free(mk);
    if (st != DL_OK) {
        cli_error("compare", "%s: %s", observed, err.msg);
        return 1;
    }
    char conclusion[2048];
    dl_compare_cause cause = dl_compare_conclude(&r, &rconv, &geo, conclusion, sizeof conclusion);
    if (json)
        print_json(&r, &rconv, p->dt_TF, how, cause, conclusion, band, band ? &bconv : NULL,
                   sc);
    else
        print_text(observed, &r, &rconv, p->dt_TF, how, conclusion, band, band ? &bconv : NULL);
    int rc = prefix ? figures(prefix, &r, &rconv) : 0;
    dl_compare_free(&r);
    dl_compare_free(&rconv);
    return rc;
}

/* The options that make the scene (each NULL when not given). */
typedef struct scene_opts {
    const char *scene, *lab, *session, *gamma, *dt, *starts, *T_max, *solver;
} scene_opts;

/* The one precedence: built-in scene (histogram: the band's ensemble) <
 * --scene < --lab < --session < the options; a hold log's band into *band
 * (band->used = 0: none). */
static int compare_scene(const scene_opts *o, dl_scene *sc, dl_gamma_band *band)
{
    dl_err err;
    if (dl_scene_open("histogram", o->scene, o->lab, sc, &err) != DL_OK) {
        cli_error("compare", "%s", err.msg);
        return 1;
    }
    band->used = 0;
    if (o->session && apply_session(o->session, &sc->params, band))
        return 1;
    if ((o->gamma && cli_scene_set("compare", sc, "--gamma", "bath", "gamma_ratio", o->gamma)) ||
        (o->dt && cli_scene_set("compare", sc, "--dt", "numerics", "dt_TF", o->dt)) ||
        (o->starts && cli_scene_set("compare", sc, "--starts", "ensemble", "starts", o->starts)) ||
        (o->T_max && cli_scene_set("compare", sc, "--T-max", "ensemble", "T_max", o->T_max)) ||
        (o->solver && cli_scene_set("compare", sc, "--solver", "numerics", "solver", o->solver)))
        return 1;
    if (dl_scene_check(sc, &err) != DL_OK || dl_params_validate(&sc->params, &err) != DL_OK) {
        cli_error("compare", "%s", err.msg);
        return 1;
    }
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct option opts[] = {
        {"observed", required_argument, 0, 'O'}, {"session", required_argument, 0, 'S'},
        {"gamma", required_argument, 0, 'g'},    {"lab", required_argument, 0, 'l'},
        {"sims", required_argument, 0, 'n'},     {"noise-mm", required_argument, 0, 'N'},
        {"transient", required_argument, 0, 'T'},{"seed", required_argument, 0, 's'},
        {"json", no_argument, 0, 'j'},           {"figures", required_argument, 0, 'F'},
        {"fps", required_argument, 0, 'f'},      {"px-per-mm", required_argument, 0, 'p'},
        {"centre", required_argument, 0, 'c'},   {"radius", required_argument, 0, 'r'},
        {"length-unit", required_argument, 0, 'u'}, {"angle-unit", required_argument, 0, 'a'},
        {"track", required_argument, 0, 'K'},    {"particle", required_argument, 0, 'P'},
        {"max-sims", required_argument, 0, 'X'}, {"level", required_argument, 0, 'L'},
        {"plan", no_argument, 0, 'Q'},           {"scene", required_argument, 0, 'C'},
        {"dt", required_argument, 0, 'd'},       {"starts", required_argument, 0, 'm'},
        {"T-max", required_argument, 0, 'M'},    {"solver", required_argument, 0, 'v'},
        {"help", no_argument, 0, 'h'},           {0, 0, 0, 0}};
    const char *observed = NULL, *session = NULL, *gamma = NULL, *lab = NULL, *prefix = NULL;
    const char *scene = NULL, *dt = NULL, *starts = NULL, *T_max = NULL, *solver = NULL;
    dl_compare_config cc;
    dl_compare_config_default(&cc);
    dl_obs_opts oo;
    dl_obs_opts_default(&oo);
    double radius = 0;
    long sims = 100, seed = 1, max_sims = 0;
    int json = 0, plan = 0, c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'O': observed = optarg; break;
        case 'S': session = optarg; break;
        case 'g': gamma = optarg; break;
        case 'l': lab = optarg; break;
        case 'C': scene = optarg; break;
        case 'd': dt = optarg; break;
        case 'm': starts = optarg; break;
        case 'M': T_max = optarg; break;
        case 'v': solver = optarg; break;
        case 'n':
            if (cli_long("compare", "--sims", optarg, 20, 100000, &sims))
                return 2;
            break;
        case 'N':
            if (cli_double("compare", "--noise-mm", optarg, 0, 100, &cc.noise_mm))
                return 2;
            break;
        case 'T':
            if (cli_double("compare", "--transient", optarg, 0, 1e4, &cc.transient_s))
                return 2;
            break;
        case 's':
            if (cli_long("compare", "--seed", optarg, 0, 2147483647L, &seed))
                return 2;
            break;
        case 'X':
            if (cli_long("compare", "--max-sims", optarg, 20, 100000, &max_sims))
                return 2;
            break;
        case 'L':
            if (cli_double("compare", "--level", optarg, 1e-4, 0.5, &cc.alpha))
                return 2;
            break;
        case 'Q': plan = 1; break;
        case 'j': json = 1; break;
        case 'F': prefix = optarg; break;
        case 'f':
            if (cli_double("compare", "--fps", optarg, 1e-3, 1e7, &oo.fps))
                return 2;
            break;
        case 'p':
            if (cli_double("compare", "--px-per-mm", optarg, 1e-6, 1e6, &oo.px_per_mm))
                return 2;
            break;
        case 'c':
            if (cli_centre("compare", optarg, &oo.centre_x, &oo.centre_y))
                return 2;
            oo.have_centre = 1;
            break;
        case 'r':
            if (cli_double("compare", "--radius", optarg, 1e-3, 1e5, &radius))
                return 2;
            break;
        case 'u':
            oo.length = strcmp(optarg, "mm") == 0   ? DL_LEN_MM
                        : strcmp(optarg, "cm") == 0 ? DL_LEN_CM
                        : strcmp(optarg, "m") == 0  ? DL_LEN_M
                        : strcmp(optarg, "px") == 0 ? DL_LEN_PX
                                                    : DL_LEN_LAMBDA;
            if (oo.length == DL_LEN_LAMBDA) {
                cli_error("compare", "--length-unit: '%s' (allowed mm, cm, m, px)", optarg);
                return 2;
            }
            break;
        case 'a':
            if (strcmp(optarg, "deg") && strcmp(optarg, "rad")) {
                cli_error("compare", "--angle-unit: '%s' (allowed deg, rad)", optarg);
                return 2;
            }
            oo.angle = optarg[0] == 'd' ? DL_ANGLE_DEG : DL_ANGLE_RAD;
            break;
        case 'K':
            if (cli_text("compare", "--track", optarg, oo.track, sizeof oo.track))
                return 2;
            break;
        case 'P':
            if (cli_double("compare", "--particle", optarg, -1e15, 1e15, &oo.particle))
                return 2;
            oo.have_particle = 1;
            break;
        case 'h': help(); return 0;
        default: return cli_usage_error(argv[0]);
        }
    }
    if (optind < argc) {
        cli_error("compare", "unexpected argument '%s'", argv[optind]);
        return 2;
    }
    if (plan && observed) {
        cli_error("compare", "--plan is for before filming: it takes no --observed");
        return 2;
    }
    if (!observed && !plan) {
        cli_error("compare", "--observed FILE is required (the tracked droplet)");
        return 2;
    }
    if (session && gamma) {
        cli_error("compare", "--session and --gamma both give gamma/gamma_F: use one");
        return 2;
    }
    cc.n_sims = (size_t)sims;
    cc.seed = (unsigned long)seed;
    if (max_sims && max_sims < sims) {
        cli_error("compare", "--max-sims %ld is below --sims %ld", max_sims, sims);
        return 2;
    }
    cc.max_sims = (size_t)max_sims;

    dl_scene sc;
    static dl_gamma_band band;
    const scene_opts so = {scene, lab, session, gamma, dt, starts, T_max, solver};
    if (compare_scene(&so, &sc, &band))
        return 1;
    if (plan)
        return run_plan(&sc, oo.fps > 0 ? oo.fps : 30.0, &cc, json);
    return compare_track(observed, &sc, band.used ? &band : NULL, &oo, radius, &cc, json, prefix);
}

const cli_command cmd_compare = {"compare", "an observed droplet against the model (verdict)", run};
