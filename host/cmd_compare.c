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
           "                       [--sims N] [--noise-mm S] [--seed N] [--json]\n"
           "                       [--figures PREFIX] [observe options]\n\n"
           "Is the tracked droplet consistent with the model?  Simulates N recordings like\n"
           "the observed one (same duration, frame rate, unmarked frames, tracking noise)\n"
           "at the same gamma/gamma_F and lab parameters, computes the same statistics on\n"
           "all of them with the same code (velocities between frames at the recording's\n"
           "own rate, d(tau) over the windows it allows, D) and tests the observation\n"
           "against their spread.  Ends with a verdict.\n\n"
           "  --observed FILE  the track: anything 'droplab observe' reads, or its output\n"
           "  --session LOG    the experiment's parameters: a shaker session log (gamma/gamma_F\n"
           "                   while running), a drive WAV (its comment string), or any\n"
           "                   droplab file ('# section.key = value' header lines)\n"
           "  --gamma R        gamma/gamma_F of the experiment\n"
           "  --lab FILE       lab file (applied before --session and --gamma)\n"
           "  --sims N         simulated recordings (default 100, 20 to 100000)\n"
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
    dl_json_int(j, "simulated_recordings", (long)r->M);
    dl_json_exact(j, "sd_scatter", r->sd_cv);
    for (int k = 0; k < DL_CMP_NSTATS; k++) {
        const dl_cmp_stat *s = &r->stat[k];
        dl_json_object_begin(j, stat_keys[k]);
        dl_json_exact(j, "observed", s->obs);
        dl_json_exact(j, "observed_lo95", s->obs_lo);
        dl_json_exact(j, "observed_hi95", s->obs_hi);
        dl_json_exact(j, "model_median", s->sim_median);
        dl_json_exact(j, "model_lo95", s->sim_lo);
        dl_json_exact(j, "model_hi95", s->sim_hi);
        dl_json_exact(j, "z", s->z);
        dl_json_exact(j, "p", s->p);
        dl_json_exact(j, "p_rank", s->p_emp);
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
                       const char *how)
{
    dl_json j;
    dl_json_begin(&j, stdout);
    dl_json_str(&j, "read", how);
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

static void print_table(const dl_compare_result *r)
{
    printf("  %-28s %10s %22s %10s %22s %8s %8s\n", "statistic", "observed", "(95 % CI)",
           "model", "(95 % of recordings)", "p (t)", "p (rank)");
    for (int k = 0; k < DL_CMP_NSTATS; k++) {
        const dl_cmp_stat *s = &r->stat[k];
        char name[64], range[64], ci[64];
        snprintf(name, sizeof name, "%s%s%s%s", s->name, s->unit[0] ? " (" : "", s->unit,
                 s->unit[0] ? ")" : "");
        snprintf(ci, sizeof ci, "%.4g .. %.4g", s->obs_lo, s->obs_hi);
        snprintf(range, sizeof range, "%.4g .. %.4g", s->sim_lo, s->sim_hi);
        printf("  %-28s %10.4g %22s %10.4g %22s %8.2g %8.2g\n", name, s->obs, ci, s->sim_median,
               range, s->p, s->p_emp);
    }
}

static void print_text(const char *path, const dl_compare_result *r,
                       const dl_compare_result *rc, double dt, const char *how)
{
    const dl_track_stats *o = &r->obs;
    printf("droplab compare: %s against the model at gamma/gamma_F = %.6g\n", path, r->gamma_ratio);
    printf("  read: %s\n", how);
    printf("  recording: %zu frames at %.5g Hz (%.4g s), %zu marked, %zu velocities "
           "(correlated over ~%.1f frames)\n",
           o->n_frames, 1 / o->frame_dt_s, (double)o->n_frames * o->frame_dt_s, o->n_marked,
           o->n_v, o->vel_tau);
    printf("  model: %zu simulated recordings like it; the range is where 95 %% of them fall\n\n",
           r->M);
    printf("  the model as published (paper mode, dt = %g T_F; its statistics depend on dt):\n",
           dt);
    print_table(r);
    printf("  (p (t): Student-t predictive from the simulated recordings; p (rank): their share\n"
           "  at least as far out, (k + 1)/(M + 1). For reference only, not used in the verdict:\n"
           "  the KS test's asymptotic p with an effective sample size, %.2g)\n\n",
           r->ks_p_asymptotic);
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
}

static int figures(const char *prefix, const dl_compare_result *r)
{
    dl_err err;
    int rc = 0;
    char png[1100], svg[1100], title[160];
    /* velocity distributions as densities over a common range */
    double lo = fmin(r->obs.v_cm_s[0], r->pool_v[0]);
    double hi = fmax(r->obs.v_cm_s[r->obs.n_v - 1], r->pool_v[r->n_pool - 1]);
    if (!(hi > lo))
        hi = lo + 1;
    enum { BINS = 40 };
    gsl_histogram *ho = gsl_histogram_alloc(BINS), *hm = gsl_histogram_alloc(BINS);
    if (!ho || !hm) {
        gsl_histogram_free(ho);
        gsl_histogram_free(hm);
        cli_error("compare", "out of memory");
        return 1;
    }
    gsl_histogram_set_ranges_uniform(ho, lo, hi * (1 + 1e-12) + 1e-12);
    gsl_histogram_set_ranges_uniform(hm, lo, hi * (1 + 1e-12) + 1e-12);
    for (size_t i = 0; i < r->obs.n_v; i++)
        gsl_histogram_increment(ho, r->obs.v_cm_s[i]);
    for (size_t i = 0; i < r->n_pool; i++)
        gsl_histogram_increment(hm, r->pool_v[i]);
    double xc[BINS], yo[BINS], ym[BINS], w = (hi - lo) / BINS;
    for (size_t b = 0; b < BINS; b++) {
        double a, c;
        gsl_histogram_get_range(ho, b, &a, &c);
        xc[b] = 0.5 * (a + c);
        yo[b] = gsl_histogram_get(ho, b) / ((double)r->obs.n_v * w);
        ym[b] = gsl_histogram_get(hm, b) / ((double)r->n_pool * w);
    }
    gsl_histogram_free(ho);
    gsl_histogram_free(hm);
    plot pl;
    snprintf(title, sizeof title, "velocities: observed vs model at gamma/gamma_F = %.4g",
             r->gamma_ratio);
    plot_init(&pl, title, "v (cm/s)", "probability density (s/cm)");
    pl.legend = 1;
    plot_series sb = {.style = PLOT_BARS, .label = "observed", .x = xc, .y = yo, .n = BINS,
                      .rgb = {plot_colours[0][0], plot_colours[0][1], plot_colours[0][2]},
                      .alpha = 0.6, .bar_width = w};
    plot_series sm = {.style = PLOT_LINE, .label = "model (simulated recordings)", .x = xc,
                      .y = ym, .n = BINS,
                      .rgb = {plot_colours[1][0], plot_colours[1][1], plot_colours[1][2]},
                      .width = 2};
    snprintf(png, sizeof png, "%s-velocity.png", prefix);
    snprintf(svg, sizeof svg, "%s-velocity.svg", prefix);
    if (plot_add(&pl, &sb, &err) != DL_OK || plot_add(&pl, &sm, &err) != DL_OK ||
        plot_write(&pl, png, svg, &err) != DL_OK) {
        cli_error("compare", "%s", err.msg);
        rc = 1;
    }
    plot_free(&pl);
    if (!rc && r->obs.K >= 2) {
        plot_init(&pl, "d(tau): observed vs model", "lag tau (s)", "d(tau) (lambda_F^2 / T_F)");
        pl.legend = 1;
        plot_series band = {.style = PLOT_BAND, .label = "model, 95 % of recordings",
                            .x = r->obs.lag_s, .y = r->d_sim_lo, .y2 = r->d_sim_hi,
                            .n = r->obs.K,
                            .rgb = {plot_colours[1][0], plot_colours[1][1], plot_colours[1][2]},
                            .alpha = 0.25};
        plot_series med = {.style = PLOT_LINE, .label = "model median", .x = r->obs.lag_s,
                           .y = r->d_sim_median, .n = r->obs.K,
                           .rgb = {plot_colours[1][0], plot_colours[1][1], plot_colours[1][2]}};
        plot_series ob = {.style = PLOT_POINTS, .label = "observed", .x = r->obs.lag_s,
                          .y = r->obs.d, .n = r->obs.K,
                          .rgb = {plot_colours[0][0], plot_colours[0][1], plot_colours[0][2]}};
        snprintf(png, sizeof png, "%s-diffusion.png", prefix);
        snprintf(svg, sizeof svg, "%s-diffusion.svg", prefix);
        if (plot_add(&pl, &band, &err) != DL_OK || plot_add(&pl, &med, &err) != DL_OK ||
            plot_add(&pl, &ob, &err) != DL_OK || plot_write(&pl, png, svg, &err) != DL_OK) {
            cli_error("compare", "%s", err.msg);
            rc = 1;
        }
        plot_free(&pl);
    }
    plot_shutdown();
    return rc;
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
        {"help", no_argument, 0, 'h'},           {0, 0, 0, 0}};
    const char *observed = NULL, *session = NULL, *gamma = NULL, *lab = NULL, *prefix = NULL;
    dl_compare_config cc;
    dl_compare_config_default(&cc);
    dl_observe_opts oo;
    dl_observe_opts_default(&oo);
    double radius = 0;
    long sims = 100, seed = 1;
    int json = 0, c;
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
    if (!observed) {
        cli_error("compare", "--observed FILE is required (the tracked droplet)");
        return 2;
    }
    if (session && gamma) {
        cli_error("compare", "--session and --gamma both give gamma/gamma_F: use one");
        return 2;
    }
    cc.n_sims = (size_t)sims;
    cc.seed = (unsigned long)seed;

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
    oo.radius_mm = radius > 0 ? radius : p.channel_radius_mm;
    oo.wavelength_mm = p.wavelength_mm;
    dl_obs obs;
    if (dl_observe_read(observed, &oo, &obs, &err) != DL_OK) {
        cli_error("compare", "%s", err.msg);
        return 1;
    }
    double *xg;
    unsigned char *mk;
    size_t nf;
    double dt;
    dl_status st = dl_frames_from_times(obs.t_s, obs.x_mm, obs.n, oo.fps, obs.t_round_s, &xg, &mk,
                                        &nf, &dt, &err);
    /* what observe says about the track, its cautions above all: the
     * comparison is only as good as the reading (on standard error with
     * --json, where standard output holds the object alone) */
    char how[sizeof obs.how];
    snprintf(how, sizeof how, "%s", obs.how);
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
    st = compare_model(&p, &model, &err);
    if (st == DL_OK)
        st = dl_compare_run(xg, mk, nf, dt, &model, &cc, &r, &err);
    if (st == DL_OK) {
        dl_compare_config conv = cc;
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
    if (json)
        print_json(&r, &rconv, p.dt_TF, how);
    else
        print_text(observed, &r, &rconv, p.dt_TF, how);
    int rc = prefix ? figures(prefix, &r) : 0;
    dl_compare_free(&r);
    dl_compare_free(&rconv);
    return rc;
}

const cli_command cmd_compare = {"compare", "an observed droplet against the model (verdict)", run};
