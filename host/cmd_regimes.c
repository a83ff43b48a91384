/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <stdlib.h>

#include "commands.h"
#include "dl_params.h"
#include "stats_cli.h"

static const char usage[] =
    "usage: droplab regimes [--gamma R | A:B:STEP] [--starts N] [--T-max T] [--tau-c T] ...\n\n"
    "Residence times near the sites x = m lambda_F/2: a stay lasts while the droplet\n"
    "remains within lambda_F/2 of its site.  A start is trapped when its longest stay\n"
    "covers >= 90% of the run, in transient confinement when its time-weighted stay\n"
    "sum(t^2)/sum(t) exceeds tau-c (default 20 T_F: stays >> 10 T_F), erratic otherwise.\n"
    "--out writes regimes.csv (one row per start), residence_times.csv and\n"
    "fig_residence_times (the distribution of the stays, log-log).";

static int run(int argc, char **argv)
{
    static const st_setup_spec spec = {"regimes", usage, DL_PAPER_STARTS, DL_PAPER_T_MAX, 0, NULL, 0, 0};
    st_job j;
    int rc = st_setup(&spec, argc, argv, &j);
    if (rc >= 0)
        return rc;
    rc = 0;
    dl_ens_result *r = calloc(j.ng, sizeof *r);
    if (!r) {
        free(r);
        outdir_abort(&j.d);
        st_job_free(&j);
        cli_error(j.o.cmd, "out of memory");
        return 1;
    }
    j.c.disp_dT = 0.0;
    j.c.residence = 1;
    rc = st_run(&j.o, "regimes", &j.c, j.m, j.ng, j.x0, (size_t)j.o.starts, r);
    if (!rc && j.o.out)
        rc = st_write_regimes(&j.o, &j.d, &j.p, r, j.ng) || st_write_residence(&j.o, &j.d, &j.p, r, j.ng) ||
             outdir_commit(&j.d, j.o.cmd);
    dl_regime_rule rule;
    dl_regime_rule_default(&rule);
    rule.tau_c = j.o.tau_c;
    if (rc) {
        outdir_abort(&j.d);
    } else {
        if (j.o.json) {
            st_json_begin();
            st_json_int("starts", j.o.starts);
            st_json_num("T_max_TF", j.o.T_max);
            st_json_str("solver", j.o.solver);
        st_json_numerics(&j.o, &j.p);
            st_json_num("tau_c_TF", j.o.tau_c);
            printf(", \"points\": [");
        } else {
            printf("regimes (%ld starts, T = %g T_F; stays near the lambda_F/2 sites; tau_c = %g T_F):\n"
                   "  gamma/gamma_F  weighted stay (T_F)  trapped  confined  erratic  regime\n",
                   j.o.starts, j.o.T_max, j.o.tau_c);
        }
        for (size_t i = 0; i < j.ng; i++) {
            double tw;
            dl_regime reg = dl_ens_regime(&r[i], &rule, &tw);
            long cnt[3] = {0, 0, 0};
            for (size_t k = 0; k < r[i].n_starts; k++)
                cnt[dl_regime_classify(&r[i].res[k], r[i].T_max, &rule)]++;
            double N = (double)r[i].n_starts;
            if (j.o.json)
                printf("%s{\"gamma_ratio\": %.6f, \"regime\": \"%s\", \"weighted_stay_TF\": %.6g, "
                       "\"fraction_trapped\": %.6g, \"fraction_confined\": %.6g, "
                       "\"fraction_erratic\": %.6g}",
                       i ? ", " : "", j.g[i], dl_regime_name(reg), tw, cnt[0] / N, cnt[1] / N,
                       cnt[2] / N);
            else
                printf("  %12.4f  %19.2f  %6.0f%%  %7.0f%%  %6.0f%%  %s\n", j.g[i], tw,
                       100.0 * cnt[0] / N, 100.0 * cnt[1] / N, 100.0 * cnt[2] / N,
                       dl_regime_name(reg));
        }
        if (j.o.json) {
            printf("]");
            st_json_end();
        } else {
            st_print_dt_note(&j.o, &j.p);
        }
        if (!j.o.json && j.o.out) {
            printf("  wrote %s/regimes.csv, residence_times.csv, fig_residence_times.{png,svg}\n",
                   j.o.out);
        }
    }
    for (size_t i = 0; i < j.ng; i++)
        dl_ens_result_free(&r[i]);
    free(r);
    st_job_free(&j);
    return rc;
}

const cli_command cmd_regimes = {"regimes", "residence times near the sites: trapped, confined or erratic", run};
