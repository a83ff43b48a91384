/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "scene_cli.h"

#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "dl_scene_run.h"

int cli_scene_set(const char *cmd, dl_scene *sc, const char *opt, const char *section,
                  const char *key, const char *value)
{
    char where[64];
    dl_err err;
    snprintf(where, sizeof where, "%s: ", opt);
    if (dl_scene_set(sc, section, key, value, where, &err) != DL_OK) {
        cli_error(cmd, "%s", err.msg);
        return 2;
    }
    return 0;
}

/* --law and the constant coefficients, checked with the options' own
 * messages before they become scene keys. */
static int set_law(const char *cmd, const cli_physics *o, dl_scene *sc)
{
    if (!o->law && !o->e_normal && !o->e_tangential)
        return 0;
    const dl_law *law = dl_law_find(o->law ? o->law : "paper");
    if (!law) {
        char list[256];
        dl_law_list(list, sizeof list);
        cli_error(cmd, "--law: unknown collision law '%s' (allowed: %s)", o->law, list);
        return 2;
    }
    if ((o->e_normal || o->e_tangential) && law != &dl_law_classic) {
        cli_error(cmd, "--restitution-normal/--restitution-tangential need --law classic "
                       "(the paper law uses the author's Weber-number fits)");
        return 2;
    }
    double e;
    if ((o->e_normal && cli_double(cmd, "--restitution-normal", o->e_normal, 0.0, 1.0, &e)) ||
        (o->e_tangential &&
         cli_double(cmd, "--restitution-tangential", o->e_tangential, 0.0, 1.0, &e)))
        return 2;
    if (!o->e_normal != !o->e_tangential) {
        cli_error(cmd, "--restitution-normal and --restitution-tangential: give both or neither "
                       "(without them the classic law uses the Weber-number fits)");
        return 2;
    }
    if (cli_scene_set(cmd, sc, "--law", "physics", "law", law->name) ||
        (o->e_normal && cli_scene_set(cmd, sc, "--restitution-normal", "physics",
                                      "restitution_normal", o->e_normal)) ||
        (o->e_tangential && cli_scene_set(cmd, sc, "--restitution-tangential", "physics",
                                          "restitution_tangential", o->e_tangential)))
        return 2;
    return 0;
}

int cli_model(const char *cmd, const cli_physics *o, dl_scene *sc, dl_model *m,
              const dl_solver **solver)
{
    dl_err err;
    if (dl_scene_open(NULL, NULL, o->lab, sc, &err) != DL_OK) {
        cli_error(cmd, "%s", err.msg);
        return 1;
    }
    if (o->gamma && cli_scene_set(cmd, sc, "--gamma", "bath", "gamma_ratio", o->gamma))
        return 1; /* as a bad lab file */
    dl_params scratch = sc->params;
    const dl_solver *s;
    if (cli_solver(cmd, o->solver, NULL, &scratch, &s) ||
        cli_scene_set(cmd, sc, "--solver", "numerics", "solver", s->name) ||
        (o->tol && cli_scene_set(cmd, sc, "--tol", "numerics", "solver_tolerance", o->tol)) ||
        (o->dt && cli_scene_set(cmd, sc, "--dt", "numerics", "dt_TF", o->dt)) ||
        set_law(cmd, o, sc))
        return 2;
    dl_shadow_kind k;
    if (cli_shadowing_kind(cmd, o->shadowing, s, sc->law == DL_LAW_PAPER, 0, &k) ||
        cli_scene_set(cmd, sc, "--shadowing", "physics", "shadowing", dl_shadow_name(k)))
        return 2;
    sc->outputs = DL_OUT_IMPACTS | DL_OUT_TRAJECTORIES; /* one trajectory, every event */
    dl_plan plan;
    if (dl_scene_check(sc, &err) != DL_OK || dl_plan_compile(sc, &plan, &err) != DL_OK ||
        dl_scene_models_at(sc, &plan, &sc->params.gamma_ratio, 1, m, &err) != DL_OK) {
        cli_error(cmd, "%s", err.msg);
        return 2;
    }
    *solver = s;
    return 0;
}
