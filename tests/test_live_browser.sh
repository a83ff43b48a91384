#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# droplab live in Debian's Chromium (headless) driven by puppeteer-core
# (tests/live/browser.mjs): the page, its stream, the gamma slider, the
# screenshots' content, a viewer without the token, the exported lesson
# offline.  DROPLAB_SCREENSHOT_OUT=docs/img/live.png also writes the
# README's picture.
set -u
source tests/live/env.sh "the browser test"
if [ ! -x "$CHROMIUM" ]; then
    echo "skip: the browser test: no $CHROMIUM (make deps installs Debian's chromium)"
    exit 0
fi
D=${DROPLAB:-build/droplab}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$D" live --export "$out/lesson.html" --seconds 4 --speed slow10 --x0 0.25 || exit 1
case "$D" in /*) ;; *) D="../../$D" ;; esac
cd tests/live && node browser.mjs "$D" "$out" "$out/lesson.html"
