/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <math.h>
#include <stdlib.h>

#include "commands.h"
#include "dl_params.h"
#include "stats_cli.h"

static const char usage[] =
    "usage: droplab sweep [--gamma A:B:STEP] [--starts N] [--T-max T] [--out DIR] [--json] ...\n\n"
    "D against forcing: for every gamma/gamma_F of the range (default the paper's\n"
    DL_PAPER_SWEEP ", 48 values), N starts x0 = k/N (default " DL_STR(DL_PAPER_STARTS)
        ") to T (default " DL_STR(DL_PAPER_T_MAX) "),\n"
    "all in parallel; D with its bootstrap interval.  --out writes sweep.csv and\n"
    "fig_D_vs_forcing (D against sqrt(gamma/gamma_F - 1)).";

static int run(int argc, char **argv)
{
    static const st_setup_spec spec = {"sweep", usage, DL_PAPER_STARTS, DL_PAPER_T_MAX, 0,
        DL_PAPER_SWEEP, 1, 0};
    st_job j;
    int rc = st_setup(&spec, argc, argv, &j);
    if (rc >= 0)
        return rc;
    rc = 0;
    dl_ens_result *r = calloc(j.ng, sizeof *r);
    st_diff *df = calloc(j.ng, sizeof *df);
    if (!r || !df) {
        free(r);
        free(df);
        outdir_abort(&j.d);
        st_job_free(&j);
        cli_error(j.o.cmd, "out of memory");
        return 1;
    }
    j.c.disp_dT = j.o.disp_dT;
    rc = st_run(&j.o, "sweep", &j.c, j.m, j.ng, j.x0, (size_t)j.o.starts, r);
    for (size_t i = 0; !rc && i < j.ng; i++)
        rc = st_diffusion_stats(&j.o, &r[i], &df[i]);
    if (!rc && j.o.out)
        rc = st_write_sweep(&j.o, &j.d, &j.p, r, df, j.ng, NULL) || outdir_commit(&j.d, j.o.cmd);
    if (rc) {
        outdir_abort(&j.d);
    } else if (j.o.json) {
        st_json_begin();
        st_json_int("starts", j.o.starts);
        st_json_num("T_max_TF", j.o.T_max);
        st_json_str("solver", j.o.solver);
        st_json_numerics(&j.o, &j.p);
        st_json_str("convention", j.o.conv == DL_DCONV_PAPER ? "paper" : "code");
        st_json_num("confidence_level", j.o.level);
        printf(", \"points\": [");
        for (size_t i = 0; i < j.ng; i++)
            printf("%s{\"gamma_ratio\": %.6f, \"D_lambda2_per_TF\": %.8g, \"D_lo_lambda2_per_TF\": "
                   "%.8g, \"D_hi_lambda2_per_TF\": %.8g}",
                   i ? ", " : "", j.g[i], df[i].D[j.o.conv], df[i].ci[j.o.conv].lo, df[i].ci[j.o.conv].hi);
        printf("]");
        st_json_end();
    } else {
        printf("D against forcing (%ld starts, T = %g T_F, %s convention, lambda_F^2/T_F):\n",
               j.o.starts, j.o.T_max, j.o.conv == DL_DCONV_PAPER ? "paper" : "code");
        printf("  gamma/gamma_F  sqrt(g-1)        D      [%2.0f%% interval]\n", 100.0 * j.o.level);
        for (size_t i = 0; i < j.ng; i++)
            printf("  %12.4f  %9.4f  %9.5f  [%.5f, %.5f]\n", j.g[i], sqrt(fmax(j.g[i] - 1.0, 0.0)),
                   df[i].D[j.o.conv], df[i].ci[j.o.conv].lo, df[i].ci[j.o.conv].hi);
        st_print_dt_note(&j.o, &j.p);
        if (j.o.out)
            printf("  wrote %s/sweep.csv, fig_D_vs_forcing.{png,svg}\n", j.o.out);
    }
    for (size_t i = 0; i < j.ng; i++)
        dl_ens_result_free(&r[i]);
    free(r);
    free(df);
    st_job_free(&j);
    return rc;
}

const cli_command cmd_sweep = {"sweep", "D against gamma/gamma_F over a range, in parallel", run};
