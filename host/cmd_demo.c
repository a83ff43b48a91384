/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "commands.h"
#include "dl_params.h"
#include "stats_cli.h"

/* The embedded default run: the erratic regime at gamma/gamma_F = 1.047 in
 * paper mode, with the paper's 299/300 starts to T = 80: velocity mean and
 * spread, D and the regime, and the figures in out/demo/ (the D(gamma)
 * figure from a coarser sweep than the paper's, 24 values x 100 starts, to
 * stay fast: fine enough for its peak and dip). */

static const char usage[] =
    "usage: droplab demo [--out DIR] [--threads N] [--json]\n\n"
    "Runs the default scene (gamma/gamma_F = " DL_STR(DL_PAPER_GAMMA_RATIO) ", paper mode, "
        DL_STR(DL_PAPER_VEL_STARTS) " starts for the\n"
    "velocities and " DL_STR(DL_PAPER_STARTS) " for the diffusion, T = " DL_STR(DL_PAPER_T_MAX)
        " T_F), prints the velocity mean and\n"
    "spread, D and the regime, and writes the figures into DIR (default out/demo).";

static int run(int argc, char **argv)
{
    st_opts o;
    int rc = st_parse(&o, "demo", usage, argc, argv);
    if (rc)
        return rc == 1 ? 0 : 2;
    if (o.gamma || o.starts || o.T_max > 0.0 || o.lab || o.sweep) {
        cli_error("demo", "the demo runs its embedded defaults: use droplab figures to change them");
        return 2;
    }
    return st_figures(&o, 1);
}

const cli_command cmd_demo = {"demo", "the default run: erratic regime, statistics and figures", run};
