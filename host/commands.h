/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_COMMANDS_H
#define DROPLAB_HOST_COMMANDS_H

/* One dl_command per host/cmd_*.c file; host/main.c lists them. */
#include "cli.h"

extern const dl_command cmd_demo;
extern const dl_command cmd_params;
extern const dl_command cmd_simulate;
extern const dl_command cmd_scenes;
extern const dl_command cmd_run;
extern const dl_command cmd_bench;
extern const dl_command cmd_hardware;
extern const dl_command cmd_histogram;
extern const dl_command cmd_converge;
extern const dl_command cmd_diffusion;
extern const dl_command cmd_sweep;
extern const dl_command cmd_regimes;
extern const dl_command cmd_figures;
extern const dl_command cmd_calibrate;
extern const dl_command cmd_observe;
extern const dl_command cmd_compare;
extern const dl_command cmd_track;
extern const dl_command cmd_animate;

#endif
