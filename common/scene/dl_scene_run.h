/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_SCENE_RUN_H
#define DROPLAB_DL_SCENE_RUN_H

/* From a scene to what runs it: the one path every front end takes (run,
 * the statistics commands, which are their built-in scenes with options
 * applied, compare, the benchmarks).  A scene states the physics; its plan
 * (dl_plan.h) says what is computed and recorded; these build the models,
 * the starts and the ensemble's configuration from the two. */

#include <stddef.h>

#include "dl_ensemble.h"
#include "dl_plan.h"

/* The models of sc at the given gammas: sc->params at each gamma/gamma_F,
 * the scene's law and restitution, and the plan's physics (shadowing, drag,
 * offset, wave).  Fails naming the gamma when its parameters do not
 * validate. */
dl_status dl_scene_models_at(const dl_scene *sc, const dl_plan *plan, const double *gammas,
                             size_t n, dl_model *models, dl_err *err);

/* The same at the scene's own gammas: its sweep (DL_OUT_SWEEP), or
 * sc->params.gamma_ratio alone.  *models and *gammas (may be NULL) are
 * allocated; free them. */
dl_status dl_scene_models(const dl_scene *sc, const dl_plan *plan, dl_model **models,
                          double **gammas, size_t *n, dl_err *err);

/* The scene's starts (sc->starts of them, by sc->starts_rule) into x0. */
void dl_scene_starts(const dl_scene *sc, double *x0);

/* The ensemble configuration of sc for its first model m0: the solver, the
 * run length, sampling as the solver and the physics ask
 * (dl_ens_config_sampling), and what the plan records. */
dl_status dl_scene_ens_config(const dl_scene *sc, const dl_plan *plan, const dl_model *m0,
                              dl_ens_config *c, dl_err *err);

#endif
