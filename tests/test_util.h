/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_TEST_UTIL_H
#define DROPLAB_TEST_UTIL_H

/* cmocka helpers: tolerance asserts that print expected, actual and the
 * tolerance, in the manner of Box2D's ENSURE_SMALL. */

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

/* The sanitizer pass (`make sanitize`, CI) sets DROPLAB_SANITIZED=1: tests
 * whose cost is statistics rather than code paths run smaller there. */
static inline int test_sanitized(void)
{
    const char *s = getenv("DROPLAB_SANITIZED");
    return s && strcmp(s, "1") == 0;
}

#define assert_close(actual, expected, tol)                                              \
    do {                                                                                 \
        double a_ = (actual), e_ = (expected), t_ = (tol);                               \
        if (!(fabs(a_ - e_) <= t_)) {                                                    \
            print_error("%s = %.17g, expected %.17g within %.3g (off by %.3g)\n",        \
                        #actual, a_, e_, t_, fabs(a_ - e_));                              \
            fail();                                                                      \
        }                                                                                \
    } while (0)

/* The same, naming what is compared (a loop's case, a signal's property). */
#define assert_close_msg(actual, expected, tol, what)                                    \
    do {                                                                                 \
        double a_ = (actual), e_ = (expected), t_ = (tol);                               \
        if (!(fabs(a_ - e_) <= t_)) {                                                    \
            print_error("%s: %s = %.17g, expected %.17g within %.3g (off by %.3g)\n",    \
                        (what), #actual, a_, e_, t_, fabs(a_ - e_));                      \
            fail();                                                                      \
        }                                                                                \
    } while (0)

#define assert_rel_close(actual, expected, rel)                                          \
    assert_close(actual, expected, (rel) * fabs((double)(expected)))

#define assert_ok(status_expr, err)                                                      \
    do {                                                                                 \
        dl_status s_ = (status_expr);                                                    \
        if (s_ != DL_OK) {                                                               \
            print_error("%s failed (%d): %s\n", #status_expr, (int)s_, (err).msg);       \
            fail();                                                                      \
        }                                                                                \
    } while (0)

#define assert_contains(haystack, needle)                                                \
    do {                                                                                 \
        if (!strstr((haystack), (needle))) {                                             \
            print_error("'%s' does not contain '%s'\n", (haystack), (needle));          \
            fail();                                                                      \
        }                                                                                \
    } while (0)

#endif
