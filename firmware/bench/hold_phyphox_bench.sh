#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The hold through an emulated phone (make bench): shaker --hold phyphox:
# -> JACK dummy -> the plant (3 % weaker than its calibration, -5 % over
# 60 s) -> tests/phyphox_phone (clock 2 % fast, 100 s ahead, sensor 1 %
# slow) at 400 Hz and at 100 Hz, gamma 1.047 for SECONDS (default 70).
# Prints, over the run after 8 s, the measured gamma's mean and rms
# deviation from the target (%), its largest deviation, and the share of
# the updates held.  Skipped without jackd.
set -u
BUILD=${BUILD:-build}
SHAKER=${SHAKER:-$BUILD/shaker}
PHONE=$BUILD/tests/phyphox_phone
SECONDS_RUN=${SECONDS_RUN:-70}
if ! command -v jackd >/dev/null || [ ! -x "$PHONE" ]; then
    echo "hold_phyphox_bench: skipped (no jackd or no $PHONE)"
    exit 0
fi
tmp=$(mktemp -d)
ppid=
source tests/jack_lib.sh
jack_start phyphox-bench || exit 1
printf '[shaker]\nlevel_at_threshold = 0.2\nmax_level = 0.5\n' >"$tmp/lab.ini"
echo "hold through a phone (phyphox emulation), gamma 1.047, $SECONDS_RUN s, after 8 s:"
for rate in 400 100; do
    rm -f "$tmp/port"
    "$PHONE" --port-file "$tmp/port" --rate "$rate" --clock-error 0.02 --rate-error -0.01 \
        --offset 100 2>"$tmp/phone.log" &
    ppid=$!
    for _ in $(seq 100); do
        [ -s "$tmp/port" ] && break
        sleep 0.05
    done
    "$SHAKER" --device system --hold "phyphox:http://127.0.0.1:$(cat "$tmp/port")" \
        --lab "$tmp/lab.ini" --gamma 1.047 --duration "$SECONDS_RUN" \
        --session "$tmp/log.csv" >/dev/null 2>"$tmp/err"
    rc=$?
    kill "$ppid" 2>/dev/null
    wait "$ppid" 2>/dev/null
    ppid=
    grep -v '^#' "$tmp/log.csv" | tail -n +2 |
        awk -F, -v rate="$rate" -v rc="$rc" -v end="$SECONDS_RUN" '
            $1 > 8 && $1 < end - 3 && $2 == "running" {
                n++
                if ($12 == "hold" && $7 == $7 + 0) {
                    d = ($7 / 1.047 - 1) * 100; h++; s += d; s2 += d * d
                    if (d > mx) mx = d
                    if (-d > mx) mx = -d
                }
            }
            END {
                if (!h) { printf "  %3d Hz: nothing held (exit %d)\n", rate, rc; exit }
                m = s / h
                printf "  %3d Hz: mean %+.3f %%, rms %.3f %%, largest %.3f %%, held %d of %d updates (exit %d)\n",
                       rate, m, sqrt(s2 / h), mx, h, n, rc
            }'
    grep -q "audio underflow" "$tmp/err" && echo "         (an audio underflow ended the run: a loaded machine)"
done
