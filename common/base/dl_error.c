/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_error.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

dl_status dl_fail(dl_err *err, dl_status code, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err->msg, sizeof err->msg, fmt, ap);
        va_end(ap);
    }
    return code;
}

void dl_err_prefix(dl_err *err, const char *fmt, ...)
{
    if (!err)
        return;
    char head[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(head, sizeof head, fmt, ap);
    va_end(ap);
    /* Shift the old message right, truncating its tail if need be. */
    size_t hl = strlen(head), cap = sizeof err->msg - 1;
    if (hl > cap)
        hl = cap;
    size_t ol = strnlen(err->msg, cap);
    if (hl + ol > cap)
        ol = cap - hl;
    memmove(err->msg + hl, err->msg, ol);
    memcpy(err->msg, head, hl);
    err->msg[hl + ol] = '\0';
}
