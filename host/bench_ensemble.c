/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include <omp.h>

#include "bench.h"
#include "dl_json.h"
#include "dl_scene_run.h"
#include "cli.h"
#include "dl_ensemble.h"
#include "dl_out.h"
#include "dl_params.h"

/* Ensembles in paper mode: the paper's whole D-against-gamma sweep (48
 * values x 300 starts to T = 80; the author's code: ~1.8 s per start under
 * GNU Octave, some seven hours), d(T) to T = 800 for 300 starts in one
 * pass, and wall time against starts, T and threads (linear cost and the
 * parallel speed-up).  Timings are printed, never asserted. */

#define OCTAVE_SECONDS_PER_START 1.8

typedef struct row {
    const char *what;
    size_t gammas, starts;
    double T;
    int threads;
    const char *solver;
    double wall, cpu, D;
    long impacts;
} row;

static void progress_cb(void *user, size_t done, size_t total)
{
    (void)total;
    cli_progress_update(user, (double)done);
}

/* CPU time of the whole process (all threads), s: unlike wall time it does
 * not count the time other programs on a shared machine take. */
/* One timed ensemble: diffusion statistics only, as `droplab sweep`. */
static int measure(row *r, double g0, double dg, int show)
{
    /* the sweep scene at these gammas, as `droplab sweep` runs it */
    dl_model *m = malloc(r->gammas * sizeof *m);
    double *x0 = malloc(r->starts * sizeof *x0), *g = malloc(r->gammas * sizeof *g);
    dl_ens_result *res = calloc(r->gammas, sizeof *res);
    dl_err err;
    dl_scene sc;
    dl_plan plan;
    int rc = (!m || !x0 || !g || !res) ? 1 : 0;
    for (size_t i = 0; !rc && i < r->gammas; i++)
        g[i] = g0 + dg * (double)i;
    if (!rc) {
        dl_status st = dl_scene_load_string(dl_scene_builtin("sweep")->text, "built-in", &sc, &err);
        if (st == DL_OK) {
            snprintf(sc.solver, sizeof sc.solver, "%s", r->solver);
            sc.starts = (long)r->starts;
            sc.T_max = r->T;
            st = dl_plan_compile(&sc, &plan, &err);
        }
        if (st == DL_OK)
            st = dl_scene_models_at(&sc, &plan, g, r->gammas, m, &err);
        if (st != DL_OK) {
            cli_error("bench", "%s", err.msg);
            rc = 1;
        }
    }
    if (!rc) {
        dl_scene_starts(&sc, x0);
        dl_ens_config c;
        dl_scene_ens_config(&sc, &plan, &m[0], &c, &err);
        c.threads = r->threads;
        cli_progress pg;
        cli_progress_start(&pg, r->what, (double)(r->gammas * r->starts));
        if (show) {
            c.progress = progress_cb;
            c.progress_user = &pg;
        }
        double t0 = bench_now_s(), c0 = bench_cpu_s();
        dl_status st = dl_ens_run(&c, m, r->gammas, x0, r->starts, res, &err);
        r->wall = bench_now_s() - t0;
        r->cpu = bench_cpu_s() - c0;
        cli_progress_end(&pg);
        if (st != DL_OK) {
            cli_error("bench", "%s", err.msg);
            rc = 1;
        } else {
            r->impacts = 0;
            for (size_t i = 0; i < r->gammas; i++)
                r->impacts += res[i].impacts;
            r->D = dl_diffusion_D(&res[r->gammas - 1].diff, DL_DCONV_PAPER, 20);
        }
    }
    for (size_t i = 0; res && i < r->gammas; i++)
        dl_ens_result_free(&res[i]);
    free(res);
    free(x0);
    free(g);
    free(m);
    return rc;
}

static int run(const bench_opts *o)
{
    const int q = o->quick;
    const size_t S = q ? 20 : DL_PAPER_STARTS;
    int cores = omp_get_num_procs(), two = cores < 2 ? cores : 2;
    row rows[16];
    size_t n = 0;
    rows[n++] = (row){"paper sweep " DL_PAPER_SWEEP, 48, S, DL_PAPER_T_MAX, two,
        "paper", 0, 0, 0, 0};
    rows[n++] = (row){"d(T) to T = 800, one pass", 1, S, q ? 100.0 : 800.0, two, "paper", 0, 0, 0, 0};
    /* scaling runs: each the best of three (the machine is shared) */
    const size_t sc[3] = {q ? 10 : 150, q ? 20 : 300, q ? 40 : 600};
    for (int i = 0; i < 3; i++)
        rows[n++] = (row){"scaling: starts", 1, sc[i], DL_PAPER_T_MAX, two, "paper", 0, 0, 0, 0};
    const double Ts[3] = {DL_PAPER_T_MAX, 2 * DL_PAPER_T_MAX, 4 * DL_PAPER_T_MAX};
    for (int i = 0; i < 3; i++)
        rows[n++] = (row){"scaling: T", 1, q ? 20 : 300, Ts[i], two, "paper", 0, 0, 0, 0};
    rows[n++] = (row){"scaling: threads", 1, q ? 20 : 300, 160.0, 1, "paper", 0, 0, 0, 0};
    rows[n++] = (row){"scaling: threads", 1, q ? 20 : 300, 160.0, two, "paper", 0, 0, 0, 0};
    /* the same sweep with the certified solver, once it exists */
    size_t cert = 0;
    if (dl_solver_find("certified")) {
        cert = n;
        rows[n++] = (row){"certified sweep 1.000:" DL_STR(DL_PAPER_GAMMA_RATIO), 48, S,
            DL_PAPER_T_MAX, two, "certified", 0, 0, 0, 0};
    }
    for (size_t i = 0; i < n; i++) {
        int big = i < 2 || (cert && i == cert);
        if (measure(&rows[i], big && i != 1 ? 1.0 : DL_PAPER_GAMMA_RATIO, 0.001, big))
            return 1;
        for (int rep = 1; !big && rep < 3; rep++) {
            row again = rows[i];
            if (measure(&again, DL_PAPER_GAMMA_RATIO, 0.001, 0))
                return 1;
            if (again.wall < rows[i].wall)
                rows[i] = again;
        }
    }

    const row *sw = &rows[0];
    double per_start = sw->wall / (double)(sw->gammas * sw->starts);
    double octave = OCTAVE_SECONDS_PER_START * (double)(sw->gammas * sw->starts);
    size_t t1 = cert ? n - 3 : n - 2, t2 = t1 + 1;
    double speedup_threads = rows[t1].wall / rows[t2].wall;
    if (o->json) {
        dl_json j;
        dl_json_begin(&j, stdout);
        dl_json_str(&j, "suite", "ensemble");
        dl_json_str(&j, "solver", "paper");
        dl_json_int(&j, "cores", cores);
        dl_json_array_begin(&j, "rows");
        for (size_t i = 0; i < n; i++) {
            const row *r = &rows[i];
            dl_json_object_begin(&j, NULL);
            dl_json_str(&j, "what", r->what);
            dl_json_int(&j, "gammas", (long)r->gammas);
            dl_json_int(&j, "starts", (long)r->starts);
            dl_json_num(&j, "T_max_TF", r->T);
            dl_json_int(&j, "threads", r->threads);
            dl_json_str(&j, "solver", r->solver);
            dl_json_num(&j, "wall_s", r->wall);
            dl_json_num(&j, "cpu_s", r->cpu);
            dl_json_int(&j, "impacts", r->impacts);
            dl_json_num(&j, "cpu_ms_per_start_and_80_TF",
                        1e3 * r->cpu * DL_PAPER_T_MAX / ((double)(r->gammas * r->starts) * r->T));
            dl_json_object_end(&j);
        }
        dl_json_array_end(&j);
        dl_json_num(&j, "sweep_wall_s", sw->wall);
        dl_json_num(&j, "sweep_target_s", 30);
        dl_json_num(&j, "octave_estimate_s", octave);
        dl_json_num(&j, "thread_speedup", speedup_threads);
        dl_json_end(&j);
    } else {
        printf("ensemble: paper mode unless named, x0 = k/N, d(T) every T_F, on %d of %d cores%s\n", two, cores,
               q ? " (--quick: reduced sizes)" : "");
        printf("  %-30s %6s %6s %6s %7s %9s %9s %11s %12s\n", "run", "gammas", "starts", "T_TF",
               "threads", "wall_s", "cpu_s", "impacts", "cpu-ms/run80");
        for (size_t i = 0; i < n; i++)
            printf("  %-30s %6zu %6zu %6g %7d %9.3f %9.3f %11ld %12.3f\n", rows[i].what,
                   rows[i].gammas, rows[i].starts, rows[i].T, rows[i].threads, rows[i].wall,
                   rows[i].cpu, rows[i].impacts,
                   1e3 * rows[i].cpu *
                       DL_PAPER_T_MAX / ((double)(rows[i].gammas * rows[i].starts) * rows[i].T));
        printf("  sweep: %.2f s (target < 30 s; %.2f ms per start; the author's code ~%.0f s = "
               "%.1f h under Octave: %.0fx)\n",
               sw->wall, 1e3 * per_start, octave, octave / 3600.0, octave / sw->wall);
        printf("  thread speed-up (1 -> %d): %.2fx in wall time; cpu-ms/run80 = CPU time per start\n"
               "  and 80 T_F: flat = linear cost (wall times include other programs' load)\n",
               two, speedup_threads);
    }
    if (o->out) {
        char path[1100];
        snprintf(path, sizeof path, "%s/bench_ensemble.csv", o->out);
        dl_out f;
        dl_err err;
        if (dl_out_open(&f, path, &err) != DL_OK) {
            cli_error("bench", "%s", err.msg);
            return 1;
        }
        dl_params p;
        dl_params_default(&p);
        dl_write_header(f.fp, "bench ensemble (paper mode)", &p);
        fprintf(f.fp, "run,gammas,starts,T_max_TF,threads,wall_s,cpu_s,impacts\n");
        for (size_t i = 0; i < n; i++)
            fprintf(f.fp, "%s,%zu,%zu,%g,%d,%.6f,%.6f,%ld\n", rows[i].what, rows[i].gammas,
                    rows[i].starts, rows[i].T, rows[i].threads, rows[i].wall, rows[i].cpu,
                    rows[i].impacts);
        if (dl_out_commit(&f, &err) != DL_OK) {
            cli_error("bench", "%s", err.msg);
            return 1;
        }
    }
    return 0;
}

const bench_suite bench_ensemble = {
    "ensemble", "the paper's D(gamma) sweep, d(T) to T = 800, scaling with starts/T/threads", run};
