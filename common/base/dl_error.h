/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_ERROR_H
#define DROPLAB_DL_ERROR_H

/* Errors are values: every fallible function returns a dl_status and, when it
 * is not DL_OK, fills a dl_err with a message that names what was wrong and
 * where (file, line, field, allowed range).  Library code never exits. */

typedef enum dl_status {
    DL_OK = 0,
    DL_EINVAL,   /* bad input: a value, a key, a file's content */
    DL_EIO,      /* a file could not be read or written */
    DL_ENUMERIC, /* a non-finite value or a solver that did not converge */
    DL_ENOMEM
} dl_status;

typedef struct dl_err {
    char msg[768];
} dl_err;

/* Formats into err (if err is non-NULL) and returns code, so that callers can
 * write `return dl_fail(err, DL_EINVAL, "...", ...)`. */
dl_status dl_fail(dl_err *err, dl_status code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Prefixes an existing message, e.g. with a file name. */
void dl_err_prefix(dl_err *err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

#endif
