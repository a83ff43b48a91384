/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "link.h"

#include "dl_text.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const shk_link_fields[] = {
    "shaker.level_at_threshold", "shaker.threshold_frequency_hz", "shaker.gain_g_per_level",
    "shaker.max_level", "bath.frequency_hz", "bath.threshold_g", NULL};

uint32_t shk_link_crc32(const char *s, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; i++) {
        c ^= (uint8_t)s[i];
        for (int k = 0; k < 8; k++)
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return ~c;
}

static const dl_field *field_of(const char *name, size_t len)
{
    char sec[32];
    const char *dot = memchr(name, '.', len);
    if (!dot || (size_t)(dot - name) >= sizeof sec)
        return NULL;
    memcpy(sec, name, (size_t)(dot - name));
    sec[dot - name] = '\0';
    char key[48];
    size_t kl = len - (size_t)(dot - name) - 1;
    if (kl >= sizeof key)
        return NULL;
    memcpy(key, dot + 1, kl);
    key[kl] = '\0';
    return dl_field_find(sec, key);
}

size_t shk_link_lab_line(const dl_params *p, char *buf, size_t n)
{
    size_t at = (size_t)snprintf(buf, n, "lab");
    for (int i = 0; shk_link_fields[i] && at < n; i++) {
        const dl_field *f = field_of(shk_link_fields[i], strlen(shk_link_fields[i]));
        if (!f)
            return 0;
        /* the shortest exact form: the board gets the very double the host has */
        char v[32];
        at += (size_t)snprintf(buf + at, n - at, " %s=%s", shk_link_fields[i],
                               dl_format_double(v, sizeof v, dl_field_get(p, f)));
    }
    if (at >= n)
        return 0;
    uint32_t crc = shk_link_crc32(buf, at);
    at += (size_t)snprintf(buf + at, n - at, " crc=%08lx", (unsigned long)crc);
    return at < n ? at : 0;
}

dl_status shk_link_lab_parse(const char *line, dl_params *p, uint32_t *crc_out, dl_err *err)
{
    const char *c = strstr(line, " crc=");
    if (strncmp(line, "lab ", 4) != 0 || !c)
        return dl_fail(err, DL_EINVAL, "lab: expected 'lab KEY=VALUE ... crc=XXXXXXXX'");
    char *end;
    unsigned long want = strtoul(c + 5, &end, 16);
    if (end == c + 5 || *end != '\0' || end - (c + 5) != 8)
        return dl_fail(err, DL_EINVAL, "lab: the checksum '%s' is not 8 hex digits", c + 5);
    uint32_t got = shk_link_crc32(line, (size_t)(c - line));
    if (got != (uint32_t)want)
        return dl_fail(err, DL_EINVAL,
                       "lab: checksum mismatch (sent %08lx, line gives %08lx): a corrupted "
                       "line, nothing changed",
                       want, (unsigned long)got);
    dl_params q;
    dl_params_default(&q);
    const char *s = line + 4;
    while (s < c) {
        while (*s == ' ')
            s++;
        if (s >= c)
            break;
        const char *sp = memchr(s, ' ', (size_t)(c - s));
        size_t len = sp ? (size_t)(sp - s) : (size_t)(c - s);
        const char *eq = memchr(s, '=', len);
        const dl_field *f = eq ? field_of(s, (size_t)(eq - s)) : NULL;
        if (!f)
            return dl_fail(err, DL_EINVAL, "lab: '%.*s' is not a known KEY=VALUE", (int)len, s);
        char val[40];
        size_t vl = len - (size_t)(eq - s) - 1;
        if (vl >= sizeof val)
            return dl_fail(err, DL_EINVAL, "lab: the value of %s is too long", f->key);
        memcpy(val, eq + 1, vl);
        val[vl] = '\0';
        if (dl_params_set(&q, f->section, f->key, val, "lab: ", err) != DL_OK)
            return DL_EINVAL;
        s += len;
    }
    *p = q;
    if (crc_out)
        *crc_out = got;
    return DL_OK;
}
