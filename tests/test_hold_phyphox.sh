#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# `shaker --hold phyphox:` end to end, with no sound card and no phone:
# shaker -> PortAudio -> a JACK server of its own (dummy driver) -> the
# plant (tests/plant.c: a loudspeaker 3 % weaker than its calibration,
# drifting, distorting) -> an emulated phone running phyphox
# (tests/phyphox_phone: its clock 2 % fast and 100 s ahead, its sensor 1 %
# slow) -> HTTP on 127.0.0.1 -> the shaker's loop.  At 400 Hz the loop
# holds gamma, the phone leaves the network and comes back, then sends bad
# answers (cut mid-JSON, null values, a login page, a huge buffer): frozen
# at each, held again after it, the last one outlasting freeze_s: ramped
# down; at 100 Hz (the drive at its alias) it holds gamma and the sensor
# stalls (frozen, then the drive ramps down); the console and the log say
# why.  Every bad answer, each ramping down, in simulated time with the
# same client: tests/test_hold_faults.c.
# Bad addresses first (no JACK needed); the rest is skipped without jackd.
set -u
BUILD=${BUILD:-build}
SHAKER=${SHAKER:-$BUILD/shaker}
PHONE=$BUILD/tests/phyphox_phone
fails=0
check() { # check NAME CONDITION...
    local name=$1
    shift
    if "$@"; then echo "ok   $name"; else echo "FAIL $name"; fails=$((fails + 1)); fi
}
has() { grep -q -- "$2" "$1"; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# bad addresses: refused with the options (exit 2), before any device; a
# phone that is not there: refused at once (exit 1), no stream opened
printf '[shaker]\nlevel_at_threshold = 0.2\nmax_level = 0.5\n' >"$tmp/lab.ini"
bad_url() { # bad_url ADDRESS TEXT: refused with the options, nothing opened or written
    "$SHAKER" --device system --lab "$tmp/lab.ini" --gamma 1 --duration 5 --hold "$1" \
        --session "$tmp/bad.csv" >"$tmp/bad.out" 2>"$tmp/bad.err"
    local rc=$?
    check "refused: $1 (exit $rc)" test "$rc" -eq 2
    check "refused: $1 says why" has "$tmp/bad.err" "$2"
    check "refused: $1: nothing driven, no log" \
        test -z "$(ls "$tmp" | grep '^bad\.csv')$(grep -i 'stream\|device\|underflow' "$tmp/bad.err")"
}
bad_url "phyphox:http://user:pw@10.0.0.5:8080" "no user or password"
bad_url "phyphox:http://10.0.0.5:8080/get?accX" "no path, query or fragment"
bad_url "phyphox:https://10.0.0.5:8080" "only http://"
bad_url "phyphox:http://10.0.0.5:99999" "outside 1 to 65535"
"$SHAKER" --device system --lab "$tmp/lab.ini" --gamma 1 --duration 5 \
    --hold phyphox:http://127.0.0.1:9 >"$tmp/bad.out" 2>"$tmp/bad.err"
rc=$?
check "no phone there: exit 1 ($rc)" test "$rc" -eq 1
check "no phone there: says where it looked" has "$tmp/bad.err" "127.0.0.1:9 /config"
rm -rf "$tmp"
trap - EXIT

if ! command -v jackd >/dev/null; then
    echo "skip: jackd is not installed (make deps installs jackd2): the phone route is not run"
    [ "$fails" -eq 0 ] || exit 1
    exit 77
fi
if [ ! -x "$PHONE" ]; then
    echo "skip: $PHONE is not built (libjack-jackd2-dev missing at build time)"
    [ "$fails" -eq 0 ] || exit 1
    exit 77
fi
tmp=$(mktemp -d)
ppid=
source "$(dirname "$0")/jack_lib.sh"
# one server for each run (below), side by side; the sanitizers run one
servers="p400 p100"
[ "${DROPLAB_SANITIZED:-0}" = 1 ] && servers=p100
for srv in $servers; do
    if ! jack_start "$srv"; then
        echo "skip: the JACK dummy server did not start"
        [ "$fails" -eq 0 ] || exit 1
        exit 77
    fi
done
# the calibration says 21.45 g per unit level (4.29 g at 0.2); the plant
# gives 20.8: open loop would drive gamma 3 % low.  lab FREEZE_S writes it.
lab() {
    printf '[shaker]\nlevel_at_threshold = 0.2\nmax_level = 0.5\n[sensor]\nfreeze_s = %s\n' "$1" \
        >"$tmp/lab.ini"
}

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
    local port=$tmp/$name.port
    rm -f "$port"
    # shellcheck disable=SC2086
    "$PHONE" --port-file "$port" --clock-error 0.02 --rate-error -0.01 --offset 100 \
        --hv 0.03 --connect "${SHAKER_JACK_CLIENT:-PortAudio}:out_0" $pargs \
        2>"$tmp/$name.phone" &
    ppid=$!
    for _ in $(seq 100); do
        [ -s "$port" ] && break
        sleep 0.05
    done
    "$SHAKER" --device system --hold "phyphox:http://127.0.0.1:$(cat "$port")" \
        --lab "$tmp/lab.ini" --ramp 0.5 --session "$tmp/$name.csv" "$@" \
        >"$tmp/$name.out" 2>"$tmp/$name.err"
    rc=$?
    kill "$ppid" 2>/dev/null
    wait "$ppid" 2>/dev/null
    ppid=
    grep -v '^#' "$tmp/$name.csv" | tail -n +2 >"$tmp/$name.rows"
}
# awk over the rows: $4 level, $7 measured gamma, $12 hold, $13 sensor, $15 h/v
rows() { awk -F, "$2" "$tmp/$1.rows"; }

# Held: the measurement within 0.3 % of 1.047 over [FROM, TO] s (open loop
# is 3 % off; the phone's own standard error is 1e-4 at 400 Hz, 3e-4 at
# 100 Hz; a clocked sensor's window is 2 s, the hold begins at 2.5-3 s and
# is within 0.2 % by 6.5 s; the window's 1 s lag behind the coil's 5 %/min
# drift costs 0.1 %).
held_checks() { # held_checks NAME FROM TO
    local name=$1 from=$2 to=$3 n bad
    check "$name: holding" has "$tmp/$name.err" "hold: holding gamma/gamma_F 1.047"
    n=$(rows "$name" '$1 > '"$from"' && $1 < '"$to"' && $12 == "hold" && $13 == "ok" { n++ } END { print n + 0 }')
    check "$name: ~10 updates a second held from $from to $to s ($n)" \
        test "$n" -ge "$(awk -v a="$from" -v b="$to" 'BEGIN { print int((b - a) * 7) }')"
    bad=$(rows "$name" '$1 > '"$from"' && $1 < '"$to"' && ($7 < 1.047 * 0.997 || $7 > 1.047 * 1.003) { n++ } END { print n + 0 }')
    check "$name: measured within 0.3 % ($bad outside)" test "$bad" -eq 0
    check "$name: never above max_level" test "$(rows "$name" '$4 > 0.5 { n++ } END { print n + 0 }')" -eq 0
    # the phone's x axis sees 3 % of the vertical (--hv 0.03): the log's h/v
    # is 3 % within 0.05 points; its standard error is the phone's 0.003 g
    # noise over a 2 s window against 4.49 g: 0.003 sqrt(2/200) / 4.49 =
    # 0.007 points at 100 Hz (0.0033 at 400 Hz), so 0.05 is 7 of them
    check "$name: the log's last column, h/v" has "$tmp/$name.csv" ",event,h_over_v_pct\$"
    # (the rows of the loop's messages have commas in their event: not these)
    bad=$(rows "$name" '$1 > '"$from"' && $1 < '"$to"' && $12 == "hold" && $14 == "\"\"" && ($15 < 2.95 || $15 > 3.05) { n++ } END { print n + 0 }')
    check "$name: h/v 3 % within 0.05 ($bad outside)" test "$bad" -eq 0
    check "$name: silent at the end" has "$tmp/$name.rows" '^[0-9.]*,stopped,0,0,'
}
# A fault from AT to UNTIL s: frozen with the sensor's STATE at the last
# level held (never raised), the console and the session log saying TEXT.
fault_checks() { # fault_checks NAME AT UNTIL STATE TEXT
    local name=$1 at=$2 until=$3 state=$4 text=$5
    check "$name: frozen from $at s, the sensor $state" \
        test "$(rows "$name" '$1 > '"$at"' && $1 < '"$until"' + 0.2 && $12 == "frozen" && $13 == "'"$state"'" { n++ } END { print n + 0 }')" -ge 2
    check "$name: the console says why ($text)" has "$tmp/$name.err" "$text"
    check "$name: the log says why ($text)" \
        test "$(rows "$name" '$1 > '"$at"' && $1 < '"$until"' + 0.2 && $12 == "frozen" && index($0, "'"$text"'") { n++ } END { print n + 0 }')" -ge 1
}
never_raised() { # (2e-6: the log prints 6 digits, two roundings of a level ~0.2)
    check "$1: never raised while frozen" \
        test "$(rows "$1" '$12 == "hold" { l = $5 } $12 == "frozen" && ($4 > l + 2e-6 || $5 > l + 2e-6) { n++ } END { print n + 0 }')" -eq 0
}
held_again() { # held_again NAME FROM TO: held (the sensor ok) again in [FROM, TO]
    check "$1: held again from $2 to $3 s" \
        test "$(rows "$1" '$1 > '"$2"' && $1 < '"$3"' && $12 == "hold" && $13 == "ok" { n++ } END { print n + 0 }')" -ge 2
}
show() {
    [ "$fails" -gt 0 ] && sed 's/^/    | /' "$tmp/$1.err" "$tmp/$1.phone" | tail -n 30
}

# Held from 3.2 s (a 2 s window filled, the frequency fitted in the
# phone's clock, settled one window), or from 3.9 s when the fit retuned
# once more (the window refilled), within 0.3 % 2-2.4 s later: checked
# from 6.3 s at 400 Hz, 7 s at 100 Hz (where a retune is likelier).  A fault's effect is seen at the next poll (0.1 s), a
# recovery the same: 0.4 s of fault are 3-4 frozen updates, 0.4 s after it
# 3-4 held ones (2 of each asked).  freeze_s = 1: ten frozen updates
# before the ramp down.
lab 1.0

# The two runs side by side, each on a server of its own (and a JACK client
# name of its own, with the pid: JACK 2 names a client's socket after the
# client alone, whatever the server):
# their checks follow the drive's clock, nothing in one waits on the other.
bgpids=
bg() { # bg SERVER NAME "PHONE ARGS" SHAKER ARGS...: run in the background; NAME.status
    local srv=$1
    shift
    (
        trap - EXIT
        export JACK_DEFAULT_SERVER=$(jack_name "$srv") SHAKER_JACK_CLIENT=shaker-$srv-$$
        run "$@"
        echo "$rc" >"$tmp/$1.status"
    ) &
    bgpids="$bgpids $!"
}
status() { read -r rc <"$tmp/$1.status" || rc=1; }

# 400 Hz: held; the phone off the network for 0.5 s (frozen, then held
# again: its samples of the gap arrive late, none lost); then its bad
# answers one after another, each frozen and held again after it: an
# answer cut mid-JSON, null values, a Wi-Fi login page instead of JSON; at
# last a huge buffer that does not end: down after freeze_s, exit 1.
if [ "${DROPLAB_SANITIZED:-0}" != 1 ]; then
    bg p400 bad400 "--rate 400 --fault 7:gone --fault 7.5:none --fault 8.5:cut --fault 8.9:none --fault 9.3:nulls --fault 9.7:none --fault 10.1:ctype --fault 10.5:none --fault 10.9:huge" \
        --gamma 1.047 --duration 14
fi
# 100 Hz, the drive at its 21 Hz alias: held, then the sensor stalls:
# frozen 1 s later, down freeze_s after that, exit 1
bg p100 stall100 "--rate 100 --fault 8.5:stall" --gamma 1.047 --duration 14
# shellcheck disable=SC2086
wait $bgpids

if [ "${DROPLAB_SANITIZED:-0}" = 1 ]; then
    echo "skip: the 400 Hz run is not repeated under the sanitizers (time; the normal pass runs it; test_hold_faults runs every bad answer)"
else
status bad400
check "bad400: exit 1 (ramped down on the last fault) ($rc)" test "$rc" -eq 1
held_checks bad400 6.3 6.9
fault_checks bad400 7.0 7.5 gone "remote access"
held_again bad400 7.7 8.4
fault_checks bad400 8.5 8.9 bad-data "cut short"
held_again bad400 9.0 9.3
fault_checks bad400 9.3 9.7 bad-data "null value"
held_again bad400 9.8 10.1
fault_checks bad400 10.1 10.5 bad-data "not JSON"
held_again bad400 10.6 10.9
fault_checks bad400 10.9 11.9 bad-data "over 1048576 bytes"
never_raised bad400
check "bad400: not down before the last fault" \
    test "$(rows bad400 '$1 < 11.8 && $12 == "down" { n++ } END { print n + 0 }')" -eq 0
check "bad400: down freeze_s after it" \
    test "$(rows bad400 '$1 > 11.8 && $1 < 12.3 && $12 == "down" && $13 == "bad-data" { n++ } END { print n + 0 }')" -ge 1
check "bad400: says so" has "$tmp/bad400.err" "ended: the hold ramped down the drive (sensor bad-data"
show bad400
fi

status stall100
check "stall100: exit 1 (the drive ramped down on a fault) ($rc)" test "$rc" -eq 1
held_checks stall100 7.0 8.4
fault_checks stall100 9.4 10.5 stalled "no new sample"
never_raised stall100
check "stall100: then down" test "$(rows stall100 '$1 > 10.4 && $12 == "down" { n++ } END { print n + 0 }')" -gt 0
show stall100
[ "$fails" -eq 0 ]
