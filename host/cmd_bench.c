/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <getopt.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "commands.h"
#include "dl_sim.h"

/* Benchmarks: wall time of paper-mode trajectories (the paper's
 * gamma/gamma_F = 1.047, T = 80), against the author's code (about 1.8 s per
 * trajectory under GNU Octave on this kind of machine). */

#define OCTAVE_SECONDS_PER_TRAJECTORY 1.8

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int run(int argc, char **argv)
{
    static const struct option opts[] = {{"json", no_argument, 0, 'j'},
                                         {"starts", required_argument, 0, 'n'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    int json = 0, c;
    long starts = 300;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'j': json = 1; break;
        case 'n':
            if (cli_long("bench", "--starts", optarg, 1, 100000, &starts))
                return 2;
            break;
        case 'h':
            printf("usage: droplab bench [--starts N] [--json]\n\n"
                   "Times paper-mode trajectories at gamma/gamma_F = 1.047 to T = 80 from\n"
                   "x0 = k/N, k = 0..N-1 (default N = 300), on one core.\n");
            return 0;
        default: return 2;
        }
    }
    dl_params p;
    dl_params_default(&p);
    dl_model m;
    dl_err err;
    if (dl_model_init(&m, &p, &err) != DL_OK) {
        cli_error("bench", "%s", err.msg);
        return 1;
    }
    const double T_max = 80.0;
    dl_time T_end = dl_time_make(T_max);
    long impacts = 0, snaps = 0;
    cli_progress pg;
    cli_progress_start(&pg, "bench", (double)starts);
    double t0 = now_s();
    for (long k = 0; k < starts; k++) {
        dl_sim s;
        dl_event ev;
        dl_sim_start(&s, &m, &dl_solver_paper, (double)k / (double)starts, dl_time_make(0.0));
        while (dl_sim_next(&s, &ev, &err) == DL_OK && dl_time_cmp(ev.state.T, T_end) <= 0) {
            impacts += ev.kind != DL_EV_SNAP;
            snaps += ev.kind == DL_EV_SNAP;
        }
        cli_progress_update(&pg, (double)(k + 1));
    }
    double wall = now_s() - t0;
    cli_progress_end(&pg);
    double per_traj = wall / (double)starts;
    double ns_per_impact = 1e9 * wall / (double)impacts;
    double speedup = OCTAVE_SECONDS_PER_TRAJECTORY / per_traj;
    if (json) {
        printf("{\"benchmark\": \"paper_trajectory\", \"gamma_ratio\": %g, \"T_max_TF\": %g, "
               "\"starts\": %ld, \"impacts\": %ld, \"snaps\": %ld, \"wall_s\": %.6f, "
               "\"ms_per_trajectory\": %.6f, \"ns_per_impact\": %.1f, "
               "\"speedup_vs_octave\": %.1f}\n",
               p.gamma_ratio, T_max, starts, impacts, snaps, wall, 1e3 * per_traj,
               ns_per_impact, speedup);
    } else {
        printf("paper mode, gamma/gamma_F = %g, T = %g, %ld starts, one core\n", p.gamma_ratio,
               T_max, starts);
        printf("  %-28s %ld (%ld)\n", "impacts (snaps)", impacts, snaps);
        printf("  %-28s %.3f ms\n", "time per trajectory", 1e3 * per_traj);
        printf("  %-28s %.0f ns\n", "time per impact", ns_per_impact);
        printf("  %-28s %.0fx (author's code: %.1f s per trajectory; target >= 200x)\n",
               "speed-up over GNU Octave", speedup, OCTAVE_SECONDS_PER_TRAJECTORY);
    }
    return 0;
}

const dl_command cmd_bench = {"bench", "benchmarks: cost of the simulation", run};
