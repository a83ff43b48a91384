/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_lab.h"

#include <ini.h>
#include <stdio.h>
#include <string.h>

/* inih calls the handler once per key; its line number is only available as
 * ini_parse()'s return value (the line of the first error), so the handler
 * keeps the first message and the caller prefixes the line. */
typedef struct lab_ctx {
    dl_params work;
    dl_err first;
    int failed;
} lab_ctx;

static int on_key(void *user, const char *section, const char *name, const char *value)
{
    lab_ctx *c = user;
    if (c->failed)
        return 0;
    if (section[0] == '\0') {
        dl_fail(&c->first, DL_EINVAL, "key '%s' is outside any [section]", name);
        c->failed = 1;
        return 0;
    }
    if (dl_params_set(&c->work, section, name, value, "", &c->first) != DL_OK) {
        c->failed = 1;
        return 0;
    }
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
    int rc = ini_parse(path, on_key, &c);
    return finish(rc, &c, path, p, err);
}

dl_status dl_lab_load_string(const char *text, const char *name, dl_params *p, dl_err *err)
{
    lab_ctx c;
    memset(&c, 0, sizeof c);
    c.work = *p;
    int rc = ini_parse_string(text, on_key, &c);
    return finish(rc, &c, name, p, err);
}
