/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_IO_H
#define DROPLAB_DL_IO_H

/* Output files that are never half-written: data goes to a temporary file
 * beside the target, renamed over it only by dl_out_commit().  "-" means
 * standard output (written directly). */

#include <locale.h>
#include <stdio.h>

#include "dl_error.h"
#include "dl_params.h"
#include "dl_sim.h"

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

/* Switches the calling thread to the C locale (for '.' decimal points
 * whatever setlocale() did); returns what to restore with dl_c_locale_pop. */
/* The previous thread locale (a POSIX locale_t), opaque here so that the
 * header compiles under plain C11. */
typedef void *dl_locale;
dl_locale dl_c_locale_push(void);
void dl_c_locale_pop(dl_locale previous);

/* Seconds on the monotonic clock (cpu = 0) or of the process's CPU time,
 * all threads (cpu = 1): costs of runs, never a test's verdict. */
double dl_clock_s(int cpu);

/* The shortest decimal text (C locale) that reads back as exactly v. */
const char *dl_format_double(char *buf, size_t size, double v);

/* The '#' lines that open every droplab CSV: program, version, command and
 * every parameter with its unit, then the derived dimensionless set. */
void dl_write_header(FILE *fp, const char *what, const dl_params *p);

/* The impacts CSV (droplab simulate --impacts, droplab run): the header
 * lines after dl_write_header, and one row per event. */
void dl_write_impact_header(FILE *fp);
void dl_write_impact_row(FILE *fp, const dl_params *p, const dl_event *ev);

#ifndef DROPLAB_VERSION
#define DROPLAB_VERSION "0.0.0"
#endif
#ifndef DROPLAB_GIT
#define DROPLAB_GIT "unknown"
#endif

#endif
