#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The hold's sensor scale: droplab calibrate --accel PHONE --sensor INPUT.wav
# stores [sensor] g_per_full_scale = the phone's peak g / the input's peak
# in full scale.  The oracle: a phone CSV of 4.49 g at 80 Hz (100 Hz
# sampling: aliased at 20 Hz) and an input recording that is a pure 80 Hz
# sine of 0.449 full scale (the shaker's own WAV at --level 0.449): 10 g
# per full scale.
set -u
DROPLAB=${DROPLAB:-build/droplab}
SHAKER=${SHAKER:-build/shaker}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
check() { # check NAME CONDITION...
    local name=$1
    shift
    if "$@"; then echo "ok   $name"; else echo "FAIL $name"; fails=$((fails + 1)); fi
}
has() { grep -q -- "$2" "$1"; }

# a little noise (uniform, 0.006 g rms): an exact sine sampled at its
# alias repeats its peak values, which the reader takes for clipping
awk 'BEGIN { print "time (s),az (g)"; pi = atan2(0, -1); srand(7)
             for (i = 0; i < 600; i++) { t = i / 100
                 printf "%.4f,%.7f\n", t, 1 + 4.49 * sin(2 * pi * 80 * t + 0.3) + 0.02 * (rand() - 0.5) } }' \
    >"$tmp/phone.csv"
# 10 s at 0.449 with the shortest ramps (the fit takes the whole file)
"$SHAKER" --wav "$tmp/drive.wav" --level 0.449 --duration 10 --ramp 0.05 --max-level 0.5 2>"$tmp/err"
check "a sensor recording made" test -s "$tmp/drive.wav"
printf '[shaker]\nmax_level = 0.5\n' >"$tmp/lab.ini"
"$DROPLAB" calibrate --accel "$tmp/phone.csv" --sensor "$tmp/drive.wav" --lab "$tmp/lab.ini" \
    --update >"$tmp/out" 2>"$tmp/err"
check "calibrate --sensor: exit 0" test $? -eq 0
check "calibrate --sensor: reports the scale" has "$tmp/out" "g per full scale"
v=$(awk -F' *= *' '$1 == "g_per_full_scale" { print $2 }' "$tmp/lab.ini")
# 10 s with 50 ms ramps: the mean amplitude is 0.449 (1 - 0.05 / 10) =
# 0.5 % under the plateau, so the scale reads 0.5 % high; 0.8 % allowed
check "calibrate --sensor: stored 10 g per full scale ($v)" \
    awk -v v="${v:-0}" 'BEGIN { exit !(v > 10 * 0.998 && v < 10 * 1.008) }'
check "calibrate --sensor: no gain stored without --level" test "$(grep -c gain_g_per_level "$tmp/lab.ini")" -eq 0
"$DROPLAB" calibrate --accel "$tmp/phone.csv" --sensor "$tmp/missing.wav" --lab "$tmp/lab.ini" --update \
    >"$tmp/out" 2>"$tmp/err"
check "calibrate --sensor: a missing file refused" test $? -ne 0
check "calibrate --sensor: names it" has "$tmp/err" "missing.wav"
"$DROPLAB" calibrate --accel "$tmp/phone.csv" --update --lab "$tmp/lab.ini" >"$tmp/out" 2>"$tmp/err"
check "calibrate --update without --level or --sensor refused" has "$tmp/err" "or --sensor FILE"
[ "$fails" -eq 0 ]
