#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The WebAssembly build of the model (make web) under node's test runner
# (tests/web/*.test.mjs): conformance vectors, statistics against native's
# bootstrap, the registry's ranges, the bit-identity report.  Skipped, with
# the reason, without emcc or node; the normal pass only (wasm has no
# sanitizer build).
set -u
BUILD=${BUILD:-build}
if [ "${DROPLAB_SANITIZED:-0}" = 1 ]; then
    echo "skip: the web tests run in the normal pass only"
    exit 0
fi
if ! command -v emcc >/dev/null; then
    echo "skip: the web tests: no emcc (make deps installs Debian's emscripten)"
    exit 0
fi
if ! command -v node >/dev/null; then
    echo "skip: the web tests: no node (make deps installs Debian's nodejs)"
    exit 0
fi
for f in web/droplab-model.wasm web/droplab-model.js web/droplab.js web-build/native-probe; do
    if [ ! -e "$BUILD/$f" ]; then
        echo "$BUILD/$f missing: make test builds it (make web)" >&2
        exit 1
    fi
done
BUILD=$BUILD DROPLAB=${DROPLAB:-$BUILD/droplab} node --test tests/web/
