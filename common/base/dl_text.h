/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_TEXT_H
#define DROPLAB_DL_TEXT_H

/* Text whatever the locale: the C locale per thread, the shortest exact
 * decimal form of a double, and the version every output names. */

#include <stddef.h>

/* Switches the calling thread to the C locale (for '.' decimal points
 * whatever setlocale() did); returns what to restore with dl_c_locale_pop. */
/* The previous thread locale (a POSIX locale_t), opaque here so that the
 * header compiles under plain C11. */
typedef void *dl_locale;
dl_locale dl_c_locale_push(void);
void dl_c_locale_pop(dl_locale previous);

/* The shortest decimal text (C locale) that reads back as exactly v. */
const char *dl_format_double(char *buf, size_t size, double v);

#ifndef DROPLAB_VERSION
#define DROPLAB_VERSION "0.0.0"
#endif
#ifndef DROPLAB_GIT
#define DROPLAB_GIT "unknown"
#endif

#endif
