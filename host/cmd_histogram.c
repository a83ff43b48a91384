/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "dl_params.h"
#include "stats_cli.h"

static const char usage[] =
    "usage: droplab histogram [--gamma R] [--starts N] [--T-max T] [--out DIR] [--json] ...\n\n"
    "The velocity distribution of the paper: N starts x0 = k/(N+1), k = 1..N (default\n"
    DL_STR(DL_PAPER_VEL_STARTS) ", i.e. k/" DL_STR(DL_PAPER_STARTS) "), each run to T (default "
        DL_STR(DL_PAPER_T_MAX) " T_F); the position sampled every 1/30 s\n"
    "(paper mode: at the first in-flight step after each boundary, exact zeros dropped),\n"
    "velocities in cm/s; the fitted normal, skewness, excess kurtosis, Jarque-Bera.\n"
    "--out writes velocity_histogram.csv, fig_velocity_histogram and fig_log_density.";

static int run(int argc, char **argv)
{
    static const st_setup_spec spec = {"histogram", usage, DL_PAPER_VEL_STARTS,
        DL_PAPER_T_MAX, 1, NULL, 0, 1};
    st_job j;
    int rc = st_setup(&spec, argc, argv, &j);
    if (rc >= 0)
        return rc;
    rc = 0;
    j.c.velocities = 1;
    dl_ens_config_sampling(&j.c, j.c.solver, &j.m[0]);
    j.c.disp_dT = 0.0;
    dl_ens_result r;
    st_velocity v;
    rc = st_run(&j.o, "histogram", &j.c, j.m, 1, j.x0, (size_t)j.o.starts, &r);
    if (!rc)
        rc = st_velocity_stats(&j.o, &r, &v);
    if (!rc && j.o.out)
        rc = st_write_velocity(&j.o, &j.d, &j.p, &r, &v) || outdir_commit(&j.d, j.o.cmd);
    if (rc) {
        outdir_abort(&j.d);
    } else if (j.o.json) {
        st_json_begin();
        st_json_num("gamma_ratio", r.gamma_ratio);
        st_json_int("starts", (long)r.n_starts);
        st_json_num("T_max_TF", j.o.T_max);
        st_json_str("solver", j.o.solver);
        st_json_numerics(&j.o, &j.p);
        st_json_int("velocity_samples", v.s.n);
        st_json_int("velocity_zeros_dropped", r.vel_zeros);
        st_json_velocity(&v);
        st_json_num("confidence_level", j.o.level);
        st_json_int("impacts", r.impacts);
        st_json_end();
    } else {
        st_print_velocity(&r, &v, j.o.level);
        st_print_dt_note(&j.o, &j.p);
        if (j.o.out)
            printf("  wrote %s/velocity_histogram.csv, fig_velocity_histogram.{png,svg}, "
                   "fig_log_density.{png,svg}\n", j.o.out);
    }
    dl_ens_result_free(&r);
    st_job_free(&j);
    return rc;
}

const cli_command cmd_histogram = {"histogram", "velocity distribution of many starts, fitted normal", run};
