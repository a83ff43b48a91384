#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# Runs every test program ($BUILD/tests/test_*) and every shell test
# (tests/test_*.sh), each from the repository root, and ends with the line
# "N passed, N failed".  A test's output is shown only when it fails (or
# with VERBOSE=1).
set -u
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
export BUILD DROPLAB="$BUILD/droplab" SHAKER="$BUILD/shaker"
export LC_ALL=C.UTF-8 DROPLAB_NO_PROGRESS=1 JACK_NO_START_SERVER=1
source tests/real_data.sh
real_data_link "$BUILD"
[ -e "$BUILD/real-data" ] || echo "note: $REAL_DATA_HOWTO; the tests that need them skip"
passed=0 failed=0 skipped=0 failures=()
log=$(mktemp -d)
trap 'rm -rf "$log"' EXIT
for t in "$BUILD"/tests/test_* tests/test_*.sh; do
    [ -e "$t" ] || continue
    case "$t" in *.d) continue ;; esac
    name=$(basename "$t")
    # a binary whose source is gone (a renamed test) is stale: skip it
    [[ "$t" == *.sh ]] || [ -f "tests/$name.c" ] || continue
    start=$EPOCHREALTIME
    if [[ "$t" == *.sh ]]; then cmd=(bash "$t"); else cmd=("$t"); fi
    # exit status 77: the whole test skipped (its "skip:" line says why)
    "${cmd[@]}" >"$log/$name.out" 2>&1
    rc=$?
    if [ "$rc" -eq 0 ]; then
        passed=$((passed + 1)) status=ok
    elif [ "$rc" -eq 77 ]; then
        status=skip
        grep -q '^skip:' "$log/$name.out" || echo "skip: $name (exit 77)" >>"$log/$name.out"
    else
        failed=$((failed + 1)) status=FAIL failures+=("$name")
    fi
    secs=$(awk -v a="$start" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }')
    # cases a passing program skipped (cmocka's skip(), a script's "skip:"
    # line) are reported and counted, never taken for passes
    nskip=0
    [ "$status" != skip ] && nskip=$(grep -e '^\[  SKIPPED \] test_' -e '^skip:' "$log/$name.out" | sort -u | wc -l)
    skipped=$((skipped + nskip))
    note=""
    [ "$nskip" -gt 0 ] && note=" ($nskip skipped: $(grep -h -e '^\[  SKIPPED \] test_' -e '^skip:' "$log/$name.out" | sort -u | sed 's/^\[  SKIPPED \] //; s/^skip: //' | tr '\n' ';' | cut -c1-120))"
    [ "$status" = skip ] && note=" ($(tail -n 1 "$log/$name.out" | cut -c1-120))"
    printf '%-4s %-36s %6ss%s\n' "$status" "$name" "$secs" "$note"
    if [ "$status" = FAIL ] || [ "${VERBOSE:-0}" = 1 ]; then
        sed 's/^/     | /' "$log/$name.out" | tail -n 60
    fi
done
echo
[ ${#failures[@]} -gt 0 ] && echo "failed: ${failures[*]}"
echo "$passed passed, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ] && [ "$passed" -gt 0 ]
