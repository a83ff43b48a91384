/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "converge_cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "dl_text.h"
#include "dl_params.h"
#include "dl_lab.h"
#include "dl_scene.h"
#include "dl_scene_run.h"
#include "plot.h"
#include "stats_cli.h"

void cv_opts_default(cv_opts *o)
{
    memset(o, 0, sizeof *o);
    dl_conv_config_default(&o->cc);
    o->label = "converge";
}

static const char *const stat_label[DL_STAT_COUNT] = {"velocity sd", "kurtosis", "D"};

/* The paper's own setting (dt = 1e-3), marked in tables and figures. */
static int published(const dl_conv_setting *s)
{
    return s->solver == &dl_solver_paper && dl_dt_as_published(s->value);
}

static void setting_name(const dl_conv_setting *s, char *buf, size_t size)
{
    if (s->solver->caps & DL_SOLVER_STEPPED)
        snprintf(buf, size, "%s dt=%g", s->solver->name, s->value);
    else
        snprintf(buf, size, "%s tol=%g", s->solver->name, s->value);
}

/* The model: the scene's (built-in or file; the defaults without --scene) <
 * the lab file < --gamma, its physics checked. */
static int build_model(const cv_opts *o, dl_conv_config *cc, dl_model *m)
{
    dl_err err;
    dl_scene sc;
    const char *b = o->scene ? dl_scene_pick(o->scene) : NULL;
    if (dl_scene_open(b, o->scene && !b ? o->scene : NULL, NULL, &sc, &err) != DL_OK) {
        cli_error(o->label, "--scene %s", err.msg);
        return 2;
    }
    if (o->lab && dl_scene_lab(&sc, o->lab, &err) != DL_OK) {
        cli_error(o->label, "%s", err.msg);
        return 1;
    }
    if (o->gamma && dl_scene_set(&sc, "bath", "gamma_ratio", o->gamma, "--gamma: ", &err) != DL_OK) {
        cli_error(o->label, "%s", err.msg);
        return 1;
    }
    if (!sc.outputs) /* the study's own statistics */
        sc.outputs = DL_OUT_VELOCITY;
    if (dl_scene_check(&sc, &err) != DL_OK) {
        cli_error(o->label, "%s%s", o->scene ? "--scene " : "", err.msg);
        return 2;
    }
    if (sc.law != DL_LAW_PAPER || sc.shadowing != DL_SHADOW_PAPER || sc.drag ||
        sc.radius_offset != DL_OFFSET_VERTICAL || !sc.wave) {
        cli_error(o->label,
                  "--scene %s: the study compares paper mode with its exact dt -> 0 limit, "
                  "derived for the paper's physics (law = paper, shadowing = paper, no "
                  "drag, vertical offset, the wave on); this scene changes it",
                  o->scene);
        return 2;
    }
    if (o->scene && !o->T_given)
        cc->T_max = sc.T_max;
    dl_plan plan;
    if (dl_plan_compile(&sc, &plan, &err) != DL_OK ||
        dl_scene_models_at(&sc, &plan, &sc.params.gamma_ratio, 1, m, &err) != DL_OK) {
        cli_error(o->label, "%s", err.msg);
        return 2;
    }
    return 0;
}

static void pct(char *buf, size_t size, const dl_interval *e)
{
    snprintf(buf, size, "%+6.1f%% [%+.1f, %+.1f]", 100.0 * e->estimate, 100.0 * e->lo,
             100.0 * e->hi);
}

static void print_text(const cv_opts *o, const dl_conv_config *cc, const dl_model *m,
                       const dl_conv_row *rows)
{
    char ref[64];
    setting_name(&rows[o->ref].set, ref, sizeof ref);
    printf("convergence at gamma/gamma_F = %.4g: %zu starts (velocity), %zu (diffusion), T = %g "
           "T_F\n  reference: %s, the converged model (the exact dt -> 0 limit of paper mode)\n"
           "  intervals: %.0f%% bootstrap over starts; errors against the reference from a "
           "paired bootstrap\n\n",
           m->params.gamma_ratio, cc->vel_starts, cc->diff_starts, cc->T_max, ref,
           100.0 * cc->level);
    printf("%-22s %11s %9s  %-24s %-26s %-20s %-24s %-26s\n", "setting", "cost", "CPU s",
           "velocity sd (cm/s)", "  error", "excess kurtosis", "D (lambda_F^2/T_F)", "  error");
    for (size_t i = 0; i < o->n; i++) {
        const dl_conv_row *r = &rows[i];
        char name[64], sd[64], ksd[64], kk[64], dd[64], kd[64];
        setting_name(&r->set, name, sizeof name);
        if (published(&r->set))
            strncat(name, " (paper)", sizeof name - strlen(name) - 1);
        snprintf(sd, sizeof sd, "%.3f [%.3f, %.3f]", r->stat[DL_STAT_VEL_SD].estimate,
                 r->stat[DL_STAT_VEL_SD].lo, r->stat[DL_STAT_VEL_SD].hi);
        snprintf(kk, sizeof kk, "%.2f [%.2f, %.2f]", r->stat[DL_STAT_VEL_KURT].estimate,
                 r->stat[DL_STAT_VEL_KURT].lo, r->stat[DL_STAT_VEL_KURT].hi);
        snprintf(dd, sizeof dd, "%.4f [%.4f, %.4f]", r->stat[DL_STAT_D].estimate,
                 r->stat[DL_STAT_D].lo, r->stat[DL_STAT_D].hi);
        if (i == o->ref) {
            snprintf(ksd, sizeof ksd, "  (reference)");
            snprintf(kd, sizeof kd, "  (reference)");
        } else {
            pct(ksd, sizeof ksd, &r->err[DL_STAT_VEL_SD]);
            pct(kd, sizeof kd, &r->err[DL_STAT_D]);
        }
        printf("%-22s %11.4g %9.3f  %-24s %-26s %-20s %-24s %-26s\n", name, r->cost,
               r->cpu_s, sd, ksd, kk, dd, kd);
    }
    const long best = dl_converge_fastest(rows, o->n, o->ref);
    long paper_best = -1, pub = -1;
    for (size_t i = 0; i < o->n; i++) {
        if ((rows[i].set.solver->caps & DL_SOLVER_STEPPED) && rows[i].within_1pc &&
            (paper_best < 0 || rows[i].cost < rows[paper_best].cost))
            paper_best = (long)i;
        if (published(&rows[i].set))
            pub = (long)i;
    }
    /* what the ensemble resolves: the mean half-width of the error intervals */
    double hw[DL_STAT_COUNT] = {0};
    for (size_t i = 0; i < o->n; i++)
        for (int k = 0; k < DL_STAT_COUNT && i != o->ref; k++)
            hw[k] += 0.5 * (rows[i].err[k].hi - rows[i].err[k].lo) / (double)(o->n - 1);
    printf("\n");
    char name[64];
    if (best >= 0) {
        setting_name(&rows[best].set, name, sizeof name);
        printf("cheapest within 1 %% of the converged velocity sd and D: %s, cost %.4g (%.3f s "
               "CPU)",
               name, rows[best].cost, rows[best].cpu_s);
        if (pub >= 0 && rows[best].cost > 0)
            printf(" (%.1fx cheaper than paper mode at dt = 1e-3)",
                   rows[pub].cost / rows[best].cost);
        printf("\n");
    } else {
        printf("no setting cheaper than the reference is within 1 %% of the converged velocity "
               "sd and D\n");
    }
    if (paper_best >= 0) {
        setting_name(&rows[paper_best].set, name, sizeof name);
        printf("paper mode first gets there at %s (cost %.4g, %.3f s CPU)\n", name,
               rows[paper_best].cost, rows[paper_best].cpu_s);
    } else {
        printf("paper mode gets there at none of the steps tried\n");
    }
    printf("(\"within 1 %%\": the whole error interval inside +-1 %%; cost: gap evaluations in "
           "paper-mode steps, a certified one weighing %.0f, a count that does not depend on "
           "the machine's load; this ensemble resolves the "
           "velocity sd to about +-%.1f %% and D to +-%.0f %%: chaos makes each setting's "
           "trajectories a sample of their own)\n",
           DL_CONV_EXACT_WEIGHT, 100.0 * hw[DL_STAT_VEL_SD], 100.0 * hw[DL_STAT_D]);
}

static void write_json(const cv_opts *o, const dl_conv_config *cc, const dl_model *m,
                       const dl_conv_row *rows, FILE *fp)
{
    st_json_begin_file(fp);
    st_json_num("gamma_ratio", m->params.gamma_ratio);
    st_json_int("velocity_starts", (long)cc->vel_starts);
    st_json_int("diffusion_starts", (long)cc->diff_starts);
    st_json_num("T_max_TF", cc->T_max);
    st_json_num("confidence_level", cc->level);
    char name[64];
    setting_name(&rows[o->ref].set, name, sizeof name);
    st_json_str("reference", name);
    const long best = dl_converge_fastest(rows, o->n, o->ref);
    if (best >= 0)
        setting_name(&rows[best].set, name, sizeof name);
    st_json_str("fastest_within_1_percent", best >= 0 ? name : "none");
    st_json_array_begin("settings");
    for (size_t i = 0; i < o->n; i++) {
        const dl_conv_row *r = &rows[i];
        st_json_object_begin();
        st_json_str("solver", r->set.solver->name);
        st_json_num((r->set.solver->caps & DL_SOLVER_STEPPED) ? "dt_TF" : "tolerance_TF",
                 r->set.value);
        st_json_num("cpu_s", r->cpu_s);
        st_json_num("wall_s", r->wall_s);
        st_json_int("impacts", r->impacts);
        st_json_int("snaps", r->snaps);
        st_json_int("gap_evaluations", r->work);
        st_json_num("cost_steps", r->cost);
        st_json_int("within_1_percent", r->within_1pc);
        static const char *const suffix[6] = {"",           "_lo",           "_hi",
                                              "_rel_error", "_rel_error_lo", "_rel_error_hi"};
        for (int k = 0; k < DL_STAT_COUNT; k++)
            for (int q = 0; q < 6; q++) {
                const dl_interval *v = q < 3 ? &r->stat[k] : &r->err[k];
                char key[96];
                snprintf(key, sizeof key, "%s%s", dl_ens_stat_name((dl_ens_stat_kind)k),
                         suffix[q]);
                st_json_num(key, q % 3 == 0 ? v->estimate : q % 3 == 1 ? v->lo : v->hi);
            }
        st_json_num("fraction_trapped", r->regime_frac[DL_REGIME_TRAPPED]);
        st_json_num("fraction_confined", r->regime_frac[DL_REGIME_CONFINED]);
        st_json_num("fraction_erratic", r->regime_frac[DL_REGIME_ERRATIC]);
        st_json_object_end();
    }
    st_json_array_end();
    st_json_end();
}

static int write_csv(const st_opts *so, outdir *d, const cv_opts *o, const dl_conv_config *cc,
                     const dl_model *m, const dl_conv_row *rows)
{
    FILE *fp = st_csv_open(so, d, "converge.csv",
                           "statistics against the numerical settings (converge)", &m->params,
                           cc->diff_starts, cc->T_max);
    if (!fp)
        return 1;
    char ref[64];
    setting_name(&rows[o->ref].set, ref, sizeof ref);
    fprintf(fp, "# velocity: %zu starts x0 = k/%zu; diffusion: %zu starts x0 = k/%zu; T_max = %g "
                "T_F; intervals: %.0f%% bootstrap over starts (%ld resamples, seed %lu)\n",
            cc->vel_starts, cc->vel_starts + 1, cc->diff_starts, cc->diff_starts, cc->T_max,
            100.0 * cc->level, cc->boot, cc->seed);
    fprintf(fp, "# rel_error: (value - converged) / converged, paired bootstrap; reference %s (the "
                "converged model); dt and tolerance in T_F; the numerics.dt_TF line above is the "
                "lab default, each row's own setting is in its columns\n",
            ref);
    fprintf(fp, "solver,dt_TF,tolerance_TF,cpu_s,wall_s,impacts,snaps");
    for (int k = 0; k < DL_STAT_COUNT; k++) {
        const char *n = dl_ens_stat_name((dl_ens_stat_kind)k);
        fprintf(fp, ",%s,%s_lo,%s_hi,%s_rel_error,%s_rel_error_lo,%s_rel_error_hi", n, n, n, n, n,
                n);
    }
    fprintf(fp, ",fraction_trapped,fraction_confined,fraction_erratic,within_1_percent,"
                "gap_evaluations\n");
    for (size_t i = 0; i < o->n; i++) {
        const dl_conv_row *r = &rows[i];
        const int stepped = (r->set.solver->caps & DL_SOLVER_STEPPED) != 0;
        fprintf(fp, "%s,%.6g,%.6g,%.6f,%.6f,%ld,%ld", r->set.solver->name,
                stepped ? r->set.value : 0.0, stepped ? 0.0 : r->set.value, r->cpu_s, r->wall_s,
                r->impacts, r->snaps);
        for (int k = 0; k < DL_STAT_COUNT; k++)
            fprintf(fp, ",%.8g,%.8g,%.8g,%.8g,%.8g,%.8g", r->stat[k].estimate, r->stat[k].lo,
                    r->stat[k].hi, r->err[k].estimate, r->err[k].lo, r->err[k].hi);
        fprintf(fp, ",%.6f,%.6f,%.6f,%d,%ld\n", r->regime_frac[0], r->regime_frac[1],
                r->regime_frac[2], r->within_1pc, r->work);
    }
    return st_csv_close(so, d, fp, "converge.csv");
}

/* |error| against CPU cost, log-log, one curve per solver, the paper's
 * setting marked, the 1 % line. */
static int write_figure(const st_opts *so, outdir *d, const cv_opts *o, const dl_conv_row *rows,
                        dl_ens_stat_kind k, const char *stem)
{
    double x[2][CV_MAX_SETTINGS], y[2][CV_MAX_SETTINGS], px[1], py[1], one[1] = {0.0};
    double res[1] = {0.0};
    size_t n[2] = {0, 0}, np = 0;
    for (size_t i = 0; i < o->n; i++) {
        if (i == o->ref)
            continue;
        res[0] += 50.0 * (rows[i].err[k].hi - rows[i].err[k].lo) / (double)(o->n - 1);
        const int s = (rows[i].set.solver->caps & DL_SOLVER_STEPPED) ? 0 : 1;
        const double e = fabs(rows[i].err[k].estimate) * 100.0;
        x[s][n[s]] = log10(rows[i].cpu_s > 1e-6 ? rows[i].cpu_s : 1e-6);
        y[s][n[s]] = log10(e > 1e-3 ? e : 1e-3);
        if (published(&rows[i].set)) {
            px[0] = x[s][n[s]];
            py[0] = y[s][n[s]];
            np = 1;
        }
        n[s]++;
    }
    char title[160];
    snprintf(title, sizeof title, "%s: error against the converged model vs cost",
             stat_label[k]);
    plot pl;
    plot_init(&pl, title, "log₁₀(CPU time of both ensembles / s)",
              "log₁₀(|relative error| / %)");
    res[0] = log10(res[0] > 1e-3 ? res[0] : 1e-3);
    pl.legend = 2; /* top left: the cheap, accurate corner is bottom left */
    /* limits with a margin, so that no point sits on the frame */
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int q = 0; q < 2; q++)
        for (size_t i = 0; i < n[q]; i++) {
            lo[0] = fmin(lo[0], x[q][i]);
            hi[0] = fmax(hi[0], x[q][i]);
            lo[1] = fmin(lo[1], y[q][i]);
            hi[1] = fmax(hi[1], y[q][i]);
        }
    lo[1] = fmin(fmin(lo[1], res[0]), 0.0);
    hi[1] = fmax(fmax(hi[1], res[0]), 0.0);
    if (isfinite(lo[0])) {
        pl.fixed_x = pl.fixed_y = 1;
        pl.xmin = lo[0] - 0.15;
        pl.xmax = hi[0] + 0.15;
        pl.ymin = lo[1] - 0.2;
        pl.ymax = hi[1] + 0.35 * (hi[1] - lo[1]) + 0.3; /* room for the legend */
    }
    dl_err err;
    plot_series s0 = {PLOT_LINE, "paper mode, dt from 1e-3 down", x[0], y[0], NULL, n[0],
                      {0.0, 0.3, 0.7}, 0, 0, 0, NULL};
    plot_series s0p = {PLOT_POINTS, NULL, x[0], y[0], NULL, n[0], {0.0, 0.3, 0.7},
                       0, 0, 0, NULL};
    plot_series s1 = {PLOT_POINTS, "converged model (certified), each tolerance", x[1], y[1],
                      NULL, n[1], {0.8, 0.3, 0.1}, 0, 5.0, 0, NULL};
    plot_series sres = {PLOT_HLINE, "ensemble resolution (mean interval half-width)", res, res,
                        NULL, 1, {0.6, 0.6, 0.9}, 0, 0, 0, NULL};
    plot_series sp = {PLOT_POINTS, "as published (dt = 1e-3)", px, py, NULL, np,
                      {0.1, 0.6, 0.2}, 0, 7.0, 0, NULL};
    plot_series s1pc = {PLOT_HLINE, "1 %", one, one, NULL, 1, {0.5, 0.5, 0.5},
                        0, 0, 0, NULL};
    int rc = 0;
    if (plot_add(&pl, &s0, &err) != DL_OK || plot_add(&pl, &s0p, &err) != DL_OK ||
        (n[1] && plot_add(&pl, &s1, &err) != DL_OK) || plot_add(&pl, &sres, &err) != DL_OK ||
        (np && plot_add(&pl, &sp, &err) != DL_OK) || plot_add(&pl, &s1pc, &err) != DL_OK) {
        cli_error(o->label, "%s", err.msg);
        rc = 1;
    }
    if (!rc)
        rc = st_figure(so, d, &pl, stem);
    plot_free(&pl);
    return rc;
}

static void on_setting(void *user, size_t i, size_t n)
{
    cli_progress_update(user, (double)i / (double)n);
}

int cv_main(const cv_opts *o)
{
    dl_conv_config cc = o->cc;
    dl_model m;
    int rc = build_model(o, &cc, &m);
    if (rc)
        return rc;
    st_opts so;
    memset(&so, 0, sizeof so);
    so.cmd = o->label;
    so.solver = "paper and certified";
    outdir d;
    memset(&d, 0, sizeof d);
    if (o->out && outdir_open(&d, o->label, o->out))
        return 1;
    dl_conv_row rows[CV_MAX_SETTINGS];
    cli_progress pg;
    cli_progress_start(&pg, o->label, 1.0);
    cc.progress = on_setting;
    cc.progress_user = &pg;
    dl_err err;
    dl_status st = dl_converge_run(&m, o->set, o->n, o->ref, &cc, rows, &err);
    cli_progress_end(&pg);
    if (st != DL_OK) {
        cli_error(o->label, "%s", err.msg);
        if (o->out)
            outdir_abort(&d);
        return 1;
    }
    if (o->out) {
        FILE *fp = fopen(outdir_file(&d, "converge.json"), "w");
        if (!fp) {
            cli_error(o->label, "%s/converge.json: cannot write", o->out);
            rc = 1;
        } else {
            dl_locale lc = dl_c_locale_push();
            write_json(o, &cc, &m, rows, fp);
            dl_c_locale_pop(lc);
            if (ferror(fp) | (fclose(fp) != 0)) {
                cli_error(o->label, "%s/converge.json: write error", o->out);
                rc = 1;
            }
        }
        rc = rc || write_csv(&so, &d, o, &cc, &m, rows) ||
             write_figure(&so, &d, o, rows, DL_STAT_VEL_SD, "fig_converge_sd") ||
             write_figure(&so, &d, o, rows, DL_STAT_D, "fig_converge_D");
        rc = rc ? (outdir_abort(&d), 1) : outdir_commit(&d, o->label);
    }
    if (rc)
        return rc;
    if (o->json)
        write_json(o, &cc, &m, rows, stdout);
    else {
        print_text(o, &cc, &m, rows);
        if (o->out)
            printf("  wrote %s/converge.csv, converge.json, fig_converge_sd.{png,svg}, "
                   "fig_converge_D.{png,svg}\n",
                   o->out);
    }
    return 0;
}
