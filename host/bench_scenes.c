/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The cost of each built-in scene as compiled (dl_plan: only what its
 * outputs need) against the full model for the same outputs: every
 * statistic recorded, full paths kept, the wave evaluated even where it is
 * zero (A* = 1e-300 runs every wave term without changing a result). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "cli.h"
#include "dl_ensemble.h"
#include "dl_plan.h"
#include "dl_json.h"
#include "dl_scene_run.h"

static double time_run(const dl_ens_config *c, const dl_model *m, size_t n_models,
                       const double *x0, size_t n, int reps, dl_err *err)
{
    double best = INFINITY;
    for (int r = 0; r < reps; r++) {
        dl_ens_result *res = calloc(n_models, sizeof *res);
        if (!res)
            return NAN;
        double t0 = bench_now_s();
        dl_status s = dl_ens_run(c, m, n_models, x0, n, res, err);
        double dt = bench_now_s() - t0;
        for (size_t i = 0; i < n_models; i++)
            dl_ens_result_free(&res[i]);
        free(res);
        if (s != DL_OK)
            return NAN;
        best = fmin(best, dt);
    }
    return best;
}

static int run(const bench_opts *o)
{
    size_t nb;
    const dl_builtin_scene *b = dl_scene_builtins(&nb);
    dl_json j;
    if (o->json) {
        dl_json_begin(&j, stdout);
        dl_json_str(&j, "suite", "scenes");
        dl_json_array_begin(&j, "rows");
    } else
        printf("scenes: each built-in scene as compiled vs the full model (best of 3, wall)\n"
               "  %-14s %8s %8s %10s %10s %7s\n", "scene", "models", "starts", "plan_ms",
               "full_ms", "ratio");
    for (size_t i = 0; i < nb; i++) {
        dl_scene sc;
        dl_err err;
        dl_plan plan;
        if (dl_scene_load_string(b[i].text, b[i].name, &sc, &err) != DL_OK ||
            dl_plan_compile(&sc, &plan, &err) != DL_OK) {
            cli_error("bench", "%s", err.msg);
            return 1;
        }
        /* the scene's models and configuration as `droplab run` builds them */
        dl_model *m = NULL;
        size_t n_models = 0;
        if (dl_scene_models(&sc, &plan, &m, NULL, &n_models, &err) != DL_OK) {
            cli_error("bench", "%s", err.msg);
            return 1;
        }
        size_t starts = (size_t)sc.starts;
        if (o->quick) { /* a smoke run: a handful of each */
            n_models = n_models < 3 ? n_models : 3;
            starts = starts < 20 ? starts : 20;
        }
        dl_model *full = malloc(n_models * sizeof *full);
        double *x0 = malloc((size_t)sc.starts * sizeof *x0);
        if (!full || !x0) {
            free(m);
            free(full);
            free(x0);
            return 1;
        }
        /* the full model: the wave term evaluated even where it is zero */
        for (size_t k = 0; k < n_models; k++) {
            full[k] = m[k];
            if (full[k].A == 0.0)
                full[k].A = 1e-300;
        }
        dl_scene_starts(&sc, x0);
        dl_ens_config c, cf;
        dl_scene_ens_config(&sc, &plan, &m[0], &c, &err);
        cf = c;
        cf.velocities = 1;
        cf.disp_dT = 1.0;
        cf.keep_paths = 1;
        cf.residence = 1;
        double tp = time_run(&c, m, n_models, x0, starts, 3, &err);
        double tf = time_run(&cf, full, n_models, x0, starts, 3, &err);
        if (o->json) {
            dl_json_object_begin(&j, NULL);
            dl_json_str(&j, "scene", sc.name);
            dl_json_int(&j, "models", (long)n_models);
            dl_json_int(&j, "starts", (long)starts);
            dl_json_num(&j, "plan_ms", 1e3 * tp);
            dl_json_num(&j, "full_ms", 1e3 * tf);
            dl_json_object_end(&j);
        } else
            printf("  %-14s %8zu %8zu %10.2f %10.2f %6.2fx\n", sc.name, n_models, starts,
                   1e3 * tp, 1e3 * tf, tf / tp);
        free(m);
        free(full);
        free(x0);
    }
    if (o->json) {
        dl_json_array_end(&j);
        dl_json_end(&j);
    }
    return 0;
}

const bench_suite bench_scenes = {"scenes", "each built-in scene as compiled vs the full model",
                                  run};
