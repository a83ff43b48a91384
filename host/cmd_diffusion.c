/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <stdlib.h>

#include "commands.h"
#include "dl_params.h"
#include "stats_cli.h"

static const char usage[] =
    "usage: droplab diffusion [--gamma R] [--starts N] [--T-max T] [--dT T] [--out DIR] [--json] ...\n\n"
    "The diffusivity d(T) = (T_F/lambda_F^2) sigma^2(T)/(2T) of N starts x0 = k/N,\n"
    "k = 0..N-1 (default " DL_STR(DL_PAPER_STARTS)
        "), for every sample time T = dT, 2 dT, ... up to T-max in one\n"
    "pass, and D = the mean of d over the last 20 sample times, in the paper's\n"
    "convention (ensemble variance, N - 1) and the author's code's (mean square over N,\n"
    "position at the last impact before T); bootstrap intervals over the starts.\n"
    "--out writes diffusion.csv, dispersion.csv, fig_diffusion and fig_dispersion.";

static int run(int argc, char **argv)
{
    static const st_setup_spec spec = {"diffusion", usage, DL_PAPER_STARTS,
        DL_PAPER_T_MAX, 1, NULL, 1, 0};
    st_job j;
    int rc = st_setup(&spec, argc, argv, &j);
    if (rc >= 0)
        return rc;
    rc = 0;
    j.c.disp_dT = j.o.disp_dT;
    j.c.keep_paths = j.o.out != NULL;
    dl_ens_result r;
    st_diff df;
    rc = st_run(&j.o, "diffusion", &j.c, j.m, 1, j.x0, (size_t)j.o.starts, &r);
    if (!rc)
        rc = st_diffusion_stats(&j.o, &r, &df);
    if (!rc && j.o.out)
        rc = st_write_diffusion(&j.o, &j.d, &j.p, &r, &df) || st_write_dispersion(&j.o, &j.d, &j.p, &r) ||
             outdir_commit(&j.d, j.o.cmd);
    if (rc) {
        outdir_abort(&j.d);
    } else if (j.o.json) {
        st_json_begin();
        st_json_num("gamma_ratio", r.gamma_ratio);
        st_json_int("starts", (long)r.n_starts);
        st_json_num("T_max_TF", j.o.T_max);
        st_json_num("dT_TF", j.o.disp_dT);
        st_json_str("solver", j.o.solver);
        st_json_numerics(&j.o, &j.p);
        st_json_str("convention", j.o.conv == DL_DCONV_PAPER ? "paper" : "code");
        st_json_diffusion(&df, j.o.conv);
        st_json_num("D_paper_lambda2_per_TF", df.D[0]);
        st_json_num("D_code_lambda2_per_TF", df.D[1]);
        st_json_num("D_mm2_per_s", dl_D_to_mm2_s(&j.p, df.D[j.o.conv]));
        st_json_num("d_last_lambda2_per_TF", dl_diffusion_d(&r.diff, (dl_dconv)j.o.conv, r.diff.K - 1));
        st_json_num("confidence_level", j.o.level);
        st_json_int("tail_samples", (long)r.tail);
        st_json_end();
    } else {
        st_print_diffusion(&j.o, &j.p, &r, &df);
        st_print_dt_note(&j.o, &j.p);
        if (j.o.out)
            printf("  wrote %s/diffusion.csv, dispersion.csv, fig_diffusion.{png,svg}, "
                   "fig_dispersion.{png,svg}\n", j.o.out);
    }
    dl_ens_result_free(&r);
    st_job_free(&j);
    return rc;
}

const cli_command cmd_diffusion = {"diffusion", "d(T) for all T in one pass and D, with intervals", run};
