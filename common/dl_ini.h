/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_INI_H
#define DROPLAB_DL_INI_H

/* inih with line numbers: the handler is told the line of each key, and
 * whether that line was indented (inih reads an indented line as the
 * continuation of the previous key's value: the usual cause of a baffling
 * "not a number").  Shared by lab files and scene files. */

typedef int (*dl_ini_handler)(void *user, int line, int indented, const char *section,
                              const char *key, const char *value);

/* inih's return codes: 0 ok, -1 cannot open, -2 out of memory, > 0 the
 * first line whose handler returned 0 or that did not parse. */
int dl_ini_parse_file(const char *path, dl_ini_handler h, void *user);
int dl_ini_parse_string(const char *text, dl_ini_handler h, void *user);

#endif
