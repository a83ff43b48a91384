/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "live_json.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>

void live_json_init(live_json *j, char *buf, size_t size)
{
    j->buf = buf;
    j->size = size;
    j->len = 0;
    j->overflow = size == 0;
    if (size)
        buf[0] = '\0';
}

void live_json_printf(live_json *j, const char *fmt, ...)
{
    if (j->overflow)
        return;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(j->buf + j->len, j->size - j->len, fmt, ap);
    va_end(ap);
    if (n < 0 || (size_t)n >= j->size - j->len) {
        j->overflow = 1;
        return;
    }
    j->len += (size_t)n;
}

static const char *sep(const live_json *j)
{
    char last = j->len ? j->buf[j->len - 1] : '{';
    return last == '{' || last == '[' ? "" : ",";
}

void live_json_num(live_json *j, const char *key, double v)
{
    if (isfinite(v))
        live_json_printf(j, "%s\"%s\":%.10g", sep(j), key, v);
    else
        live_json_printf(j, "%s\"%s\":null", sep(j), key);
}

void live_json_str(live_json *j, const char *key, const char *s)
{
    live_json_printf(j, "%s\"%s\":\"", sep(j), key);
    for (; *s && !j->overflow; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            live_json_printf(j, "\\%c", c);
        else if (c < 0x20 || c == '<' || c == '>' || c == '&')
            /* < > & escaped too: the text may sit inside an HTML <script> */
            live_json_printf(j, "\\u%04x", c);
        else
            live_json_printf(j, "%c", c);
    }
    live_json_printf(j, "\"");
}

size_t live_json_end(live_json *j)
{
    return j->overflow ? 0 : j->len;
}
