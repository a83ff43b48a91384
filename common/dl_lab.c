/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_lab.h"

#include "dl_ini.h"

#include <stdio.h>
#include <string.h>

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

static dl_status finish(int rc, lab_ctx *c, const char *name, dl_params *p, dl_err *err)
{
    if (rc == -1)
        return dl_fail(err, DL_EIO, "%s: cannot open the lab file", name);
    if (rc == -2)
        return dl_fail(err, DL_ENOMEM, "%s: out of memory while reading", name);
    if (rc > 0) {
        if (!c->failed)
            return dl_fail(err, DL_EINVAL,
                           "%s:%d: not an INI line (expected '[section]' or 'key = value')",
                           name, rc);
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
    int rc = dl_ini_parse_file(path, on_key, &c);
    return finish(rc, &c, path, p, err);
}

dl_status dl_lab_load_string(const char *text, const char *name, dl_params *p, dl_err *err)
{
    lab_ctx c;
    memset(&c, 0, sizeof c);
    c.work = *p;
    int rc = dl_ini_parse_string(text, on_key, &c);
    return finish(rc, &c, name, p, err);
}
