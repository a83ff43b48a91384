#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# Runs every test program ($BUILD/tests/test_*) and every shell test
# (tests/test_*.sh), each from the repository root, and ends with the line
# "N passed, N failed, N skipped"; each test's line gives its wall and
# processor seconds (all its processes).  A test's output is shown only when it
# fails (or with VERBOSE=1).  TEST_JOBS=N (CI: 2) runs N tests at a time,
# except those whose checks follow the wall clock (real-time audio through
# JACK, the emulated board's serial line, browsers' timers, load, MPI on
# both cores): they run afterwards, one at a time, with nothing beside them.
set -u
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
export BUILD DROPLAB="$BUILD/droplab" SHAKER="$BUILD/shaker"
export LC_ALL=C.UTF-8 DROPLAB_NO_PROGRESS=1 JACK_NO_START_SERVER=1
source tests/real_data.sh
real_data_link "$BUILD"
[ -e "$BUILD/real-data" ] || echo "note: $REAL_DATA_HOWTO; the tests that need them skip"
JOBS=${TEST_JOBS:-1}
ALONE=" test_shaker_hold.sh test_hold_phyphox.sh test_mcu_serial.sh test_live_load.sh test_live_browser.sh test_web_browser.sh test_live_http.sh test_live_sweep.sh test_cluster.sh test_shaker_e2e "
passed=0 failed=0 skipped=0 failures=()
log=$(mktemp -d)
trap 'rm -rf "$log"' EXIT

tests=()
for t in "$BUILD"/tests/test_* tests/test_*.sh; do
    [ -e "$t" ] || continue
    case "$t" in *.d) continue ;; esac
    name=$(basename "$t")
    # a binary whose source is gone (a renamed test) is stale: skip it
    [[ "$t" == *.sh ]] || [ -f "tests/$name.c" ] || continue
    tests+=("$t")
done

run_one() { # run_one TEST: its output, exit status and seconds into $log
    local t=$1 name start
    name=$(basename "$t")
    start=$EPOCHREALTIME
    # in a subshell, whose `times` are then the test's own processor time
    (
        if [[ "$t" == *.sh ]]; then bash "$t"; else "$t"; fi >"$log/$name.out" 2>&1
        echo $? >"$log/$name.rc"
        times >"$log/$name.times" # not in a pipe: a pipe's side is a child of its own
        awk 'NR == 2 { split($1, u, /[ms]/); split($2, s, /[ms]/)
                       printf "%.1f", u[1] * 60 + u[2] + s[1] * 60 + s[2] }' "$log/$name.times" >"$log/$name.cpu"
    )
    awk -v a="$start" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }' >"$log/$name.secs"
}

report() { # report TEST: one line, counted; the output when it failed
    local name rc status nskip note
    name=$(basename "$1")
    rc=$(cat "$log/$name.rc")
    # exit status 77: the whole test skipped (its "skip:" line says why)
    if [ "$rc" -eq 0 ]; then
        passed=$((passed + 1)) status=ok
    elif [ "$rc" -eq 77 ]; then
        status=skip skipped=$((skipped + 1))
        grep -q '^skip:' "$log/$name.out" || echo "skip: $name (exit 77)" >>"$log/$name.out"
    else
        failed=$((failed + 1)) status=FAIL failures+=("$name")
    fi
    # cases a passing program skipped (cmocka's skip(), a script's "skip:"
    # line) are reported and counted, never taken for passes
    nskip=0
    [ "$status" != skip ] && nskip=$(grep -e '^\[  SKIPPED \] test_' -e '^skip:' "$log/$name.out" | sort -u | wc -l)
    skipped=$((skipped + nskip))
    note=""
    [ "$nskip" -gt 0 ] && note=" ($nskip skipped: $(grep -h -e '^\[  SKIPPED \] test_' -e '^skip:' "$log/$name.out" | sort -u | sed 's/^\[  SKIPPED \] //; s/^skip: //' | tr '\n' ';' | cut -c1-120))"
    [ "$status" = skip ] && note=" ($(grep '^skip:' "$log/$name.out" | tail -n 1 | sed 's/^skip: //' | cut -c1-120))"
    printf '%-4s %-36s %6ss %6ss cpu%s\n' "$status" "$name" "$(cat "$log/$name.secs")" "$(cat "$log/$name.cpu")" "$note"
    if [ "$status" = FAIL ] || [ "${VERBOSE:-0}" = 1 ]; then
        sed 's/^/     | /' "$log/$name.out" | tail -n 60
    fi
}

# the others, JOBS at a time, reported in order once all are done
shared=() alone=()
for t in "${tests[@]}"; do
    if [[ "$ALONE" == *" $(basename "$t") "* ]]; then alone+=("$t"); else shared+=("$t"); fi
done
running=0
for t in "${shared[@]}"; do
    if [ "$JOBS" -le 1 ]; then
        run_one "$t"
        report "$t"
        continue
    fi
    run_one "$t" &
    running=$((running + 1))
    if [ "$running" -ge "$JOBS" ]; then
        wait -n
        running=$((running - 1))
    fi
done
wait
[ "$JOBS" -gt 1 ] && for t in "${shared[@]}"; do report "$t"; done
for t in "${alone[@]}"; do
    run_one "$t"
    report "$t"
done
echo
[ ${#failures[@]} -gt 0 ] && echo "failed: ${failures[*]}"
echo "$passed passed, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ] && [ "$passed" -gt 0 ]
