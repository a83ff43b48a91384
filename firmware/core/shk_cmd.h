/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_SHK_CMD_H
#define DROPLAB_SHK_CMD_H

/* The shaker's line commands, as typed at the console or read from a
 * script: `gamma 1.03`, `level 0.2`, `start`, `stop`, `ramp 5`, `status`,
 * `help`, `quit` and the rest of shk_cmd_help.  A bad line gets a message
 * naming the command, the value and the allowed range, and changes nothing.
 * Portable: no allocation, no I/O; the caller prints the replies.
 * Not thread-safe on one shk_console (one control thread). */

#include <stddef.h>

#include "dl_params.h"
#include "shk_core.h"

#define SHK_LINE_MAX 255

typedef struct shk_console {
    shk_ctl *ctl;        /* the control block driven (not owned) */
    dl_params params;    /* lab-file parameters: calibration, max_level, f */
    double gamma_ratio;  /* gamma/gamma_F requested, 1; NaN if the level was given
                            directly and no calibration converts it */
    int enter_marks;     /* 1: an empty line means 'mark' (threshold finding) */
} shk_console;

typedef enum shk_action {
    SHK_ACT_NONE = 0, /* done; print reply text if any */
    SHK_ACT_QUIT,     /* ramp down and end */
    SHK_ACT_WAIT,     /* let wait_s seconds of signal play, then go on */
    SHK_ACT_MARK      /* the user marked the Faraday threshold */
} shk_action;

typedef struct shk_reply {
    shk_action action;
    double wait_s;      /* SHK_ACT_WAIT: seconds of signal, s */
    char text[512];     /* a confirmation or status line ("" = none) */
    const char *help;   /* the help text, when asked for (static) */
} shk_reply;

/* Fills con; ctl must have been initialised with params' max_level. */
void shk_console_init(shk_console *con, shk_ctl *ctl, const dl_params *params);

/* Executes one line.  On error returns DL_EINVAL with err naming the
 * problem, and neither ctl nor con changed. */
dl_status shk_cmd_exec(shk_console *con, const char *line, shk_reply *r, dl_err *err);

/* One status line: state, level, target, gamma/gamma_F, f, time. */
void shk_cmd_status_line(shk_console *con, char *buf, size_t n);

extern const char shk_cmd_help[];

#endif
