/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* droplab: the command-line tool over libdroplab. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "dl_jobs.h"
#include "dl_out.h"
#include "dl_text.h"

const cli_command *const cli_commands[] = {
    &cmd_demo,
    &cmd_params,
    &cmd_simulate,
    &cmd_scenes,
    &cmd_run,
    &cmd_bench,
    &cmd_hardware,
    &cmd_histogram,
    &cmd_converge,
    &cmd_diffusion,
    &cmd_sweep,
    &cmd_regimes,
    &cmd_figures,
    &cmd_calibrate,
    &cmd_observe,
    &cmd_compare,
    &cmd_track,
    &cmd_animate,
    &cmd_live,
    NULL,
};

static void usage(FILE *fp)
{
    fprintf(fp, "usage: droplab COMMAND [OPTIONS]   (droplab COMMAND --help for its options)\n\n"
                "A bouncing droplet on a vibrated oil bath: simulation, statistics and the\n"
                "classroom lab of Rahman, Phys. Rev. E 108, 035103 (2023).\n\ncommands:\n");
    for (int i = 0; cli_commands[i]; i++)
        fprintf(fp, "  %-10s %s\n", cli_commands[i]->name, cli_commands[i]->summary);
}

int main(int argc, char **argv)
{
    /* No setlocale(): the C locale stays in force, so every number printed
     * or parsed uses '.' whatever the user's locale. */
    dl_out_cleanup_on_signals();
    /* Under an MPI launcher rank 0 runs the command and the other ranks
     * run its ensembles' jobs (docs/cluster.md); a plain run never
     * initialises MPI. */
    dl_err err;
    int rank = dl_cluster_init(&argc, &argv, &err);
    if (rank < 0) {
        fprintf(stderr, "droplab: %s\n", err.msg);
        return 1;
    }
    if (rank > 0)
        return dl_cluster_serve();
    atexit(dl_cluster_finish);
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    const char *name = argv[1];
    if (strcmp(name, "--help") == 0 || strcmp(name, "-h") == 0 || strcmp(name, "help") == 0) {
        usage(stdout);
        return 0;
    }
    if (strcmp(name, "--version") == 0) {
        printf("droplab %s (%s)%s\n", DROPLAB_VERSION, DROPLAB_GIT,
               dl_cluster_available() ? ", MPI" : "");
        return 0;
    }
    for (int i = 0; cli_commands[i]; i++)
        if (strcmp(cli_commands[i]->name, name) == 0)
            return cli_commands[i]->run(argc - 1, argv + 1);
    fprintf(stderr, "droplab: unknown command '%s'\n", name);
    usage(stderr);
    return 2;
}
