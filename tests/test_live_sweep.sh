#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The class sweep of droplab live (tests/live/sweep.mjs): 30 simulated
# phones run the WebAssembly model and post their D; bad input from a
# phone is refused; the presenter's run is unaffected.  Skipped without
# emcc (no WebAssembly model) or node.
set -u
source tests/live/env.sh "the class-sweep test"
if ! command -v emcc >/dev/null; then
    echo "skip: the class-sweep test: no emcc (make deps installs Debian's emscripten)"
    exit 0
fi
BUILD=${BUILD:-build}
D=${DROPLAB:-$BUILD/droplab}
case "$D" in /*) ;; *) D="$PWD/$D" ;; esac
web=$(cd "$BUILD/web" && pwd)
cd tests/live && node sweep.mjs "$D" "$web"
