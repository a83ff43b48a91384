/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_CLI_H
#define DROPLAB_HOST_CLI_H

/* Helpers shared by the droplab commands: option values checked against
 * their allowed range with a message naming the option, the lab file and
 * --gamma applied to the parameters, and a terminal progress bar. */

#include <stdio.h>

#include "dl_params.h"
#include "dl_sim.h"

typedef struct cli_command {
    const char *name;
    const char *summary;
    int (*run)(int argc, char **argv); /* argv[0] is the command's name */
} cli_command;

/* Every command, in the order `droplab help` lists them. */
extern const cli_command *const cli_commands[];

/* Prints "droplab CMD: " and the message to stderr. */
void cli_error(const char *cmd, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* After getopt's own message: points to --help on stderr; returns 2. */
int cli_usage_error(const char *cmd);

/* Parses a number for option `opt` in [lo, hi]; on failure prints a message
 * naming the option, the value and the range, and returns nonzero. */
int cli_double(const char *cmd, const char *opt, const char *arg, double lo, double hi,
               double *out);
int cli_long(const char *cmd, const char *opt, const char *arg, long lo, long hi, long *out);

/* --centre X,Y: two whole numbers ('.' decimal point, nothing after);
 * prints the error and returns 1 on bad input. */
int cli_centre(const char *cmd, const char *arg, double *x, double *y);

/* A text option (a track's name): non-empty and shorter than size; copied
 * into dst.  Prints the error and returns 1 on bad input. */
int cli_text(const char *cmd, const char *opt, const char *arg, char *dst, size_t size);

/* Defaults, then the lab file (if lab != NULL), then --gamma (if gamma !=
 * NULL); validated.  Prints the message and returns nonzero on error. */
int cli_params(const char *cmd, const char *lab, const char *gamma, dl_params *p);

/* --solver NAME and --tol T: finds the solver (the message lists the
 * known ones) and sets p->solver_tolerance when tol != NULL. */
struct dl_solver;
int cli_solver(const char *cmd, const char *name, const char *tol, dl_params *p,
               const struct dl_solver **out);

/* --shadowing NAME (NULL: paper) for a physics (the paper law or not,
 * DL_VARIANT_* bits), checked against the solver's capabilities so that a
 * run never starts on physics it cannot compute: the kind in *out. */
int cli_shadowing_kind(const char *cmd, const char *name, const dl_solver *solver, int paper_law,
                       unsigned variants, dl_shadow_kind *out);

/* Lists the -- options shared by the simulating commands, for --help. */
extern const char cli_help_params[];

/* A progress bar on stderr, shown only when stderr is a terminal: the bar,
 * done/total, the rate and the time left (from the rate since the first
 * update, so that work found done, a resumed checkpoint, does not count). */
typedef struct cli_progress {
    const char *label;
    double total;
    int active;
    int last_permille;
    double t0, base;      /* clock and done at the first update (base < 0: none yet) */
    double last_t;        /* clock of the last line */
} cli_progress;

void cli_progress_start(cli_progress *pg, const char *label, double total);
void cli_progress_update(cli_progress *pg, double done);
void cli_progress_end(cli_progress *pg);

#endif
