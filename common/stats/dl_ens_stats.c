/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* What an ensemble's result gives (dl_ensemble.h): bootstrap intervals over
 * its starts, the statistics a convergence study compares, its regime. */
#include "dl_ensemble.h"

#include <math.h>
#include <stddef.h>

/* ---- bootstrap over starts ----------------------------------------------- */

typedef struct vel_boot {
    const dl_ens_result *r;
    int want_sd;
} vel_boot;

static double vel_stat(void *user, const size_t *idx, size_t n)
{
    const vel_boot *b = user;
    dl_moments m;
    dl_moments_init(&m);
    for (size_t i = 0; i < n; i++)
        dl_moments_merge(&m, &b->r->vel_start[idx[i]]);
    if (!b->want_sd)
        return m.n > 0.0 ? m.mean : nan("");
    return m.n > 1.0 ? sqrt(m.M2 / (m.n - 1.0)) : nan("");
}

dl_status dl_ens_boot_velocity_sd(const dl_ens_result *r, long reps, double level,
                                  unsigned long seed, dl_interval *out, dl_err *err)
{
    if (!r->vel_start)
        return dl_fail(err, DL_EINVAL, "bootstrap: no velocities were collected");
    vel_boot b = {r, 1};
    return dl_bootstrap(r->n_starts, vel_stat, &b, reps, level, seed, out, err);
}

dl_status dl_ens_boot_velocity_mean(const dl_ens_result *r, long reps, double level,
                                    unsigned long seed, dl_interval *out, dl_err *err)
{
    if (!r->vel_start)
        return dl_fail(err, DL_EINVAL, "bootstrap: no velocities were collected");
    vel_boot b = {r, 0};
    return dl_bootstrap(r->n_starts, vel_stat, &b, reps, level, seed, out, err);
}

typedef struct D_boot {
    const dl_ens_result *r;
    dl_dconv c;
} D_boot;

static double D_stat(void *user, const size_t *idx, size_t n)
{
    const D_boot *b = user;
    const dl_ens_result *r = b->r;
    return dl_D_from_tail(b->c == DL_DCONV_PAPER ? r->tail_disp : r->tail_disp_code, r->tail,
                          idx, n, r->diff.T + (r->diff.K - r->tail), r->tail, b->c);
}

dl_status dl_ens_boot_D(const dl_ens_result *r, dl_dconv c, long reps, double level,
                        unsigned long seed, dl_interval *out, dl_err *err)
{
    if (!r->tail_disp)
        return dl_fail(err, DL_EINVAL, "bootstrap: no displacements were collected");
    D_boot b = {r, c};
    return dl_bootstrap(r->n_starts, D_stat, &b, reps, level, seed, out, err);
}

const char *dl_ens_stat_name(dl_ens_stat_kind k)
{
    static const char *const names[] = {"velocity_sd_cm_per_s", "velocity_excess_kurtosis",
                                        "D_lambda2_per_TF"};
    return (unsigned)k < DL_STAT_COUNT ? names[k] : "?";
}

double dl_ens_stat(const dl_ens_result *r, dl_ens_stat_kind k, const size_t *idx, size_t n)
{
    if (k == DL_STAT_D)
        return r->tail_disp ? dl_D_from_tail(r->tail_disp, r->tail, idx, n,
                                             r->diff.T + (r->diff.K - r->tail), r->tail,
                                             DL_DCONV_PAPER)
                            : nan("");
    if (!r->vel_start)
        return nan("");
    dl_moments m;
    dl_moments_init(&m);
    for (size_t i = 0; i < n; i++)
        dl_moments_merge(&m, &r->vel_start[idx[i]]);
    dl_summary s;
    dl_moments_summary(&m, &s);
    return k == DL_STAT_VEL_SD ? s.sd : s.kurtosis;
}

typedef struct stat_boot {
    const dl_ens_result *a, *b;
    dl_ens_stat_kind k;
} stat_boot;

static double one_stat(void *user, const size_t *idx, size_t n)
{
    const stat_boot *sb = user;
    return dl_ens_stat(sb->a, sb->k, idx, n);
}

static double reldiff_stat(void *user, const size_t *idx, size_t n)
{
    const stat_boot *sb = user;
    const double a = dl_ens_stat(sb->a, sb->k, idx, n), b = dl_ens_stat(sb->b, sb->k, idx, n);
    return (a - b) / b;
}

dl_status dl_ens_boot_stat(const dl_ens_result *r, dl_ens_stat_kind k, long reps, double level,
                           unsigned long seed, dl_interval *out, dl_err *err)
{
    stat_boot sb = {r, NULL, k};
    return dl_bootstrap(r->n_starts, one_stat, &sb, reps, level, seed, out, err);
}

dl_status dl_ens_boot_reldiff(const dl_ens_result *a, const dl_ens_result *b,
                              dl_ens_stat_kind k, long reps, double level, unsigned long seed,
                              dl_interval *out, dl_err *err)
{
    if (a->n_starts != b->n_starts)
        return dl_fail(err, DL_EINVAL,
                       "paired bootstrap: the ensembles have %zu and %zu starts (the same "
                       "starts are needed)",
                       a->n_starts, b->n_starts);
    for (size_t i = 0; i < a->n_starts; i++)
        if (a->x0[i] != b->x0[i])
            return dl_fail(err, DL_EINVAL, "paired bootstrap: start %zu differs (%.17g, %.17g)",
                           i, a->x0[i], b->x0[i]);
    stat_boot sb = {a, b, k};
    return dl_bootstrap(a->n_starts, reldiff_stat, &sb, reps, level, seed, out, err);
}

dl_regime dl_ens_regime(const dl_ens_result *r, const dl_regime_rule *rule, double *tau_w)
{
    double s1 = 0.0, s2 = 0.0;
    long trapped = 0;
    for (size_t i = 0; r->res && i < r->n_starts; i++) {
        s1 += r->res[i].sum_t;
        s2 += r->res[i].sum_t2;
        trapped += dl_regime_classify(&r->res[i], r->T_max, rule) == DL_REGIME_TRAPPED;
    }
    double w = s1 > 0.0 ? s2 / s1 : nan("");
    if (tau_w)
        *tau_w = w;
    if (2 * trapped > (long)r->n_starts)
        return DL_REGIME_TRAPPED;
    return w > rule->tau_c ? DL_REGIME_CONFINED : DL_REGIME_ERRATIC;
}
