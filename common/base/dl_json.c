/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_json.h"

#include <math.h>

#include "dl_text.h"

static void open_level(dl_json *j, char c)
{
    fputc(c, j->fp);
    /* deeper than the bound: members are still separated, at the last level */
    if (j->depth < DL_JSON_MAX_DEPTH - 1)
        j->depth++;
    j->first[j->depth] = 1;
}

static void close_level(dl_json *j, char c)
{
    fputc(c, j->fp);
    if (j->depth > 0)
        j->depth--;
}

static void key(dl_json *j, const char *k)
{
    if (!j->first[j->depth])
        fputs(", ", j->fp);
    j->first[j->depth] = 0;
    if (k) {
        fputc('"', j->fp);
        for (const char *c = k; *c; c++)
            fputc(*c, j->fp);
        fputs("\": ", j->fp);
    }
}

void dl_json_begin(dl_json *j, FILE *fp)
{
    j->fp = fp;
    j->depth = -1;
    open_level(j, '{');
}

void dl_json_end(dl_json *j)
{
    close_level(j, '}');
    fputc('\n', j->fp);
}

void dl_json_num(dl_json *j, const char *k, double v)
{
    key(j, k);
    if (!isfinite(v)) {
        fputs("null", j->fp);
        return;
    }
    dl_locale old = dl_c_locale_push();
    fprintf(j->fp, "%.10g", v);
    dl_c_locale_pop(old);
}

void dl_json_exact(dl_json *j, const char *k, double v)
{
    key(j, k);
    char b[32];
    fputs(isfinite(v) ? dl_format_double(b, sizeof b, v) : "null", j->fp);
}

void dl_json_int(dl_json *j, const char *k, long v)
{
    key(j, k);
    fprintf(j->fp, "%ld", v);
}

void dl_json_bool(dl_json *j, const char *k, int v)
{
    key(j, k);
    fputs(v ? "true" : "false", j->fp);
}

void dl_json_str(dl_json *j, const char *k, const char *v)
{
    key(j, k);
    fputc('"', j->fp);
    for (const unsigned char *c = (const unsigned char *)v; *c; c++) {
        if (*c == '"' || *c == '\\')
            fprintf(j->fp, "\\%c", *c);
        else if (*c == '\n')
            fputs("\\n", j->fp);
        else if (*c == '\t')
            fputs("\\t", j->fp);
        else if (*c < 0x20)
            fprintf(j->fp, "\\u%04x", *c);
        else
            fputc(*c, j->fp);
    }
    fputc('"', j->fp);
}

void dl_json_raw(dl_json *j, const char *k, const char *v)
{
    key(j, k);
    fputs(v, j->fp);
}

void dl_json_object_begin(dl_json *j, const char *k)
{
    key(j, k);
    open_level(j, '{');
}

void dl_json_object_end(dl_json *j) { close_level(j, '}'); }

void dl_json_array_begin(dl_json *j, const char *k)
{
    key(j, k);
    open_level(j, '[');
}

void dl_json_array_end(dl_json *j) { close_level(j, ']'); }
