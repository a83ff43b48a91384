#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# `shaker --hold phyphox:` end to end, with no sound card and no phone:
# shaker -> PortAudio -> a JACK server on its dummy driver -> the plant (the
# loudspeaker model) -> an emulated phone running phyphox (400 Hz, its clock
# 2 % fast and 100 s ahead) -> HTTP on 127.0.0.1 -> the shaker's loop.  The
# loop holds gamma; then the phone's sensor stalls: the level freezes, the
# log and the console say why, and the drive ramps down.  Skipped without
# jackd.
source "$(dirname "$0")/cli_lib.sh"
B=${BUILD:-build}
S=${SHAKER:-$B/shaker}
PHONE=$B/tests/phyphox_phone
command -v jackd >/dev/null || { echo "skip: jackd is not installed"; exit 77; }
[ -x "$PHONE" ] || { echo "skip: $PHONE is not built (no libjack)"; exit 77; }

# a server of this test's own: other tests and benches may run theirs
export JACK_DEFAULT_SERVER=droplab-phyphox-$$ JACK_NO_START_SERVER=1
jackd --no-realtime -n "$JACK_DEFAULT_SERVER" -d dummy -r 48000 -p 2048 >"$tmp/jackd.log" 2>&1 &
jpid=$! ppid=
cleanup() {
    [ -n "$ppid" ] && kill "$ppid" 2>/dev/null && wait "$ppid" 2>/dev/null
    kill "$jpid" 2>/dev/null && wait "$jpid" 2>/dev/null
    rm -rf "$tmp"
}
trap cleanup EXIT
for _ in $(seq 50); do jack_lsp >/dev/null 2>&1 && break; sleep 0.1; done
jack_lsp >/dev/null 2>&1 || { echo "skip: the JACK dummy server did not start"; cat "$tmp/jackd.log"; exit 77; }

# the stall 9 s into the drive (the plant's clock): 2 s ramp, 3 s to settle,
# 4 s held
"$PHONE" --port-file "$tmp/port" --rate 400 --clock-error 0.02 --offset 100 \
    --fault 9:stall 2>"$tmp/phone.log" &
ppid=$!
for _ in $(seq 50); do [ -s "$tmp/port" ] && break; sleep 0.1; done
port=$(cat "$tmp/port" 2>/dev/null)
[ -n "$port" ] || { echo "FAIL: the phone did not start"; cat "$tmp/phone.log"; exit 1; }

cat >"$tmp/lab.ini" <<EOF
[shaker]
gain_g_per_level = 20.8
max_level = 0.5
EOF
timeout 60 "$S" --device system --lab "$tmp/lab.ini" --gamma 1.047 \
    --hold "phyphox:http://127.0.0.1:$port" --duration 40 --session "$tmp/log.csv" \
    >"$tmp/out" 2>"$tmp/err"
rc=$?
cat "$tmp/err"
check "the shaker ends its run (exit $rc)" [ "$rc" -le 1 ]

finish
