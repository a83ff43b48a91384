#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# `shaker --hold phyphox:` end to end, with no sound card and no phone:
# shaker -> PortAudio -> a JACK server of its own (dummy driver) -> the
# plant (tests/plant.c: a loudspeaker 3 % weaker than its calibration,
# drifting, distorting) -> an emulated phone running phyphox
# (tests/phyphox_phone: its clock 2 % fast and 100 s ahead, its sensor 1 %
# slow) -> HTTP on 127.0.0.1 -> the shaker's loop.  At 400 Hz and at 100 Hz
# (the drive seen at its alias) the loop holds gamma; then the phone's
# sensor stalls, or the phone leaves the network: the level freezes, the
# console and the log say why, and the drive ramps down.  Skipped without
# jackd.
set -u
BUILD=${BUILD:-build}
SHAKER=${SHAKER:-$BUILD/shaker}
PHONE=$BUILD/tests/phyphox_phone
if ! command -v jackd >/dev/null; then
    echo "skip: jackd is not installed (make deps installs jackd2): the phone route is not run"
    exit 77
fi
if [ ! -x "$PHONE" ]; then
    echo "skip: $PHONE is not built (libjack-jackd2-dev missing at build time)"
    exit 77
fi
tmp=$(mktemp -d)
export JACK_DEFAULT_SERVER=droplab-phyphox-$$ JACK_NO_START_SERVER=1
# a period of 2048 frames: without real-time scheduling shorter ones miss
# deadlines on a loaded 2-core machine
jackd --no-realtime -d dummy -r 48000 -p 2048 >"$tmp/jackd.log" 2>&1 &
jpid=$!
ppid=
cleanup() {
    [ -n "$ppid" ] && kill "$ppid" 2>/dev/null && wait "$ppid" 2>/dev/null
    kill "$jpid" 2>/dev/null
    wait "$jpid" 2>/dev/null
    if [ -n "${KEEP:-}" ]; then echo "kept $tmp"; else rm -rf "$tmp"; fi
}
trap cleanup EXIT
for _ in $(seq 100); do
    jack_lsp >/dev/null 2>&1 && break
    sleep 0.05
done
if ! jack_lsp >/dev/null 2>&1; then
    echo "skip: the JACK dummy server did not start"
    sed 's/^/    /' "$tmp/jackd.log"
    exit 77
fi
fails=0
check() { # check NAME CONDITION...
    local name=$1
    shift
    if "$@"; then echo "ok   $name"; else echo "FAIL $name"; fails=$((fails + 1)); fi
}
has() { grep -q -- "$2" "$1"; }

# the calibration says 21.45 g per unit level (4.29 g at 0.2); the plant
# gives 20.8: open loop would drive gamma 3 % low
cat >"$tmp/lab.ini" <<'LAB'
[shaker]
level_at_threshold = 0.2
max_level = 0.5
[sensor]
freeze_s = 1.5
LAB

# run NAME "PHONE ARGS" SHAKER ARGS...: one shaker run against a fresh phone;
# once more if the dummy server underflowed (a loaded machine's deadline
# missed: the shaker rightly faults, but the run then says nothing of the
# loop)
run() {
    run_once "$@"
    if grep -q "audio underflow" "$tmp/$1.err"; then
        echo "note: $1: an audio underflow (a loaded machine): run again"
        run_once "$@"
    fi
}
run_once() {
    local name=$1 pargs=$2
    shift 2
    rm -f "$tmp/port"
    # shellcheck disable=SC2086
    "$PHONE" --port-file "$tmp/port" --clock-error 0.02 --rate-error -0.01 --offset 100 \
        $pargs 2>"$tmp/$name.phone" &
    ppid=$!
    for _ in $(seq 100); do
        [ -s "$tmp/port" ] && break
        sleep 0.05
    done
    "$SHAKER" --device system --hold "phyphox:http://127.0.0.1:$(cat "$tmp/port")" \
        --lab "$tmp/lab.ini" --ramp 0.5 --session "$tmp/$name.csv" "$@" \
        >"$tmp/$name.out" 2>"$tmp/$name.err"
    rc=$?
    kill "$ppid" 2>/dev/null
    wait "$ppid" 2>/dev/null
    ppid=
    grep -v '^#' "$tmp/$name.csv" | tail -n +2 >"$tmp/$name.rows"
}
# awk over the rows: $4 level, $7 measured gamma, $12 hold, $13 sensor
rows() { awk -F, "$2" "$tmp/$1.rows"; }

# held, then a fault: the measurement within 0.3 % of 1.047 from 6 s to
# 7.4 s (open loop is 3 % off; the phone's own standard error is 1e-4 at
# 400 Hz, 3e-4 at 100 Hz; a clocked sensor's window is 2 s and the hold
# begins at 2.6 s, so 6 s is settled; the window's 1 s lag behind the coil's
# 5 %/min drift costs 0.08 %), then frozen from the fault at 7.5 s at the
# last level held (never raised), down freeze_s = 1.5 s later
case_run() { # case_run NAME RATE FAULT SENSOR_STATE MESSAGE
    local name=$1 rate=$2 fault=$3 state=$4 text=$5
    run "$name" "--rate $rate --fault 7.5:$fault" --gamma 1.047 --duration 16
    check "$name: exit 1 (the drive ramped down on a fault)" test "$rc" -eq 1
    check "$name: holding" has "$tmp/$name.err" "hold: holding gamma/gamma_F 1.047"
    local n bad
    n=$(rows "$name" '$1 > 6 && $1 < 7.4 && $12 == "hold" && $13 == "ok" { n++ } END { print n + 0 }')
    check "$name: ~14 updates held in 1.4 s ($n)" test "$n" -ge 10
    bad=$(rows "$name" '$1 > 6 && $1 < 7.4 && ($7 < 1.047 * 0.997 || $7 > 1.047 * 1.003) { n++ } END { print n + 0 }')
    check "$name: measured within 0.3 % ($bad outside)" test "$bad" -eq 0
    check "$name: never above max_level" test "$(rows "$name" '$4 > 0.5 { n++ } END { print n + 0 }')" -eq 0
    check "$name: frozen, the sensor $state" \
        test "$(rows "$name" '$1 > 7.5 && $12 == "frozen" && $13 == "'"$state"'" { n++ } END { print n + 0 }')" -gt 3
    check "$name: never raised while frozen" \
        test "$(rows "$name" '$12 == "hold" { l = $5 } $12 == "frozen" && ($4 > l + 1e-9 || $5 > l + 1e-9) { n++ } END { print n + 0 }')" -eq 0
    check "$name: then down" test "$(rows "$name" '$1 > 8.9 && $12 == "down" { n++ } END { print n + 0 }')" -gt 0
    check "$name: the console says why" has "$tmp/$name.err" "$text"
    check "$name: silent at the end" has "$tmp/$name.rows" '^[0-9.]*,stopped,0,0,'
    if [ "$fails" -gt 0 ]; then
        sed 's/^/    | /' "$tmp/$name.err" "$tmp/$name.phone" | tail -n 30
    fi
}
case_run stall400 400 stall stalled "no new sample"
if [ "${DROPLAB_SANITIZED:-0}" = 1 ]; then
    echo "skip: the 100 Hz run is not repeated under the sanitizers (time; the normal pass runs it)"
else
    case_run gone100 100 gone gone "remote access"
fi
[ "$fails" -eq 0 ]
