/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_scene_run.h"

#include <stdlib.h>

dl_status dl_scene_models_at(const dl_scene *sc, const dl_plan *plan, const double *gammas,
                             size_t n, dl_model *models, dl_err *err)
{
    const dl_law *law = dl_law_find(dl_scene_law_name((dl_law_kind)sc->law));
    for (size_t i = 0; i < n; i++) {
        dl_params p = sc->params;
        p.gamma_ratio = gammas[i];
        dl_status st = dl_params_validate(&p, err);
        if (st == DL_OK)
            st = dl_model_init(&models[i], &p, err);
        if (st != DL_OK) {
            dl_err inner = *err;
            return dl_fail(err, st, "gamma/gamma_F %g: %s", gammas[i], inner.msg);
        }
        models[i].law = law;
        models[i].e_normal = sc->restitution_normal;
        models[i].e_tangential = sc->restitution_tangential;
        dl_plan_apply(plan, &models[i]);
    }
    return DL_OK;
}

dl_status dl_scene_models(const dl_scene *sc, const dl_plan *plan, dl_model **models,
                          double **gammas, size_t *n, dl_err *err)
{
    double *g = NULL;
    const size_t count = dl_scene_gammas(sc, &g);
    dl_model *m = count ? malloc(count * sizeof *m) : NULL;
    if (!g || !m) {
        free(g);
        free(m);
        return dl_fail(err, DL_ENOMEM, "out of memory for %zu models", count);
    }
    dl_status st = dl_scene_models_at(sc, plan, g, count, m, err);
    if (st != DL_OK) {
        free(g);
        free(m);
        return st;
    }
    *models = m;
    *n = count;
    if (gammas)
        *gammas = g;
    else
        free(g);
    return DL_OK;
}

void dl_scene_starts(const dl_scene *sc, double *x0)
{
    const size_t n = (size_t)sc->starts;
    switch ((dl_starts_kind)sc->starts_rule) {
    case DL_STARTS_HISTOGRAM:
        dl_starts_histogram(x0, n);
        return;
    case DL_STARTS_DIFFUSION:
        dl_starts_diffusion(x0, n);
        return;
    case DL_STARTS_GRID:
        break;
    }
    for (size_t k = 0; k < n; k++)
        x0[k] = sc->x0_first + (double)k * sc->x0_step;
}

dl_status dl_scene_ens_config(const dl_scene *sc, const dl_plan *plan, const dl_model *m0,
                              dl_ens_config *c, dl_err *err)
{
    const dl_solver *solver = dl_solver_find(sc->solver);
    if (!solver)
        return dl_fail(err, DL_EINVAL, "%s: unknown solver '%s'", sc->source, sc->solver);
    dl_ens_config_default(c, &m0->params);
    c->solver = solver;
    c->T_max = sc->T_max;
    c->velocities = plan->samples;
    if (plan->samples)
        c->vel_dT = dl_s_to_T(&m0->params, 1.0 / plan->sample_rate_hz);
    dl_ens_config_sampling(c, solver, m0);
    c->disp_dT = plan->displacements ? 1.0 : 0.0;
    c->residence = plan->residence;
    return DL_OK;
}
