/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <stdlib.h>

#include "commands.h"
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
    st_opts o;
    int rc = st_parse(&o, "regimes", usage, argc, argv);
    if (rc)
        return rc == 1 ? 0 : 2;
    if (o.sweep || o.sweep_starts) {
        cli_error("regimes", "--sweep and --sweep-starts belong to droplab figures");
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
    dl_params p;
    dl_model *m = NULL;
    if ((rc = st_models(&o, g, ng, &p, &m))) {
        free(g);
        return rc;
    }
    outdir d = {0};
    double *x0 = malloc((size_t)o.starts * sizeof *x0);
    dl_ens_result *r = calloc(ng, sizeof *r);
    if (!x0 || !r || (o.out && outdir_open(&d, o.cmd, o.out))) {
        free(x0);
        free(r);
        free(m);
        free(g);
        return 1;
    }
    dl_starts_diffusion(x0, (size_t)o.starts);
    dl_ens_config c;
    dl_ens_config_default(&c, &p);
    c.solver = dl_solver_find(o.solver);
    c.T_max = o.T_max;
    c.disp_dT = 0.0;
    c.residence = 1;
    rc = st_run(&o, "regimes", &c, m, ng, x0, (size_t)o.starts, r);
    if (!rc && o.out)
        rc = st_write_regimes(&o, &d, &p, r, ng) || st_write_residence(&o, &d, &p, r, ng) ||
             outdir_commit(&d, o.cmd);
    dl_regime_rule rule;
    dl_regime_rule_default(&rule);
    rule.tau_c = o.tau_c;
    if (rc) {
        outdir_abort(&d);
    } else {
        if (o.json) {
            json_begin();
            json_int("starts", o.starts);
            json_num("T_max_TF", o.T_max);
            json_str("solver", o.solver);
            json_num("tau_c_TF", o.tau_c);
            printf(", \"points\": [");
        } else {
            printf("regimes (%ld starts, T = %g T_F; stays near the lambda_F/2 sites; tau_c = %g T_F):\n"
                   "  gamma/gamma_F  weighted stay (T_F)  trapped  confined  erratic  regime\n",
                   o.starts, o.T_max, o.tau_c);
        }
        for (size_t i = 0; i < ng; i++) {
            double tw;
            dl_regime reg = dl_ens_regime(&r[i], &rule, &tw);
            long cnt[3] = {0, 0, 0};
            for (size_t k = 0; k < r[i].n_starts; k++)
                cnt[dl_regime_classify(&r[i].res[k], r[i].T_max, &rule)]++;
            double N = (double)r[i].n_starts;
            if (o.json)
                printf("%s{\"gamma_ratio\": %.6f, \"regime\": \"%s\", \"weighted_stay_TF\": %.6g, "
                       "\"fraction_trapped\": %.6g, \"fraction_confined\": %.6g, "
                       "\"fraction_erratic\": %.6g}",
                       i ? ", " : "", g[i], dl_regime_name(reg), tw, cnt[0] / N, cnt[1] / N,
                       cnt[2] / N);
            else
                printf("  %12.4f  %19.2f  %6.0f%%  %7.0f%%  %6.0f%%  %s\n", g[i], tw,
                       100.0 * cnt[0] / N, 100.0 * cnt[1] / N, 100.0 * cnt[2] / N,
                       dl_regime_name(reg));
        }
        if (o.json) {
            printf("]");
            json_end();
        } else if (o.out) {
            printf("  wrote %s/regimes.csv, residence_times.csv, fig_residence_times.{png,svg}\n",
                   o.out);
        }
    }
    for (size_t i = 0; i < ng; i++)
        dl_ens_result_free(&r[i]);
    free(r);
    free(x0);
    free(m);
    free(g);
    return rc;
}

const dl_command cmd_regimes = {"regimes", "residence times near the sites: trapped, confined or erratic", run};
