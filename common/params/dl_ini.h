/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_INI_H
#define DROPLAB_DL_INI_H

/* inih with line numbers: the handler is told the line of each key (its
 * section name without the spaces inside the brackets), and
 * whether that line was indented (inih reads an indented line as the
 * continuation of the previous key's value: the usual cause of a baffling
 * "not a number").  Shared by lab files and scene files. */

typedef int (*dl_ini_handler)(void *user, int line, int indented, const char *section,
                              const char *key, const char *value);

#include <stddef.h>

/* Where and why a parse stopped, for dl_ini_describe. */
typedef struct dl_ini_status {
    int line;   /* DL_INI_LONG_LINE, DL_INI_NUL: the line */
    int limit;  /* its limit, characters */
    int errnum; /* -1, DL_INI_READ_ERROR: errno */
} dl_ini_status;

/* A line longer than inih's buffer (it would read the rest as a line of
 * its own), and a read error (a folder given as a file). */
#define DL_INI_LONG_LINE (-3)
#define DL_INI_READ_ERROR (-4)
/* A NUL byte in a line (st->line): refused, as everywhere else in the
 * project, rather than read as the line's end. */
#define DL_INI_NUL (-5)

/* inih's return codes: 0 ok, -1 cannot open, -2 out of memory, > 0 the
 * first line whose handler returned 0 or that did not parse; and the two
 * above (st: their details). */
int dl_ini_parse_file(const char *path, dl_ini_handler h, void *user, dl_ini_status *st);
int dl_ini_parse_string(const char *text, dl_ini_handler h, void *user, dl_ini_status *st);

/* The message for a code other than 0 (and other than a line the handler
 * refused, which the handler explains): "file:line: ...". what names the
 * kind of file ("lab file", "scene file"). */
void dl_ini_describe(int rc, const dl_ini_status *st, const char *name, const char *what,
                     char *buf, size_t size);

#endif
