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
#include "dl_json.h"
#include "dl_scene_run.h"
#include "dl_sim.h"
#include "dl_text.h"
#include "dl_params.h"
#include "dl_lab.h"
#include "dl_observe.h"
#include "dl_table.h"
#include "plot.h"

static void help(void)
{
    printf("usage: droplab compare --observed FILE [--session LOG | --gamma R] [--lab FILE]\n"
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
           "                   droplab file ('# section.key = value' header lines)\n"
           "  --gamma R        gamma/gamma_F of the experiment\n"
           "  --lab FILE       lab file (applied before --session and --gamma)\n"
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

static int apply_session(const char *path, dl_params *p)
{
    dl_err err;
    char note[300];
    if (dl_compare_session(path, p, note, sizeof note, &err) != DL_OK) {
        cli_error("compare", "--session %s", err.msg);
        return 1;
    }
    if (note[0])
        fprintf(stderr, "droplab compare: note: %s\n", note);
    return 0;
}

static const char *const stat_keys[] = {"velocity_sd_cm_per_s", "velocity_mean_cm_per_s",
                                         "D_lambda2_per_TF", "ks_distance"};

/* Numbers are written exactly (the shortest text that reads back). */
static void print_json_model(dl_json *j, const dl_compare_result *r)
{
    dl_json_str(j, "verdict", dl_cmp_verdict_name(r->verdict));
    dl_json_str(j, "verdict_text", r->verdict_text);
    dl_json_str(j, "decision_rule", "Holm over the statistics tested, on their rank p");
    dl_json_exact(j, "level", r->alpha);
    dl_json_int(j, "simulated_recordings", (long)r->M);
    dl_json_int(j, "simulated_recordings_at_start", (long)r->M_start);
    dl_json_bool(j, "settled", r->settled);
    dl_json_int(j, "bootstrap_block_velocities", (long)r->block_len);
    dl_json_exact(j, "sd_scatter", r->sd_cv);
    for (int k = 0; k < DL_CMP_NSTATS; k++) {
        const dl_cmp_stat *s = &r->stat[k];
        dl_json_object_begin(j, stat_keys[k]);
        dl_json_exact(j, "observed", s->obs);
        dl_json_exact(j, "observed_lo95_block_bootstrap", s->obs_lo);
        dl_json_exact(j, "observed_hi95_block_bootstrap", s->obs_hi);
        dl_json_exact(j, "model_median", s->sim_median);
        dl_json_exact(j, "model_lo95", s->sim_lo);
        dl_json_exact(j, "model_hi95", s->sim_hi);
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

/* r: against paper mode (as published); rc: against the converged model,
 * or NULL. */
static void print_json(const dl_compare_result *r, const dl_compare_result *rc, double dt,
                       const char *how, dl_cmp_cause cause, const char *conclusion)
{
    dl_json j;
    dl_json_begin(&j, stdout);
    dl_json_str(&j, "read", how);
    dl_json_str(&j, "conclusion", conclusion);
    dl_json_str(&j, "cause", dl_cmp_cause_name(cause));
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
static void fmt_rank_p(char *buf, size_t size, const dl_cmp_stat *s)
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
    for (int k = 0; k < DL_CMP_NSTATS; k++) {
        const dl_cmp_stat *s = &r->stat[k];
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
           r->settled ? ", enough for the decision" : ", at the maximum: a p is close to its threshold",
           r->alpha, "statistics tested");
}

static void print_text(const char *path, const dl_compare_result *r,
                       const dl_compare_result *rc, double dt, const char *how,
                       const char *conclusion)
{
    const dl_track_stats *o = &r->obs;
    printf("droplab compare: %s against the model at gamma/gamma_F = %.6g\n", path, r->gamma_ratio);
    printf("  read: %s\n", how);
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
    snprintf(title, sizeof title, "velocities: observed vs model at gamma/gamma_F = %.4g",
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
        plot_init(&pl, "d(tau): observed vs model", "lag tau (s)", "d(tau) (lambda_F^2 / T_F)");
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

/* The model a recording is compared with: the paper's physics at the lab
 * file's parameters, built as every scene is (dl_scene_models); the solver
 * (paper mode, then the converged model) is the comparison's numerics. */
static dl_status compare_model(const dl_params *p, dl_model *m, dl_err *err)
{
    dl_scene sc;
    dl_scene_default(&sc);
    sc.params = *p;
    sc.outputs = DL_OUT_VELOCITY | DL_OUT_DIFFUSION;
    sc.velocity_rate_hz = 30.0;
    dl_plan plan;
    dl_status st = dl_plan_compile(&sc, &plan, err);
    return st == DL_OK ? dl_scene_models_at(&sc, &plan, &p->gamma_ratio, 1, m, err) : st;
}

/* compare --plan: the three questions a class asks, each the shortest film
 * with 80 % power at the level, from simulated recordings. */
static int run_plan(const dl_params *p, double fps, const dl_compare_config *cc, int json)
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
    if (1.0 / (double)(cc->n_sims + 1) > cc->alpha / DL_CMP_NSTATS) {
        cli_error("compare", "--plan with --sims %zu: no film could be rejected at level %g "
                             "(1/(M+1) is above %g); give --sims %.0f or more",
                  cc->n_sims, cc->alpha, cc->alpha / DL_CMP_NSTATS,
                  ceil(DL_CMP_NSTATS / cc->alpha));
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
        dl_params pt = *p, ph = *p;
        pt.gamma_ratio = q[i].truth;
        ph.gamma_ratio = q[i].hyp;
        dl_model mt, mh;
        if (compare_model(&pt, &mt, &err) != DL_OK || compare_model(&ph, &mh, &err) != DL_OK) {
            cli_progress_end(&pg);
            cli_error("compare", "%s", err.msg);
            return 1;
        }
        /* the film: the droplet at the truth (a real droplet is the
         * converged model); the comparison: the model in paper mode */
        dl_plan_case pc = {q[i].name, &mt, q[i].conv_truth ? &dl_solver_certified : NULL, &mh,
                           NULL};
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

/* The track read, put on its frame grid and compared with both answers of
 * the model; the tables, the conclusion and the figures. */
static int compare_track(const char *observed, const dl_params *p, dl_obs_opts *oo,
                         double radius, const dl_compare_config *cc, int json,
                         const char *prefix)
{
    dl_err err;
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
    dl_status st = dl_frames_from_times(obs.t_s, obs.x_mm, obs.n, oo->fps, obs.t_round_s, &xg, &mk,
                                        &nf, &dt, &err);
    /* what observe says about the track, its cautions above all: the
     * comparison is only as good as the reading (on standard error with
     * --json, where standard output holds the object alone) */
    char how[sizeof obs.how];
    snprintf(how, sizeof how, "%s", obs.how);
    dl_cmp_geometry geo;
    dl_cmp_geometry_unknown(&geo);
    geo.channel_radius_mm = oo->radius_mm;
    geo.channel_width_mm = p->channel_width_mm;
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
    st = compare_model(p, &model, &err);
    if (st == DL_OK)
        st = dl_compare_run(xg, mk, nf, dt, &model, cc, &r, &err);
    if (st == DL_OK) {
        dl_compare_config conv = *cc;
        conv.solver = &dl_solver_certified;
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
    dl_cmp_cause cause = dl_compare_conclude(&r, &rconv, &geo, conclusion, sizeof conclusion);
    if (json)
        print_json(&r, &rconv, p->dt_TF, how, cause, conclusion);
    else
        print_text(observed, &r, &rconv, p->dt_TF, how, conclusion);
    int rc = prefix ? figures(prefix, &r, &rconv) : 0;
    dl_compare_free(&r);
    dl_compare_free(&rconv);
    return rc;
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
        {"plan", no_argument, 0, 'Q'},
        {"help", no_argument, 0, 'h'},           {0, 0, 0, 0}};
    const char *observed = NULL, *session = NULL, *gamma = NULL, *lab = NULL, *prefix = NULL;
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

    dl_params p;
    if (cli_params("compare", lab, NULL, &p))
        return 1;
    if (session && apply_session(session, &p))
        return 1;
    dl_err err;
    if (gamma && dl_params_set(&p, "bath", "gamma_ratio", gamma, "--gamma: ", &err) != DL_OK) {
        cli_error("compare", "%s", err.msg);
        return 1;
    }
    if (dl_params_validate(&p, &err) != DL_OK) {
        cli_error("compare", "%s", err.msg);
        return 1;
    }
    if (plan)
        return run_plan(&p, oo.fps > 0 ? oo.fps : 30.0, &cc, json);
    return compare_track(observed, &p, &oo, radius, &cc, json, prefix);
}

const cli_command cmd_compare = {"compare", "an observed droplet against the model (verdict)", run};
