/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Must fail: a failing check must give a non-zero exit status under QEMU
 * (tests/mcu/run.sh requires it), or the on-target tests could not fail. */
#include "harness.h"

static void passes(void) { CHECK(1 + 1 == 2); }
static void fails(void)
{
    volatile int two = 2;
    CHECK(two == 3);
}

int main(void)
{
    static const mt_case cases[] = {{"passes", passes}, {"fails on purpose", fails}};
    return mt_main(cases, sizeof cases / sizeof cases[0]);
}
