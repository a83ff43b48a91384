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

expect_error "plan with observed" "--plan is for before filming" -- $D compare --plan --observed "$tmp/sim.csv"
expect_error "max-sims below sims" "--max-sims 30 is below --sims 40" -- $D compare --observed "$tmp/sim.csv" --sims 40 --max-sims 30
expect_error "bad level" "--level" -- $D compare --observed "$tmp/sim.csv" --level 0.9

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
