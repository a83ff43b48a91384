/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_NAMED_H
#define DROPLAB_DL_NAMED_H

/* Lookup in the const strategy tables (solvers, laws): arrays of pointers to
 * structs whose first member is `const char *name` (a pointer to a struct
 * converts to a pointer to its first member). */

#include <stddef.h>

const void *dl_named_find(const void *const *items, size_t n, const char *name);
/* The names, comma separated, into buf (truncated to size). */
void dl_named_list(const void *const *items, size_t n, char *buf, size_t size);

#endif
