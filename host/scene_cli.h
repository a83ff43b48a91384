/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_SCENE_CLI_H
#define DROPLAB_HOST_SCENE_CLI_H

/* The command line's layer of a scene (docs/scenes.md: built-in scene <
 * scene file < lab file < command line): options become scene keys
 * (dl_scene_set), and the model of one trajectory (simulate, animate)
 * comes from the scene like every ensemble's. */

#include "dl_scene.h"
#include "dl_sim.h"

/* One option's value as a scene key; the message names the option.
 * Prints it and returns 2 when refused. */
int cli_scene_set(const char *cmd, dl_scene *sc, const char *opt, const char *section,
                  const char *key, const char *value);

/* The physics options of a one-trajectory command (each may be NULL). */
typedef struct cli_physics {
    const char *lab, *gamma, *solver, *tol, *dt, *law, *e_normal, *e_tangential, *shadowing;
} cli_physics;

/* The defaults' scene < the lab file < these options, checked, and its one
 * model (through the scene's plan, as every ensemble's).  Prints the
 * message and returns nonzero on bad input. */
int cli_model(const char *cmd, const cli_physics *o, dl_scene *sc, dl_model *m,
              const dl_solver **solver);

#endif
