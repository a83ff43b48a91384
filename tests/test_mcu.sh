#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The shaker firmware under QEMU (tests/mcu/run.sh), once: not again in
# the sanitizer pass, whose build does not change the target's images.
set -u
cd "$(dirname "$0")/.."
if [ "${DROPLAB_SANITIZED:-0}" = 1 ]; then
    echo "skip: mcu: runs once, in the normal pass (the sanitizers do not reach the target)"
    exit 0
fi
exec bash tests/mcu/run.sh
