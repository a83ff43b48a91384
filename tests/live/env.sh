# SPDX-License-Identifier: MIT
# Sourced by tests/test_live_browser.sh and tests/test_live_load.sh: skips
# (a 'skip:' line, exit 0) when what they need is missing, saying what to do.
if [ "${DROPLAB_SANITIZED:-0}" = 1 ]; then
    echo "skip: $1 runs in the normal pass only (the sanitizer pass runs test_live_http.sh)"
    exit 0
fi
if ! command -v node >/dev/null; then
    echo "skip: $1: no node (make deps installs Debian's nodejs)"
    exit 0
fi
if [ ! -d tests/live/node_modules/puppeteer-core ] || [ ! -d tests/live/node_modules/pngjs ]; then
    echo "skip: $1: tests/live/node_modules missing (make test-deps runs npm ci there)"
    exit 0
fi
CHROMIUM=${CHROMIUM:-/usr/bin/chromium}
export CHROMIUM
