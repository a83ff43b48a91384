#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# droplab live in Debian's Chromium (headless) driven by puppeteer-core
# (tests/live/browser.mjs, tests/live/layout.mjs) at a projector's
# 1280x800: the projected page's layout and text size, no token on it or
# on a viewer's, the presenter's controls (slider, pause, step, reset), a
# viewer refused, the screenshots' content, the QR code, the exported
# lesson offline with pause, step, speed and reset.
# DROPLAB_SCREENSHOT_OUT=docs/img/live.png also writes the README's picture.
set -u
source tests/live/env.sh "the browser test"
if [ ! -x "$CHROMIUM" ]; then
    echo "skip: the browser test: no $CHROMIUM (make deps installs Debian's chromium)"
    exit 0
fi
D=${DROPLAB:-build/droplab}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# a short lesson: 1 s of the model in slow motion, 3 s at real time
"$D" live --export "$out/lesson.html" --seconds 4 --slow-seconds 1 --speed slow10 --x0 0.25 || exit 1
case "$D" in /*) ;; *) D="../../$D" ;; esac
# the picture's path as given from the top of the tree (the test runs in tests/live)
case "${DROPLAB_SCREENSHOT_OUT:-}" in "" | /*) ;; *) export DROPLAB_SCREENSHOT_OUT="$PWD/$DROPLAB_SCREENSHOT_OUT" ;; esac
cd tests/live && node browser.mjs "$D" "$out" "$out/lesson.html"
