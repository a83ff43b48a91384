/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_text.h"

#include <stdio.h>
#include <stdlib.h>

/* ---- the C locale, whatever the program's ---------------------------- */

#ifdef DL_C_LOCALE_ONLY
/* A microcontroller's libc (picolibc, firmware/mcu) has only the C locale
 * and no threads: there is nothing to switch. */
dl_locale dl_c_locale_push(void) { return NULL; }
void dl_c_locale_pop(dl_locale previous) { (void)previous; }
#else
#include <locale.h>
#include <pthread.h>

static locale_t c_locale;
static pthread_once_t c_locale_once = PTHREAD_ONCE_INIT;

static void make_c_locale(void)
{
    c_locale = newlocale(LC_ALL_MASK, "C", (locale_t)0);
}

dl_locale dl_c_locale_push(void)
{
    pthread_once(&c_locale_once, make_c_locale);
    return c_locale ? (dl_locale)uselocale(c_locale) : NULL;
}

void dl_c_locale_pop(dl_locale previous)
{
    if (previous)
        uselocale((locale_t)previous);
}
#endif

const char *dl_format_double(char *buf, size_t size, double v)
{
    /* The shortest of %.15g..%.17g that reads back to the same double. */
    dl_locale old = dl_c_locale_push();
    for (int prec = 15; prec <= 17; prec++) {
        snprintf(buf, size, "%.*g", prec, v);
        if (strtod(buf, NULL) == v)
            break;
    }
    dl_c_locale_pop(old);
    return buf;
}
