/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Must fail: abort() (as assert() calls it) in a case must never read as a
 * pass: tests/mcu/run.sh requires a non-zero exit status. */
#include <stdlib.h>

#include "harness.h"

static void aborts(void) { abort(); }

int main(void)
{
    static const mt_case cases[] = {{"aborts on purpose", aborts}};
    return mt_main(cases, sizeof cases / sizeof cases[0]);
}
