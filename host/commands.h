/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_COMMANDS_H
#define DROPLAB_HOST_COMMANDS_H

/* One cli_command per host/cmd_*.c file; host/main.c lists them. */
#include "cli.h"

extern const cli_command cmd_demo;
extern const cli_command cmd_params;
extern const cli_command cmd_simulate;
extern const cli_command cmd_scenes;
extern const cli_command cmd_run;
extern const cli_command cmd_bench;
extern const cli_command cmd_hardware;
extern const cli_command cmd_histogram;
extern const cli_command cmd_converge;
extern const cli_command cmd_diffusion;
extern const cli_command cmd_sweep;
extern const cli_command cmd_regimes;
extern const cli_command cmd_figures;
extern const cli_command cmd_calibrate;
extern const cli_command cmd_observe;
extern const cli_command cmd_compare;
extern const cli_command cmd_track;
extern const cli_command cmd_animate;
extern const cli_command cmd_live;

#endif
