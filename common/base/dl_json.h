/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_JSON_H
#define DROPLAB_DL_JSON_H

/* The one JSON writer of droplab's outputs (--json of every command, the
 * benchmarks, the convergence study): objects and arrays written in order,
 * keys carrying units by name, numbers in the C locale (non-finite ones as
 * null), strings escaped (quotes, backslashes, control characters).  It
 * writes as it goes: no tree, no allocation. */

#include <stdio.h>

#define DL_JSON_MAX_DEPTH 16

typedef struct dl_json {
    FILE *fp;
    int depth;                    /* open objects and arrays */
    int first[DL_JSON_MAX_DEPTH]; /* 1 until the level's first member */
} dl_json;

/* Opens the top-level object on fp. */
void dl_json_begin(dl_json *j, FILE *fp);
/* Closes it and ends the line. */
void dl_json_end(dl_json *j);

/* Members of the current object (key) or items of the current array (key
 * NULL).  dl_json_num gives 10 significant digits, dl_json_exact the
 * shortest text that reads back as exactly v. */
void dl_json_num(dl_json *j, const char *key, double v);
void dl_json_exact(dl_json *j, const char *key, double v);
void dl_json_int(dl_json *j, const char *key, long v);
void dl_json_bool(dl_json *j, const char *key, int v);
void dl_json_str(dl_json *j, const char *key, const char *v);
/* v is JSON already. */
void dl_json_raw(dl_json *j, const char *key, const char *v);

void dl_json_object_begin(dl_json *j, const char *key);
void dl_json_object_end(dl_json *j);
void dl_json_array_begin(dl_json *j, const char *key);
void dl_json_array_end(dl_json *j);

#endif
