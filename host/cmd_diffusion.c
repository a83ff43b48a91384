/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <stdlib.h>

#include "commands.h"
#include "stats_cli.h"

static const char usage[] =
    "usage: droplab diffusion [--gamma R] [--starts N] [--T-max T] [--dT T] [--out DIR] [--json] ...\n\n"
    "The diffusivity d(T) = (T_F/lambda_F^2) sigma^2(T)/(2T) of N starts x0 = k/N,\n"
    "k = 0..N-1 (default 300), for every sample time T = dT, 2 dT, ... up to T-max in one\n"
    "pass, and D = the mean of d over the last 20 sample times, in the paper's\n"
    "convention (ensemble variance, N - 1) and the author's code's (mean square over N,\n"
    "position at the last impact before T); bootstrap intervals over the starts.\n"
    "--out writes diffusion.csv, dispersion.csv, fig_diffusion and fig_dispersion.";

static int run(int argc, char **argv)
{
    st_opts o;
    int rc = st_parse(&o, "diffusion", usage, argc, argv);
    if (rc)
        return rc == 1 ? 0 : 2;
    if (o.sweep || o.sweep_starts) {
        cli_error("diffusion", "--sweep and --sweep-starts belong to droplab figures");
        return 2;
    }
    if (!o.starts)
        o.starts = 300;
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
    if (o.disp_dT > o.T_max) {
        free(g);
        cli_error(o.cmd, "--dT %g: allowed up to --T-max %g", o.disp_dT, o.T_max);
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
    dl_starts_diffusion(x0, (size_t)o.starts);
    dl_ens_config c;
    dl_ens_config_default(&c, &p);
    c.solver = dl_solver_find(o.solver);
    c.T_max = o.T_max;
    c.disp_dT = o.disp_dT;
    c.keep_paths = o.out != NULL;
    dl_ens_result r;
    st_diff df;
    rc = st_run(&o, "diffusion", &c, m, 1, x0, (size_t)o.starts, &r);
    if (!rc)
        rc = st_diffusion_stats(&o, &r, &df);
    if (!rc && o.out)
        rc = st_write_diffusion(&o, &d, &p, &r, &df) || st_write_dispersion(&o, &d, &p, &r) ||
             outdir_commit(&d, o.cmd);
    if (rc) {
        outdir_abort(&d);
    } else if (o.json) {
        double k = p.wavelength_mm * p.wavelength_mm * p.frequency_hz / 2.0;
        json_begin();
        json_num("gamma_ratio", r.gamma_ratio);
        json_int("starts", (long)r.n_starts);
        json_num("T_max_TF", o.T_max);
        json_num("dT_TF", o.disp_dT);
        json_str("solver", o.solver);
        json_str("convention", o.conv == DL_DCONV_PAPER ? "paper" : "code");
        json_num("D_lambda2_per_TF", df.D[o.conv]);
        json_num("D_lo_lambda2_per_TF", df.ci[o.conv].lo);
        json_num("D_hi_lambda2_per_TF", df.ci[o.conv].hi);
        json_num("D_paper_lambda2_per_TF", df.D[0]);
        json_num("D_code_lambda2_per_TF", df.D[1]);
        json_num("D_mm2_per_s", df.D[o.conv] * k);
        json_num("d_last_lambda2_per_TF", dl_diffusion_d(&r.diff, (dl_dconv)o.conv, r.diff.K - 1));
        json_num("confidence_level", o.level);
        json_int("tail_samples", (long)r.tail);
        json_end();
    } else {
        st_print_diffusion(&o, &p, &r, &df);
        if (o.out)
            printf("  wrote %s/diffusion.csv, dispersion.csv, fig_diffusion.{png,svg}, "
                   "fig_dispersion.{png,svg}\n", o.out);
    }
    dl_ens_result_free(&r);
    free(x0);
    free(m);
    free(g);
    return rc;
}

const dl_command cmd_diffusion = {"diffusion", "d(T) for all T in one pass and D, with intervals", run};
