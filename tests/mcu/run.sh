#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The shaker firmware on an emulated Cortex-M4 (QEMU netduinoplus2,
# STM32F405), run by `make test-mcu` and, once, by `make test`
# (tests/test_mcu.sh):
#  1. the core's unit tests on the target; exit status by semihosting, and
#     the must-fail images (a failing check, abort(), a failing assert(), a hang) must fail;
#  2. the board renders 10 s of a script's drive into a host file; it must
#     equal the host generator's WAV for the same script, sample for sample
#     (at most 1 LSB of 24 bits; the largest difference is printed);
#  3. shaker --serial drives the emulated board through a pty: lab line,
#     gamma, ramp, status, a level above the board's limit refused, Ctrl-C,
#     bad input on the serial line;
#  and the closed loop on the board (part 2).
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
if [ ! -f "$MCU/shaker-netduinoplus2.elf" ] || [ ! -f "$MCU/test-core.elf" ] || [ ! -x "$TOOL" ]; then
    echo "skip: mcu: $MCU/*.elf not built (arm-none-eabi-gcc missing: make deps; make firmware-mcu)"
    exit 0
fi
tmp=${MCU_TMP:-$(mktemp -d)}
qpid=""
# QEMU blocked on a pty nobody reads ignores SIGTERM: -9
cleanup() { [ -n "$qpid" ] && kill -9 "$qpid" 2>/dev/null; [ -z "${MCU_TMP:-}" ] && rm -rf "$tmp"; }
trap cleanup EXIT
fails=0
PARTS=${MCU_PARTS:-1 2 3} # a subset while working on one: MCU_PARTS=3
part() { [[ " $PARTS " == *" $1 "* ]]; }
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
if part 1; then
qemu "$MCU/test-core.elf" 120 test >"$tmp/unit.out" 2>&1
rc=$?
sed 's/^/     | /' "$tmp/unit.out"
if [ $rc -eq 0 ] && grep -q '^0 of [0-9]* cases failed' "$tmp/unit.out"; then
    ok "unit tests on the target"
else
    bad "unit tests on the target (exit status $rc)"
fi
for m in assert abort cassert; do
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
fi

# ---- 2. 10 s of a script's drive, board against host ----------------------
printf '[shaker]\nlevel_at_threshold = 0.2\nmax_level = 0.4\nthreshold_frequency_hz = 80\n' >"$tmp/lab.ini"
if part 2; then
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
# the closed loop on the board: firmware/hold.c on the emulated
# accelerometer (the bench's speaker model, whose gain is 3 % below the
# lab file's calibration): open loop would measure 0.999, held 1.03
{ "$TOOL" lab-line "$tmp/lab.ini"; printf 'gamma 1.03\nhold on\nramp 0.5\nstart\nwait 4\nstatus\nstop\nwait 0.6\n'; } >"$tmp/hold.txt"
qemu "$MCU/shaker-netduinoplus2.elf" 120 shaker "script=$tmp/hold.txt" tick=16 >"$tmp/hold.out" 2>&1
rc=$?
tr -d '\r' <"$tmp/hold.out" >"$tmp/hold.txt.out"
m=$(sed -n 's/^ok status state=running .* hold=hold measured=\([0-9.]*\)$/\1/p' "$tmp/hold.txt.out")
# 0.25 %: the lock-in's standard error is 3e-4 here; the integral is still
# closing the last 0.1 % at 4 s (1.0287; 1.0294 at 5 s)
if [ $rc -eq 0 ] && [ -n "$m" ] && awk -v m="$m" 'BEGIN { exit !(m > 1.03 * 0.9975 && m < 1.03 * 1.0025) }'; then
    ok "closed loop on the board: held gamma/gamma_F 1.03, measured $m after 4 s ($(grep -o 'drive level [0-9.]*' "$tmp/hold.out" | head -1) open loop, $(sed -n 's/^ok status .* level=\([0-9.]*\) target.*/\1/p' "$tmp/hold.txt.out") held)"
else
    bad "closed loop (status $rc, measured '$m')"; sed 's/^/     | /' "$tmp/hold.out"
fi
fi

# ---- 3. shaker --serial on the emulated board, through a pty ----------------
# sleep=off: the board's virtual time runs ahead when it idles, so its
# waits cost little (sleep=on on a loaded machine slowed virtual time 20x:
# every 0.3 ms idle became a host sleep); its DAC is captured to check the
# limit afterwards.
if part 3; then
"$QEMU" -M netduinoplus2 -nographic -monitor none -serial pty \
    -semihosting-config "enable=on,target=native,arg=shaker,arg=tick=16,arg=capture=$tmp/serial.raw" \
    -icount shift=3,sleep=off -kernel "$MCU/shaker-netduinoplus2.elf" </dev/null >"$tmp/q.out" 2>&1 &
qpid=$!
pty=""
for _ in $(seq 50); do
    pty=$(grep -o '/dev/pts/[0-9]*' "$tmp/q.out" | head -1)
    [ -n "$pty" ] && break
    sleep 0.1
done
export SHAKER_SERIAL_TIMEOUT=20 # an emulated board on a busy machine
if [ -z "$pty" ]; then
    bad "no pty from QEMU"; sed 's/^/     | /' "$tmp/q.out"
else
    printf 'gamma 1.03\nramp 0.5\nstart\nwait 1\nstatus\nlevel 0.45\nstatus\n' >"$tmp/ser.txt"
    timeout 60 "$SHAKER" --serial "$pty" --lab "$tmp/lab.ini" --script "$tmp/ser.txt" \
        >"$tmp/s1.out" 2>"$tmp/s1.err"
    rc=$?
    if [ $rc -eq 1 ] && grep -q '^board: lab crc=[0-9a-f]\{8\} max_level=0.4 ' "$tmp/s1.out" &&
        grep -q '^gamma/gamma_F = 1.03: drive level 0.206' "$tmp/s1.out" &&
        grep -q '^ramp 0.5 s' "$tmp/s1.out" &&
        grep -q '^status state=running level=0.206 target=0.206 max=0.4 board_max=0.5 gamma=1.03 ' "$tmp/s1.out" &&
        grep -q 'ser.txt:6: level: level 0.45 is out of range: allowed 0 to 0.4' "$tmp/s1.err" &&
        grep -q '^status state=stopped .* silent=1 ' "$tmp/s1.out"; then
        ok "shaker --serial: lab line, gamma, ramp, status; a level above the limit refused, script ends (1), silent"
    else
        bad "shaker --serial session (status $rc)"; sed 's/^/     | /' "$tmp/s1.out" "$tmp/s1.err"
    fi
    # a lab file whose max_level is above the board's compiled limit
    printf '[shaker]\nlevel_at_threshold = 0.2\nmax_level = 0.8\n' >"$tmp/lab8.ini"
    timeout 60 "$SHAKER" --serial "$pty" --lab "$tmp/lab8.ini" --gamma 1 --duration 5 \
        >"$tmp/s2.out" 2>"$tmp/s2.err"
    rc=$?
    if [ $rc -eq 1 ] && grep -q "max_level 0.8 is above this board's limit 0.5 (compiled in): refused" "$tmp/s2.err"; then
        ok "a lab max_level above the board's compiled limit: refused"
    else
        bad "lab above the board's limit (status $rc)"; sed 's/^/     | /' "$tmp/s2.out" "$tmp/s2.err"
    fi
    # Ctrl-C on the host: a break byte; the board ramps down at once, the
    # wait it was in is cancelled, shaker exits 0 once the board is silent
    "$SHAKER" --serial "$pty" --lab "$tmp/lab.ini" --gamma 1 --ramp 0.2 --duration 60 \
        >"$tmp/s3.out" 2>"$tmp/s3.err" &
    spid=$!
    for _ in $(seq 100); do grep -q '^waiting' "$tmp/s3.out" && break; sleep 0.1; done
    sleep 0.3
    kill -INT "$spid"
    for _ in $(seq 100); do kill -0 "$spid" 2>/dev/null || break; sleep 0.2; done
    kill -9 "$spid" 2>/dev/null
    wait "$spid"
    rc=$?
    if [ $rc -eq 0 ] && grep -q 'signal: the board ramps down' "$tmp/s3.err" &&
        grep -q 'board: break: ramping down' "$tmp/s3.err" &&
        grep -q '^status state=stopped .* silent=1 ' "$tmp/s3.out"; then
        ok "Ctrl-C on shaker --serial: a break, the board ramps down, the host exits 0"
    else
        bad "Ctrl-C on shaker --serial (status $rc)"; sed 's/^/     | /' "$tmp/s3.out" "$tmp/s3.err"
    fi
    # bad input straight onto the line: junk, an over-long line, a NUL, a
    # corrupted lab line, then a flood; every line gets a clear error, the
    # render is never starved (no underflow), the board still answers
    stty -F "$pty" raw -echo 2>/dev/null
    cat "$pty" >"$tmp/junk.out" 2>/dev/null &
    cpid=$!
    {
        printf '\001\002garbage\377\n'
        head -c 300 /dev/zero | tr '\0' 'x'; printf '\n'
        printf 'level 0.1\000junk\n'
        printf 'lab shaker.max_level=0.3 crc=00000000\n'
        printf 'level 0.3\nstart\n'
        for _ in $(seq 200); do printf 'status\nlevel 0.35\nbogus line\n'; done
    } | timeout 30 tee "$pty" >/dev/null
    # the flood's tail may still be arriving (and losing bytes): a newline
    # ends any damaged line, then the marker is sent until it is answered
    for _ in $(seq 30); do
        printf '\nlevel 0.125\n' >"$pty"
        sleep 1
        grep -aq '^ok drive level 0.125' "$tmp/junk.out" && break
    done
    printf 'status\n' >"$pty"
    for _ in $(seq 50); do
        grep -a '^ok status' "$tmp/junk.out" | tail -1 | grep -q ' target=0.125 ' && break
        sleep 0.2
    done
    last=$(grep -a '^ok status' "$tmp/junk.out" | tail -1)
    nover=$(grep -ac '^error: input overrun' "$tmp/junk.out")
    if grep -aq "^error: unknown command '.*garbage" "$tmp/junk.out" && grep -aq '^error: line too long' "$tmp/junk.out" &&
        grep -aq "^error: level: '0.1?junk' is not a number" "$tmp/junk.out" &&
        grep -aq '^error: lab: checksum mismatch' "$tmp/junk.out" &&
        [ "$(grep -ac "^error: unknown command 'bogus'" "$tmp/junk.out")" -gt 50 ] &&
        [[ "$last" == "ok status state="*" target=0.125 "*" underflows=0 fault=0 "* ]]; then
        ok "bad input on the serial line: junk, too long, NUL, bad checksum, a flood of 600 lines ($nover lost to overrun): clear errors, no underflow, still answering"
    else
        bad "bad input on the serial line (last status: $last)"; head -c 2000 "$tmp/junk.out" | sed 's/^/     | /'
    fi
    printf 'quit\n' >"$pty"
    # QEMU's pty is slow on a loaded machine (seconds for a flood's replies)
    for _ in $(seq 200); do kill -0 "$qpid" 2>/dev/null || break; sleep 0.2; done
    wait "$qpid"
    rc=$?
    qpid=""
    kill "$cpid" 2>/dev/null; wait "$cpid" 2>/dev/null
    if [ $rc -eq 0 ] && "$TOOL" peak "$tmp/serial.raw" 0.4 >"$tmp/peak.out"; then
        ok "the board's DAC through it all: $(cat "$tmp/peak.out"); quit ended the emulation (0)"
    else
        bad "after the serial tests (status $rc)"; cat "$tmp/peak.out"
    fi
fi
fi

[ "$fails" -eq 0 ] && echo "mcu: all passed" || echo "mcu: $fails failed"
[ "$fails" -eq 0 ]
