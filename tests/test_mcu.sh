#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The shaker firmware under QEMU (tests/mcu/run.sh), parts 1 and 2: the
# unit tests on the target and the board's renders against the host's.
# Both run under -icount (virtual time counts instructions), so they do not
# follow the wall clock and run beside other tests; part 3, shaker --serial
# through a pty, does (tests/test_mcu_serial.sh).  Once: not again in the
# sanitizer pass, whose build does not change the target's images.
set -u
cd "$(dirname "$0")/.."
if [ "${DROPLAB_SANITIZED:-0}" = 1 ]; then
    echo "skip: mcu: runs once, in the normal pass (the sanitizers do not reach the target)"
    exit 0
fi
MCU_PARTS="1 2" exec bash tests/mcu/run.sh
