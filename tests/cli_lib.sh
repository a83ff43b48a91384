# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# Shared by the command-line tests (source it): a temporary folder $tmp
# removed on exit, `check NAME COMMAND...` (passes when the command
# succeeds), `expect_error NAME TEXT... -- COMMAND...` (passes when the
# command fails and stdout or stderr holds every TEXT), and `finish`, which
# prints "N passed, N failed" and exits non-zero on any failure.
set -u
D=${DROPLAB:-build/droplab}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0 checks=0

check() {
    local name=$1; shift
    checks=$((checks + 1))
    if "$@"; then :; else echo "FAIL: $name"; fails=$((fails + 1)); fi
}

expect_error() {
    local name=$1; shift
    local needles=()
    while [ "$1" != -- ]; do needles+=("$1"); shift; done
    shift
    checks=$((checks + 1))
    "$@" >"$tmp/out" 2>"$tmp/err"
    local rc=$?
    if [ $rc -eq 0 ]; then echo "FAIL: $name: exit 0"; fails=$((fails + 1)); return; fi
    for n in "${needles[@]}"; do
        if ! grep -qF -- "$n" "$tmp/err" "$tmp/out"; then
            echo "FAIL: $name: message lacks '$n':"; sed 's/^/    /' "$tmp/err"
            fails=$((fails + 1)); return
        fi
    done
}

finish() {
    echo "$((checks - fails)) passed, $fails failed"
    [ $fails -eq 0 ]
    exit $?
}
