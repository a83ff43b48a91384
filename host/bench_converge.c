/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "bench.h"
#include "dl_params.h"
#include "cli.h"
#include "converge_cli.h"
#include "stats_cli.h"

/* The converged model against paper mode on the numbers users read: the
 * paper's histogram run (299 starts, T = 80) timed side by side at the
 * paper's dt = 1e-3, at dt = 1e-5 (where paper mode agrees with the limit
 * within its intervals) and with the certified solver (the limit itself);
 * then the whole convergence study of `droplab converge`.  Targets: the
 * converged histogram run costs no more than
 * paper mode at dt = 1e-3 and at least 30 times less than at dt = 1e-5.
 * Timings are printed, never asserted. */

typedef struct hrow {
    const char *what;
    const dl_solver *solver;
    double value, wall, cpu, sd;
} hrow;

static int histogram_run(hrow *h, size_t starts, double T_max)
{
    dl_model m;
    if (bench_default_model(&m))
        return 1;
    if (h->solver->caps & DL_SOLVER_STEPPED)
        m.params.dt_TF = h->value;
    else
        m.solver_tol = m.params.solver_tolerance = h->value;
    double x0[DL_PAPER_VEL_STARTS];
    dl_starts_histogram(x0, starts);
    dl_ens_config c;
    dl_ens_config_default(&c, &m.params);
    c.solver = h->solver;
    c.T_max = T_max;
    c.velocities = 1;
    c.disp_dT = 0.0;
    dl_ens_config_sampling(&c, h->solver, &m);
    dl_ens_result r;
    dl_err err;
    const double w0 = bench_now_s(), c0 = bench_cpu_s();
    dl_status st = dl_ens_run(&c, &m, 1, x0, starts, &r, &err);
    h->wall = bench_now_s() - w0;
    h->cpu = bench_cpu_s() - c0;
    if (st != DL_OK) {
        cli_error("bench", "%s", err.msg);
        return 1;
    }
    dl_summary s;
    dl_moments_summary(&r.vel, &s);
    h->sd = s.sd;
    dl_ens_result_free(&r);
    return 0;
}

static int run(const bench_opts *o)
{
    const size_t starts = o->quick ? 60 : DL_PAPER_VEL_STARTS;
    const double T_max = o->quick ? 20.0 : DL_PAPER_T_MAX;
    hrow h[] = {{"paper mode, dt = 1e-3 (as published)", &dl_solver_paper, 1e-3, 0, 0, 0},
                {"paper mode, dt = 1e-5", &dl_solver_paper, 1e-5, 0, 0, 0},
                {"converged model (certified, tol 1e-10)", &dl_solver_certified, 1e-10, 0, 0, 0}};
    const size_t n = sizeof h / sizeof h[0];
    for (size_t i = 0; i < n; i++)
        if (histogram_run(&h[i], starts, T_max))
            return 1;
    const double r3 = h[0].cpu / h[2].cpu, r5 = h[1].cpu / h[2].cpu;
    if (o->json) {
        st_json_begin();
        st_json_str("suite", "converge");
        st_json_int("starts", (long)starts);
        st_json_num("T_max_TF", T_max);
        st_json_num("paper_dt1e-3_cpu_s", h[0].cpu);
        st_json_num("paper_dt1e-5_cpu_s", h[1].cpu);
        st_json_num("converged_cpu_s", h[2].cpu);
        st_json_num("paper_dt1e-3_velocity_sd_cm_per_s", h[0].sd);
        st_json_num("paper_dt1e-5_velocity_sd_cm_per_s", h[1].sd);
        st_json_num("converged_velocity_sd_cm_per_s", h[2].sd);
        st_json_num("cheaper_than_dt1e-3", r3);
        st_json_num("cheaper_than_dt1e-5", r5);
        st_json_end();
    } else {
        printf("converge: the paper's histogram run (%zu starts, T = %g T_F), side by side\n",
               starts, T_max);
        printf("  %-42s %9s %9s %14s\n", "setting", "wall s", "CPU s", "velocity sd");
        for (size_t i = 0; i < n; i++)
            printf("  %-42s %9.3f %9.3f %9.3f cm/s\n", h[i].what, h[i].wall, h[i].cpu, h[i].sd);
        printf("  the converged model costs %.1fx less CPU than paper mode at dt = 1e-3 (target "
               ">= 1: %s) and %.0fx less than at dt = 1e-5 (target >= 30: %s)\n\n",
               r3, r3 >= 1.0 ? "met" : "NOT met", r5, r5 >= 30.0 ? "met" : "NOT met");
    }
    cv_opts c;
    cv_opts_default(&c);
    c.label = "bench";
    c.json = o->json;
    c.out = o->out;
    if (o->quick) {
        c.cc.vel_starts = 59;
        c.cc.diff_starts = 60;
        c.cc.T_max = 20.0;
        c.cc.boot = 200;
    }
    static const double dts[] = {1e-3, 3e-4, 1e-4, 3e-5, 1e-5};
    static const double tols[] = {1e-6, 1e-8, 1e-10, 1e-12};
    const size_t nd = o->quick ? 2 : 5, nt = o->quick ? 2 : 4;
    for (size_t i = 0; i < nd; i++)
        c.set[c.n++] = (dl_conv_setting){&dl_solver_paper, dts[i]};
    for (size_t i = 0; i < nt; i++)
        c.set[c.n++] = (dl_conv_setting){&dl_solver_certified, o->quick ? tols[2 * i] : tols[i]};
    c.ref = c.n - 1;
    return cv_main(&c);
}

const bench_suite bench_converge = {
    "converge", "the converged model against paper mode at each dt: statistics, errors, cost", run};
