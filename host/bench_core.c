/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <stdio.h>

#include "bench.h"
#include "dl_params.h"
#include "dl_json.h"
#include "cli.h"
#include "dl_sim.h"

/* Paper-mode trajectories at the paper's gamma/gamma_F = 1.047 to T = 80, one
 * core, against the author's code: about 1.8 s per trajectory under GNU
 * Octave on this kind of machine. */

#define OCTAVE_SECONDS_PER_TRAJECTORY 1.8

static int run(const bench_opts *o)
{
    dl_model m;
    dl_err err;
    if (bench_default_model(&m))
        return 1;
    const long starts = o->quick ? 20 : DL_PAPER_STARTS;
    const double T_max = DL_PAPER_T_MAX;
    dl_time T_end = dl_time_make(T_max);
    long impacts = 0, snaps = 0;
    cli_progress pg;
    cli_progress_start(&pg, "bench core", (double)starts);
    double t0 = bench_now_s();
    for (long k = 0; k < starts; k++) {
        dl_sim s;
        dl_event ev;
        dl_sim_start(&s, &m, &dl_solver_paper, (double)k / (double)starts, dl_time_make(0.0));
        dl_status st;
        while ((st = dl_sim_next(&s, &ev, &err)) == DL_OK &&
               dl_time_cmp(ev.state.T, T_end) <= 0) {
            impacts += ev.kind != DL_EV_SNAP;
            snaps += ev.kind == DL_EV_SNAP;
        }
        if (st != DL_OK) {
            cli_progress_end(&pg);
            cli_error("bench", "%s", err.msg);
            return 1;
        }
        cli_progress_update(&pg, (double)(k + 1));
    }
    double wall = bench_now_s() - t0;
    cli_progress_end(&pg);
    double per_traj = wall / (double)starts;
    double ns_per_impact = 1e9 * wall / (double)impacts;
    double speedup = OCTAVE_SECONDS_PER_TRAJECTORY / per_traj;
    if (o->json) {
        dl_json j;
        dl_json_begin(&j, stdout);
        dl_json_str(&j, "suite", "core");
        dl_json_str(&j, "solver", "paper");
        dl_json_num(&j, "gamma_ratio", m.params.gamma_ratio);
        dl_json_num(&j, "T_max_TF", T_max);
        dl_json_int(&j, "starts", starts);
        dl_json_int(&j, "impacts", impacts);
        dl_json_int(&j, "snaps", snaps);
        dl_json_num(&j, "wall_s", wall);
        dl_json_num(&j, "ms_per_trajectory", 1e3 * per_traj);
        dl_json_num(&j, "ns_per_impact", ns_per_impact);
        dl_json_num(&j, "speedup_vs_octave", speedup);
        dl_json_end(&j);
        return 0;
    }
    printf("core: one paper-mode trajectory, gamma/gamma_F = %g, T = %g (%ld starts x0 = k/%ld, one core)\n",
           m.params.gamma_ratio, T_max, starts, starts);
    printf("  %-30s %ld (%ld shadowing snaps)\n", "impacts", impacts, snaps);
    printf("  %-30s %.3f ms\n", "time per trajectory", 1e3 * per_traj);
    printf("  %-30s %.0f ns (snaps included in the cost)\n", "time per impact", ns_per_impact);
    printf("  %-30s %.0fx (author's code: %.1f s per trajectory; target >= 200x)\n",
           "speed-up over GNU Octave", speedup, OCTAVE_SECONDS_PER_TRAJECTORY);
    return 0;
}

const bench_suite bench_core = {"core", "one paper-mode trajectory at " DL_STR(DL_PAPER_GAMMA_RATIO)
    " to T = " DL_STR(DL_PAPER_T_MAX), run};
