/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_lab.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dl_ini.h"
#include "dl_out.h"
#include "dl_params.h"

/* The handler keeps the first message; the line of every field set, to
 * refuse a key given twice. */
typedef struct lab_ctx {
    dl_params work;
    dl_err first;
    int failed;
    int set_on_line[DL_MAX_FIELDS];
} lab_ctx;

static int on_key(void *user, int line, int indented, const char *section, const char *name,
                  const char *value)
{
    lab_ctx *c = user;
    if (c->failed)
        return 0;
    c->failed = 1;
    if (section[0] == '\0') {
        dl_fail(&c->first, DL_EINVAL, "key '%s' is outside any [section]", name);
        return 0;
    }
    if (indented) {
        dl_fail(&c->first, DL_EINVAL,
                "the line is indented, so INI reads it as a continuation of [%s] %s: remove "
                "the indentation",
                section, name);
        return 0;
    }
    size_t n;
    const dl_field *all = dl_fields(&n);
    (void)n;
    const dl_field *f = dl_field_find(section, name);
    if (f) {
        size_t i = (size_t)(f - all);
        if (c->set_on_line[i]) {
            dl_fail(&c->first, DL_EINVAL, "[%s] %s is set twice (first on line %d)", section, name,
                    c->set_on_line[i]);
            return 0;
        }
        c->set_on_line[i] = line;
    }
    if (dl_params_set(&c->work, section, name, value, "", &c->first) != DL_OK)
        return 0;
    c->failed = 0;
    return 1;
}

static dl_status finish(int rc, const dl_ini_status *st, lab_ctx *c, const char *name,
                        dl_params *p, dl_err *err)
{
    if (rc < 0 || (rc > 0 && !c->failed)) {
        char msg[512];
        dl_ini_describe(rc, st, name, "lab file", msg, sizeof msg);
        return dl_fail(err, rc == -1 || rc == DL_INI_READ_ERROR ? DL_EIO
                            : rc == -2                          ? DL_ENOMEM
                                                                : DL_EINVAL,
                       "%s", msg);
    }
    if (rc > 0) {
        if (err) {
            *err = c->first;
            dl_err_prefix(err, "%s:%d: ", name, rc);
        }
        return DL_EINVAL;
    }
    dl_err verr;
    if (dl_params_validate(&c->work, &verr) != DL_OK) {
        if (err) {
            *err = verr;
            dl_err_prefix(err, "%s: ", name);
        }
        return DL_EINVAL;
    }
    *p = c->work;
    return DL_OK;
}

dl_status dl_lab_load(const char *path, dl_params *p, dl_err *err)
{
    lab_ctx c;
    memset(&c, 0, sizeof c);
    c.work = *p;
    dl_ini_status st;
    int rc = dl_ini_parse_file(path, on_key, &c, &st);
    return finish(rc, &st, &c, path, p, err);
}

dl_status dl_lab_load_string(const char *text, const char *name, dl_params *p, dl_err *err)
{
    lab_ctx c;
    memset(&c, 0, sizeof c);
    c.work = *p;
    dl_ini_status st;
    int rc = dl_ini_parse_string(text, on_key, &c, &st);
    return finish(rc, &st, &c, name, p, err);
}

/* ---- dl_lab_update ------------------------------------------------------- */

#define LAB_MAX_BYTES (1L << 20)

static const char *skip_ws(const char *s, const char *end)
{
    while (s < end && (*s == ' ' || *s == '\t'))
        s++;
    return s;
}

/* Section name of a "[name]" line into out (empty if not a section line). */
static int section_of(const char *s, const char *end, char *out, size_t n)
{
    s = skip_ws(s, end);
    if (s == end || *s != '[')
        return 0;
    const char *close = memchr(s, ']', (size_t)(end - s));
    if (!close)
        return 0;
    const char *a = skip_ws(s + 1, close);
    const char *b = close;
    while (b > a && (b[-1] == ' ' || b[-1] == '\t'))
        b--;
    size_t len = (size_t)(b - a) < n - 1 ? (size_t)(b - a) : n - 1;
    memcpy(out, a, len);
    out[len] = '\0';
    return 1;
}

/* True when the line is `key = ...` or `key: ...` for this key (inih's two
 * separators); sets *tail to an inline ';' comment to keep, if any. */
static int is_key_line(const char *s, const char *end, const char *key, const char **tail)
{
    s = skip_ws(s, end);
    if (s == end || *s == ';' || *s == '#' || *s == '[')
        return 0;
    const char *sep = s;
    while (sep < end && *sep != '=' && *sep != ':')
        sep++;
    if (sep == end)
        return 0;
    const char *b = sep;
    while (b > s && (b[-1] == ' ' || b[-1] == '\t'))
        b--;
    size_t kl = strlen(key);
    if ((size_t)(b - s) != kl || memcmp(s, key, kl) != 0)
        return 0;
    *tail = NULL;
    for (const char *q = sep + 1; q < end; q++)
        if (*q == ';' && (q[-1] == ' ' || q[-1] == '\t')) {
            *tail = q;
            break;
        }
    return 1;
}

static char *read_all(const char *path, size_t *len, int *missing, dl_status *why,
                      dl_err *err)
{
    *missing = 0;
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        if (errno == ENOENT) {
            *missing = 1;
            *len = 0;
            char *empty = malloc(1);
            if (empty)
                empty[0] = '\0';
            return empty;
        }
        dl_fail(err, DL_EIO, "%s: cannot open the lab file: %s", path, strerror(errno));
        return NULL;
    }
    char *buf = malloc((size_t)LAB_MAX_BYTES + 1);
    if (!buf) {
        fclose(fp);
        dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
        return NULL;
    }
    size_t n = fread(buf, 1, (size_t)LAB_MAX_BYTES + 1, fp);
    int bad = ferror(fp);
    fclose(fp);
    if (bad || n > (size_t)LAB_MAX_BYTES) {
        free(buf);
        dl_fail(err, DL_EIO, bad ? "%s: read error" : "%s: larger than 1 MiB: not a lab file",
                path);
        return NULL;
    }
    const char *nul = memchr(buf, '\0', n);
    if (nul) {
        /* the loader refuses it too: a file the updater kept would not load
         * (and the validation in memory would stop at the NUL) */
        dl_ini_status st = {1, 0, 0};
        for (const char *q = buf; q < nul; q++)
            st.line += *q == '\n';
        char msg[1200];
        dl_ini_describe(DL_INI_NUL, &st, path, "lab file", msg, sizeof msg);
        free(buf);
        *why = dl_fail(err, DL_EINVAL, "%s", msg);
        return NULL;
    }
    buf[n] = '\0';
    *len = n;
    return buf;
}

dl_status dl_lab_update(const char *path, const char *section, const char *key,
                        const char *value, dl_err *err)
{
    dl_params probe;
    dl_params_default(&probe);
    char where[1100];
    snprintf(where, sizeof where, "%s: ", path);
    dl_status s = dl_params_set(&probe, section, key, value, where, err);
    if (s != DL_OK)
        return s;
    size_t len;
    int missing;
    dl_status why = DL_EIO;
    char *old = read_all(path, &len, &missing, &why, err);
    if (!old)
        return missing ? DL_ENOMEM : why;

    char *text = NULL;
    size_t text_len = 0;
    FILE *mem = open_memstream(&text, &text_len);
    if (!mem) {
        free(old);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
    }
    /* Pass 1: where does the key go if absent (after the last non-blank,
     * non-comment line of the section's last occurrence)? */
    const char *end = old + len;
    const char *insert_after = NULL;
    int replaced = 0, in_sec = 0;
    char cur[128];
    for (const char *l = old; l < end;) {
        const char *nl = memchr(l, '\n', (size_t)(end - l));
        const char *le = nl ? nl : end;
        const char *tail;
        if (section_of(l, le, cur, sizeof cur)) {
            in_sec = strcmp(cur, section) == 0;
            if (in_sec)
                insert_after = le;
        } else if (in_sec) {
            const char *t = skip_ws(l, le);
            if (t < le && *t != ';' && *t != '#' && *t != '\r')
                insert_after = le;
            if (is_key_line(l, le, key, &tail))
                replaced = 1;
        }
        l = nl ? nl + 1 : end;
    }
    /* Pass 2: copy, replacing or inserting. */
    in_sec = 0;
    for (const char *l = old; l < end;) {
        const char *nl = memchr(l, '\n', (size_t)(end - l));
        const char *le = nl ? nl : end;
        const char *tail = NULL;
        if (section_of(l, le, cur, sizeof cur))
            in_sec = strcmp(cur, section) == 0;
        if (in_sec && replaced && is_key_line(l, le, key, &tail)) {
            fprintf(mem, "%s = %s", key, value);
            if (tail) {
                fputc(' ', mem);
                fwrite(tail, 1, (size_t)(le - tail), mem);
            } else if (le > l && le[-1] == '\r') {
                fputc('\r', mem);
            }
        } else {
            fwrite(l, 1, (size_t)(le - l), mem);
        }
        if (nl)
            fputc('\n', mem);
        if (!replaced && insert_after == le) {
            if (!nl)
                fputc('\n', mem);
            fprintf(mem, "%s = %s\n", key, value);
        }
        l = nl ? nl + 1 : end;
    }
    if (!replaced && !insert_after) {
        if (len > 0 && old[len - 1] != '\n')
            fputc('\n', mem);
        fprintf(mem, "%s[%s]\n%s = %s\n", len > 0 ? "\n" : "", section, key, value);
    }
    free(old);
    if (fclose(mem) != 0 || !text) {
        free(text);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
    }
    /* The whole new file must load: cross-field rules included. */
    dl_params check;
    dl_params_default(&check);
    s = dl_lab_load_string(text, path, &check, err);
    if (s != DL_OK) {
        free(text);
        return s;
    }
    /* dl_out keeps the file's permissions and writes a symlinked lab file
     * where it really is */
    dl_out o;
    s = dl_out_open(&o, path, err);
    if (s != DL_OK) {
        free(text);
        return s;
    }
    fwrite(text, 1, text_len, o.fp);
    free(text);
    return dl_out_commit(&o, err);
}
