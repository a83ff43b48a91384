/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_OUT_H
#define DROPLAB_DL_OUT_H

/* Output files that are never half-written: data goes to a temporary file
 * beside the target, renamed over it only by dl_out_commit().  "-" means
 * standard output (written directly). */

#include <stdio.h>

#include "dl_error.h"

typedef struct dl_out {
    FILE *fp;
    char path[1024];
    char tmp[1060];
    int is_stdout;
} dl_out;

dl_status dl_out_open(dl_out *o, const char *path, dl_err *err);
/* Flushes, checks for write errors, fsyncs and renames; on failure removes
 * the temporary file. */
dl_status dl_out_commit(dl_out *o, dl_err *err);
/* Discards the temporary file (no-op for stdout or an unopened dl_out). */
void dl_out_abort(dl_out *o);

/* Removes the temporary files of outputs still open when SIGINT or SIGTERM
 * arrives, then dies of the signal (call once from a program's main). */
void dl_out_cleanup_on_signals(void);

#endif
