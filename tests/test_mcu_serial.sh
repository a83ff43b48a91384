#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The shaker firmware under QEMU (tests/mcu/run.sh), part 3: shaker
# --serial drives the emulated board through a pty.  Its timeouts follow
# the wall clock, so tests/run.sh runs it alone.  Once: not again in the
# sanitizer pass (the sanitized shaker is the host side only, and the
# serial protocol's parser is fuzzed: the shaker target).
set -u
cd "$(dirname "$0")/.."
if [ "${DROPLAB_SANITIZED:-0}" = 1 ]; then
    echo "skip: mcu serial: runs once, in the normal pass (the sanitizers do not reach the target)"
    exit 0
fi
MCU_PARTS=3 exec bash tests/mcu/run.sh
