/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_converge.h"
#include "dl_params.h"

#include "dl_time.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void dl_conv_config_default(dl_conv_config *c)
{
    memset(c, 0, sizeof *c);
    c->vel_starts = DL_PAPER_VEL_STARTS;
    c->diff_starts = DL_PAPER_STARTS;
    c->T_max = DL_PAPER_T_MAX;
    c->boot = DL_DEFAULT_BOOTSTRAP;
    c->level = DL_DEFAULT_LEVEL;
    c->seed = 1;
}

/* The two ensembles of one setting: velocities (paper's histogram starts)
 * and displacements with residence (the diffusion starts). */
static dl_status run_setting(const dl_model *m0, const dl_conv_setting *s,
                             const dl_conv_config *c, const double *xv, const double *xd,
                             dl_ens_result *rv, dl_ens_result *rd, dl_conv_row *row,
                             dl_err *err)
{
    dl_model m = *m0;
    /* the step is the model's parameter (the outputs' parameter lines
     * carry it); the tolerance is also the solver's copy */
    if (s->solver->caps & DL_SOLVER_STEPPED) {
        m.params.dt_TF = s->value;
    } else {
        m.solver_tol = s->value;
        m.params.solver_tolerance = s->value;
    }
    dl_ens_config e;
    dl_ens_config_default(&e, &m.params);
    e.solver = s->solver;
    e.T_max = c->T_max;
    e.threads = c->threads;
    dl_ens_config_sampling(&e, s->solver, &m);
    const double w0 = dl_clock_s(0), c0 = dl_clock_s(1);
    e.velocities = 1;
    e.disp_dT = 0.0;
    dl_status st = dl_ens_run(&e, &m, 1, xv, c->vel_starts, rv, err);
    if (st == DL_OK) {
        e.velocities = 0;
        e.disp_dT = 1.0;
        e.residence = 1;
        st = dl_ens_run(&e, &m, 1, xd, c->diff_starts, rd, err);
    }
    row->wall_s = dl_clock_s(0) - w0;
    row->cpu_s = dl_clock_s(1) - c0;
    if (st != DL_OK)
        return st;
    row->set = *s;
    row->impacts = rv->impacts + rd->impacts;
    row->snaps = rv->snaps + rd->snaps;
    row->work = rv->work + rd->work;
    row->cost = (double)row->work * ((s->solver->caps & DL_SOLVER_STEPPED) ? 1.0
                                                                          : DL_CONV_EXACT_WEIGHT);
    for (int k = 0; k < 3; k++)
        row->regime_frac[k] = (double)rd->regime_count[k] / (double)c->diff_starts;
    for (int k = 0; k < DL_STAT_COUNT; k++) {
        const dl_ens_result *r = k == DL_STAT_D ? rd : rv;
        st = dl_ens_boot_stat(r, (dl_ens_stat_kind)k, c->boot, c->level, c->seed + (unsigned)k,
                              &row->stat[k], err);
        if (st != DL_OK)
            return st;
    }
    return DL_OK;
}

dl_status dl_converge_run(const dl_model *m, const dl_conv_setting *set, size_t n, size_t ref,
                          const dl_conv_config *c, dl_conv_row *rows, dl_err *err)
{
    if (n == 0 || ref >= n)
        return dl_fail(err, DL_EINVAL, "converge: %zu settings, reference %zu", n, ref);
    if (!dl_model_paper_physics(m))
        return dl_fail(err, DL_EINVAL,
                       "converge: the study compares paper mode with its dt -> 0 limit, derived "
                       "for the paper's physics (its law and shadowing, no drag, the vertical "
                       "offset); this model has shadowing = %s and the %s law",
                       dl_shadow_name(m->shadowing), m->law ? m->law->name : "paper");
    for (size_t i = 0; i < n; i++)
        if (!(set[i].value > 0.0) || !set[i].solver)
            return dl_fail(err, DL_EINVAL, "converge: setting %zu has no solver or step", i);
    if (c->vel_starts < 2 || c->diff_starts < 2)
        return dl_fail(err, DL_EINVAL, "converge: at least 2 starts per ensemble");
    memset(rows, 0, n * sizeof *rows);
    double *xv = malloc(c->vel_starts * sizeof *xv), *xd = malloc(c->diff_starts * sizeof *xd);
    dl_ens_result *rv = calloc(n, sizeof *rv), *rd = calloc(n, sizeof *rd);
    dl_status st = DL_OK;
    if (!xv || !xd || !rv || !rd) {
        st = dl_fail(err, DL_ENOMEM, "converge: out of memory");
        goto done;
    }
    dl_starts_histogram(xv, c->vel_starts);
    dl_starts_diffusion(xd, c->diff_starts);
    for (size_t i = 0; i < n && st == DL_OK; i++) {
        if (c->progress)
            c->progress(c->progress_user, i, n);
        st = run_setting(m, &set[i], c, xv, xd, &rv[i], &rd[i], &rows[i], err);
        if (st != DL_OK)
            dl_err_prefix(err, "converge, %s at %g: ", set[i].solver->name, set[i].value);
    }
    for (size_t i = 0; i < n && st == DL_OK; i++) {
        int ok = 1;
        for (int k = 0; k < DL_STAT_COUNT && st == DL_OK; k++) {
            dl_interval *e = &rows[i].err[k];
            if (i == ref) {
                *e = (dl_interval){0.0, 0.0, 0.0, 0.0, c->level};
                continue;
            }
            const dl_ens_result *a = k == DL_STAT_D ? &rd[i] : &rv[i];
            const dl_ens_result *b = k == DL_STAT_D ? &rd[ref] : &rv[ref];
            st = dl_ens_boot_reldiff(a, b, (dl_ens_stat_kind)k, c->boot, c->level,
                                     c->seed + 100u + (unsigned)k, e, err);
            /* "within 1 %" on the headline statistics (sd, D): the whole
             * error interval inside [-1 %, +1 %], so that the ensemble
             * shows the setting's bias is below 1 % (an interval that only
             * overlaps it says the ensemble cannot tell); the kurtosis's
             * interval is too wide to decide anything */
            if (k != DL_STAT_VEL_KURT)
                ok = ok && e->lo >= -0.01 && e->hi <= 0.01;
        }
        rows[i].within_1pc = ok;
    }
done:
    for (size_t i = 0; rv && rd && i < n; i++) {
        dl_ens_result_free(&rv[i]);
        dl_ens_result_free(&rd[i]);
    }
    free(rv);
    free(rd);
    free(xv);
    free(xd);
    return st;
}

long dl_converge_fastest(const dl_conv_row *rows, size_t n, size_t ref)
{
    long best = -1;
    for (size_t i = 0; i < n; i++)
        if (i != ref && rows[i].within_1pc &&
            (best < 0 || rows[i].cost < rows[best].cost ||
             (rows[i].cost == rows[best].cost && rows[i].cpu_s < rows[best].cpu_s)))
            best = (long)i;
    return best;
}
