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
    "  --bootstrap B    bootstrap resamples of the starts for the intervals (default "
        DL_STR(DL_DEFAULT_BOOTSTRAP) ")\n"
    "  --seed S         bootstrap seed (default 1)\n"
    "  --level P        confidence level of the intervals (default " DL_STR(DL_DEFAULT_LEVEL) ")\n"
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
    o->boot = DL_DEFAULT_BOOTSTRAP;
    o->seed = 1;
    o->level = DL_DEFAULT_LEVEL;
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
                                         : dl_shadow_name((dl_shadow_kind)sc->shadowing);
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
        sc->starts = DL_PAPER_STARTS;           /* the paper's ensemble (--starts) */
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
    dl_status st = dl_ens_run(c, models, n_models, x0, n_starts, res, &err);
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

const char *st_conv_name(int conv) { return conv == DL_DCONV_PAPER ? "paper" : "code"; }

/* ---- statistics ---------------------------------------------------------- */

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

/* ---- JSON ---------------------------------------------------------------- */

/* The command's one JSON object, through the library's writer (dl_json). */
static dl_json jw;

void st_json_begin_file(FILE *fp) { dl_json_begin(&jw, fp); }
void st_json_begin(void) { st_json_begin_file(stdout); }
void st_json_num(const char *key, double v) { dl_json_num(&jw, key, v); }
void st_json_int(const char *key, long v) { dl_json_int(&jw, key, v); }
void st_json_str(const char *key, const char *v) { dl_json_str(&jw, key, v); }
void st_json_array_begin(const char *key) { dl_json_array_begin(&jw, key); }
void st_json_array_end(void) { dl_json_array_end(&jw); }
void st_json_object_begin(void) { dl_json_object_begin(&jw, NULL); }
void st_json_object_end(void) { dl_json_object_end(&jw); }
void st_json_end(void) { dl_json_end(&jw); }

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
    st_json_str("numerics", variant ? "a variant of the paper's shadowing"
                         : paper ? "paper mode: fixed steps dt, the statistics depend on dt"
                                 : "converged model (the dt -> 0 limit of paper mode)");
    if (paper)
        st_json_num("dt_TF", p->dt_TF);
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
           st_conv_name(o->conv));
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
    st_json_num("velocity_mean_cm_s", v->s.mean);
    st_json_num("velocity_mean_lo_cm_s", v->mean_ci.lo);
    st_json_num("velocity_mean_hi_cm_s", v->mean_ci.hi);
    st_json_num("velocity_std_cm_s", v->s.sd);
    st_json_num("velocity_std_lo_cm_s", v->sd_ci.lo);
    st_json_num("velocity_std_hi_cm_s", v->sd_ci.hi);
    st_json_num("velocity_skewness", v->s.skewness);
    st_json_num("velocity_excess_kurtosis", v->s.kurtosis);
    st_json_num("jarque_bera", v->s.jb);
    st_json_num("jarque_bera_p", v->s.jb_p);
}

void st_json_diffusion(const st_diff *df, int conv)
{
    st_json_num("D_lambda2_per_TF", df->D[conv]);
    st_json_num("D_lo_lambda2_per_TF", df->ci[conv].lo);
    st_json_num("D_hi_lambda2_per_TF", df->ci[conv].hi);
}
