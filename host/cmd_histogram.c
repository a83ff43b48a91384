/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "stats_cli.h"

static const char usage[] =
    "usage: droplab histogram [--gamma R] [--starts N] [--T-max T] [--out DIR] [--json] ...\n\n"
    "The velocity distribution of the paper: N starts x0 = k/(N+1), k = 1..N (default\n"
    "299, i.e. k/300), each run to T (default 80 T_F); the position sampled every 1/30 s\n"
    "(paper mode: at the first in-flight step after each boundary, exact zeros dropped),\n"
    "velocities in cm/s; the fitted normal, skewness, excess kurtosis, Jarque-Bera.\n"
    "--out writes velocity_histogram.csv, fig_velocity_histogram and fig_log_density.";

static int run(int argc, char **argv)
{
    st_opts o;
    int rc = st_parse(&o, "histogram", usage, argc, argv);
    if (rc)
        return rc == 1 ? 0 : 2;
    if (o.sweep || o.sweep_starts) {
        cli_error("histogram", "--sweep and --sweep-starts belong to droplab figures");
        return 2;
    }
    if (!o.starts)
        o.starts = 299;
    if (!o.T_max)
        o.T_max = 80.0;
    double *g;
    size_t ng;
    if ((rc = st_gamma_list(o.cmd, o.gamma, st_lab_gamma(&o), &g, &ng)))
        return rc;
    if (ng != 1) {
        free(g);
        cli_error(o.cmd, "--gamma: one value expected (droplab sweep takes ranges)");
        return 2;
    }
    dl_params p;
    dl_model *m = NULL;
    if ((rc = st_models(&o, g, 1, &p, &m))) {
        free(g);
        return rc;
    }
    outdir d = {0};
    double *x0 = malloc((size_t)o.starts * sizeof *x0);
    if (!x0 || (o.out && outdir_open(&d, o.cmd, o.out))) {
        free(x0);
        free(m);
        free(g);
        return 1;
    }
    dl_starts_histogram(x0, (size_t)o.starts);
    dl_ens_config c;
    dl_ens_config_default(&c, &p);
    c.solver = dl_solver_find(o.solver);
    c.T_max = o.T_max;
    c.velocities = 1;
    c.paper_sampling = strcmp(o.solver, "paper") == 0;
    c.disp_dT = 0.0;
    dl_ens_result r;
    st_velocity v;
    rc = st_run(&o, "histogram", &c, m, 1, x0, (size_t)o.starts, &r);
    if (!rc)
        rc = st_velocity_stats(&o, &r, &v);
    if (!rc && o.out)
        rc = st_write_velocity(&o, &d, &p, &r, &v) || outdir_commit(&d, o.cmd);
    if (rc) {
        outdir_abort(&d);
    } else if (o.json) {
        json_begin();
        json_num("gamma_ratio", r.gamma_ratio);
        json_int("starts", (long)r.n_starts);
        json_num("T_max_TF", o.T_max);
        json_str("solver", o.solver);
        json_int("velocity_samples", v.s.n);
        json_int("velocity_zeros_dropped", r.vel_zeros);
        json_num("velocity_mean_cm_s", v.s.mean);
        json_num("velocity_mean_lo_cm_s", v.mean_ci.lo);
        json_num("velocity_mean_hi_cm_s", v.mean_ci.hi);
        json_num("velocity_std_cm_s", v.s.sd);
        json_num("velocity_std_lo_cm_s", v.sd_ci.lo);
        json_num("velocity_std_hi_cm_s", v.sd_ci.hi);
        json_num("velocity_skewness", v.s.skewness);
        json_num("velocity_excess_kurtosis", v.s.kurtosis);
        json_num("jarque_bera", v.s.jb);
        json_num("jarque_bera_p", v.s.jb_p);
        json_num("confidence_level", o.level);
        json_int("impacts", r.impacts);
        json_end();
    } else {
        st_print_velocity(&r, &v, o.level);
        if (o.out)
            printf("  wrote %s/velocity_histogram.csv, fig_velocity_histogram.{png,svg}, "
                   "fig_log_density.{png,svg}\n", o.out);
    }
    dl_ens_result_free(&r);
    free(x0);
    free(m);
    free(g);
    return rc;
}

const dl_command cmd_histogram = {"histogram", "velocity distribution of many starts, fitted normal", run};
