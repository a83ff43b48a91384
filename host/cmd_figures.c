/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "dl_params.h"
#include "stats_cli.h"

/* What a figures run computed, for its summary. */
typedef struct fig_summary {
    const st_opts *o;
    const dl_params *p;
    const dl_model *m0;
    const dl_ens_result *rh, *rd;
    const st_velocity *v, *cv; /* paper mode, the converged model (when side) */
    const st_diff *df, *cdf;
    int side;                  /* the converged model ran beside paper mode */
    size_t nh, nd, ns, nsw;    /* starts: histogram, diffusion; sweep values, starts */
    dl_regime reg;
    double tw;                 /* time-weighted stay, T_F */
} fig_summary;

static void print_json(const fig_summary *f)
{
    st_json_begin();
    st_json_num("gamma_ratio", f->p->gamma_ratio);
    st_json_num("T_max_TF", f->o->T_max);
    st_json_str("solver", f->o->solver);
    st_json_int("velocity_starts", (long)f->nh);
    st_json_velocity(f->v);
    st_json_int("diffusion_starts", (long)f->nd);
    st_json_str("convention", f->o->conv == DL_DCONV_PAPER ? "paper" : "code");
    st_json_diffusion(f->df, f->o->conv);
    st_json_num("D_mm2_per_s", dl_D_to_mm2_s(f->p, f->df->D[f->o->conv]));
    st_json_str("regime", dl_regime_name(f->reg));
    st_json_num("weighted_stay_TF", f->tw);
    st_json_numerics(f->o, f->p);
    if (f->side) {
        st_json_num("converged_velocity_sd_cm_per_s", f->cv->s.sd);
        st_json_num("converged_velocity_sd_lo_cm_per_s", f->cv->sd_ci.lo);
        st_json_num("converged_velocity_sd_hi_cm_per_s", f->cv->sd_ci.hi);
        st_json_num("converged_velocity_excess_kurtosis", f->cv->s.kurtosis);
        st_json_num("converged_D_lambda2_per_TF", f->cdf->D[f->o->conv]);
        st_json_num("converged_D_lo_lambda2_per_TF", f->cdf->ci[f->o->conv].lo);
        st_json_num("converged_D_hi_lambda2_per_TF", f->cdf->ci[f->o->conv].hi);
    }
    st_json_int("sweep_points", (long)f->ns);
    st_json_int("sweep_starts", (long)f->nsw);
    st_json_str("out", f->o->out);
    st_json_end();
}

static void print_text(const fig_summary *f, int demo)
{
    if (demo)
        printf("droplab demo: the erratic regime of Rahman, PRE 108, 035103 (2023), paper mode\n"
               "  bath f = %g Hz, gamma/gamma_F = %.3f, wave amplitude A = %.3f mm, "
               "lambda_F = %g mm\n",
               f->p->frequency_hz, f->p->gamma_ratio, f->m0->derived.A_mm, f->p->wavelength_mm);
    st_print_velocity(f->rh, f->v, f->o->level);
    st_print_diffusion(f->o, f->p, f->rd, f->df);
    if (f->side) {
        const int k = f->o->conv;
        char head[64];
        snprintf(head, sizeof head, "%s (dt = %g)",
                 dl_dt_as_published(f->p->dt_TF) ? "as published" : "paper mode", f->p->dt_TF);
        printf("\nboth answers of the model (the paper's statistics are numerics: they "
               "move with the search step dt):\n"
               "  %-18s %-34s %s\n"
               "  %-18s %6.3f cm/s [%.3f, %.3f]%8s %6.3f cm/s [%.3f, %.3f]\n"
               "  %-18s %6.2f %27s %6.2f\n"
               "  %-18s %7.4f [%.4f, %.4f] %9s %7.4f [%.4f, %.4f] lambda_F^2/T_F\n"
               "  (droplab converge shows every dt between; the experiment's spread: "
               "4.23 cm/s)\n\n",
               "", head, "converged (dt -> 0)", "velocity spread",
               f->v->s.sd, f->v->sd_ci.lo, f->v->sd_ci.hi, "", f->cv->s.sd, f->cv->sd_ci.lo,
               f->cv->sd_ci.hi, "excess kurtosis", f->v->s.kurtosis, "", f->cv->s.kurtosis, "D",
               f->df->D[k], f->df->ci[k].lo, f->df->ci[k].hi, "", f->cdf->D[k], f->cdf->ci[k].lo,
               f->cdf->ci[k].hi);
    }
    printf("regime: %s (time-weighted stay near a site %.1f T_F; tau_c = %g T_F)\n",
           dl_regime_name(f->reg), f->tw, f->o->tau_c);
    printf("figures in %s/: fig_trajectory_g1047, fig_trajectory_g1005,\n"
           "  fig_velocity_histogram, fig_log_density, fig_dispersion, fig_diffusion,\n"
           "  fig_D_vs_forcing (%zu values x %zu starts), as PNG and SVG with their CSV\n",
           f->o->out, f->ns, f->nsw);
}

/* The three ensembles' starts: histogram, diffusion, sweep. */
typedef struct fig_starts {
    const double *xh;
    size_t nh;
    const double *xd;
    size_t nd;
    const double *xs;
    size_t nsw;
} fig_starts;

/* The converged model (the certified solver on the same physics) on the
 * same starts as paper mode's three ensembles. */
static int run_converged(const st_opts *o, const dl_ens_config *c, const dl_model *m,
                         const dl_model *ms, size_t ns, const fig_starts *x, dl_ens_result *ch,
                         st_velocity *cv, dl_ens_result *cd, st_diff *cdf, dl_ens_result *cs,
                         st_diff *cdfs)
{
    /* the converged model at its own tolerance, as the README's table and
     * the converged scene (not the registry's default 1e-10) */
    dl_model mc = m[0], *msc = malloc((ns ? ns : 1) * sizeof *msc);
    if (!msc)
        return 1;
    mc.solver_tol = mc.params.solver_tolerance = DL_CONVERGED_TOL;
    for (size_t i = 0; i < ns; i++) {
        msc[i] = ms[i];
        msc[i].solver_tol = msc[i].params.solver_tolerance = DL_CONVERGED_TOL;
    }
    m = &mc;
    ms = msc;
    dl_ens_config cc = *c;
    cc.solver = &dl_solver_certified;
    dl_ens_config_sampling(&cc, cc.solver, &m[0]);
    cc.velocities = 1;
    cc.disp_dT = 0.0;
    int rc = st_run(o, "converged histogram", &cc, m, 1, x->xh, x->nh, ch) ||
             st_velocity_stats(o, ch, cv);
    cc.velocities = 0;
    cc.disp_dT = o->disp_dT;
    rc = rc || st_run(o, "converged diffusion", &cc, m, 1, x->xd, x->nd, cd) ||
         st_diffusion_stats(o, cd, cdf) ||
         st_run(o, "converged sweep", &cc, ms, ns, x->xs, x->nsw, cs);
    for (size_t i = 0; !rc && i < ns; i++)
        rc = st_diffusion_stats(o, &cs[i], &cdfs[i]);
    free(msc);
    return rc;
}

/* What the figures are drawn from: paper mode's three ensembles and, when
 * it ran beside them, the converged model's (ch and cdfs NULL otherwise). */
typedef struct fig_results {
    const dl_ens_result *rh;
    const st_velocity *v;
    const dl_ens_result *ch;
    const st_velocity *cv;
    const dl_ens_result *rd;
    const st_diff *df;
    const dl_ens_result *rs;
    const st_diff *dfs, *cdfs;
    size_t ns;
} fig_results;

/* Every CSV and figure into d, then the folder committed. */
static int write_all(const st_opts *o, outdir *d, const dl_params *p, const fig_results *f)
{
    const double regimes[2] = {DL_PAPER_GAMMA_RATIO, 1.005};
    dl_params pc = *p; /* the converged model's, for its CSV's header */
    pc.solver_tolerance = DL_CONVERGED_TOL;
    return st_write_velocity_pair(o, d, p, f->rh, f->v, &pc, f->ch, f->cv) ||
           st_write_diffusion(o, d, p, f->rd, f->df) || st_write_dispersion(o, d, p, f->rd) ||
           st_write_regimes(o, d, p, f->rd, 1) || st_write_residence(o, d, p, f->rd, 1) ||
           st_write_sweep(o, d, p, f->rs, f->dfs, f->ns, f->cdfs) ||
           st_write_trajectories(o, d, p, regimes, 2, 0.37, 8.0 * o->T_max) ||
           outdir_commit(d, o->cmd);
}

/* The paper's theoretical figures in one run; the demo is the same with a
 * coarser D(gamma) sweep so that it takes a few seconds: every 0.002 (the
 * peak at 1.016 and the dip at 1.019-1.024 are each 3-5 thousandths wide:
 * 0.009 stepped over both) with 100 starts (at 60 the intervals of the dip
 * and of the peak overlap in paper mode; docs/findings.md, section 10). */
int st_figures(st_opts *o, int demo)
{
    const char *cmd = o->cmd;
    if (!o->T_max)
        o->T_max = DL_PAPER_T_MAX;
    if (!o->out)
        o->out = demo ? "out/demo" : "out/figures";
    if (!o->sweep)
        o->sweep = demo ? "1.001:1.047:0.002" : DL_PAPER_SWEEP;
    if (!o->sweep_starts)
        o->sweep_starts = demo ? 100 : DL_PAPER_STARTS;
    if (o->disp_dT > o->T_max) {
        cli_error(cmd, "--dT %g: allowed up to --T-max %g", o->disp_dT, o->T_max);
        return 2;
    }
    double *gs = NULL;
    size_t ns = 0;
    int rc = 0;
    if (o->gamma && strchr(o->gamma, ':')) {
        cli_error(cmd, "--gamma: one value expected (the sweep's range is --sweep)");
        rc = 2;
    }
    /* one scene (--gamma, the lab file, the numerics); the sweep is the same
     * scene over --sweep's gammas */
    dl_scene sc, sw;
    if (!rc)
        rc = st_scene(o, &sc);
    sw = sc;
    if (!rc)
        rc = st_gamma_option(cmd, "--sweep", o->sweep, &sw);
    if (!rc && (ns = dl_scene_gammas(&sw, &gs)) == 0) {
        cli_error(cmd, "out of memory");
        rc = 1;
    }
    dl_params p;
    dl_model *m = NULL, *ms = NULL;
    if (!rc)
        rc = st_scene_models(o, &sc, &sc.params.gamma_ratio, 1, &m);
    if (!rc)
        rc = st_scene_models(o, &sc, gs, ns, &ms);
    if (!rc)
        p = m[0].params;
    size_t nh = o->starts ? (size_t)o->starts : DL_PAPER_VEL_STARTS,
           nd = o->starts ? (size_t)o->starts : DL_PAPER_STARTS;
    size_t nsw = (size_t)o->sweep_starts;
    double *xh = rc ? NULL : malloc(nh * sizeof *xh), *xd = rc ? NULL : malloc(nd * sizeof *xd);
    double *xs = rc ? NULL : malloc(nsw * sizeof *xs);
    dl_ens_result rh, rd, *rs = rc ? NULL : calloc(ns, sizeof *rs);
    st_diff *dfs = rc ? NULL : calloc(ns, sizeof *dfs);
    memset(&rh, 0, sizeof rh);
    memset(&rd, 0, sizeof rd);
    outdir d = {0};
    if (!rc && (!xh || !xd || !xs || !rs || !dfs)) {
        cli_error(cmd, "out of memory");
        rc = 1;
    }
    if (!rc)
        rc = outdir_open(&d, cmd, o->out);
    st_velocity v;
    st_diff df;
    dl_ens_config c;
    if (!rc) {
        dl_starts_histogram(xh, nh);
        dl_starts_diffusion(xd, nd);
        dl_starts_diffusion(xs, nsw);
        dl_ens_config_default(&c, &p);
        c.solver = dl_solver_find(o->solver);
        c.T_max = o->T_max;
        c.velocities = 1;
        dl_ens_config_sampling(&c, c.solver, &m[0]);
        c.disp_dT = 0.0;
        rc = st_run(o, "histogram", &c, m, 1, xh, nh, &rh);
    }
    if (!rc)
        rc = st_velocity_stats(o, &rh, &v);
    if (!rc) {
        c.velocities = 0;
        c.disp_dT = o->disp_dT;
        c.keep_paths = 1;
        c.residence = 1;
        rc = st_run(o, "diffusion", &c, m, 1, xd, nd, &rd);
    }
    if (!rc)
        rc = st_diffusion_stats(o, &rd, &df);
    if (!rc) {
        c.keep_paths = 0;
        c.residence = 0;
        rc = st_run(o, "sweep", &c, ms, ns, xs, nsw, rs);
    }
    for (size_t i = 0; !rc && i < ns; i++)
        rc = st_diffusion_stats(o, &rs[i], &dfs[i]);
    /* Paper mode's statistics depend on its step: the converged model (the
     * certified solver on the same physics, the dt -> 0 limit) beside it,
     * on the same starts; cheap (a tenth of paper mode's cost). */
    const int side = !rc && c.solver && (c.solver->caps & DL_SOLVER_STEPPED) &&
                     dl_model_paper_physics(&m[0]);
    dl_ens_result ch, cd, *cs = side ? calloc(ns, sizeof *cs) : NULL;
    st_diff *cdfs = side ? calloc(ns, sizeof *cdfs) : NULL;
    st_velocity cv;
    st_diff cdf;
    memset(&ch, 0, sizeof ch);
    memset(&cd, 0, sizeof cd);
    if (side && (!cs || !cdfs)) {
        cli_error(cmd, "out of memory");
        rc = 1;
    }
    if (side && !rc) {
        const fig_starts st = {xh, nh, xd, nd, xs, nsw};
        rc = run_converged(o, &c, m, ms, ns, &st, &ch, &cv, &cd, &cdf, cs, cdfs);
    }
    if (!rc) {
        const fig_results fr = {&rh, &v, side ? &ch : NULL, &cv, &rd, &df, rs, dfs,
                                side ? cdfs : NULL, ns};
        rc = write_all(o, &d, &p, &fr);
    }
    if (rc) {
        outdir_abort(&d);
    } else {
        dl_regime_rule rule;
        dl_regime_rule_default(&rule);
        rule.tau_c = o->tau_c;
        double tw;
        dl_regime reg = dl_ens_regime(&rd, &rule, &tw);
        const fig_summary f = {o,   &p,   &m[0], &rh, &rd, &v,  &cv,  &df, &cdf,
                               side, nh, nd,    ns,  nsw, reg, tw};
        if (o->json)
            print_json(&f);
        else
            print_text(&f, demo);
    }
    dl_ens_result_free(&rh);
    dl_ens_result_free(&rd);
    dl_ens_result_free(&ch);
    dl_ens_result_free(&cd);
    for (size_t i = 0; cs && i < ns; i++)
        dl_ens_result_free(&cs[i]);
    free(cs);
    free(cdfs);
    for (size_t i = 0; rs && i < ns; i++)
        dl_ens_result_free(&rs[i]);
    free(rs);
    free(dfs);
    free(xh);
    free(xd);
    free(xs);
    free(m);
    free(ms);
    free(gs);
    return rc;
}

static const char usage[] =
    "usage: droplab figures [--gamma R] [--starts N] [--T-max T] [--sweep A:B:STEP]\n"
    "                       [--sweep-starts N] [--out DIR] [--json] ...\n\n"
    "Regenerates the paper's theoretical figures into DIR (default out/figures):\n"
    "x(t) at gamma/gamma_F = " DL_STR(DL_PAPER_GAMMA_RATIO) " (erratic) and 1.005 (trapped at a site), the\n"
    "velocity histogram with its normal fit, the log density, the dispersion of " DL_STR(DL_PAPER_STARTS) "\n"
    "trajectories, d(T) with D and a one-sigma band, and D against sqrt(gamma/gamma_F - 1)\n"
    "(default " DL_PAPER_SWEEP " with " DL_STR(DL_PAPER_STARTS) " starts each: the paper's sweep).  PNG, SVG and\n"
    "the CSV behind each.";

static int run(int argc, char **argv)
{
    st_opts o;
    int rc = st_parse(&o, "figures", usage, argc, argv);
    if (rc)
        return rc == 1 ? 0 : 2;
    return st_figures(&o, 0);
}

const cli_command cmd_figures = {"figures", "the paper's theoretical figures (PNG, SVG, CSV)", run};
