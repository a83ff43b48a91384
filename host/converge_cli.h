/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_CONVERGE_CLI_H
#define DROPLAB_HOST_CONVERGE_CLI_H

/* droplab converge and bench --suite converge: one study, one printer. */

#include "dl_converge.h"

#define CV_MAX_SETTINGS 24

typedef struct cv_opts {
    const char *gamma, *scene, *lab, *out;
    int json, T_given;
    dl_conv_config cc;
    dl_conv_setting set[CV_MAX_SETTINGS];
    size_t n, ref;
    const char *label; /* the command's name in messages */
} cv_opts;

void cv_opts_default(cv_opts *o);
/* Builds the model, runs the study, prints it (text or JSON) and writes
 * --out.  Returns the exit status. */
int cv_main(const cv_opts *o);

#endif
