/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_LIVE_JSON_H
#define DROPLAB_HOST_LIVE_JSON_H

/* Writes the small JSON objects of `droplab live` into a fixed buffer:
 * numbers in the C locale ('.' always: droplab never calls setlocale),
 * non-finite numbers as null, strings escaped.  An overflow is remembered
 * and live_json_end() then returns 0. */

#include <stddef.h>

typedef struct live_json {
    char *buf;
    size_t size, len;
    int overflow;
} live_json;

void live_json_init(live_json *j, char *buf, size_t size);
void live_json_printf(live_json *j, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* ,"key":value (the comma left out after '{' or '['). */
void live_json_num(live_json *j, const char *key, double v);
void live_json_str(live_json *j, const char *key, const char *s);
/* The length written (NUL-terminated), or 0 after an overflow. */
size_t live_json_end(live_json *j);

#endif
