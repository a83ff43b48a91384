/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_MCU_HARNESS_H
#define DROPLAB_MCU_HARNESS_H

/* A minimal unit-test harness for the target (cmocka needs a hosted C
 * library): cases run in order, a failed CHECK ends its case, the image's
 * exit status (semihosting SYS_EXIT_EXTENDED, QEMU's own exit status) is
 * the number of failed cases, capped at 100; a fault is 70. */

#include <stddef.h>

typedef struct mt_case {
    const char *name;
    void (*fn)(void);
} mt_case;

void mt_fail(const char *file, int line, const char *what);
void mt_print(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
int mt_main(const mt_case *cases, size_t n);

#define CHECK(c)                                        \
    do {                                                \
        if (!(c)) {                                     \
            mt_fail(__FILE__, __LINE__, #c);            \
            return;                                     \
        }                                               \
    } while (0)

#define CHECKF(c, ...)                                  \
    do {                                                \
        if (!(c)) {                                     \
            mt_print(__VA_ARGS__);                      \
            mt_fail(__FILE__, __LINE__, #c);            \
            return;                                     \
        }                                               \
    } while (0)

#endif
