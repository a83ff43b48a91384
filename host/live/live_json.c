/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "live_json.h"

int live_json_open(live_json *lj, char *buf, size_t size)
{
    lj->buf = buf;
    lj->size = size;
    lj->fp = size > 1 ? fmemopen(buf, size, "w") : NULL;
    if (!lj->fp)
        return -1;
    /* no stdio buffer of its own: a write past the end fails at once */
    setvbuf(lj->fp, NULL, _IONBF, 0);
    dl_json_begin(&lj->j, lj->fp);
    return 0;
}

size_t live_json_close(live_json *lj)
{
    if (!lj->fp)
        return 0;
    dl_json_end(&lj->j);
    long n = ftell(lj->fp);
    int bad = ferror(lj->fp);
    fclose(lj->fp);
    lj->fp = NULL;
    /* the last byte is kept for the NUL: a text that reaches it may be cut */
    if (bad || n <= 0 || (size_t)n >= lj->size - 1)
        return 0;
    size_t len = (size_t)n;
    while (len && (lj->buf[len - 1] == '\n' || lj->buf[len - 1] == ' '))
        len--;
    lj->buf[len] = '\0';
    return len;
}
