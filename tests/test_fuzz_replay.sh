#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The fuzz corpus as regression tests: every target of tests/fuzz/targets.txt
# (built by make all as $BUILD/fuzz/replay_NAME, with the sanitizers in the
# sanitizer pass) runs once on every stored input (tests/fuzz/corpus/NAME)
# and every seed (the built-in scenes, the real files).  A crash, a
# sanitizer report or a failed oracle fails the test.
source "$(dirname "$0")/cli_lib.sh"
B=${BUILD:-build}
source "$(dirname "$0")/real_data.sh"
real=$(real_data_dir)
while read -r name seeds; do
    case "$name" in '' | '#'*) continue ;; esac
    bin=$B/fuzz/replay_$name
    if [ ! -x "$bin" ]; then
        echo "FAIL: $bin is not built"; fails=$((fails + 1)); checks=$((checks + 1)); continue
    fi
    args=("tests/fuzz/corpus/$name")
    for s in $seeds; do
        name_s=$s
        case "$s" in @real/*) s=${real:-/nonexistent}/${s#@real/} ;; esac
        if [ "$s" = scenes: ]; then
            mkdir -p "$tmp/scenes"
            for sc in $($D scenes | awk 'NR > 1 { print $1 }'); do
                $D scenes --show "$sc" >"$tmp/scenes/$sc.ini"
            done
            args+=("$tmp/scenes")
        elif [ -e "$s" ]; then
            args+=("$s")
        else
            echo "skip: fuzz seeds $name_s (not there)"
        fi
    done
    check "replay $name" bash -c '"$@" >"'"$tmp"'/replay.out" 2>&1 || { cat "'"$tmp"'/replay.out"; exit 1; }' _ "$bin" "${args[@]}"
    [ -s "$tmp/replay.out" ] && echo "$name: $(tail -n 1 "$tmp/replay.out")"
done <tests/fuzz/targets.txt
finish
