#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# compare as a user reads it: the table says what each interval is, every
# printed p is at least 1/(M + 1) (parsed from --json), the conclusion
# names the first cause: geometry for a track 125.5 mm from the centre of a
# 66.3 mm channel (a model track drawn there) and for the Tracker project
# of a car from ../shared/real-data; "too little data" with how much
# longer to film for a 2 s track; --plan's refusals.
source "$(dirname "$0")/cli_lib.sh"
R=../shared/real-data

# every "M": m, "p_rank": p pair of a JSON answer has p >= 1/(m + 1)
p_floor_ok() {
    grep -o '"M": [0-9]*, "p_rank": [^,}]*' "$1" | awk -F'[:,]' '
        { m = $2 + 0; p = $4; if (p == " NaN" || p == " null") next; n++
          if (p + 0 < 1 / (m + 1) - 1e-12) { print "p " p " below 1/(M+1), M = " m; bad = 1 } }
        END { exit (bad || n == 0) }'
}

# a model track (paper mode, 20 s at 30 Hz) drawn on a circle of 125.5 mm
$D simulate --x0 0.43 --T-max 800 --positions "$tmp/sim.csv" --rate 30 >/dev/null
awk -F, 'BEGIN { print "t (s),x (mm),y (mm)" }
    /^[0-9]/ { a = $4 / 66.3; printf "%s,%.6f,%.6f\n", $1, 125.5 * cos(a), 125.5 * sin(a) }' \
    "$tmp/sim.csv" >"$tmp/wide.csv"
check "compare wide track" bash -c "$D compare --observed '$tmp/wide.csv' --centre 0,0 --gamma 1.047 --sims 20 --max-sims 20 >'$tmp/wide.out' 2>&1"
check "wide: geometry first" grep -qF "conclusion: Wrong geometry first: the track's median radius is 125.5 mm where the channel's centreline is at 66.3 mm" "$tmp/wide.out"
check "wide: no calibration advice" bash -c "! grep -qi 'calibrat' '$tmp/wide.out'"
check "table: the observation's own interval" grep -qF "obs. 95 % (bootstrap)" "$tmp/wide.out"
check "table: a block bootstrap of this track" grep -qF "a block bootstrap of this track alone" "$tmp/wide.out"
check "table: Holm's rule stated" grep -qF "Holm's rule at 0.05 over the statistics tested" "$tmp/wide.out"

# the same track on the centreline, positions along the channel: it is
# the model's own, so it is no geometry case (and JSON p's on the floor)
check "compare sim json" bash -c "$D compare --observed '$tmp/sim.csv' --gamma 1.047 --sims 20 --max-sims 20 --json >'$tmp/sim.json' 2>/dev/null"
check "sim: not geometry" bash -c "! grep -qF '\"cause\": \"geometry\"' '$tmp/sim.json'"
check "sim: every p >= 1/(M+1)" p_floor_ok "$tmp/sim.json"
check "sim: the decision rule" grep -qF '"decision_rule": "Holm over the statistics tested, on their rank p"' "$tmp/sim.json"

# 2 s of the model's own track: too little, and how much longer to film
grep '^#' "$tmp/sim.csv" >"$tmp/short.csv"
grep -v '^#' "$tmp/sim.csv" | head -61 >>"$tmp/short.csv"
check "compare short" bash -c "$D compare --observed '$tmp/short.csv' --gamma 1.047 --sims 20 >'$tmp/short.out' 2>&1"
check "short: how much longer" grep -qE "conclusion: Too little data to tell: .* Film about [0-9]+ s \([0-9]+ s longer\)" "$tmp/short.out"

expect_error "plan with too few sims" "no film could be rejected at level 0.05" "--sims 80 or more" -- $D compare --plan --sims 20
expect_error "plan with observed" "--plan is for before filming" -- $D compare --plan --observed "$tmp/sim.csv"
expect_error "max-sims below sims" "--max-sims 30 is below --sims 40" -- $D compare --observed "$tmp/sim.csv" --sims 40 --max-sims 30
expect_error "bad level" "--level" -- $D compare --observed "$tmp/sim.csv" --level 0.9

# a shaker --hold session log: 2 s open loop, then 30 s held at 1.047 +/- 0.0006 (a
# triangle wave), then a frozen sensor and the ramp down.  The band's model on a
# tiny ensemble (--starts 6 --T-max 10: the scene's overrides; the numbers are not
# the point here, the band is)
hold_log() { # FILE HELD-STATE
    {
        echo "# droplab 0.1.0, shaker session log"
        echo "# sensor.window_s = 0.5 s"
        echo "t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,measured_gamma_over_gammaF,measured_se,measured_g,harmonic2_pct,harmonic3_pct,hold,sensor,event"
        awk -v held="$2" 'BEGIN {
            for (i = 0; i < 20; i++) printf "%.1f,running,1.047,0.2,0.2,80,1.03,4e-05,4.4,0.01,0.07,open,ok,\"\"\n", 0.1 * i
            for (i = 0; i < 300; i++) { d = (i % 20) / 10 - 1; if (d < 0) d = -d
                printf "%.1f,running,1.047,0.2,0.2,80,%.6f,4e-05,4.4,0.01,0.07,%s,ok,\"\"\n", 2 + 0.1 * i, 1.0464 + 0.0012 * d, held }
            printf "32.0,running,1.047,0.2,0.2,80,nan,nan,nan,nan,nan,frozen,silent,\"\"\n"
            printf "32.1,ramping-down,0.9,0.2,0.2,80,nan,nan,nan,nan,nan,down,silent,\"\"\n" }'
    } >"$1"
}
hold_log "$tmp/hold.csv" hold
band=(--observed "$tmp/short.csv" --sims 20 --max-sims 20 --transient 0.5 --starts 6 --T-max 10)
check "compare --session hold log" bash -c "$D compare ${band[*]} --session '$tmp/hold.csv' --json >'$tmp/hold.json' 2>'$tmp/hold.err'"
check "hold: held" grep -qF '"held": true' "$tmp/hold.json"
# 295 readings (5 settling), the triangle 1.0464 .. 1.0476 by 0.00012 steps
check "hold: the band's ends" grep -qE '"gamma_lo": 1\.04640?[0-9]*, "gamma_hi": 1\.0476' "$tmp/hold.json"
check "hold: left out" grep -qF '"left_out_open_loop": 20, "left_out_settling": 5, "left_out_fault": 1' "$tmp/hold.json"
check "hold: the band's model on the scene's ensemble" grep -qF '"model_starts": 6, "model_T_max_TF": 10' "$tmp/hold.json"
check "hold: the conclusion names the band" grep -qE '"conclusion": "[^"]*\(measured 1\.046[0-9]* to 1\.047[0-9]*\)' "$tmp/hold.json"
check "hold: the tested range over the band" grep -qF '"model_hi95_over_band"' "$tmp/hold.json"
check "hold: compared at the mean" bash -c "[ \"\$(grep -o '\"gamma_mean\": [^,]*' '$tmp/hold.json' | cut -d' ' -f2)\" = \"\$(grep -o '\"cautions\": [a-z]*, \"gamma_ratio\": [^,]*' '$tmp/hold.json' | sed 's/.* //')\" ]"
check "hold: measured and the model over the band" grep -qE '"text": "measured gamma/gamma_F 1\.04[67][0-9]* \+/- .* model sd .* cm/s .* over that band \(5 gammas' "$tmp/hold.json"
# the same log with the loop never closed: the open-loop spread, said
hold_log "$tmp/open.csv" open
check "compare --session open loop" bash -c "$D compare ${band[*]} --session '$tmp/open.csv' >'$tmp/open.out' 2>&1"
check "open: NOT held" grep -qF "the drive was NOT held (held 0.0 s of 32.1 s running" "$tmp/open.out"
check "open: the conclusion says so" grep -qF "the drive NOT held: the open-loop spread)" "$tmp/open.out"
# bad logs: file, line and field
sed 's/^5\.0,running,1.047,0.2,0.2,80,[0-9.]*,/5.0,running,1.047,0.2,0.2,80,1.04x,/' "$tmp/hold.csv" >"$tmp/bad.csv"
expect_error "hold log: not a number" "bad.csv:54:" "measured_gamma_over_gammaF" "'1.04x' is not a number" \
    -- $D compare "${band[@]}" --session "$tmp/bad.csv"
sed 's/^5\.0,running,1.047,0.2,0.2,80,[0-9.]*,/5.0,running,1.047,0.2,0.2,80,nan,/' "$tmp/hold.csv" >"$tmp/nan.csv"
expect_error "hold log: NaN held" "nan.csv:54: field measured_gamma_over_gammaF is nan" \
    -- $D compare "${band[@]}" --session "$tmp/nan.csv"
head -4 "$tmp/hold.csv" >"$tmp/one.csv"
expect_error "hold log: one row" "one.csv:3: 1 data row(s)" -- $D compare "${band[@]}" --session "$tmp/one.csv"

if [ -r "$R/README.md" ]; then
    # the car: 634 cm/s, its radius sweeping 57 mm in a 7.5 mm channel
    check "compare car" bash -c "$D compare --observed '$R/tracker/tracker_car.trk' --gamma 1.047 --sims 20 --json >'$tmp/car.json' 2>/dev/null"
    check "car: geometry first" grep -qF '"cause": "geometry"' "$tmp/car.json"
    check "car: the scale named" grep -qF "a length scale or unit is wrong, or this is no droplet" "$tmp/car.json"
    check "car: every p >= 1/(M+1)" p_floor_ok "$tmp/car.json"
    check "car: KS interval inside [0, 1]" bash -c "grep -o '\"ks_distance\": {[^}]*' '$tmp/car.json' | grep -o 'observed_hi95_block_bootstrap\": [0-9.e+-]*' | awk -F': ' '{ exit !(\$2 <= 1) }'"
    # a 3 s classroom track at 30 fps, twice as fast as the model: dynamics
    check "compare 3 s" bash -c "$D compare --observed '$R/tracker/qiudylan_fast_data_final.txt' --gamma 1.04 --sims 20 >'$tmp/q.out' 2>&1"
    check "3 s: dynamics, faster" grep -qF "conclusion: NOT consistent with the model at gamma/gamma_F = 1.04, in paper mode or converged: the droplet's motion differs (see the statistics rejected above); it moves faster" "$tmp/q.out"
else
    echo "skip: $R is not there (the shared real files)"
fi
finish
