/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_LIVE_JSON_H
#define DROPLAB_HOST_LIVE_JSON_H

/* droplab's one JSON writer (dl_json) into a fixed buffer, for the texts
 * `droplab live` streams: bounded (no allocation grows with a run), and an
 * overflow is a refusal, never a cut text. */

#include <stddef.h>
#include <stdio.h>

#include "dl_json.h"

typedef struct live_json {
    dl_json j;
    FILE *fp;
    char *buf;
    size_t size;
} live_json;

/* Opens the top-level object writing into buf (size bytes, NUL included);
 * 0, or -1 when no stream could be opened. */
int live_json_open(live_json *lj, char *buf, size_t size);
/* Closes the object; the length written (no trailing newline, NUL-
 * terminated), or 0 when it did not fit. */
size_t live_json_close(live_json *lj);

#endif
