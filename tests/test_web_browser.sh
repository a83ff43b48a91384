#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# "Run here" in Debian's Chromium, headless (tests/live/here.mjs): the
# exported lesson runs the WebAssembly model offline, gamma changed on the
# page, the droplet, wave and histogram drawn checked in pixels against the
# model's state; the static page of make web.  Skipped without emcc (droplab
# then carries no WebAssembly model), Chromium or node.
set -u
source tests/live/env.sh "the run-here browser test"
if [ ! -x "$CHROMIUM" ]; then
    echo "skip: the run-here browser test: no $CHROMIUM (make deps installs Debian's chromium)"
    exit 0
fi
if ! command -v emcc >/dev/null; then
    echo "skip: the run-here browser test: no emcc (make deps installs Debian's emscripten)"
    exit 0
fi
BUILD=${BUILD:-build}
D=${DROPLAB:-$BUILD/droplab}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$D" live --export "$out/lesson.html" --seconds 4 --speed slow10 --x0 0.25 || exit 1
grep -q '<script id="wasm"' "$out/lesson.html" || { echo "the lesson carries no WebAssembly model" >&2; exit 1; }
web=$(cd "$BUILD/web" && pwd)
case "$D" in /*) ;; *) D="../../$D" ;; esac
cd tests/live && node here.mjs "$out/lesson.html" "$web" "$D"
