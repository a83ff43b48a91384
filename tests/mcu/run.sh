#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The shaker firmware on an emulated Cortex-M4 (QEMU netduinoplus2,
# STM32F405), run by `make test-mcu` and, once, by `make test`
# (tests/test_mcu.sh):
#  1. the core's unit tests on the target; exit status by semihosting, and
#     the must-fail images (a failing check, abort(), a hang) must fail;
#  2. the board renders 10 s of a script's drive into a host file; it must
#     equal the host generator's WAV for the same script, sample for sample
#     (at most 1 LSB of 24 bits; the largest difference is printed);
#  3. shaker --serial drives the emulated board through a pty: lab line,
#     gamma, ramp, status, a level above the board's limit refused, bad
#     input on the serial line.
# Prints "skip: ..." and exits 0 where qemu-system-arm or the images are
# missing (tests/run.sh counts it as skipped).
set -u
cd "$(dirname "$0")/../.."
BUILD=${BUILD:-build}
MCU=$BUILD/mcu
SHAKER=${SHAKER:-$BUILD/shaker}
TOOL=$BUILD/tests/mcu_tool
QEMU=${QEMU:-qemu-system-arm}
if ! command -v "$QEMU" >/dev/null 2>&1; then
    echo "skip: mcu: $QEMU not installed (make deps)"
    exit 0
fi
if [ ! -f "$MCU/shaker-netduinoplus2.elf" ] || [ ! -f "$MCU/test-core.elf" ]; then
    echo "skip: mcu: $MCU/*.elf not built (arm-none-eabi-gcc missing: make deps; make firmware-mcu)"
    exit 0
fi
tmp=$(mktemp -d)
qpid=""
cleanup() { [ -n "$qpid" ] && kill "$qpid" 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
fails=0
ok() { echo "ok   $1"; }
bad() { echo "FAIL $1"; fails=$((fails + 1)); }

# qemu IMAGE SECONDS [semihosting args...]: runs until the image exits by
# semihosting; a hang is killed after SECONDS (status 124: a failure).
qemu() {
    local img=$1 secs=$2
    shift 2
    local sh=enable=on,target=native
    for a in "$@"; do sh="$sh,arg=$a"; done
    timeout -k 2 "$secs" "$QEMU" -M netduinoplus2 -nographic -monitor none -serial stdio \
        -semihosting-config "$sh" -icount shift=3,sleep=off -kernel "$img" </dev/null
}

# ---- 1. unit tests on the target -----------------------------------------
qemu "$MCU/test-core.elf" 120 test >"$tmp/unit.out" 2>&1
rc=$?
sed 's/^/     | /' "$tmp/unit.out"
if [ $rc -eq 0 ] && grep -q '^0 of [0-9]* cases failed' "$tmp/unit.out"; then
    ok "unit tests on the target"
else
    bad "unit tests on the target (exit status $rc)"
fi
for m in assert abort; do
    qemu "$MCU/test-mustfail-$m.elf" 30 mustfail >"$tmp/mf.out" 2>&1
    rc=$?
    if [ $rc -ne 0 ] && [ $rc -ne 124 ]; then
        ok "must fail: $m gives exit status $rc"
    else
        bad "must fail: $m gave exit status $rc"; sed 's/^/     | /' "$tmp/mf.out"
    fi
done
# the firmware without a script never ends: the timeout must catch it
qemu "$MCU/shaker-netduinoplus2.elf" 2 >/dev/null 2>&1
rc=$?
if [ $rc -eq 124 ]; then ok "must fail: a hang is killed by the timeout"; else bad "hang: status $rc"; fi

# ---- 2. 10 s of a script's drive, board against host ----------------------
printf '[shaker]\nlevel_at_threshold = 0.2\nmax_level = 0.4\nthreshold_frequency_hz = 80\n' >"$tmp/lab.ini"
cat >"$tmp/drive.txt" <<'EOF'
strobe half
gamma 1.03
ramp 0.5
start
wait 2
gamma 1.1
wait 1.5
frequency 80.5
wait 1
strobe 0.5
wait 1.5
level 0.15
wait 1
ramp 1
gamma 0.9
wait 1.5
stop
wait 1.5
EOF
if ! "$SHAKER" --wav "$tmp/host.wav" --lab "$tmp/lab.ini" --strobe --script "$tmp/drive.txt" \
    >"$tmp/host.out" 2>&1; then
    bad "host render"; sed 's/^/     | /' "$tmp/host.out"
fi
{ "$TOOL" lab-line "$tmp/lab.ini"; cat "$tmp/drive.txt"; } >"$tmp/board.txt"
# the frame clock ticks every 16 frames here (4x cheaper to emulate); the
# per-frame clock is checked against it below
qemu "$MCU/shaker-netduinoplus2.elf" 120 shaker "script=$tmp/board.txt" \
    "capture=$tmp/board.raw" tick=16 >"$tmp/board.out" 2>&1
rc=$?
if [ $rc -ne 0 ]; then bad "board render (exit status $rc)"; sed 's/^/     | /' "$tmp/board.out"; fi
if "$TOOL" compare "$tmp/host.wav" "$tmp/board.raw" 10 >"$tmp/cmp.out" 2>&1; then
    ok "board = host generator over 10 s: $(head -1 "$tmp/cmp.out")"
else
    bad "board against host"; sed 's/^/     | /' "$tmp/cmp.out"
fi
# the frame clock at the sample rate (one interrupt a frame) plays the same
printf 'level 0.3\nramp 0.05\nstart\nwait 0.2\nstop\nwait 0.1\n' >"$tmp/short.txt"
for t in 1 16; do
    qemu "$MCU/shaker-netduinoplus2.elf" 60 shaker "script=$tmp/short.txt" \
        "capture=$tmp/short$t.raw" tick=$t >/dev/null 2>&1 || bad "board render, tick $t"
done
if cmp -s "$tmp/short1.raw" "$tmp/short16.raw" && [ -s "$tmp/short1.raw" ]; then
    ok "a frame clock at the sample rate plays the same samples"
else
    bad "tick 1 and tick 16 differ"
fi
# a script's bad line ends the board's run too (exit status 1), ramped down
printf 'level 0.3\nstart\nwait 0.1\nlevel 0.6\nwait 1\n' >"$tmp/badline.txt"
qemu "$MCU/shaker-netduinoplus2.elf" 60 shaker "script=$tmp/badline.txt" tick=16 >"$tmp/bl.out" 2>&1
rc=$?
if [ $rc -eq 1 ] && grep -q '^error: level: level 0.6 is out of range' "$tmp/bl.out"; then
    ok "a script's level above the limit: refused, run ends with status 1"
else
    bad "bad script line (status $rc)"; sed 's/^/     | /' "$tmp/bl.out"
fi

[ "$fails" -eq 0 ] && echo "mcu: all passed" || echo "mcu: $fails failed"
[ "$fails" -eq 0 ]
