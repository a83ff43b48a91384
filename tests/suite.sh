#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# `make test`, in order: the browser tests' npm packages fetched while the
# build runs; the build, `make check`, the WebAssembly and microcontroller
# builds; the suite (tests/run.sh).  Under CI=true also the fuzz smoke and
# the suite again under ASan + UBSan with the real files hidden.  Their two
# trees (clang + libFuzzer, gcc + sanitizers) are built, and the fuzz smoke
# run, at the lowest priority while the normal pass runs: its last tests
# follow the wall clock
# and leave most of both cores idle, and a nice-19 build takes only what
# they leave (the kernel gives a nice-0 task ~70x its weight).  Each phase's
# time is printed, so a slow one is seen.
set -u
cd "$(dirname "$0")/.."
MAKE=${MAKE:-make}
BUILD=${BUILD:-build}
CI=${CI:-}
logs=$BUILD/suite
mkdir -p "$logs"
start=$EPOCHREALTIME
phase() { awk -v a="$start" -v b="$EPOCHREALTIME" -v w="$1" 'BEGIN { printf "make test: %s done at %.0f s\n", w, b - a }'; }
bg=()
trap 'for p in "${bg[@]}"; do kill -- -"$p" 2>/dev/null; done' EXIT
# run_bg LOG NICE CMD...: CMD in its own process group (killed with it on
# exit), in this session: setsid would put it in a scheduler autogroup of
# its own, which the kernel shares the cores with equally whatever its nice
# (measured: the tests beside a setsid'd nice-19 build got half the cores)
run_bg() {
    local log=$1 n=$2
    shift 2
    set -m
    nice -n "$n" "$@" >"$log" 2>&1 </dev/null &
    bg+=($!)
    set +m
}
wait_bg() { # wait_bg PID LOG WHAT: its status; its log's tail when it failed
    local rc
    wait "$1"
    rc=$?
    [ "$rc" -eq 0 ] || { tail -n 40 "$2" | sed 's/^/     | /'; echo "make test: $3 failed (log: $2)" >&2; }
    return "$rc"
}

run_bg "$logs/test-deps.log" 0 "$MAKE" --no-print-directory test-deps
deps_pid=${bg[-1]}
for t in all check web-if-emcc mcu-maybe; do
    "$MAKE" --no-print-directory "$t" || exit 1
done
wait_bg "$deps_pid" "$logs/test-deps.log" "npm ci in tests/live" || exit 1
cat "$logs/test-deps.log"
phase "build and checks"

if [ "$CI" = true ]; then
    # the fuzz smoke too: each target for a few seconds (libFuzzer's clock
    # is the wall's, and the cores are mostly idle by then)
    rm -f "$logs/fuzz-run.log" "$logs/fuzz.rc"
    run_bg "$logs/trees.log" 19 bash -c "$MAKE --no-print-directory fuzz-build &&
        { $MAKE --no-print-directory fuzz-run FUZZ_SECONDS=${FUZZ_SMOKE_SECONDS:-2} >'$logs/fuzz-run.log' 2>&1; echo \$? >'$logs/fuzz.rc'; } &&
        $MAKE --no-print-directory sanitize-build"
    trees_pid=${bg[-1]}
fi
rc=0
# pass NAME CMD...: CMD's output shown and kept; its "N passed, N failed"
# line added to the totals printed last
totals=()
pass() {
    local name=$1
    shift
    "$@" 2>&1 | tee "$logs/$name.log"
    local st=${PIPESTATUS[0]}
    totals+=("$name: $(grep -E '^[0-9]+ passed, [0-9]+ failed' "$logs/$name.log" | tail -n 1)")
    return "$st"
}
pass suite env BUILD="$BUILD" tests/run.sh || rc=1
phase "the suite"
[ "$CI" = true ] || exit "$rc"

wait_bg "$trees_pid" "$logs/trees.log" "the fuzz and sanitizer builds" || exit 1
phase "the fuzz smoke and the sanitizer tree (beside the suite)"
pass fuzz cat "$logs/fuzz-run.log"
[ "$(cat "$logs/fuzz.rc")" = 0 ] || rc=1
pass sanitizers env DROPLAB_REAL_DATA=none "$MAKE" --no-print-directory sanitize-run || rc=1
phase "the sanitizer pass"
echo
printf 'make test: %s\n' "${totals[@]}"
# the closing line: all three passes
printf '%s\n' "${totals[@]}" | awk -F'[:,] *' '{ for (i = 2; i <= NF; i++) { split($i, w, " "); n[w[2]] += w[1] } }
    END { printf "%d passed, %d failed, %d skipped\n", n["passed"], n["failed"], n["skipped"] }'
exit "$rc"
