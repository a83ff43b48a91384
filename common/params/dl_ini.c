/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_ini.h"

#include <errno.h>
#include <ini.h>
#include <stdio.h>
#include <string.h>

typedef struct ini_ctx {
    dl_ini_handler h;
    void *user;
    FILE *fp;
    const char *text;
    int line;     /* inih handles a line right after reading it */
    int indented;
    int too_long; /* the line that did not fit inih's buffer, or 0 */
    int nul;      /* the line holding a NUL byte, or 0 */
    int limit;    /* that buffer's size less the terminator, characters */
} ini_ctx;

static char *reader(char *str, int num, void *stream)
{
    ini_ctx *c = stream;
    char *r;
    if (c->fp) {
        /* fgets would hide a NUL: the rest of the line after it would be
         * silently dropped ("1.0\0" "47" read as 1.0) */
        int i = 0, ch = 0;
        while (i < num - 1 && (ch = getc(c->fp)) != EOF) {
            if (ch == '\0') {
                c->nul = c->line + 1;
                return NULL;
            }
            str[i++] = (char)ch;
            if (ch == '\n')
                break;
        }
        str[i] = '\0';
        r = i > 0 ? str : NULL;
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
        /* a full buffer without the line's end: inih would read the rest
         * as a line of its own (a key hidden in a long comment, wrong
         * line numbers); stop here instead */
        const size_t n = strlen(r);
        int more;
        if (c->fp) {
            /* feof is not set yet after exactly num - 1 characters: look at
             * the next one (a last line of exactly the buffer's length is
             * whole, as the string reader sees it) */
            const int next = getc(c->fp);
            more = next != EOF;
            if (more)
                ungetc(next, c->fp);
        } else {
            more = *c->text != '\0';
        }
        if (n == (size_t)(num - 1) && r[n - 1] != '\n' && more) {
            c->too_long = c->line;
            c->limit = num - 2;
            return NULL;
        }
    }
    return r;
}

static int forward(void *user, const char *section, const char *key, const char *value)
{
    ini_ctx *c = user;
    /* inih keeps the spaces inside "[ shaker ]"; the name is "shaker", as
     * dl_lab_update (and any reader) sees it */
    char name[128];
    while (*section == ' ' || *section == '\t')
        section++;
    size_t n = strlen(section);
    while (n > 0 && (section[n - 1] == ' ' || section[n - 1] == '\t'))
        n--;
    if (n >= sizeof name)
        n = sizeof name - 1;
    memcpy(name, section, n);
    name[n] = '\0';
    return c->h(c->user, c->line, c->indented, name, key, value);
}

static int result(const ini_ctx *c, int rc, dl_ini_status *st)
{
    st->line = c->too_long;
    st->limit = c->limit;
    if (c->nul && (rc == 0 || rc > c->nul)) {
        st->line = c->nul;
        return DL_INI_NUL;
    }
    if (c->too_long && (rc == 0 || rc > c->too_long))
        return DL_INI_LONG_LINE;
    return rc;
}

int dl_ini_parse_file(const char *path, dl_ini_handler h, void *user, dl_ini_status *st)
{
    ini_ctx c = {h, user, fopen(path, "r"), NULL, 0, 0, 0, 0, 0};
    memset(st, 0, sizeof *st);
    if (!c.fp) {
        st->errnum = errno;
        return -1;
    }
    int rc = ini_parse_stream(reader, &c, forward, &c);
    /* a read error (a folder, an I/O failure) is not an empty file */
    const int bad = ferror(c.fp);
    st->errnum = bad ? errno : 0;
    fclose(c.fp);
    if (bad && rc == 0)
        return DL_INI_READ_ERROR;
    return result(&c, rc, st);
}

int dl_ini_parse_string(const char *text, dl_ini_handler h, void *user, dl_ini_status *st)
{
    ini_ctx c = {h, user, NULL, text, 0, 0, 0, 0, 0};
    memset(st, 0, sizeof *st);
    return result(&c, ini_parse_stream(reader, &c, forward, &c), st);
}

void dl_ini_describe(int rc, const dl_ini_status *st, const char *name, const char *what,
                     char *buf, size_t size)
{
    if (rc == -1)
        snprintf(buf, size, "%s: cannot open the %s: %s", name, what, strerror(st->errnum));
    else if (rc == DL_INI_READ_ERROR)
        snprintf(buf, size, "%s: cannot read the %s: %s", name, what,
                 st->errnum ? strerror(st->errnum) : "read error");
    else if (rc == DL_INI_LONG_LINE)
        snprintf(buf, size, "%s:%d: line longer than %d characters (the INI reader's limit)",
                 name, st->line, st->limit);
    else if (rc == DL_INI_NUL)
        snprintf(buf, size, "%s:%d: a NUL byte in the line (not a text file?)", name, st->line);
    else if (rc == -2)
        snprintf(buf, size, "%s: out of memory while reading", name);
    else
        snprintf(buf, size, "%s:%d: not an INI line (expected '[section]' or 'key = value')",
                 name, rc);
}
