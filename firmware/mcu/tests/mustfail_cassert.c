/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Must fail: a failing C assert() (picolibc: a message, then abort())
 * must give a non-zero exit status under QEMU. */
#include <assert.h>

#include "harness.h"

static void asserts(void)
{
    volatile int two = 2;
    assert(two == 3);
}

int main(void)
{
    static const mt_case cases[] = {{"assert() fails on purpose", asserts}};
    return mt_main(cases, sizeof cases / sizeof cases[0]);
}
