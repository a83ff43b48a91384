/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <math.h>
#include <stdlib.h>

#include "commands.h"
#include "stats_cli.h"

static const char usage[] =
    "usage: droplab sweep [--gamma A:B:STEP] [--starts N] [--T-max T] [--out DIR] [--json] ...\n\n"
    "D against forcing: for every gamma/gamma_F of the range (default the paper's\n"
    "1.000:1.047:0.001, 48 values), N starts x0 = k/N (default 300) to T (default 80),\n"
    "all in parallel; D with its bootstrap interval.  --out writes sweep.csv and\n"
    "fig_D_vs_forcing (D against sqrt(gamma/gamma_F - 1)).";

static int run(int argc, char **argv)
{
    st_opts o;
    int rc = st_parse(&o, "sweep", usage, argc, argv);
    if (rc)
        return rc == 1 ? 0 : 2;
    if (o.sweep || o.sweep_starts) {
        cli_error("sweep", "--sweep and --sweep-starts belong to droplab figures (use --gamma)");
        return 2;
    }
    if (!o.starts)
        o.starts = 300;
    if (!o.T_max)
        o.T_max = 80.0;
    if (o.disp_dT > o.T_max) {
        cli_error(o.cmd, "--dT %g: allowed up to --T-max %g", o.disp_dT, o.T_max);
        return 2;
    }
    double *g;
    size_t ng;
    if ((rc = st_gamma_list(o.cmd, o.gamma ? o.gamma : "1.000:1.047:0.001", 1.047, &g, &ng)))
        return rc;
    dl_params p;
    dl_model *m = NULL;
    if ((rc = st_models(&o, g, ng, &p, &m))) {
        free(g);
        return rc;
    }
    outdir d = {0};
    double *x0 = malloc((size_t)o.starts * sizeof *x0);
    dl_ens_result *r = calloc(ng, sizeof *r);
    st_diff *df = calloc(ng, sizeof *df);
    if (!x0 || !r || !df || (o.out && outdir_open(&d, o.cmd, o.out))) {
        free(x0);
        free(r);
        free(df);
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
    rc = st_run(&o, "sweep", &c, m, ng, x0, (size_t)o.starts, r);
    for (size_t i = 0; !rc && i < ng; i++)
        rc = st_diffusion_stats(&o, &r[i], &df[i]);
    if (!rc && o.out)
        rc = st_write_sweep(&o, &d, &p, r, df, ng) || outdir_commit(&d, o.cmd);
    if (rc) {
        outdir_abort(&d);
    } else if (o.json) {
        json_begin();
        json_int("starts", o.starts);
        json_num("T_max_TF", o.T_max);
        json_str("solver", o.solver);
        json_str("convention", o.conv == DL_DCONV_PAPER ? "paper" : "code");
        json_num("confidence_level", o.level);
        printf(", \"points\": [");
        for (size_t i = 0; i < ng; i++)
            printf("%s{\"gamma_ratio\": %.6f, \"D_lambda2_per_TF\": %.8g, \"D_lo_lambda2_per_TF\": "
                   "%.8g, \"D_hi_lambda2_per_TF\": %.8g}",
                   i ? ", " : "", g[i], df[i].D[o.conv], df[i].ci[o.conv].lo, df[i].ci[o.conv].hi);
        printf("]");
        json_end();
    } else {
        printf("D against forcing (%ld starts, T = %g T_F, %s convention, lambda_F^2/T_F):\n",
               o.starts, o.T_max, o.conv == DL_DCONV_PAPER ? "paper" : "code");
        printf("  gamma/gamma_F  sqrt(g-1)        D      [%2.0f%% interval]\n", 100.0 * o.level);
        for (size_t i = 0; i < ng; i++)
            printf("  %12.4f  %9.4f  %9.5f  [%.5f, %.5f]\n", g[i], sqrt(fmax(g[i] - 1.0, 0.0)),
                   df[i].D[o.conv], df[i].ci[o.conv].lo, df[i].ci[o.conv].hi);
        if (o.out)
            printf("  wrote %s/sweep.csv, fig_D_vs_forcing.{png,svg}\n", o.out);
    }
    for (size_t i = 0; i < ng; i++)
        dl_ens_result_free(&r[i]);
    free(r);
    free(df);
    free(x0);
    free(m);
    free(g);
    return rc;
}

const dl_command cmd_sweep = {"sweep", "D against gamma/gamma_F over a range, in parallel", run};
