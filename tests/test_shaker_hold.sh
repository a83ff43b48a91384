#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# shaker --hold input:1 through the real PortAudio path with no sound card:
# a JACK server of its own (dummy driver, no real-time scheduling) and the
# plant (tests/jack_plant: a loudspeaker 3 % weaker than its calibration,
# drifting, distorting, with sensor noise and latency) turning the shaker's
# output into its input.  Short runs check the behaviour: held near the
# target where open loop would be 3 % off, a step, never above max_level
# (pinned at a lowered one), the input silent and then clipping freezing
# the level, then ramping down, the log and the console saying why (the
# faults of the signal alone, stalled, noisy, a gain far off, in simulated
# time: tests/test_hold_faults.c), the threshold as a measurement.  The figures (0.1 % over 60 s, the step response) are the
# bench's: firmware/bench/hold_bench.sh.
set -u
BUILD=${BUILD:-build}
SHAKER=${SHAKER:-$BUILD/shaker}
PLANT=$BUILD/tests/jack_plant
if ! command -v jackd >/dev/null; then
    echo "skip: jackd is not installed (make deps installs jackd2): the hold through JACK is not run"
    exit 77
fi
if [ ! -x "$PLANT" ]; then
    echo "skip: $PLANT is not built (libjack-jackd2-dev missing at build time)"
    exit 77
fi
tmp=$(mktemp -d)
source "$(dirname "$0")/jack_lib.sh"
# one server for each run (below); under the sanitizers the first run only
servers="hold faults thr"
[ "${DROPLAB_SANITIZED:-0}" = 1 ] && servers=hold
for srv in $servers; do
    if ! jack_start "$srv"; then
        echo "skip: the JACK dummy server did not start"
        exit 77
    fi
done
fails=0
skipcase=0
check() { # check NAME CONDITION...
    local name=$1
    shift
    [ "$skipcase" = 1 ] && return 0
    if "$@"; then echo "ok   $name"; else echo "FAIL $name"; fails=$((fails + 1)); fi
}
has() { grep -q -- "$2" "$1"; }

# The calibration says 21.45 g per unit level (4.29 g at 0.2); the plant
# gives 20.8: open loop would drive gamma 3 % low.
cat >"$tmp/lab.ini" <<'LAB'
[shaker]
level_at_threshold = 0.2
max_level = 0.5
[sensor]
g_per_full_scale = 10
freeze_s = 1.0
LAB

# run NAME "PLANT ARGS" SHAKER ARGS...: one shaker run against a fresh
# plant.  A dummy server without real-time scheduling may miss a deadline
# on a loaded machine: the shaker then rightly faults (underflow) and the
# run says nothing about the hold, so it is tried again, three times at
# most, and its checks are skipped (with the reason) if it never ran clean.
run() {
    local name=$1 pargs=$2 try
    shift 2
    skipcase=0
    for try in 1 2 3; do
        # shellcheck disable=SC2086
        "$PLANT" --client "${SHAKER_JACK_CLIENT:-PortAudio}" $pargs --truth "$tmp/$name.truth" \
            >"$tmp/$name.plant" 2>&1 &
        ppid=$!
        "$SHAKER" --device system --hold input:1 --lab "$tmp/lab.ini" --ramp 0.5 \
            --session "$tmp/$name.csv" "$@" >"$tmp/$name.out" 2>"$tmp/$name.err"
        rc=$?
        # the plant ends once the shaker's ports are gone
        for _ in $(seq 40); do kill -0 "$ppid" 2>/dev/null || break; sleep 0.05; done
        kill "$ppid" 2>/dev/null
        wait "$ppid" 2>/dev/null
        ppid=
        grep -q "audio underflow" "$tmp/$name.err" || break
        echo "note: $name: an audio underflow (try $try): the machine is loaded"
    done
    if grep -q "audio underflow" "$tmp/$name.err"; then
        echo "skip: $name: audio underflows in 3 tries (a loaded machine): its checks not run"
        skipcase=1
    fi
    grep -v '^#' "$tmp/$name.csv" | tail -n +2 >"$tmp/$name.rows"
}
# awk over the rows: $3 gamma set, $4 level, $7 measured gamma, $12 hold, $13 sensor,
# $14 the event (the scripts' have no comma), $15 h/v
rows() { local f=$1; shift; awk -F, "$@" "$tmp/$f.rows"; }

thr_run() { # the threshold run (its own: no retry; skipped on an underflow)
    cp "$tmp/lab.ini" "$tmp/thr.ini"
    printf 'wait 2\nmark\n' >"$tmp/thr.script"
    "$PLANT" --client "${SHAKER_JACK_CLIENT:-PortAudio}" >"$tmp/thr.plant" 2>&1 &
    ppid=$!
    "$SHAKER" --device system --hold input:1 --lab "$tmp/thr.ini" --find-threshold --ramp 4 \
        --script "$tmp/thr.script" >"$tmp/thr.out" 2>"$tmp/thr.err"
    rc=$?
    for _ in $(seq 40); do kill -0 "$ppid" 2>/dev/null || break; sleep 0.05; done
    kill "$ppid" 2>/dev/null; wait "$ppid" 2>/dev/null; ppid=
    skipcase=0
    grep -q "audio underflow" "$tmp/thr.err" && { echo "skip: threshold: an audio underflow (a loaded machine)"; skipcase=1; }
}

# The runs side by side, each on a server of its own: their checks follow
# the drive's clock (frames), and nothing in one waits on another, so the
# test takes its longest run's time, not their sum.  Each writes its exit
# status and whether it was skipped to NAME.status; the checks follow.
bgpids=
bg() { # bg SERVER COMMAND NAME ARGS...
    local srv=$1
    shift
    (
        trap - EXIT
        # a server and a client name of its own (JACK 2 names a client's
        # socket after the client alone: two "PortAudio"s would collide, on
        # any of the user's servers: the pid keeps two copies of the test apart)
        export JACK_DEFAULT_SERVER=$(jack_name "$srv") SHAKER_JACK_CLIENT=shaker-$srv-$$
        "$@"
        echo "$rc $skipcase" >"$tmp/$2.status"
    ) &
    bgpids="$bgpids $!"
}
status() { read -r rc skipcase <"$tmp/$1.status" || { rc=1; skipcase=0; }; }

# Held, from a script (the console's commands): over the second before a
# 1 % step the measured gamma is within 0.2 % of 1.047 (the measurement's own error
# is 0.005 %; the loop's lag behind the 5 %/min drift costs 0.05 %: 0.2 %
# is 4 times that and 15 times below the 3 % of open loop), and so is the
# dish's true acceleration (the plant's truth, 1.047 x 4.29 g); 1 s after
# the step both are within 0.2 % of 1.05747.  The step comes 3.5 s after
# the start: held from 1.1 s (ramp 0.5 s, one window 0.5 s), the 3 %
# calibration error integrated out to 0.2 % by 2.1 s: the checked second
# begins 0.4 s after that.
printf 'gamma 1.047\nstart\nwait 3.5\ngamma 1.05747\nwait 1.5\nstatus\nquit\n' >"$tmp/held.script"
bg hold run held "" --script "$tmp/held.script"

# The limit and the input's faults, as phases of one run (each run costs
# a server connection and a plant start; the faults that are a property of
# the signal alone, stalled, noisy and a gain far off, are in simulated
# time with the same loop: tests/test_hold_faults.c, with these two too).
# max_level 0.21 under the 0.216 the target needs: the level sits at 0.21,
# never above, gamma below the target.  Then the sensor silent (a cable
# off) from 2.3 s to 4.3 s (held from 1.1 s, at the limit from 1.6 s):
# frozen at the last good level (never raised), down freeze_s = 1 s later,
# silent; the script starts again at 4.5 s (up 0.5 s, settled one window
# 0.5 s later: held again from 5.5 s); the input clipping from 6.1 s:
# frozen, down, exit 1.  The log and the console say why at each.
if [ "${DROPLAB_SANITIZED:-0}" != 1 ]; then
    printf 'gamma 1.04\nstart\nwait 4.5\nstart\nwait 3.6\nquit\n' >"$tmp/faults.script"
    bg faults run faults "--fault silent:2.3:4.3 --fault clip:6.1" --max-level 0.21 --script "$tmp/faults.script"

    # The threshold as a measurement: --find-threshold --hold stores the
    # sensor's reading at the mark, scaled to the level marked (the window
    # lags the sweep): the plant's gain (20.8 g per level, less its drift of
    # 5 % per minute over the 2 s, plus its cubic term's 0.25 % at this level)
    # times the level, within 1 % (the sensor's noise is 0.04 % of it; a
    # window mapped one JACK period off the level history is 2 % off at this
    # sweep's 0.125 per s).  The sweep, 0 to 0.5 over 4 s, is marked at 2 s:
    # level 0.25, where the cubic term and the drift are as written above.
    bg thr thr_run thr
fi
# shellcheck disable=SC2086
wait $bgpids

status held
check "held: exit 0" test "$rc" -eq 0
check "held: holding" has "$tmp/held.err" "hold: holding gamma/gamma_F 1.047"
check "held: the log's hold columns" \
    has "$tmp/held.csv" "measured_gamma_over_gammaF,measured_se,measured_g,harmonic2_pct,harmonic3_pct,hold,sensor,event,h_over_v_pct"
# one axis: no h/v ("-"), on every row (those with an event of no comma)
check "held: h/v '-' for a one-axis sensor" \
    test "$(rows held '$14 !~ /,/ && $15 != "-" { n++ } END { print n + 0 }')" -eq 0
t0=$(awk -F, '$14 ~ /"start"/ { print $1; exit }' "$tmp/held.rows")
ts=$(awk -F, '$14 ~ /"gamma 1.05747"/ { print $1; exit }' "$tmp/held.rows")
within() { # within FILE T_COL VALUE_COL FROM TO TARGET: rows in [FROM, TO) off the target by > 0.2 %
    awk -F, -v tc="$2" -v vc="$3" -v a="$4" -v b="$5" -v g="$6" \
        '$tc ~ /^[0-9]/ && $tc >= a && $tc < b { n++; if ($vc < g * 0.998 || $vc > g * 1.002) bad++ }
         END { print (n ? bad + 0 : -1) }' "$1"
}
n=$(rows held -v a="$ts" '$1 > a - 1.0 && $1 < a && $12 == "hold" && $13 == "ok" { n++ } END { print n + 0 }')
check "held: ~10 updates held in 1 s ($n)" test "$n" -ge 7
bad=$(within "$tmp/held.rows" 1 7 "$(awk -v a="$ts" 'BEGIN { print a - 1.0 }')" "$ts" 1.047)
check "held: measured within 0.2 % ($bad outside)" test "$bad" -eq 0
# the truth is on the plant's clock: from the drive's start
tbad=$(within "$tmp/held.truth" 1 2 "$(awk -v a="$ts" -v z="$t0" 'BEGIN { print a - z - 1.0 }')" \
    "$(awk -v a="$ts" -v z="$t0" 'BEGIN { print a - z }')" "$(awk 'BEGIN { print 1.047 * 4.29 }')")
check "held: the dish's true gamma within 0.2 % ($tbad outside)" test "$tbad" -eq 0
bad=$(within "$tmp/held.rows" 1 7 "$(awk -v a="$ts" 'BEGIN { print a + 1.0 }')" \
    "$(awk -v a="$ts" 'BEGIN { print a + 1.5 }')" 1.05747)
check "held: 1 s after a 1 % step, at the new target ($bad outside)" test "$bad" -eq 0
check "held: the console's status shows the hold" has "$tmp/held.out" "hold: target 1.05747"
check "held: the console's status shows h/v" has "$tmp/held.out" "h/v - %"
check "held: never above max_level" test "$(rows held '$4 > 0.5 { n++ } END { print n + 0 }')" -eq 0
check "held: harmonics measured" test "$(rows held '$12 == "hold" && $11 > 0 && $11 < 5 { n++ } END { print n + 0 }')" -gt 10
check "held: the run's summary" has "$tmp/held.err" "hold: measured gamma/gamma_F 1.0"
check "held: silent at the end" has "$tmp/held.rows" '^[0-9.]*,stopped,0,0,'

if [ "${DROPLAB_SANITIZED:-0}" = 1 ]; then
    echo "skip: the limit and fault runs are not repeated under the sanitizers (time; the normal pass runs them)"
    [ "$fails" -eq 0 ]
    exit
fi

status faults
check "limit: never above 0.21" test "$(rows faults '$4 > 0.21 { n++ } END { print n + 0 }')" -eq 0
check "limit: pinned at 0.21" test "$(rows faults '$1 > 1.7 && $1 < 2.3 && $4 > 0.2095 { n++ } END { print n + 0 }')" -ge 5
check "limit: gamma below the target" test "$(rows faults '$1 > 1.7 && $1 < 2.3 && $7 > 1.04 { n++ } END { print n + 0 }')" -eq 0
check "faults: exit 1 (the last ramped down)" test "$rc" -eq 1
phase() { # phase KIND STATE FROM TO: frozen, said why, down and silent in [FROM, TO)
    local kind=$1 want=$2 from=$3 to=$4
    check "$kind: frozen, says why" has "$tmp/faults.err" "($want"
    check "$kind: logged frozen" test "$(rows faults '$1 >= '"$from"' && $1 < '"$to"' && $12 == "frozen" && $13 == "'"$want"'" { n++ } END { print n + 0 }')" -ge 5
    check "$kind: the log says why" test "$(rows faults '$1 >= '"$from"' && $1 < '"$to"' && $12 == "frozen" && index($0, "level frozen at") { n++ } END { print n + 0 }')" -ge 1
    check "$kind: logged down" test "$(rows faults '$1 >= '"$from"' && $1 < '"$to"' && $12 == "down" && $13 == "'"$want"'" { n++ } END { print n + 0 }')" -ge 1
    check "$kind: ramped down, silent" test "$(rows faults '$1 >= '"$from"' && $1 < '"$to"' && $2 == "stopped" && $4 == 0 { n++ } END { print n + 0 }')" -ge 1
}
phase silent silent 2.3 4.5
check "silent: the console says it ramps down" has "$tmp/faults.err" "(silent) for 1 s: ramping down"
check "held again after the restart" test "$(rows faults '$1 > 5.6 && $1 < 6.1 && $12 == "hold" && $13 == "ok" { n++ } END { print n + 0 }')" -ge 3
phase clip clipping 6.1 8.1
check "clip: ramped down at the end" has "$tmp/faults.err" "ended: the hold ramped down the drive (sensor clipping"
up=$(rows faults '$12 == "hold" { last = $5 } $12 == "frozen" && $5 > last + 1e-9 { n++ } END { print n + 0 }')
check "faults: not raised while frozen" test "$up" -eq 0

status thr
lvl=$(awk -F' *= *' '$1 == "level_at_threshold" { print $2 }' "$tmp/thr.ini")
meas=$(awk -F' *= *' '$1 == "threshold_measured_g" { print $2 }' "$tmp/thr.ini")
check "threshold: exit 0" test "$rc" -eq 0
check "threshold: the level stored ($lvl)" test -n "$lvl"
check "threshold: the measurement stored ($meas g)" test -n "$meas"
check "threshold: says so" has "$tmp/thr.out" "stored \[sensor\] threshold_measured_g"
check "threshold: the reading is the plant's gain x the level" \
    awk -v l="${lvl:-0}" -v m="${meas:-0}" 'BEGIN { e = 20.8 * 0.9983 * 1.0025 * l; exit !(m > e * 0.99 && m < e * 1.01) }'

# Bad sources and setups: refused before anything plays.
skipcase=0
"$SHAKER" --device system --hold input:0 --lab "$tmp/lab.ini" --gamma 1 --duration 2 2>"$tmp/err"
check "input:0 refused" has "$tmp/err" "from 1 to 64"
"$SHAKER" --device system --hold input:3 --lab "$tmp/lab.ini" --gamma 1 --duration 2 --ramp 0.5 2>"$tmp/err"
check "input:3 on a 2-input device refused" has "$tmp/err" "has 2 input channel(s)"
"$SHAKER" --device system --hold microphone --lab "$tmp/lab.ini" --gamma 1 --duration 2 2>"$tmp/err"
check "unknown source refused" has "$tmp/err" "must be input\[:CHANNEL\]"
"$SHAKER" --wav "$tmp/x.wav" --hold input --lab "$tmp/lab.ini" --gamma 1 --duration 2 2>"$tmp/err"
check "--hold with --wav refused" has "$tmp/err" "needs --device"
printf '[shaker]\nlevel_at_threshold = 0.2\n' >"$tmp/nosensor.ini"
"$SHAKER" --device system --hold input --lab "$tmp/nosensor.ini" --gamma 1 --duration 2 --ramp 0.5 2>"$tmp/err"
check "no sensor scale refused" has "$tmp/err" "g_per_full_scale"

[ "$fails" -eq 0 ]
