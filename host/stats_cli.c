/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "stats_cli.h"

#include "dl_json.h"
#include "dl_scene_run.h"

#include <errno.h>
#include <signal.h>
#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dl_out.h"
#include "dl_params.h"
#include "dl_lab.h"
#include "dl_sampler.h"
#include "scene_cli.h"
#include "plot.h"

/* ---- options ------------------------------------------------------------- */

const char st_help_common[] =
    "  --gamma R        forcing gamma/gamma_F (sweep: A:B:STEP, inclusive)\n"
    "  --starts N       number of starts (>= 2)\n"
    "  --T-max T        length of each run, Faraday periods (> 0)\n"
    "  --solver NAME    contact search: paper (default: fixed steps dt, the author's\n"
    "                   numerics: statistics depend on dt) or certified (exact: on\n"
    "                   the paper's shadowing, the converged model, dt -> 0)\n"
    "  --tol T          impact-time tolerance of non-paper solvers, T_F\n"
    "  --dt T           paper-mode search step, T_F (default 0.001)\n"
    "  --shadowing K    contact physics: paper (default), moving (paper solver), stick\n"
    "                   (certified solver)\n"
    "  --lab FILE       lab file (INI) overriding any parameter\n"
    "  --out DIR        write CSV and figures (PNG, SVG) into DIR (created if missing)\n"
    "  --json           a summary object on standard output (keys carry units)\n"
    "  --threads N      OpenMP threads (default: all cores; results do not depend on it)\n"
    "  --checkpoint DIR keep finished jobs in DIR; the same command again resumes there\n"
    "                   (under mpirun too: docs/cluster.md)\n"
    "  --bootstrap B    bootstrap resamples of the starts for the intervals (default 1000)\n"
    "  --seed S         bootstrap seed (default 1)\n"
    "  --level P        confidence level of the intervals (default 0.95)\n"
    "  --dT T           d(T) sample interval, Faraday periods (default 1)\n"
    "  --convention C   D shown: paper (ensemble variance, N - 1, x at T) or code\n"
    "                   (the author's code: mean square over N, x at the last impact)\n"
    "  --tau-c T        regime threshold on the time-weighted stay, T_F (default 20)\n"
    "  --sweep A:B:STEP figures: the gamma values of the D(gamma) figure\n"
    "  --sweep-starts N figures: starts per gamma of the D(gamma) figure\n"
    "  --help           this text\n";

int st_parse(st_opts *o, const char *cmd, const char *usage, int argc, char **argv)
{
    static const struct option opts[] = {
        {"gamma", required_argument, 0, 'g'},   {"starts", required_argument, 0, 'N'},
        {"T-max", required_argument, 0, 'T'},   {"solver", required_argument, 0, 's'},
        {"tol", required_argument, 0, 't'},     {"lab", required_argument, 0, 'l'},
        {"out", required_argument, 0, 'o'},     {"json", no_argument, 0, 'j'},
        {"threads", required_argument, 0, 'p'}, {"bootstrap", required_argument, 0, 'B'},
        {"seed", required_argument, 0, 'S'},    {"level", required_argument, 0, 'L'},
        {"dT", required_argument, 0, 'd'},      {"convention", required_argument, 0, 'c'},
        {"tau-c", required_argument, 0, 'u'},   {"help", no_argument, 0, 'h'},
        {"sweep", required_argument, 0, 'W'},   {"sweep-starts", required_argument, 0, 'M'},
        {"shadowing", required_argument, 0, 'H'}, {"checkpoint", required_argument, 0, 'K'},
        {"dt", required_argument, 0, 'D'},      {0, 0, 0, 0}};
    memset(o, 0, sizeof *o);
    o->cmd = cmd;
    o->solver = "paper";
    o->boot = 1000;
    o->seed = 1;
    o->level = 0.95;
    o->disp_dT = 1.0;
    o->tau_c = 20.0;
    int c;
    long l;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'g': o->gamma = optarg; break;
        case 'N':
            if (cli_long(cmd, "--starts", optarg, 2, 10000000, &o->starts))
                return 2;
            break;
        case 'T':
            if (cli_double(cmd, "--T-max", optarg, 1e-3, 1e8, &o->T_max))
                return 2;
            break;
        case 's': o->solver = optarg; break;
        case 'H': o->shadowing = optarg; break;
        case 'K': o->checkpoint = optarg; break;
        case 't': o->tol = optarg; break;
        case 'D': o->dt = optarg; break;
        case 'l': o->lab = optarg; break;
        case 'o': o->out = optarg; break;
        case 'j': o->json = 1; break;
        case 'p':
            if (cli_long(cmd, "--threads", optarg, 1, 1024, &o->threads))
                return 2;
            break;
        case 'B':
            if (cli_long(cmd, "--bootstrap", optarg, 10, 1000000, &o->boot))
                return 2;
            break;
        case 'S':
            if (cli_long(cmd, "--seed", optarg, 0, 4294967295L, &l))
                return 2;
            o->seed = (unsigned long)l;
            break;
        case 'L':
            if (cli_double(cmd, "--level", optarg, 0.5, 0.999, &o->level))
                return 2;
            break;
        case 'd':
            if (cli_double(cmd, "--dT", optarg, 1e-3, 1e6, &o->disp_dT))
                return 2;
            break;
        case 'c':
            if (strcmp(optarg, "paper") == 0)
                o->conv = DL_DCONV_PAPER;
            else if (strcmp(optarg, "code") == 0)
                o->conv = DL_DCONV_CODE;
            else {
                cli_error(cmd, "--convention: '%s' is not one of paper, code", optarg);
                return 2;
            }
            break;
        case 'u':
            if (cli_double(cmd, "--tau-c", optarg, 1e-3, 1e6, &o->tau_c))
                return 2;
            break;
        case 'W': o->sweep = optarg; break;
        case 'M':
            if (cli_long(cmd, "--sweep-starts", optarg, 2, 10000000, &o->sweep_starts))
                return 2;
            break;
        case 'h':
            printf("%s\noptions:\n%s", usage, st_help_common);
            return 1;
        default:
            return cli_usage_error(cmd);
        }
    }
    if (optind < argc) {
        cli_error(cmd, "unexpected argument '%s'", argv[optind]);
        return 2;
    }
    return 0;
}

int st_gamma_option(const char *cmd, const char *opt, const char *text, dl_scene *sc)
{
    if (!strchr(text, ':')) {
        /* one value (checked here for the option's own message) */
        const dl_field *gf = dl_field_find("bath", "gamma_ratio");
        double v;
        char one[160];
        if (cli_double(cmd, opt, text, gf->min, gf->max, &v))
            return 2;
        if (cli_scene_set(cmd, sc, opt, "bath", "gamma_ratio", text))
            return 2;
        if (!(sc->outputs & DL_OUT_SWEEP))
            return 0;
        snprintf(one, sizeof one, "%s:%s:1", text, text); /* a sweep of one value */
        return cli_scene_set(cmd, sc, opt, "ensemble", "sweep", one);
    }
    if (cli_scene_set(cmd, sc, opt, "ensemble", "sweep", text))
        return 2;
    sc->outputs |= DL_OUT_SWEEP;
    return 0;
}

int st_overrides(const st_opts *o, dl_scene *sc)
{
    char num[64];
    if (o->gamma && st_gamma_option(o->cmd, "--gamma", o->gamma, sc))
        return 2;
    const dl_solver *solver = dl_solver_find(sc->solver);
    dl_params scratch = sc->params;
    if (o->solver && (cli_solver(o->cmd, o->solver, NULL, &scratch, &solver) ||
                      cli_scene_set(o->cmd, sc, "--solver", "numerics", "solver", solver->name)))
        return 2;
    if ((o->tol && cli_scene_set(o->cmd, sc, "--tol", "numerics", "solver_tolerance", o->tol)) ||
        (o->dt && cli_scene_set(o->cmd, sc, "--dt", "numerics", "dt_TF", o->dt)))
        return 2;
    /* the contact physics against the solver, with the options' remedy (the
     * scene's own check below has the file's) */
    dl_shadow_kind k;
    const char *shadowing = o->shadowing ? o->shadowing
                                         : dl_scene_shadow_name((dl_shadow_kind)sc->shadowing);
    if (solver && (o->solver || o->shadowing) &&
        (cli_shadowing_kind(o->cmd, shadowing, solver, sc->law == DL_LAW_PAPER,
                            (sc->drag ? DL_VARIANT_DRAG : 0u) |
                                (sc->radius_offset == DL_OFFSET_NORMAL ? DL_VARIANT_OFFSET : 0u),
                            &k) ||
         cli_scene_set(o->cmd, sc, "--shadowing", "physics", "shadowing", dl_shadow_name(k))))
        return 2;
    if (o->starts) {
        snprintf(num, sizeof num, "%ld", o->starts);
        if (cli_scene_set(o->cmd, sc, "--starts", "ensemble", "starts", num))
            return 2;
    }
    if (o->T_max) {
        snprintf(num, sizeof num, "%.17g", o->T_max);
        if (cli_scene_set(o->cmd, sc, "--T-max", "ensemble", "T_max", num))
            return 2;
    }
    return 0;
}

int st_scene(const st_opts *o, dl_scene *sc)
{
    dl_err err;
    const dl_builtin_scene *b = dl_scene_builtin(o->cmd);
    /* built-in scene (or the defaults) < lab file < command line */
    if (dl_scene_open(b ? b->name : NULL, NULL, o->lab, sc, &err) != DL_OK) {
        cli_error(o->cmd, "%s", err.msg);
        return 1;
    }
    if (!b) { /* regimes, figures: their ensembles, on the paper's physics */
        sc->outputs = DL_OUT_VELOCITY | DL_OUT_DIFFUSION;
        sc->velocity_rate_hz = 30.0;
        sc->starts_rule = DL_STARTS_DIFFUSION; /* st_setup picks the command's rule */
        sc->starts = 300;                       /* the paper's ensemble (--starts) */
    }
    if (st_overrides(o, sc))
        return 2;
    if (dl_scene_check(sc, &err) != DL_OK) {
        cli_error(o->cmd, "%s", err.msg);
        return 2;
    }
    return 0;
}

/* The models of sc at the given gammas; the plan sees the largest of them
 * and the scene's own gamma (where the wave is). */
int st_scene_models(const st_opts *o, dl_scene *sc, const double *gammas, size_t n,
                           dl_model **models)
{
    dl_model *m = malloc((n ? n : 1) * sizeof *m);
    if (!m) {
        cli_error(o->cmd, "out of memory for %zu models", n);
        return 1;
    }
    dl_scene top = *sc;
    for (size_t i = 0; i < n; i++)
        if (gammas[i] > top.params.gamma_ratio)
            top.params.gamma_ratio = gammas[i];
    dl_plan plan;
    dl_err err;
    if (dl_plan_compile(&top, &plan, &err) != DL_OK ||
        dl_scene_models_at(sc, &plan, gammas, n, m, &err) != DL_OK) {
        cli_error(o->cmd, "--gamma: %s", err.msg);
        free(m);
        return 2;
    }
    *models = m;
    return 0;
}

int st_models(const st_opts *o, const double *gammas, size_t n, dl_params *p0, dl_model **models)
{
    dl_scene sc;
    int rc = st_scene(o, &sc);
    if (!rc)
        rc = st_scene_models(o, &sc, gammas, n, models);
    if (!rc && n)
        *p0 = (*models)[0].params;
    return rc;
}

/* ---- output folder ------------------------------------------------------- */

int st_mkdir_p(const char *path) { return dl_mkdir_p(path); }

int outdir_open(outdir *d, const char *cmd, const char *path)
{
    dl_err err;
    if (dl_stage_open(d, path, &err) != DL_OK) {
        cli_error(cmd, "--out %s", err.msg);
        return 1;
    }
    return 0;
}

const char *outdir_file(outdir *d, const char *name)
{
    /* "" (which no fopen accepts) for a name the stage refuses: the caller
     * reports the failed open */
    const char *p = dl_stage_file(d, name);
    return p ? p : "";
}

int outdir_commit(outdir *d, const char *cmd)
{
    if (!d->active)
        return 0;
    plot_shutdown(); /* every figure is written by now */
    dl_err err;
    if (dl_stage_commit(d, &err) != DL_OK) {
        cli_error(cmd, "%s", err.msg);
        return 1;
    }
    return 0;
}

void outdir_abort(outdir *d)
{
    if (!d->active)
        return;
    plot_shutdown();
    dl_stage_abort(d);
}

FILE *st_csv_open(const st_opts *o, outdir *d, const char *name, const char *what,
                      const dl_params *p, size_t starts, double T_max)
{
    const char *path = outdir_file(d, name);
    FILE *fp = fopen(path, "w");
    if (!fp) {
        cli_error(o->cmd, "%s/%s: %s", d->final, name, strerror(errno));
        return NULL;
    }
    char buf[512];
    snprintf(buf, sizeof buf, "%s: %s (solver %s, %zu starts, T_max %g T_F)", o->cmd, what,
             o->solver, starts, T_max);
    dl_write_header(fp, buf, p);
    if (strcmp(o->solver, "paper") == 0)
        fprintf(fp, "# numerics: paper mode, fixed search steps dt = %g T_F: its statistics "
                    "depend on dt (the converged model: --solver certified; droplab converge)\n",
                p->dt_TF);
    return fp;
}

int st_csv_close(const st_opts *o, outdir *d, FILE *fp, const char *name)
{
    int bad = ferror(fp) != 0;
    if (fclose(fp) != 0)
        bad = 1;
    if (bad)
        cli_error(o->cmd, "%s/%s: write error", d->final, name);
    return bad;
}

int st_figure(const st_opts *o, outdir *d, const plot *pl, const char *stem)
{
    if (o->no_figures) /* a scene that asks for the CSV only */
        return 0;
    char png[128], svg[128], ppath[1200], spath[1200];
    snprintf(png, sizeof png, "%s.png", stem);
    snprintf(svg, sizeof svg, "%s.svg", stem);
    snprintf(ppath, sizeof ppath, "%s", outdir_file(d, png));
    snprintf(spath, sizeof spath, "%s", outdir_file(d, svg));
    dl_err err;
    if (plot_write(pl, ppath, spath, &err) != DL_OK) {
        cli_error(o->cmd, "%s", err.msg);
        return 1;
    }
    return 0;
}

/* ---- ensemble ------------------------------------------------------------ */

/* The first ensemble of a command keeps its jobs in the folder itself, a
 * second one (figures, converge) in DIR/part-2 and so on: the manifest at
 * the top names the command, so another command is refused there. */
static int st_checkpoint_dir(const st_opts *o, char *dir, size_t size, size_t *resumed,
                             dl_ens_config *c)
{
    static int part;
    part++;
    int n = part == 1 ? snprintf(dir, size, "%s", o->checkpoint)
                      : snprintf(dir, size, "%s/part-%d", o->checkpoint, part);
    if (n < 0 || (size_t)n >= size) {
        cli_error(o->cmd, "--checkpoint: folder name too long");
        return 1;
    }
    c->checkpoint = dir;
    c->command = o->cmd;
    c->ckpt_resumed = resumed;
    return 0;
}

static void progress_cb(void *user, size_t done, size_t total)
{
    (void)total;
    cli_progress_update(user, (double)done);
}

int st_run(const st_opts *o, const char *label, dl_ens_config *c, const dl_model *models,
           size_t n_models, const double *x0, size_t n_starts, dl_ens_result *res)
{
    cli_progress pg;
    cli_progress_start(&pg, label, (double)(n_models * n_starts));
    c->threads = (int)o->threads;
    c->progress = progress_cb;
    c->progress_user = &pg;
    char ck[1200];
    size_t resumed = 0;
    if (o->checkpoint && st_checkpoint_dir(o, ck, sizeof ck, &resumed, c))
        return 1;
    dl_err err;
    dl_status st = dl_ensemble_run(c, models, n_models, x0, n_starts, res, &err);
    cli_progress_end(&pg);
    if (o->checkpoint && st == DL_OK && resumed)
        fprintf(stderr, "%s: checkpoint %s: %zu of %zu jobs were there, %zu run now\n", o->cmd, ck,
                resumed, n_models * n_starts, n_models * n_starts - resumed);
    if (st != DL_OK) {
        cli_error(o->cmd, "%s", err.msg);
        return 1;
    }
    return 0;
}

/* ---- velocity ------------------------------------------------------------ */

int st_velocity_stats(const st_opts *o, const dl_ens_result *r, st_velocity *v)
{
    dl_moments_summary(&r->vel, &v->s);
    if (v->s.n < 2) {
        cli_error(o->cmd, "only %ld velocity samples (a longer --T-max is needed)", v->s.n);
        return 1;
    }
    dl_err err;
    if (dl_ens_boot_velocity_sd(r, o->boot, o->level, o->seed, &v->sd_ci, &err) != DL_OK ||
        dl_ens_boot_velocity_mean(r, o->boot, o->level, o->seed + 1, &v->mean_ci, &err) != DL_OK) {
        cli_error(o->cmd, "%s", err.msg);
        return 1;
    }
    return 0;
}

int st_write_velocity(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                      const st_velocity *v)
{
    /* display bins: about 60 over mean +- 4.5 sd, whole multiples of the
     * fine bin width, edges on fine-bin edges */
    const gsl_histogram *f = r->hist;
    double fw = (f->range[f->n] - f->range[0]) / (double)f->n;
    double w = fmax(1.0, round(9.0 * v->s.sd / 60.0 / fw)) * fw;
    double lo = f->range[0] + floor((v->s.mean - 4.5 * v->s.sd - f->range[0]) / w) * w;
    size_t bins = (size_t)ceil(9.0 * v->s.sd / w) + 2;
    gsl_histogram *h = dl_hist_rebin(f, lo, lo + (double)bins * w, bins);
    if (!h) {
        cli_error(o->cmd, "cannot rebin the velocity histogram");
        return 1;
    }
    double total = (double)v->s.n;
    double *xc = malloc(4 * bins * sizeof *xc), *dens = xc + bins, *ld = xc + 2 * bins,
           *fit = xc + 3 * bins;
    FILE *fp = xc ? st_csv_open(o, d, "velocity_histogram.csv", "velocity histogram", p, r->n_starts,
                             r->T_max)
                  : NULL;
    if (!fp) {
        free(xc);
        gsl_histogram_free(h);
        return 1;
    }
    fprintf(fp, "# %ld velocities from %zu starts at gamma/gamma_F = %.6g, sampled every 1/30 s "
                "(%s); %ld exact zeros dropped; %ld outside the fine range\n",
            v->s.n, r->n_starts, r->gamma_ratio,
            "first in-flight step after each boundary in paper mode", r->vel_zeros,
            r->hist_outside);
    fprintf(fp, "# normal fit: mean %.6f cm/s, sd %.6f cm/s\n", v->s.mean, v->s.sd);
    fprintf(fp, "v_lo_cm_per_s,v_hi_cm_per_s,v_mid_cm_per_s,count,density_s_per_cm,"
                "log_density,fit_density_s_per_cm,fit_log_density\n");
    for (size_t i = 0; i < bins; i++) {
        double a, b;
        gsl_histogram_get_range(h, i, &a, &b);
        double c = gsl_histogram_get(h, i);
        xc[i] = 0.5 * (a + b);
        dens[i] = c / (total * w);
        ld[i] = c > 0.0 ? log(dens[i]) : nan("");
        fit[i] = dl_normal_pdf(xc[i], v->s.mean, v->s.sd);
        fprintf(fp, "%.6f,%.6f,%.6f,%.0f,%.8g,%.8g,%.8g,%.8g\n", a, b, xc[i], c, dens[i], ld[i],
                fit[i], log(fit[i]));
    }
    int rc = st_csv_close(o, d, fp, "velocity_histogram.csv");

    /* smooth fitted curve */
    enum { NC = 300 };
    double cx[NC], cy[NC], cl[NC];
    for (int i = 0; i < NC; i++) {
        cx[i] = xc[0] + (xc[bins - 1] - xc[0]) * i / (NC - 1.0);
        cy[i] = dl_normal_pdf(cx[i], v->s.mean, v->s.sd);
        cl[i] = log(cy[i]);
    }
    char title[160], lab[160];
    snprintf(title, sizeof title, "Velocity distribution, gamma/gamma_F = %.3f (%zu starts, T = %g T_F)",
             r->gamma_ratio, r->n_starts, r->T_max);
    snprintf(lab, sizeof lab, "normal fit: mean %.3f, sd %.3f cm/s", v->s.mean, v->s.sd);
    plot pl;
    plot_init(&pl, title, "v (cm/s)", "probability density (s/cm)");
    dl_err err;
    plot_series sb = {.style = PLOT_BARS, .label = "simulation (30 Hz samples)", .x = xc,
                      .y = dens, .n = bins, .bar_width = w, .rgb = {0.45, 0.62, 0.85}};
    plot_series sf = {.style = PLOT_LINE, .label = lab, .x = cx, .y = cy, .n = NC,
                      .rgb = {0.8, 0.1, 0.1}, .width = 2.5};
    if (!rc && (plot_add(&pl, &sb, &err) || plot_add(&pl, &sf, &err)))
        rc = 1;
    if (!rc)
        rc = st_figure(o, d, &pl, "fig_velocity_histogram");
    plot_free(&pl);

    snprintf(title, sizeof title, "Log density of velocities, gamma/gamma_F = %.3f", r->gamma_ratio);
    plot_init(&pl, title, "v (cm/s)", "ln(probability density / (s/cm))");
    plot_series sp = {.style = PLOT_POINTS, .label = "simulation", .x = xc, .y = ld, .n = bins,
                      .rgb = {0.0, 0.3, 0.65}};
    plot_series sl = {.style = PLOT_LINE, .label = "normal fit (parabola)", .x = cx, .y = cl,
                      .n = NC, .rgb = {0.8, 0.1, 0.1}};
    /* y limits from the data: the parabola falls without bound */
    double ymin = INFINITY, ymax = -INFINITY;
    for (size_t i = 0; i < bins; i++)
        if (isfinite(ld[i])) {
            ymin = fmin(ymin, ld[i]);
            ymax = fmax(ymax, ld[i]);
        }
    if (isfinite(ymin)) {
        pl.fixed_y = 1;
        pl.ymin = ymin - 0.5;
        pl.ymax = ymax + 0.5;
    }
    if (!rc && (plot_add(&pl, &sp, &err) || plot_add(&pl, &sl, &err)))
        rc = 1;
    if (!rc)
        rc = st_figure(o, d, &pl, "fig_log_density");
    plot_free(&pl);
    free(xc);
    gsl_histogram_free(h);
    return rc;
}

/* ---- diffusion ----------------------------------------------------------- */

int st_diffusion_stats(const st_opts *o, const dl_ens_result *r, st_diff *out)
{
    dl_err err;
    for (int c = 0; c < 2; c++) {
        out->D[c] = dl_diffusion_D(&r->diff, (dl_dconv)c, r->tail);
        if (dl_ens_boot_D(r, (dl_dconv)c, o->boot, o->level, o->seed + 2 + (unsigned long)c,
                          &out->ci[c], &err) != DL_OK) {
            cli_error(o->cmd, "gamma/gamma_F = %g: %s", r->gamma_ratio, err.msg);
            return 1;
        }
    }
    return 0;
}

static const char *conv_name(int c) { return c == DL_DCONV_PAPER ? "paper" : "code"; }

int st_write_diffusion(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                       const st_diff *df)
{
    const dl_diffusion *dd = &r->diff;
    size_t K = dd->K;
    FILE *fp = st_csv_open(o, d, "diffusion.csv", "diffusivity d(T)", p, r->n_starts, r->T_max);
    if (!fp)
        return 1;
    fprintf(fp, "# d(T) = (T_F/lambda_F^2) sigma^2(T)/(2T); paper: ensemble variance (N - 1) of "
                "x(T) - x0; code: mean square over N of x(last impact <= T) - x0\n"
                "# D = mean of d over the last %zu sample times: paper %.8g, code %.8g "
                "lambda_F^2/T_F; shown: %s\n",
            r->tail, df->D[0], df->D[1], conv_name(o->conv));
    fprintf(fp, "T_TF,t_s,d_paper_lambda2_per_TF,d_paper_se_lambda2_per_TF,d_code_lambda2_per_TF,"
                "msd_paper_lambda2\n");
    double *x = malloc(4 * K * sizeof *x), *y = x + K, *lo = x + 2 * K, *hi = x + 3 * K;
    if (!x) {
        fclose(fp);
        return 1;
    }
    for (size_t k = 0; k < K; k++) {
        double dp = dl_diffusion_d(dd, DL_DCONV_PAPER, k), se = dl_diffusion_d_se(dd, k);
        double dc = dl_diffusion_d(dd, DL_DCONV_CODE, k);
        fprintf(fp, "%.6f,%.6f,%.8g,%.8g,%.8g,%.8g\n", dd->T[k], dl_T_to_s(p, dd->T[k]), dp, se,
                dc, 2.0 * dd->T[k] * dp);
        x[k] = dd->T[k];
        y[k] = o->conv == DL_DCONV_PAPER ? dp : dc;
        lo[k] = y[k] - se;
        hi[k] = y[k] + se;
    }
    int rc = st_csv_close(o, d, fp, "diffusion.csv");
    char title[160], lab[160], blab[160];
    snprintf(title, sizeof title, "Diffusivity, gamma/gamma_F = %.3f (%zu starts, %s convention)",
             r->gamma_ratio, r->n_starts, conv_name(o->conv));
    snprintf(lab, sizeof lab, "D = %.4f [%.4f, %.4f] (last %zu T)", df->D[o->conv],
             df->ci[o->conv].lo, df->ci[o->conv].hi, r->tail);
    snprintf(blab, sizeof blab, "one-sigma band");
    plot pl;
    plot_init(&pl, title, "T (Faraday periods T_F)", "d(T) (lambda_F^2 / T_F)");
    double Dv = df->D[o->conv];
    plot_series sb = {.style = PLOT_BAND, .label = blab, .x = x, .y = lo, .y2 = hi, .n = K,
                      .rgb = {0.45, 0.62, 0.85}, .alpha = 0.4};
    plot_series sl = {.style = PLOT_LINE, .label = "d(T)", .x = x, .y = y, .n = K,
                      .rgb = {0.0, 0.3, 0.65}};
    plot_series sD = {.style = PLOT_HLINE, .label = lab, .x = &Dv, .y = &Dv, .n = 1,
                      .rgb = {0.8, 0.1, 0.1}};
    dl_err err;
    pl.fixed_y = 1;
    pl.ymin = 0.0;
    pl.ymax = 0.0;
    for (size_t k = K / 10; k < K; k++)
        pl.ymax = fmax(pl.ymax, hi[k]);
    pl.ymax = pl.ymax > 0.0 ? 1.3 * pl.ymax : 1.0;
    if (!rc && (plot_add(&pl, &sb, &err) || plot_add(&pl, &sl, &err) || plot_add(&pl, &sD, &err)))
        rc = 1;
    if (!rc)
        rc = st_figure(o, d, &pl, "fig_diffusion");
    plot_free(&pl);
    free(x);
    return rc;
}

int st_write_dispersion(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r)
{
    if (!r->paths)
        return 0;
    size_t K = r->diff.K, N = r->n_starts;
    FILE *fp = st_csv_open(o, d, "dispersion.csv", "displacements of every start", p, r->n_starts,
                        r->T_max);
    if (!fp)
        return 1;
    fprintf(fp, "start,x0_lambda,T_TF,t_s,dx_lambda,dx_mm\n");
    for (size_t i = 0; i < N; i++)
        for (size_t k = 0; k < K; k++)
            fprintf(fp, "%zu,%.6f,%.6f,%.6f,%.8f,%.6f\n", i, r->x0[i], r->diff.T[k],
                    dl_T_to_s(p, r->diff.T[k]), r->paths[i * K + k],
                    dl_x_to_mm(p, r->paths[i * K + k]));
    int rc = st_csv_close(o, d, fp, "dispersion.csv");
    double *t = malloc((K + 1) * 3 * sizeof *t), *env = t + K + 1, *nenv = t + 2 * (K + 1);
    double *ys = malloc(N * (K + 1) * sizeof *ys);
    plot pl;
    char title[160];
    snprintf(title, sizeof title, "Dispersion of %zu trajectories, gamma/gamma_F = %.3f", N,
             r->gamma_ratio);
    plot_init(&pl, title, "t (s)", "x(t) - x0 (mm)");
    dl_err err;
    if (!t || !ys)
        rc = 1;
    double D = dl_diffusion_D(&r->diff, DL_DCONV_PAPER, r->tail);
    for (size_t k = 0; !rc && k <= K; k++) {
        double T = k ? r->diff.T[k - 1] : 0.0;
        t[k] = dl_T_to_s(p, T);
        env[k] = dl_x_to_mm(p, 2.0 * sqrt(2.0 * D * T));
        nenv[k] = -env[k];
    }
    for (size_t i = 0; !rc && i < N; i++) {
        ys[i * (K + 1)] = 0.0;
        for (size_t k = 0; k < K; k++)
            ys[i * (K + 1) + k + 1] = dl_x_to_mm(p, r->paths[i * K + k]);
        plot_series s = {.style = PLOT_LINE, .x = t, .y = ys + i * (K + 1), .n = K + 1,
                         .rgb = {0.1, 0.3, 0.6}, .alpha = 0.25, .width = 0.8};
        if (i == 0)
            s.label = "one line per start";
        if (plot_add(&pl, &s, &err))
            rc = 1;
    }
    plot_series e1 = {.style = PLOT_DASHED, .label = "+-2 sqrt(2 D t)", .x = t, .y = env,
                      .n = K + 1, .rgb = {0.8, 0.1, 0.1}, .width = 2.5};
    plot_series e2 = e1;
    e2.label = NULL;
    e2.y = nenv;
    pl.legend = 2;
    if (!rc && (plot_add(&pl, &e1, &err) || plot_add(&pl, &e2, &err)))
        rc = 1;
    if (!rc)
        rc = st_figure(o, d, &pl, "fig_dispersion");
    plot_free(&pl);
    free(t);
    free(ys);
    return rc;
}

int st_write_sweep(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                   const st_diff *df, size_t n, const st_diff *dfc)
{
    FILE *fp = st_csv_open(o, d, "sweep.csv", "D against forcing", p, r[0].n_starts, r[0].T_max);
    if (!fp)
        return 1;
    fprintf(fp, "# D = mean of d(T) over the last %zu sample times; intervals: percentile "
                "bootstrap over starts at level %g\n",
            r[0].tail, o->level);
    if (dfc)
        fprintf(fp, "# D_converged: the same starts with the converged model (certified solver, "
                    "the dt -> 0 limit of paper mode), paper convention\n");
    fprintf(fp, "gamma_ratio,sqrt_gamma_ratio_minus_1,D_paper_lambda2_per_TF,D_paper_lo_lambda2_per_TF,"
                "D_paper_hi_lambda2_per_TF,D_code_lambda2_per_TF,D_code_lo_lambda2_per_TF,"
                "D_code_hi_lambda2_per_TF,D_paper_mm2_per_s%s\n",
            dfc ? ",D_converged_lambda2_per_TF,D_converged_lo_lambda2_per_TF,"
                  "D_converged_hi_lambda2_per_TF"
                : "");
    double *x = malloc(7 * n * sizeof *x), *y = x + n, *lo = x + 2 * n, *hi = x + 3 * n;
    double *yc = x + 4 * n, *loc = x + 5 * n, *hic = x + 6 * n;
    if (!x) {
        fclose(fp);
        return 1;
    }
    for (size_t i = 0; i < n; i++) {
        x[i] = sqrt(fmax(r[i].gamma_ratio - 1.0, 0.0));
        y[i] = df[i].D[o->conv];
        lo[i] = df[i].ci[o->conv].lo;
        hi[i] = df[i].ci[o->conv].hi;
        fprintf(fp, "%.6f,%.6f,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g", r[i].gamma_ratio, x[i],
                df[i].D[0], df[i].ci[0].lo, df[i].ci[0].hi, df[i].D[1], df[i].ci[1].lo,
                df[i].ci[1].hi, dl_D_to_mm2_s(p, df[i].D[0]));
        if (dfc) {
            yc[i] = dfc[i].D[o->conv];
            loc[i] = dfc[i].ci[o->conv].lo;
            hic[i] = dfc[i].ci[o->conv].hi;
            fprintf(fp, ",%.8g,%.8g,%.8g", dfc[i].D[0], dfc[i].ci[0].lo, dfc[i].ci[0].hi);
        }
        fputc('\n', fp);
    }
    int rc = st_csv_close(o, d, fp, "sweep.csv");
    char title[160], blab[64];
    snprintf(title, sizeof title, "Diffusion coefficient against forcing (%zu starts, T = %g T_F, %s)",
             r[0].n_starts, r[0].T_max, conv_name(o->conv));
    snprintf(blab, sizeof blab, "%.0f%% bootstrap interval", 100.0 * o->level);
    plot pl;
    plot_init(&pl, title, "sqrt(gamma/gamma_F - 1)", "D (lambda_F^2 / T_F)");
    pl.legend = 2;
    plot_series sb = {.style = PLOT_BAND, .label = blab, .x = x, .y = lo, .y2 = hi, .n = n,
                      .rgb = {0.45, 0.62, 0.85}, .alpha = 0.4};
    plot_series sl = {.style = PLOT_LINE, .x = x, .y = y, .n = n, .rgb = {0.0, 0.3, 0.65},
                      .width = 1.2};
    char plab[80];
    snprintf(plab, sizeof plab, "D, paper mode (dt = %g%s)", p->dt_TF,
             dl_dt_as_published(p->dt_TF) ? ", as published" : "");
    plot_series sp = {.style = PLOT_POINTS,
                      .label = dfc ? plab : "D",
                      .x = x, .y = y, .n = n, .rgb = {0.0, 0.3, 0.65}};
    plot_series cb = {.style = PLOT_BAND, .x = x, .y = loc, .y2 = hic, .n = n,
                      .rgb = {0.95, 0.6, 0.4}, .alpha = 0.35};
    plot_series cl = {.style = PLOT_LINE, .x = x, .y = yc, .n = n, .rgb = {0.8, 0.3, 0.1},
                      .width = 1.2};
    plot_series cp = {.style = PLOT_POINTS, .label = "D, converged (dt -> 0)", .x = x, .y = yc,
                      .n = n, .rgb = {0.8, 0.3, 0.1}};
    dl_err err;
    if (!rc && (plot_add(&pl, &sb, &err) || plot_add(&pl, &sl, &err) || plot_add(&pl, &sp, &err)))
        rc = 1;
    if (!rc && dfc &&
        (plot_add(&pl, &cb, &err) || plot_add(&pl, &cl, &err) || plot_add(&pl, &cp, &err)))
        rc = 1;
    if (!rc)
        rc = st_figure(o, d, &pl, "fig_D_vs_forcing");
    plot_free(&pl);
    free(x);
    return rc;
}

int st_write_regimes(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                     size_t n)
{
    FILE *fp = st_csv_open(o, d, "regimes.csv", "residence times near the lambda/2 sites", p,
                         r[0].n_starts, r[0].T_max);
    if (!fp)
        return 1;
    dl_regime_rule rule;
    dl_regime_rule_default(&rule);
    rule.tau_c = o->tau_c;
    fprintf(fp, "# a stay lasts while the droplet is within %g lambda_F of its site (sites at "
                "multiples of lambda_F/2); trapped: the longest stay >= %g of the run; otherwise "
                "transient confinement if the time-weighted stay sum(t^2)/sum(t) > %g T_F, "
                "else erratic\n",
            r[0].res ? r[0].res[0].radius : 0.5, rule.trapped_fraction, rule.tau_c);
    fprintf(fp, "gamma_ratio,start,x0_lambda,stays,mean_stay_TF,weighted_stay_TF,longest_stay_TF,"
                "regime\n");
    for (size_t g = 0; g < n; g++)
        for (size_t i = 0; i < r[g].n_starts; i++) {
            const dl_residence *s = &r[g].res[i];
            double stays = (double)s->episodes + 1.0;
            fprintf(fp, "%.6f,%zu,%.6f,%.0f,%.6f,%.6f,%.6f,%s\n", r[g].gamma_ratio, i, r[g].x0[i],
                    stays, s->sum_t / stays, dl_residence_weighted(s), s->max_t,
                    dl_regime_name(dl_regime_classify(s, r[g].T_max, &rule)));
        }
    return st_csv_close(o, d, fp, "regimes.csv");
}

int st_write_residence(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                       size_t n)
{
    FILE *fp = st_csv_open(o, d, "residence_times.csv", "distribution of the stays near a site", p,
                        r[0].n_starts, r[0].T_max);
    if (!fp)
        return 1;
    fprintf(fp, "# stays of every start pooled; two bins per octave; the last stay of each start "
                "is censored at T_max (counted with its length so far)\n");
    fprintf(fp, "gamma_ratio,stay_lo_TF,stay_hi_TF,count,density_per_TF\n");
    enum { B = DL_RES_BINS };
    double *lx = malloc(n * B * 2 * sizeof *lx), *ly = lx ? lx + n * B : NULL;
    int rc = lx ? 0 : 1;
    for (size_t g = 0; !rc && g < n; g++) {
        double c[B] = {0}, total = 0.0;
        for (size_t i = 0; i < r[g].n_starts; i++)
            for (int b = 0; b < B; b++)
                c[b] += (double)r[g].res[i].hist[b];
        for (int b = 0; b < B; b++)
            total += c[b];
        for (int b = 0; b < B; b++) {
            double a = dl_residence_bin_lo(b), e = dl_residence_bin_lo(b + 1);
            double dens = total > 0.0 ? c[b] / (total * (e - a)) : 0.0;
            fprintf(fp, "%.6f,%.6g,%.6g,%.0f,%.8g\n", r[g].gamma_ratio, a, e, c[b], dens);
            lx[g * B + (size_t)b] = log10(sqrt(a * e));
            ly[g * B + (size_t)b] = c[b] > 0.0 ? log10(dens) : nan("");
        }
    }
    rc = rc || st_csv_close(o, d, fp, "residence_times.csv");
    plot pl;
    char title[160], labs[6][64];
    snprintf(title, sizeof title, "Stays near a site (%zu starts, T = %g T_F)", r[0].n_starts,
             r[0].T_max);
    plot_init(&pl, title, "log10(stay / T_F)", "log10(probability density / (1/T_F))");
    dl_err err;
    for (size_t g = 0; !rc && g < n && g < 6; g++) {
        snprintf(labs[g], sizeof labs[g], "gamma/gamma_F = %.3f", r[g].gamma_ratio);
        plot_series sl = {.style = PLOT_LINE, .label = labs[g], .x = lx + g * B, .y = ly + g * B,
                          .n = B, .width = 1.8};
        plot_series sp = {.style = PLOT_POINTS, .x = lx + g * B, .y = ly + g * B, .n = B,
                          .width = 3.0};
        memcpy(sl.rgb, plot_colours[g % 6], sizeof sl.rgb);
        memcpy(sp.rgb, plot_colours[g % 6], sizeof sp.rgb);
        if (plot_add(&pl, &sl, &err) || plot_add(&pl, &sp, &err))
            rc = 1;
    }
    if (!rc)
        rc = st_figure(o, d, &pl, "fig_residence_times");
    plot_free(&pl);
    free(lx);
    return rc;
}

/* ---- trajectories -------------------------------------------------------- */

typedef struct traj_buf {
    double *t, *x;
    size_t n, cap;
    const dl_params *p;
} traj_buf;

static void traj_sample(void *user, long k, dl_time T, double x)
{
    (void)k;
    traj_buf *b = user;
    if (b->n < b->cap) {
        b->t[b->n] = dl_T_to_s(b->p, dl_time_to_double(T));
        b->x[b->n] = dl_x_to_mm(b->p, x);
        b->n++;
    }
}

int st_write_trajectories(const st_opts *o, outdir *d, const dl_params *p0, const double *gammas,
                          size_t n, double x0, double T_max)
{
    const double dT = 0.25; /* T_F: resolves the flights' scale in x(t) */
    size_t cap = (size_t)(T_max / dT) + 2;
    traj_buf *b = calloc(n, sizeof *b);
    int rc = b ? 0 : 1;
    for (size_t g = 0; !rc && g < n; g++) {
        dl_params p = *p0;
        p.gamma_ratio = gammas[g];
        dl_model m;
        dl_err err;
        const dl_solver *solver = dl_solver_find(o->solver);
        b[g].t = malloc(cap * sizeof(double));
        b[g].x = malloc(cap * sizeof(double));
        b[g].cap = cap;
        b[g].p = p0;
        if (!b[g].t || !b[g].x || dl_model_init(&m, &p, &err) != DL_OK) {
            rc = 1;
            break;
        }
        dl_sim s;
        dl_sim_start(&s, &m, solver, x0, dl_time_make(0.0));
        dl_sampler smp;
        dl_sampler_init(&smp, dl_time_make(0.0), dT, &s.cur);
        dl_time T_end = dl_time_make(T_max);
        dl_event ev;
        while (dl_sim_next(&s, &ev, &err) == DL_OK || (rc = 1, 0)) {
            if (dl_time_cmp(ev.state.T, T_end) > 0)
                break;
            dl_sampler_event(&smp, &ev.state, traj_sample, &b[g]);
        }
        if (rc) {
            cli_error(o->cmd, "%s", err.msg);
            break;
        }
        dl_sampler_advance(&smp, T_end, 1, traj_sample, &b[g]);
    }
    FILE *fp = rc ? NULL : st_csv_open(o, d, "trajectories.csv", "x(t) of one start", p0, 1, T_max);
    if (fp) {
        fprintf(fp, "# x0 = %g lambda_F, positions every %g T_F\n", x0, dT);
        fprintf(fp, "gamma_ratio,t_s,x_mm\n");
        for (size_t g = 0; g < n; g++)
            for (size_t k = 0; k < b[g].n; k++)
                fprintf(fp, "%.6f,%.6f,%.6f\n", gammas[g], b[g].t[k], b[g].x[k]);
        rc = st_csv_close(o, d, fp, "trajectories.csv");
    } else {
        rc = 1;
    }
    /* one figure per gamma: the regimes move on very different scales */
    for (size_t g = 0; !rc && g < n; g++) {
        plot pl;
        char title[160], lab[96], stem[64];
        snprintf(title, sizeof title, "Trajectory at gamma/gamma_F = %.3f from x0 = %g lambda_F", gammas[g], x0);
        snprintf(lab, sizeof lab, "x(t), sampled every %g T_F", dT);
        snprintf(stem, sizeof stem, "fig_trajectory_g%04.0f", 1000.0 * gammas[g]);
        plot_init(&pl, title, "t (s)", "x (mm)");
        pl.legend = 2;
        dl_err err;
        plot_series s = {.style = PLOT_LINE, .label = lab, .x = b[g].t, .y = b[g].x, .n = b[g].n,
                         .width = 1.6};
        memcpy(s.rgb, plot_colours[g % 6], sizeof s.rgb);
        if (plot_add(&pl, &s, &err))
            rc = 1;
        if (!rc)
            rc = st_figure(o, d, &pl, stem);
        plot_free(&pl);
    }
    for (size_t g = 0; b && g < n; g++) {
        free(b[g].t);
        free(b[g].x);
    }
    free(b);
    return rc;
}

/* ---- JSON ---------------------------------------------------------------- */

/* The command's one JSON object, through the library's writer (dl_json). */
static dl_json jw;

void json_begin_file(FILE *fp) { dl_json_begin(&jw, fp); }
void json_begin(void) { json_begin_file(stdout); }
void json_num(const char *key, double v) { dl_json_num(&jw, key, v); }
void json_int(const char *key, long v) { dl_json_int(&jw, key, v); }
void json_str(const char *key, const char *v) { dl_json_str(&jw, key, v); }
void json_array_begin(const char *key) { dl_json_array_begin(&jw, key); }
void json_array_end(void) { dl_json_array_end(&jw); }
void json_object_begin(void) { dl_json_object_begin(&jw, NULL); }
void json_object_end(void) { dl_json_object_end(&jw); }
void json_end(void) { dl_json_end(&jw); }

void st_print_velocity(const dl_ens_result *r, const st_velocity *v, double level)
{
    printf("velocity at gamma/gamma_F = %.4f: %ld samples at 30 Hz from %zu starts (%ld exact zeros "
           "dropped)\n"
           "  mean      %8.4f cm/s   [%.4f, %.4f] (%.0f%% bootstrap over starts)\n"
           "  spread    %8.4f cm/s   [%.4f, %.4f]\n"
           "  skewness  %8.4f        excess kurtosis %.4f\n"
           "  normality Jarque-Bera %.3g, p = %.3g (%s)\n",
           r->gamma_ratio, v->s.n, r->n_starts, r->vel_zeros, v->s.mean, v->mean_ci.lo,
           v->mean_ci.hi, 100.0 * level, v->s.sd, v->sd_ci.lo, v->sd_ci.hi, v->s.skewness,
           v->s.kurtosis, v->s.jb, v->s.jb_p,
           v->s.jb_p < 0.01 ? "departs from a normal distribution"
                            : "consistent with a normal distribution");
}

void st_print_dt_note(const st_opts *o, const dl_params *p)
{
    if (o->shadowing && strcmp(o->shadowing, "paper") != 0)
        printf("  (shadowing = %s with the %s solver: a variant of the paper's physics)\n",
               o->shadowing, o->solver);
    else if (o->solver && strcmp(o->solver, "paper") == 0)
        printf("  (paper mode, dt = %g T_F: these statistics depend on dt; the converged model "
               "is --solver certified, and droplab converge measures the difference)\n",
               p->dt_TF);
    else
        printf("  (the %s solver on the paper's shadowing: the converged model, dt -> 0)\n",
               o->solver);
}

void st_json_numerics(const st_opts *o, const dl_params *p)
{
    const int paper = o->solver && strcmp(o->solver, "paper") == 0;
    const int variant = o->shadowing && strcmp(o->shadowing, "paper") != 0;
    json_str("numerics", variant ? "a variant of the paper's shadowing"
                         : paper ? "paper mode: fixed steps dt, the statistics depend on dt"
                                 : "converged model (the dt -> 0 limit of paper mode)");
    if (paper)
        json_num("dt_TF", p->dt_TF);
}

void st_print_diffusion(const st_opts *o, const dl_params *p, const dl_ens_result *r,
                        const st_diff *df)
{
    printf("diffusion at gamma/gamma_F = %.4f: %zu starts, d(T) every %g T_F to T = %g\n"
           "  D (paper: ensemble variance, N - 1)        %.5f lambda_F^2/T_F [%.5f, %.5f] = %.4f mm^2/s\n"
           "  D (code: mean square over N, last impact)  %.5f lambda_F^2/T_F [%.5f, %.5f]\n"
           "  (mean of d over the last %zu sample times; shown in figures: %s)\n",
           r->gamma_ratio, r->n_starts, o->disp_dT, r->T_max, df->D[0], df->ci[0].lo,
           df->ci[0].hi, dl_D_to_mm2_s(p, df->D[0]), df->D[1], df->ci[1].lo, df->ci[1].hi, r->tail,
           conv_name(o->conv));
}

int st_setup(const st_setup_spec *spec, int argc, char **argv, st_job *j)
{
    memset(j, 0, sizeof *j);
    st_opts *o = &j->o;
    int rc = st_parse(o, spec->cmd, spec->usage, argc, argv);
    if (rc)
        return rc == 1 ? 0 : 2;
    if (o->sweep || o->sweep_starts) {
        cli_error(spec->cmd, "--sweep and --sweep-starts belong to droplab figures%s",
                  spec->single_gamma ? "" : " (use --gamma)");
        return 2;
    }
    if (!o->starts)
        o->starts = spec->starts;
    if (!o->T_max)
        o->T_max = spec->T_max;
    if (spec->check_dT && o->disp_dT > o->T_max) {
        cli_error(o->cmd, "--dT %g: allowed up to --T-max %g", o->disp_dT, o->T_max);
        return 2;
    }
    if (spec->single_gamma && o->gamma && strchr(o->gamma, ':')) {
        cli_error(o->cmd, "--gamma: one value expected (droplab sweep takes ranges)");
        return 2;
    }
    /* the command's scene: its models, gammas and starts (histogram,
     * diffusion, sweep: the built-in scenes of the same names; the others
     * by the spec's rule) */
    dl_scene sc;
    if ((rc = st_scene(o, &sc)))
        return rc;
    j->ng = dl_scene_gammas(&sc, &j->g);
    if (!j->ng) {
        cli_error(o->cmd, "out of memory");
        return 1;
    }
    if ((rc = st_scene_models(o, &sc, j->g, j->ng, &j->m))) {
        st_job_free(j);
        return rc;
    }
    j->p = j->m[0].params;
    j->x0 = malloc((size_t)o->starts * sizeof *j->x0);
    if (!j->x0 || (o->out && outdir_open(&j->d, o->cmd, o->out))) {
        if (!j->x0)
            cli_error(o->cmd, "out of memory for %ld starts", o->starts);
        st_job_free(j);
        return 1;
    }
    if (!dl_scene_builtin(o->cmd))
        sc.starts_rule = spec->histogram_starts ? DL_STARTS_HISTOGRAM : DL_STARTS_DIFFUSION;
    dl_scene_starts(&sc, j->x0);
    dl_ens_config_default(&j->c, &j->p);
    j->c.solver = dl_solver_find(o->solver);
    j->c.T_max = o->T_max;
    return -1;
}

void st_job_free(st_job *j)
{
    free(j->x0);
    free(j->m);
    free(j->g);
    j->x0 = NULL;
    j->m = NULL;
    j->g = NULL;
}

void st_json_velocity(const st_velocity *v)
{
    json_num("velocity_mean_cm_s", v->s.mean);
    json_num("velocity_mean_lo_cm_s", v->mean_ci.lo);
    json_num("velocity_mean_hi_cm_s", v->mean_ci.hi);
    json_num("velocity_std_cm_s", v->s.sd);
    json_num("velocity_std_lo_cm_s", v->sd_ci.lo);
    json_num("velocity_std_hi_cm_s", v->sd_ci.hi);
    json_num("velocity_skewness", v->s.skewness);
    json_num("velocity_excess_kurtosis", v->s.kurtosis);
    json_num("jarque_bera", v->s.jb);
    json_num("jarque_bera_p", v->s.jb_p);
}

void st_json_diffusion(const st_diff *df, int conv)
{
    json_num("D_lambda2_per_TF", df->D[conv]);
    json_num("D_lo_lambda2_per_TF", df->ci[conv].lo);
    json_num("D_hi_lambda2_per_TF", df->ci[conv].hi);
}
