/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_ini.h"

#include <ini.h>
#include <stdio.h>

typedef struct ini_ctx {
    dl_ini_handler h;
    void *user;
    FILE *fp;
    const char *text;
    int line;     /* inih handles a line right after reading it */
    int indented;
} ini_ctx;

static char *reader(char *str, int num, void *stream)
{
    ini_ctx *c = stream;
    char *r;
    if (c->fp) {
        r = fgets(str, num, c->fp);
    } else {
        if (!c->text || *c->text == '\0')
            return NULL;
        int i = 0;
        while (i < num - 1 && *c->text != '\0') {
            str[i++] = *c->text;
            if (*c->text++ == '\n')
                break;
        }
        str[i] = '\0';
        r = str;
    }
    if (r) {
        c->line++;
        c->indented = (r[0] == ' ' || r[0] == '\t');
    }
    return r;
}

static int forward(void *user, const char *section, const char *key, const char *value)
{
    ini_ctx *c = user;
    return c->h(c->user, c->line, c->indented, section, key, value);
}

int dl_ini_parse_file(const char *path, dl_ini_handler h, void *user)
{
    ini_ctx c = {h, user, fopen(path, "r"), NULL, 0, 0};
    if (!c.fp)
        return -1;
    int rc = ini_parse_stream(reader, &c, forward, &c);
    fclose(c.fp);
    return rc;
}

int dl_ini_parse_string(const char *text, dl_ini_handler h, void *user)
{
    ini_ctx c = {h, user, NULL, text, 0, 0};
    return ini_parse_stream(reader, &c, forward, &c);
}
