/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <getopt.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "bench.h"
#include "dl_time.h"
#include "dl_params.h"
#include "commands.h"
#include "scene_cli.h"
#include "stats_cli.h"

#include <errno.h>

static const bench_suite *const suites[] = {
    &bench_core,
    &bench_scenes,
    &bench_solver,
    &bench_ensemble,
    &bench_converge,
    &bench_track,
    NULL,
};

double bench_now_s(void) { return dl_clock_s(0); }

double bench_cpu_s(void) { return dl_clock_s(1); }

int bench_default_model(dl_model *m)
{
    /* the defaults' scene, as simulate builds it without options */
    const cli_physics none = {0};
    dl_scene sc;
    const dl_solver *solver;
    return cli_model("bench", &none, &sc, m, &solver) ? 1 : 0;
}

static void help(void)
{
    printf("usage: droplab bench [--suite NAME] [--json] [--quick] [--out DIR]\n\n"
           "Runs the benchmark suites (all by default) and prints their tables.\n\n"
           "  --suite NAME     run one suite only\n"
           "  --json           one JSON object per suite on standard output\n"
           "  --quick          smaller sizes (a smoke run, not a measurement)\n"
           "  --out DIR        write CSV (and figures) of the results into DIR\n\nsuites:\n");
    for (int i = 0; suites[i]; i++)
        printf("  %-12s %s\n", suites[i]->name, suites[i]->summary);
}

static int run(int argc, char **argv)
{
    static const struct option opts[] = {{"json", no_argument, 0, 'j'},
                                         {"quick", no_argument, 0, 'q'},
                                         {"suite", required_argument, 0, 's'},
                                         {"out", required_argument, 0, 'o'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    bench_opts o = {0, 0, NULL};
    const char *only = NULL;
    int c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'j': o.json = 1; break;
        case 'q': o.quick = 1; break;
        case 's': only = optarg; break;
        case 'o': o.out = optarg; break;
        case 'h': help(); return 0;
        default: return cli_usage_error(argv[0]);
        }
    }
    if (optind < argc) {
        cli_error("bench", "unexpected argument '%s'", argv[optind]);
        return 2;
    }
    if (o.out && st_mkdir_p(o.out) != 0) {
        cli_error("bench", "--out %s: cannot create the folder: %s", o.out, strerror(errno));
        return 1;
    }
    int found = 0, rc = 0;
    for (int i = 0; suites[i]; i++) {
        if (only && strcmp(only, suites[i]->name) != 0)
            continue;
        found = 1;
        if (suites[i]->run(&o) != 0)
            rc = 1;
    }
    if (!found) {
        cli_error("bench", "--suite: unknown suite '%s' (droplab bench --help lists them)", only);
        return 2;
    }
    return rc;
}

const cli_command cmd_bench = {"bench", "benchmarks: cost and accuracy of the simulation", run};
