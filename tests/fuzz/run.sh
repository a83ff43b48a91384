#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# Runs every fuzz target of tests/fuzz/targets.txt (or the one named) for
# FUZZ_SECONDS each, from its seeds, the stored corpus tests/fuzz/corpus/NAME
# and the inputs earlier runs found ($FUZZ_BUILD/corpus/NAME, kept between
# runs).  Called by `make fuzz`, which builds $FUZZ_BUILD/fuzz/fuzz_NAME.
# A crash, a leak, a timeout or a failed oracle stops with the input's path
# and what to do with it.  Ends with "N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
FUZZ_BUILD=${FUZZ_BUILD:-build-fuzz}
FUZZ_SECONDS=${FUZZ_SECONDS:-60}
DROPLAB=${DROPLAB:-build/droplab}
# inputs up to 64 KiB: fast enough for thousands of runs a second on text
# parsers (the replay reads whole seeds, up to 1 MiB)
MAX_LEN=65536
only=${1:-}
source tests/real_data.sh
real=$(real_data_dir)
passed=0 failed=0
while read -r name seeds; do
    case "$name" in '' | '#'*) continue ;; esac
    [ -n "$only" ] && [ "$name" != "$only" ] && continue
    bin=$FUZZ_BUILD/fuzz/fuzz_$name
    work=$FUZZ_BUILD/corpus/$name
    art=$FUZZ_BUILD/artifacts/$name
    mkdir -p "$work" "$art"
    dirs=("tests/fuzz/corpus/$name")
    for s in $seeds; do
        case "$s" in @real/*) s=${real:-/nonexistent}/${s#@real/} ;; esac
        if [ "$s" = scenes: ]; then
            # the built-in scenes, as droplab shows them
            for sc in $("$DROPLAB" scenes | awk 'NR > 1 { print $1 }'); do
                "$DROPLAB" scenes --show "$sc" >"$work/builtin-$sc.ini"
            done
        elif [ -d "$s" ]; then
            dirs+=("$s")
        elif [ -f "$s" ]; then
            cp "$s" "$work/" # libFuzzer takes folders only; the work corpus is in the build tree
        else
            echo "fuzz $name: seed $s is not there, skipped"
        fi
    done
    log=$art/log
    # a target's dictionary of tokens, where it has one
    dict=()
    [ -f "tests/fuzz/$name.dict" ] && dict=(-dict="tests/fuzz/$name.dict")
    "$bin" "${dict[@]}" -max_total_time="$FUZZ_SECONDS" -timeout=20 -rss_limit_mb=2048 -max_len=$MAX_LEN \
        -print_final_stats=1 -artifact_prefix="$art/" "$work" "${dirs[@]}" >"$log" 2>&1
    rc=$?
    execs=$(awk '/stat::number_of_executed_units/ { print $NF }' "$log")
    if [ "$rc" -eq 0 ]; then
        passed=$((passed + 1))
        printf 'ok   fuzz %-12s %4ss %10s executions, corpus %s\n' "$name" "$FUZZ_SECONDS" \
            "${execs:-?}" "$(ls "$work" | wc -l)"
    else
        failed=$((failed + 1))
        echo "FAIL fuzz $name (exit $rc):"
        grep -E 'ERROR|SUMMARY|fuzz oracle|runtime error|Test unit written' "$log" | head -20 | sed 's/^/     | /'
        echo "     | log: $log"
        echo "     | minimise: $bin -minimize_crash=1 -runs=20000 ARTIFACT, then keep it in"
        echo "     | tests/fuzz/corpus/$name/ (make test replays it) and fix the fault"
    fi
done <tests/fuzz/targets.txt
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ] && [ "$passed" -gt 0 ]
