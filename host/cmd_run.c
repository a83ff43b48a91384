/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* droplab run: a scene compiled into the cheapest model for its outputs,
 * run on the ensemble engine, reported and written like the statistics
 * commands (same code: host/stats_cli.c). */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "commands.h"
#include "dl_params.h"
#include "dl_csv.h"
#include "dl_plan.h"
#include "dl_scene_run.h"
#include "dl_sampler.h"
#include "plot.h"
#include "stats_cli.h"

static void help(void)
{
    printf("usage: droplab run [SCENE|FILE] [--lab FILE] [--gamma R] [--starts N] [--explain]\n"
           "                   [--out DIR] [--json] ...\n\n"
           "Runs a scene: a built-in one by name (droplab scenes lists them; default %s)\n"
           "or a scene file (INI).  The scene states the physics, the numerics, the\n"
           "ensemble and the outputs; the engine models only what those outputs need.\n\n"
           "  --lab FILE       your lab file (channel, wavelength, calibration...): it\n"
           "                   overrides the scene's parameters, and the options below\n"
           "                   override both (docs/scenes.md)\n"
           "  --gamma R        forcing gamma/gamma_F (A:B:STEP: the scene's sweep)\n"
           "  --starts N       number of starts\n"
           "  --T-max T        length of each run, Faraday periods\n"
           "  --solver NAME    contact search: paper or certified\n"
           "  --tol T          impact-time tolerance of the certified solver, T_F\n"
           "  --dt T           paper-mode search step, T_F\n"
           "  --shadowing K    contact physics: paper, moving (paper solver), stick (certified)\n"
           "  --explain        print what is modelled, recorded and left out, and stop\n"
           "  --out DIR        write the CSV (and figures, if the scene asks) into DIR\n"
           "  --json           a summary object on standard output\n"
           "  --threads N      OpenMP threads (results do not depend on it)\n"
           "  --checkpoint DIR keep finished jobs in DIR; the same command resumes there\n"
           "  --help           this text\n",
           DL_SCENE_DEFAULT);
}

/* built-in scene < scene file < lab file < the options (docs/scenes.md) */
static int load_scene(const char *arg, const st_opts *o, dl_scene *sc)
{
    dl_err err;
    const char *b = dl_scene_pick(arg);
    if (!b && access(arg, F_OK) != 0) {
        cli_error("run", "'%s' is neither a built-in scene (droplab scenes lists them) nor a "
                         "file", arg);
        return 2;
    }
    if (dl_scene_open(b, b ? NULL : arg, o->lab, sc, &err) != DL_OK) {
        cli_error("run", "%s", err.msg);
        return 2;
    }
    if (st_overrides(o, sc))
        return 2;
    if (dl_scene_check(sc, &err) != DL_OK) {
        cli_error("run", "%s", err.msg);
        return 2;
    }
    return 0;
}

/* A scene built in code may not have gone through the loader's checks: the
 * same rule set (dl_solver_refusal) before anything runs. */
static int check_supported(const dl_scene *sc)
{
    const dl_solver *solver = dl_solver_find(sc->solver);
    const dl_refusal r =
        solver ? dl_solver_refusal(solver->caps, (dl_shadow_kind)sc->shadowing,
                                   sc->law == DL_LAW_PAPER,
                                   (sc->drag ? DL_VARIANT_DRAG : 0u) |
            (sc->radius_offset == DL_OFFSET_NORMAL ? DL_VARIANT_OFFSET : 0u))
               : DL_COMPUTES;
    if (!solver || r != DL_COMPUTES) {
        cli_error("run", "%s: %s", sc->source,
                  solver ? dl_refusal_reason(r) : "unknown [numerics] solver");
        return 2;
    }
    return 0;
}


/* x(t) of the first few starts, every T_F/4, and the impacts of a single
 * start: both need the full path, which only these outputs record.  It is
 * held in memory (the figure needs all of it), so a scene whose path cannot
 * be held is refused before it runs (paths_fit). */
#define PATH_DT 0.25
#define PATH_SHOWN 5
#define PATH_MAX_BYTES (1024.0 * 1024.0 * 1024.0)
typedef struct path_buf {
    double *t, *x;
    size_t n, cap;
    const dl_params *p;
    double ring; /* > 0: positions modulo this many wavelengths */
} path_buf;

static double wrap(double x, double ring)
{
    return ring > 0.0 ? x - ring * floor(x / ring) : x;
}

static void on_sample(void *user, long k, dl_time T, double x)
{
    (void)k;
    path_buf *b = user;
    if (b->n < b->cap) {
        b->t[b->n] = dl_T_to_s(b->p, dl_time_to_double(T));
        b->x[b->n] = dl_x_to_mm(b->p, wrap(x, b->ring));
        b->n++;
    }
}

/* The first start's impacts: the list (impacts.csv) and the summary's
 * counts. */
typedef struct first_start {
    const dl_params *p;
    FILE *imp;     /* NULL: no list */
    double ring;
    long impacts;
    double vmax;   /* largest launch speed relative to rest, mm/s */
} first_start;

static void on_first_event(void *user, const dl_sim *s, const dl_event *ev)
{
    (void)s;
    first_start *f = user;
    if (ev->kind != DL_EV_SNAP) {
        f->impacts++;
        f->vmax = fmax(f->vmax, fabs(dl_vy_to_mm_s(f->p, ev->state.vy)));
    }
    if (f->imp) {
        dl_event row = *ev;
        row.state.x = wrap(ev->state.x, f->ring);
        dl_write_impact_row(f->imp, f->p, &row);
    }
}

static int write_paths(const dl_scene *sc, const dl_model *m, const double *x0, size_t n_starts,
                       st_opts *o, outdir *d)
{
    const dl_solver *solver = dl_solver_find(sc->solver);
    const size_t shown = n_starts < PATH_SHOWN ? n_starts : PATH_SHOWN;
    const double dT = PATH_DT;
    const size_t cap = (size_t)(sc->T_max / dT) + 2;
    path_buf b[PATH_SHOWN];
    memset(b, 0, sizeof b);
    int rc = 0;
    FILE *imp = NULL;
    long impacts = 0;       /* of the first start, for the summary */
    double vmax = 0.0;      /* largest launch speed relative to rest, mm/s */
    if (d && (sc->outputs & DL_OUT_IMPACTS)) {
        imp = fopen(outdir_file(d, "impacts.csv"), "w");
        if (!imp) {
            cli_error("run", "%s/impacts.csv: %s", d->final, strerror(errno));
            return 1;
        }
        dl_write_header(imp, "run: impacts of the scene's start", &m->params);
        dl_write_impact_header(imp);
    }
    for (size_t i = 0; i < shown && !rc; i++) {
        b[i].t = malloc(cap * sizeof(double));
        b[i].x = malloc(cap * sizeof(double));
        b[i].cap = cap;
        b[i].p = &m->params;
        b[i].ring = sc->geometry == DL_GEOMETRY_RING ? sc->ring_wavelengths : 0.0;
        if (!b[i].t || !b[i].x) {
            cli_error("run", "out of memory for the path of start %zu (%zu samples)", i, cap);
            rc = 1;
            break;
        }
        dl_sim s;
        dl_sim_start(&s, m, solver, x0[i], dl_time_make(0.0));
        dl_sampler smp;
        dl_sampler_init(&smp, dl_time_make(0.0), dT, &s.cur);
        if (m->drag != 0.0)
            smp.m = m;
        dl_err err;
        first_start fs = {&m->params, imp, b[i].ring, 0, 0.0};
        if (dl_sim_run_sampled(&s, dl_time_make(sc->T_max), &smp, on_sample, &b[i],
                               i == 0 ? on_first_event : NULL, &fs, &err) != DL_OK) {
            cli_error("run", "%s", err.msg);
            rc = 1;
        }
        if (i == 0) {
            impacts = fs.impacts;
            vmax = fs.vmax;
        }
    }
    if (imp && fclose(imp) != 0)
        rc = 1;
    if (!rc && !o->json && shown) {
        double lo = INFINITY, hi = -INFINITY;
        for (size_t k = 0; k < b[0].n; k++) {
            lo = fmin(lo, b[0].x[k]);
            hi = fmax(hi, b[0].x[k]);
        }
        printf("start x0 = %g lambda_F: %ld impacts in %g T_F (one every %.3g T_F), launch speed "
               "up to %.1f mm/s, x between %.2f and %.2f mm\n",
               x0[0], impacts, sc->T_max, impacts ? sc->T_max / (double)impacts : 0.0, vmax, lo, hi);
    }
    if (!d) { /* no --out: the summary is all */
        for (size_t i = 0; i < shown; i++) {
            free(b[i].t);
            free(b[i].x);
        }
        return rc;
    }
    if (!rc && (sc->outputs & DL_OUT_TRAJECTORIES)) {
        FILE *fp = fopen(outdir_file(d, "trajectories.csv"), "w");
        if (!fp) {
            rc = 1;
        } else {
            dl_write_header(fp, "run: x(t) of the first starts", &m->params);
            fprintf(fp, "start,x0_lambda,t_s,x_mm\n");
            for (size_t i = 0; i < shown; i++)
                for (size_t k = 0; k < b[i].n; k++)
                    fprintf(fp, "%zu,%.10g,%.6f,%.6f\n", i, x0[i], b[i].t[k], b[i].x[k]);
            rc = fclose(fp) != 0;
        }
        if (!rc && (sc->outputs & DL_OUT_FIGURES)) {
            char title[160];
            snprintf(title, sizeof title, "%s: x(t), γ/γ_F = %g", sc->name,
                     m->params.gamma_ratio);
            plot pl;
            plot_init(&pl, title, "t (s)", "x (mm)");
            dl_err err;
            for (size_t i = 0; i < shown && !rc; i++) {
                plot_series ps = {.style = PLOT_LINE, .x = b[i].t, .y = b[i].x, .n = b[i].n};
                if (plot_add(&pl, &ps, &err) != DL_OK)
                    rc = 1;
            }
            char png[1300], svg[1300];
            snprintf(png, sizeof png, "%s", outdir_file(d, "fig_trajectories.png"));
            snprintf(svg, sizeof svg, "%s", outdir_file(d, "fig_trajectories.svg"));
            if (!rc && plot_write(&pl, png, svg, &err) != DL_OK) {
                cli_error("run", "%s", err.msg);
                rc = 1;
            }
            plot_free(&pl);
        }
    }
    for (size_t i = 0; i < shown; i++) {
        free(b[i].t);
        free(b[i].x);
    }
    (void)o;
    return rc;
}

/* 0 when the full paths write_paths records fit in PATH_MAX_BYTES; else
 * the reason and the largest T_max that fits, printed, and 2. */
static int paths_fit(const dl_scene *sc)
{
    const double shown = sc->starts < PATH_SHOWN ? (double)sc->starts : PATH_SHOWN;
    const double per_T = shown * 2.0 * sizeof(double) / PATH_DT; /* bytes per T_F */
    const double bytes = per_T * (sc->T_max + 2.0 * PATH_DT);
    if (bytes <= PATH_MAX_BYTES)
        return 0;
    cli_error("run",
              "%s: [outputs] trajectories and impacts hold the path of the first %g start%s in "
              "memory, a sample every %g T_F: [ensemble] T_max = %g T_F needs %.3g GB, more "
              "than the %g GiB allowed; give T_max at most %.3g T_F for these outputs",
              sc->source, shown, shown == 1 ? "" : "s", PATH_DT, sc->T_max, bytes / 1e9,
              PATH_MAX_BYTES / (1024.0 * 1024.0 * 1024.0),
              floor(PATH_MAX_BYTES / per_T - 2.0 * PATH_DT));
    return 2;
}

static int run_scene(dl_scene *sc, const char *out, int json, long threads, int explain,
                     const char *checkpoint)
{
    dl_plan plan;
    dl_err err;
    if (dl_plan_compile(sc, &plan, &err) != DL_OK) {
        cli_error("run", "%s", err.msg);
        return 2;
    }
    if (explain) {
        dl_plan_explain(sc, &plan, stdout);
        return 0;
    }
    int rc = check_supported(sc);
    if (!rc && plan.paths)
        rc = paths_fit(sc);
    if (rc)
        return rc;
    if (!dl_solver_find(sc->solver)) {
        cli_error("run", "%s: unknown solver '%s'", sc->source, sc->solver);
        return 2;
    }
    double *gammas = NULL;
    size_t n_models = 0;
    dl_model *models = NULL;
    if (dl_scene_models(sc, &plan, &models, &gammas, &n_models, &err) != DL_OK) {
        cli_error("run", "%s: %s", sc->source, err.msg);
        return 2;
    }
    size_t n_starts = (size_t)sc->starts;
    double *x0 = malloc(n_starts * sizeof *x0);
    st_opts o;
    memset(&o, 0, sizeof o);
    o.cmd = "run";
    o.solver = sc->solver;
    o.shadowing = dl_shadow_name((dl_shadow_kind)sc->shadowing);
    o.out = out;
    o.json = json;
    o.threads = threads;
    o.checkpoint = checkpoint;
    o.boot = DL_DEFAULT_BOOTSTRAP;
    o.seed = sc->seed;
    o.level = DL_DEFAULT_LEVEL;
    o.conv = DL_DCONV_PAPER;
    o.disp_dT = 1.0;
    o.tau_c = 20.0;
    o.starts = sc->starts;
    o.T_max = sc->T_max;
    o.no_figures = !(sc->outputs & DL_OUT_FIGURES);
    outdir d;
    memset(&d, 0, sizeof d);
    if (!x0 || (out && outdir_open(&d, "run", out))) {
        free(x0);
        free(models);
        free(gammas);
        return 1;
    }
    dl_scene_starts(sc, x0);
    const dl_params *p = &models[0].params;
    if (!json)
        printf("scene %s: %zu x %zu trajectories to T = %g T_F (solver %s, law %s)\n", sc->name,
               n_models, n_starts, sc->T_max, sc->solver, dl_scene_law_name((dl_law_kind)sc->law));
    dl_ens_result *res = calloc(n_models, sizeof *res);
    int ens = plan.samples || plan.displacements || plan.residence;
    if (!res) {
        rc = 1;
    } else if (ens) {
        dl_ens_config c;
        dl_scene_ens_config(sc, &plan, &models[0], &c, &err); /* the solver was checked above */
        c.keep_paths = plan.displacements && out && !(sc->outputs & DL_OUT_SWEEP);
        rc = st_run(&o, sc->name, &c, models, n_models, x0, n_starts, res);
    }
    st_velocity v;
    st_diff *df = calloc(n_models, sizeof *df);
    memset(&v, 0, sizeof v);
    if (!rc && !df)
        rc = 1;
    if (!rc && plan.samples) {
        rc = st_velocity_stats(&o, &res[0], &v);
        if (!rc && out)
            rc = st_write_velocity(&o, &d, p, &res[0], &v);
        if (!rc && !json)
            st_print_velocity(&res[0], &v, o.level);
    }
    if (!rc && plan.displacements) {
        for (size_t i = 0; i < n_models && !rc; i++)
            rc = st_diffusion_stats(&o, &res[i], &df[i]);
        if (!rc && out && (sc->outputs & DL_OUT_SWEEP))
            rc = st_write_sweep(&o, &d, p, res, df, n_models, NULL);
        else if (!rc && out)
            rc = st_write_diffusion(&o, &d, p, &res[0], &df[0]) ||
                 st_write_dispersion(&o, &d, p, &res[0]);
        if (!rc && !json && !(sc->outputs & DL_OUT_SWEEP))
            st_print_diffusion(&o, p, &res[0], &df[0]);
        if (!rc && !json && (sc->outputs & DL_OUT_SWEEP))
            for (size_t i = 0; i < n_models; i++)
                printf("  gamma/gamma_F = %.4f  D = %.5f lambda_F^2/T_F [%.5f, %.5f]\n", gammas[i],
                       df[i].D[0], df[i].ci[0].lo, df[i].ci[0].hi);
    }
    if (!rc && !json && (plan.samples || plan.displacements))
        st_print_dt_note(&o, p);
    dl_regime regime = DL_REGIME_ERRATIC;
    double tau_w = 0.0;
    if (!rc && plan.residence) {
        dl_regime_rule rule;
        dl_regime_rule_default(&rule);
        regime = dl_ens_regime(&res[0], &rule, &tau_w);
        if (out)
            rc = st_write_regimes(&o, &d, p, res, n_models) ||
                 st_write_residence(&o, &d, p, res, n_models);
        if (!rc && !json)
            printf("regime: %s (time-weighted stay near a site %.1f T_F)\n", dl_regime_name(regime),
                   tau_w);
    }
    if (!rc && plan.paths)
        rc = write_paths(sc, &models[0], x0, n_starts, &o, out ? &d : NULL);
    if (!rc && out)
        rc = outdir_commit(&d, "run");
    if (rc) {
        outdir_abort(&d);
    } else if (json) {
        st_json_begin();
        st_json_str("scene", sc->name);
        st_json_str("solver", sc->solver);
        st_json_str("law", dl_scene_law_name((dl_law_kind)sc->law));
        st_json_str("shadowing", dl_shadow_name((dl_shadow_kind)sc->shadowing));
        st_json_num("gamma_ratio", p->gamma_ratio);
        st_json_int("starts", (long)n_starts);
        st_json_num("T_max_TF", sc->T_max);
        if (plan.samples) {
            st_json_velocity(&v);
        }
        if (plan.displacements && !(sc->outputs & DL_OUT_SWEEP)) {
            st_json_diffusion(&df[0], 0);
        }
        if (plan.residence)
            st_json_str("regime", dl_regime_name(regime));
        st_json_end();
    } else if (out) {
        printf("wrote the scene's outputs into %s/\n", out);
    }
    for (size_t i = 0; i < n_models && res && ens; i++)
        dl_ens_result_free(&res[i]);
    free(res);
    free(df);
    free(x0);
    free(models);
    free(gammas);
    plot_shutdown();
    return rc;
}

static int run(int argc, char **argv)
{
    static const struct option opts[] = {{"explain", no_argument, 0, 'e'},
                                         {"out", required_argument, 0, 'o'},
                                         {"json", no_argument, 0, 'j'},
                                         {"threads", required_argument, 0, 'p'},
                                         {"lab", required_argument, 0, 'l'},
                                         {"help", no_argument, 0, 'h'},
                                         {"checkpoint", required_argument, 0, 'K'},
                                         {"gamma", required_argument, 0, 'g'},
                                         {"starts", required_argument, 0, 'N'},
                                         {"T-max", required_argument, 0, 'T'},
                                         {"solver", required_argument, 0, 's'},
                                         {"tol", required_argument, 0, 't'},
                                         {"dt", required_argument, 0, 'D'},
                                         {"shadowing", required_argument, 0, 'H'},
                                         {0, 0, 0, 0}};
    int explain = 0, json = 0, c;
    long threads = 0;
    const char *out = NULL, *checkpoint = NULL;
    st_opts o; /* the scene's command-line layer */
    memset(&o, 0, sizeof o);
    o.cmd = "run";
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'e': explain = 1; break;
        case 'o': out = optarg; break;
        case 'j': json = 1; break;
        case 'l': o.lab = optarg; break;
        case 'g': o.gamma = optarg; break;
        case 's': o.solver = optarg; break;
        case 't': o.tol = optarg; break;
        case 'D': o.dt = optarg; break;
        case 'H': o.shadowing = optarg; break;
        case 'N':
            if (cli_long("run", "--starts", optarg, 1, 1000000, &o.starts))
                return 2;
            break;
        case 'T':
            if (cli_double("run", "--T-max", optarg, 1e-3, 1e8, &o.T_max))
                return 2;
            break;
        case 'K': checkpoint = optarg; break;
        case 'p':
            if (cli_long("run", "--threads", optarg, 1, 256, &threads))
                return 2;
            break;
        case 'h': help(); return 0;
        default: return cli_usage_error(argv[0]);
        }
    }
    if (argc - optind > 1) {
        cli_error("run", "one scene at a time (got '%s' and '%s')", argv[optind], argv[optind + 1]);
        return 2;
    }
    dl_scene sc;
    int rc = load_scene(optind < argc ? argv[optind] : DL_SCENE_DEFAULT, &o, &sc);
    if (rc)
        return rc;
    return run_scene(&sc, out, json, threads, explain, checkpoint);
}

const cli_command cmd_run = {"run", "run a scene (built-in or file); --explain shows the model", run};
