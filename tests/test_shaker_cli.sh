#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The shaker's command line: device errors, bad options and script lines,
# signals, the session log and the threshold finder's lab-file round trip.
# No sound card needed: devices come from tests/shaker-asound.conf.
set -u
SHAKER=${SHAKER:-build/shaker}
DROPLAB=${DROPLAB:-build/droplab}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export ALSA_CONFIG_PATH=tests/shaker-asound.conf CAPTURE_FILE="$tmp/capture.wav"
fails=0
check() { # check NAME CONDITION...
    local name=$1
    shift
    if "$@"; then echo "ok   $name"; else echo "FAIL $name"; fails=$((fails + 1)); fi
}
has() { grep -q -- "$2" "$1"; }

# A missing device is an error naming it and the devices there are; never
# a fallback to the default speakers (and no capture file is written).
"$SHAKER" --device "No Such Card" --level 0.2 --duration 2 --ramp 0.5 >"$tmp/out" 2>"$tmp/err"
rc=$?
check "missing device: non-zero exit" test "$rc" -ne 0
check "missing device: message names it" has "$tmp/err" "no output device named 'No Such Card'"
check "missing device: lists the real ones" has "$tmp/err" "'capture'"
check "missing device: nothing played" test ! -e "$tmp/capture.wav"
check "missing device: no ALSA noise" test "$(wc -l <"$tmp/err")" -eq 1

# An unsupported rate is reported with the device's own; that rate works.
"$SHAKER" --device only44k --level 0.2 --duration 1 --ramp 0.2 >"$tmp/out" 2>"$tmp/err"
check "unsupported rate: refused" test $? -ne 0
check "unsupported rate: says which" has "$tmp/err" "does not accept 48000 Hz"
check "unsupported rate: suggests one" has "$tmp/err" "try --rate 44100"
check "unsupported rate: nothing played" test ! -e "$tmp/capture.wav"
"$SHAKER" --device only44k --level 0.2 --duration 1 --ramp 0.2 --rate 44100 >"$tmp/out" 2>"$tmp/err"
check "device rate: plays" test $? -eq 0 -a -s "$tmp/capture.wav"
rm -f "$tmp/capture.wav"

"$SHAKER" --level 0.2 --duration 2 >"$tmp/out" 2>"$tmp/err"
check "no device or file: usage error" test $? -eq 2
check "no device or file: says why" has "$tmp/err" "never plays on a default device"

"$SHAKER" --list-devices >"$tmp/out" 2>"$tmp/err"
check "list devices" has "$tmp/out" "^capture "
check "list devices: no ALSA noise" test ! -s "$tmp/err"

# Option values: range and calibration errors, exit 2.
"$SHAKER" --wav "$tmp/x.wav" --gamma 1.03 --duration 2 --ramp 0.5 2>"$tmp/err"
check "gamma without calibration refused" test $? -eq 2
check "gamma without calibration: says so" has "$tmp/err" "not calibrated"
"$SHAKER" --wav "$tmp/x.wav" --level 0.7 --duration 2 --ramp 0.5 2>"$tmp/err"
check "level above max_level refused" has "$tmp/err" "out of range: allowed 0 to 0.5"
"$SHAKER" --wav "$tmp/x.wav" --level 0.2 --duration 1 --ramp 0.5 --max-level 0.95 2>"$tmp/err"
check "max level above the ceiling refused" has "$tmp/err" "allowed 0 to 0.9"
"$SHAKER" --wav "$tmp/x.wav" --level 0.2 --duration 1 --ramp 0.5 --max-level 0.6 2>"$tmp/err"
check "max level above the lab file's refused" has "$tmp/err" "may only be lowered here"
"$SHAKER" --wav "$tmp/x.wav" --level 0.2 --duration 0.5 --ramp 0.5 2>"$tmp/err"
check "duration shorter than the ramps refused" has "$tmp/err" "includes the ramp up and the ramp down"
"$SHAKER" --wav "$tmp/x.wav" --level 0,2 --duration 2 2>"$tmp/err"
check "decimal comma refused" has "$tmp/err" "'0,2' is not a number"
check "no WAV left behind by refused runs" test -z "$(ls "$tmp" | grep 'x.wav')"

# A bad command in a script: a message with file and line, nothing changed,
# and the script stops there, ramping down (what follows was written for a
# state that did not happen); exit status 1.  The WAV holds what was played.
printf 'level 0.2\nstart\nwait 0.5\nlevel 0.7\nwait 5\nquit\n' >"$tmp/bad.txt"
"$SHAKER" --wav "$tmp/bad.wav" --script "$tmp/bad.txt" --ramp 0.2 --session "$tmp/bad.csv" \
    >"$tmp/out" 2>"$tmp/err"
check "bad script: exit 1" test $? -eq 1
check "bad script: file and line" has "$tmp/err" "bad.txt:4: level: level 0.7 is out of range"
check "bad script: stops there" has "$tmp/err" "the script stops here"
check "bad script: the wait after it never played" \
    awk -F, '$7 == "\"end\"" { t = $1 } END { exit !(t != "" && t < 2) }' "$tmp/bad.csv"
check "bad script: ends stopped" has "$tmp/bad.csv" ',stopped,'
check "bad script: the WAV is still written" test -s "$tmp/bad.wav"
printf 'levl 0.1\n' >"$tmp/bad2.txt"
"$SHAKER" --wav "$tmp/bad2.wav" --script "$tmp/bad2.txt" >"$tmp/out" 2>"$tmp/err"
check "bad script: unknown command" has "$tmp/err" "bad2.txt:1: unknown command 'levl'"
printf 'level 0.1\0garbage\nstart\nwait 1\n' >"$tmp/nul.txt"
"$SHAKER" --wav "$tmp/nul.wav" --script "$tmp/nul.txt" >"$tmp/out" 2>"$tmp/err"
check "a NUL inside a line: refused, exit 1" test $? -eq 1
check "a NUL inside a line: its rest shown" has "$tmp/err" "nul.txt:1: level: '0.1?garbage'"

# The same script from a pipe, with a session log.
printf 'level 0.3\nstart\nwait 1.5\nstop\nwait 1\n' |
    "$SHAKER" --wav "$tmp/pipe.wav" --ramp 0.5 --session "$tmp/s.csv" >"$tmp/out" 2>"$tmp/err"
check "script from a pipe" test $? -eq 0
check "session: header with units" has "$tmp/s.csv" "^t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,event$"
check "session: parameters in # lines" has "$tmp/s.csv" "^# shaker.max_level = 0.5 full scale"
check "session: ramps logged" has "$tmp/s.csv" ",ramping-up,"
check "session: level reached" has "$tmp/s.csv" ",running,nan,0.3,0.3,80,"
check "session: stopped at the end" has "$tmp/s.csv" ',stopped,nan,0,0.3,80,"end"$'
rows=$(grep -c '^[0-9]' "$tmp/s.csv")
check "session: a row every 0.1 s ($rows rows for 2.5 s)" test "$rows" -ge 25

# The same experiment as the simulator: with the same lab file and gamma,
# the session log's parameter lines equal those of droplab simulate.
if [ -x "$DROPLAB" ]; then
    printf '[bath]\nfrequency_hz = 75\n[shaker]\nlevel_at_threshold = 0.2\n' >"$tmp/same.ini"
    "$SHAKER" --wav "$tmp/same.wav" --lab "$tmp/same.ini" --gamma 1.03 --duration 1 --ramp 0.2 \
        --session "$tmp/same.csv" 2>"$tmp/err"
    "$DROPLAB" simulate --lab "$tmp/same.ini" --gamma 1.03 --T-max 1 --impacts "$tmp/sim.csv" >/dev/null 2>>"$tmp/err"
    grep -E '^# (bath|oil|droplet|air|shaker|channel)\.|^# derived' "$tmp/same.csv" >"$tmp/h1"
    grep -E '^# (bath|oil|droplet|air|shaker|channel)\.|^# derived' "$tmp/sim.csv" >"$tmp/h2"
    check "same experiment: parameter lines equal" cmp -s "$tmp/h1" "$tmp/h2"
    check "same experiment: gamma in them" has "$tmp/h1" "^# bath.gamma_ratio = 1.03$"
    check "same experiment: frequency from the lab file" has "$tmp/same.csv" ',running,1.03,0.206,0.206,75,'
fi

# SIGTERM during a long console wait: ramps down (at most 1 s) and exits
# cleanly there, not after the wait; file complete.  Synchronised by FIFOs:
# the console prints "waiting S s" before a wait begins.  The WAV sink is
# not paced (600 s render in ~0.6 s), so the wait is a day long: the signal
# has seconds to land, and ulimit -f bounds the file should it never come.
mkfifo "$tmp/fifo" "$tmp/ofifo"
( ulimit -f 400000; exec "$SHAKER" --wav "$tmp/sig.wav" --ramp 5 --session "$tmp/sig.csv" ) \
    >"$tmp/ofifo" <"$tmp/fifo" 2>"$tmp/err" &
pid=$!
exec 4<"$tmp/ofifo" 3>"$tmp/fifo"
printf 'level 0.2\nstart\nwait 6\nwait 86400\n' >&3
while read -t 60 -r l <&4; do [ "$l" = "waiting 86400 s" ] && break; done
kill -TERM "$pid"
cat <&4 >/dev/null &
wait "$pid"
rc=$?
exec 3>&- 4<&-
check "SIGTERM: clean exit" test "$rc" -eq 0
check "SIGTERM: reported" has "$tmp/err" "stopped by a signal"
check "SIGTERM: ends stopped" has "$tmp/sig.csv" ',stopped,nan,0,0.2,80,"end"$'
end=$(grep '"end"$' "$tmp/sig.csv" | cut -d, -f1)
down=$(grep -m1 ',ramping-down,' "$tmp/sig.csv" | cut -d, -f1)
check "SIGTERM: during the wait, at most 1 s of ramp down (t_down = $down s, t_end = $end s)" \
    awk -v t="$end" -v d="$down" 'BEGIN { exit !(d >= 6 && t < 86400 && t <= d + 1.1) }'

# A closed stdout (SIGPIPE) does not kill the process mid-tone: the run
# goes on to its ramped end.  The reader closes before any command is sent.
mkfifo "$tmp/in2" "$tmp/out2"
"$SHAKER" --wav "$tmp/pipe2.wav" --ramp 0.2 --session "$tmp/pipe2.csv" >"$tmp/out2" <"$tmp/in2" 2>"$tmp/err" &
pid=$!
exec 4<"$tmp/out2"
exec 4<&-
exec 3>"$tmp/in2"
printf 'level 0.2\nstart\nwait 1\nstatus\nwait 1\nquit\n' >&3
exec 3>&-
wait "$pid"
rc=$?
check "SIGPIPE: not killed (exit $rc)" test "$rc" -eq 0
check "SIGPIPE: WAV written" test -s "$tmp/pipe2.wav"
check "SIGPIPE: ends stopped" has "$tmp/pipe2.csv" ',stopped,nan,0,0.2,80,"end"$'

# Threshold finding: sweep 0 -> 0.5 over 10 s, mark at 3 s: 0.15 stored in
# the lab file, its comments kept; the next run drives gamma 1 at 0.15.
printf '; classroom bath\n[bath]\ngamma_ratio = 1.03 ; today\n\n[shaker]\nmax_level = 0.5\n' >"$tmp/lab.ini"
cp "$tmp/lab.ini" "$tmp/lab.orig"
printf 'wait 3\nmark\n' |
    "$SHAKER" --wav "$tmp/th.wav" --lab "$tmp/lab.ini" --find-threshold --ramp 10 >"$tmp/out" 2>"$tmp/err"
check "threshold: exit 0" test $? -eq 0
check "threshold: reported" has "$tmp/out" "stored \[shaker\] level_at_threshold = 0.15"
check "threshold: stored" has "$tmp/lab.ini" "^level_at_threshold = 0.15$"
check "threshold: its frequency stored" has "$tmp/lab.ini" "^threshold_frequency_hz = 80$"
check "threshold: rest of the file kept" \
    test "$(grep -v 'level_at_threshold\|threshold_frequency_hz' "$tmp/lab.ini")" = "$(cat "$tmp/lab.orig")"
check "threshold: no temporary file left" test -z "$(ls -A "$tmp" | grep 'dltmp')"
"$SHAKER" --wav "$tmp/g1.wav" --lab "$tmp/lab.ini" --gamma 1 --duration 2 --ramp 0.5 >"$tmp/out" 2>"$tmp/err"
check "threshold: drive from the stored calibration" test $? -eq 0
if [ -x "$DROPLAB" ]; then
    "$DROPLAB" params --lab "$tmp/lab.ini" >"$tmp/params" 2>&1
    check "threshold: droplab reads the same lab file" has "$tmp/params" "level_at_threshold *= 0.15 "
fi
# a sweep from a start level: 2 s to reach 0.1, then 0.1 -> 0.5 over 10 s;
# marked 5 s into it: 0.3
printf 'wait 7\nmark\n' |
    "$SHAKER" --wav "$tmp/th3.wav" --lab "$tmp/lab.ini" --find-threshold --level 0.1 --ramp 10 >"$tmp/out" 2>"$tmp/err"
check "threshold from a start level: stored" has "$tmp/lab.ini" "^level_at_threshold = 0.3$"
check "threshold from a start level: sweep reported" has "$tmp/out" "sweeping from level 0.1"
# the calibration knows its frequency: gamma at another f is warned about
"$SHAKER" --wav "$tmp/g2.wav" --lab "$tmp/lab.ini" --gamma 1 --duration 1 --ramp 0.2 --frequency 70 >"$tmp/out" 2>"$tmp/err"
check "threshold frequency: other f warned" has "$tmp/err" "measured at 80 Hz, the drive is at 70 Hz"
"$SHAKER" --wav "$tmp/g2.wav" --lab "$tmp/lab.ini" --gamma 1 --duration 1 --ramp 0.2 >"$tmp/out" 2>"$tmp/err"
check "threshold frequency: same f not warned" test ! -s "$tmp/err"
printf 'gamma 1\nfrequency 75\nquit\n' | "$SHAKER" --wav "$tmp/g3.wav" --lab "$tmp/lab.ini" --ramp 0.2 >"$tmp/out" 2>"$tmp/err"
check "threshold frequency: console frequency warned" has "$tmp/out" "frequency 75 Hz (warning: .*measured at 80 Hz"
# quit during a sweep ramps down at the normal ramp (2 s), not the sweep's
printf 'wait 3\nquit\n' | "$SHAKER" --wav "$tmp/th4.wav" --lab "$tmp/lab.ini" --find-threshold --ramp 100 \
    --session "$tmp/th4.csv" >"$tmp/out" 2>"$tmp/err"
end=$(grep '"end"$' "$tmp/th4.csv" | cut -d, -f1)
check "threshold: quit ramps down in 2 s (t_end = $end s)" awk -v t="$end" 'BEGIN { exit !(t >= 5 && t <= 5.1) }'
# no mark: the lab file is left alone
cp "$tmp/lab.ini" "$tmp/lab.before"
printf 'wait 1\nquit\n' | "$SHAKER" --wav "$tmp/th2.wav" --lab "$tmp/lab.ini" --find-threshold --ramp 10 >"$tmp/out" 2>&1
check "threshold: quit without a mark leaves the file" cmp -s "$tmp/lab.ini" "$tmp/lab.before"

# issue 16. A symlinked lab file is updated where it really is (fault 1).
mkdir -p "$tmp/labs"
printf '[shaker]\nmax_level = 0.5\n' >"$tmp/labs/real.ini"
ln -s labs/real.ini "$tmp/linked.ini"
printf 'wait 3\nmark\n' |
    "$SHAKER" --wav "$tmp/th5.wav" --lab "$tmp/linked.ini" --find-threshold --ramp 10 >"$tmp/out" 2>"$tmp/err"
check "symlinked lab: exit 0" test $? -eq 0
check "symlinked lab: still a link" test -L "$tmp/linked.ini"
check "symlinked lab: its target updated" has "$tmp/labs/real.ini" "^level_at_threshold = 0.15$"
# a mark at level 0 would store "not calibrated" over a good calibration (fault 3)
cp "$tmp/labs/real.ini" "$tmp/labs/before.ini"
printf 'mark\n' | "$SHAKER" --wav "$tmp/th6.wav" --lab "$tmp/linked.ini" --find-threshold --ramp 10 >"$tmp/out" 2>"$tmp/err"
check "mark at level 0: refused" test $? -ne 0
check "mark at level 0: says why" has "$tmp/err" "level 0"
check "mark at level 0: calibration kept" cmp -s "$tmp/labs/real.ini" "$tmp/labs/before.ini"
# a folder given as the script is a read error, not an empty script (fault 6)
"$SHAKER" --wav "$tmp/dir.wav" --level 0.2 --script "$tmp/labs" >"$tmp/out" 2>"$tmp/err"
check "script folder: refused" test $? -ne 0
check "script folder: says so" has "$tmp/err" "--script $tmp/labs"
check "script folder: no WAV" test ! -e "$tmp/dir.wav"
# --script with --duration: two ways to run, refused, not one ignored (fault 7)
"$SHAKER" --wav "$tmp/dur.wav" --level 0.2 --duration 5 --script /nonexistent >"$tmp/out" 2>"$tmp/err"
check "script with duration: usage error" test $? -eq 2
check "script with duration: says so" has "$tmp/err" "--script"
# a WAV with no audio frames has a RIFF size that counts every chunk (fault 8)
printf 'quit\n' | "$SHAKER" --wav "$tmp/empty.wav" --level 0.2 >"$tmp/out" 2>"$tmp/err"
check "empty WAV: written" test -s "$tmp/empty.wav"
riff=$(od -An -tu4 -j4 -N4 "$tmp/empty.wav" | tr -d ' ')
size=$(stat -c %s "$tmp/empty.wav")
check "empty WAV: RIFF size $riff = file size $size - 8" test "$riff" -eq $((size - 8))
"$SHAKER" --wav "$tmp/short.wav" --level 0.2 --duration 0.2 --ramp 0.05 >"$tmp/out" 2>"$tmp/err"
riff=$(od -An -tu4 -j4 -N4 "$tmp/short.wav" | tr -d ' ')
size=$(stat -c %s "$tmp/short.wav")
check "short WAV: RIFF size $riff = file size $size - 8" test "$riff" -eq $((size - 8))
# a fractional rate cannot be a WAV's or a device's rate (fault 9)
"$SHAKER" --wav "$tmp/frac.wav" --level 0.2 --duration 1 --ramp 0.2 --rate 8000.5 >"$tmp/out" 2>"$tmp/err"
check "fractional rate: refused" test $? -eq 2
check "fractional rate: says so" has "$tmp/err" "whole number"
check "fractional rate: no WAV" test ! -e "$tmp/frac.wav"
# a terminating signal the shaker does not ramp down on (here SIGUSR1) still
# removes its temporaries: the project's one handler (fault 10)
mkdir -p "$tmp/usr1"
mkfifo "$tmp/usr1.in"
exec 7<>"$tmp/usr1.in" # held open: the console waits for a line, no end of input
"$SHAKER" --wav "$tmp/usr1/u.wav" --session "$tmp/usr1/u.csv" --level 0.2 <"$tmp/usr1.in" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 200); do
    [ "$(ls -A "$tmp/usr1" | grep -c dltmp)" -eq 2 ] && break
    sleep 0.05
done
check "SIGUSR1: temporaries were open" test "$(ls -A "$tmp/usr1" | grep -c dltmp)" -eq 2
kill -USR1 "$pid"
wait "$pid"
check "SIGUSR1: the shaker died of it" test $? -gt 128
check "SIGUSR1: no temporary left" test -z "$(ls -A "$tmp/usr1")"
exec 7>&-

echo "$fails failed"
[ "$fails" -eq 0 ]
