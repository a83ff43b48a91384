#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The hold's figures (make bench): shaker --hold input:1 through PortAudio
# and a dummy JACK server, the plant (tests/jack_plant) a loudspeaker 3 %
# weaker than its calibration whose gain drifts -5 % over the run.
#   1. closed loop at gamma/gamma_F 1.047: 10 s to settle, then 60 s held:
#      the dish's TRUE gamma (the plant's own acceleration, before sensor
#      noise) relative to the target: mean, rms, worst;
#   2. a 1 % step (1.047 -> 1.05747): settling time into +/- 0.1 % and the
#      overshoot, from the true gamma;
#   3. the same plant open loop for 70 s: how far gamma drifts.
# Takes ~2.5 minutes (real time).  Prints one table; the numbers go into
# docs/benchmarks.md.
set -u
BUILD=${BUILD:-build}
SHAKER=$BUILD/shaker
PLANT=$BUILD/tests/jack_plant
command -v jackd >/dev/null || { echo "hold bench: jackd not installed (make deps)"; exit 1; }
tmp=$(mktemp -d)
source tests/jack_lib.sh
jack_start bench || exit 1
cat >"$tmp/lab.ini" <<'LAB'
[shaker]
level_at_threshold = 0.2
max_level = 0.5
[sensor]
g_per_full_scale = 10
LAB
G=1.047
STEP=1.05747
run_plant() { "$PLANT" --drift-s 75 --truth "$1" >"$tmp/plant.out" 2>&1 & ppid=$!; }
end_plant() {
    for _ in $(seq 60); do kill -0 "$ppid" 2>/dev/null || break; sleep 0.05; done
    kill "$ppid" 2>/dev/null; wait "$ppid" 2>/dev/null
}

printf 'gamma %s\nstart\nwait 70\ngamma %s\nwait 6\nquit\n' "$G" "$STEP" >"$tmp/script"
run_plant "$tmp/closed.truth"
"$SHAKER" --device system --hold input:1 --lab "$tmp/lab.ini" --ramp 0.5 \
    --script "$tmp/script" --session "$tmp/closed.csv" >"$tmp/closed.out" 2>"$tmp/closed.err"
rc_closed=$?
end_plant
run_plant "$tmp/open.truth"
"$SHAKER" --device system --lab "$tmp/lab.ini" --ramp 0.5 --gamma "$G" --duration 72 \
    --session "$tmp/open.csv" >"$tmp/open.out" 2>"$tmp/open.err"
rc_open=$?
end_plant

# the plant's clock starts at the drive's first sample: the 'start' row
t0=$(awk -F, '!/^#/ && $14 ~ /"start"/ { print $1; exit }' "$tmp/closed.csv")
ts=$(awk -F, -v s="\"gamma $STEP\"" '!/^#/ && $14 == s { print $1; exit }' "$tmp/closed.csv")
maxlev=$(awk -F, '!/^#/ && NR > 1 && $4 + 0 > m { m = $4 + 0 } END { print m + 0 }' "$tmp/closed.csv")
under=$(grep -c underflow "$tmp/closed.err" "$tmp/open.err" | awk -F: '{ s += $2 } END { print s }')
awk -F, -v g="$G" -v st="$STEP" -v t0="$t0" -v ts="$ts" -v gf=4.29 -v maxlev="$maxlev" \
    -v rc="$rc_closed" -v rco="$rc_open" -v under="$under" -v of="$tmp/open.truth" '
    BEGIN {
        while ((getline line < of) > 0) {
            split(line, f, ",")
            if (f[1] ~ /^[0-9]/) {
                r = f[2] / gf; tt = f[1] + 0
                if (tt >= 9.95 && tt <= 10.05) o10 = r
                if (tt >= 69.95 && tt <= 70.05) o70 = r
            }
        }
    }
    $1 ~ /^[0-9]/ {
        t = $1 + t0; r = $2 / gf
        if ($1 >= 10 && $1 <= 70) {
            d = r / g - 1; s += d; s2 += d * d; n++
            if (d > 0 && d > worst) worst = d
            if (d < 0 && -d > worst) worst = -d
        }
        if (t >= ts && t < ts + 5.9) {
            d = r / st - 1
            if (r > peak) peak = r
            if (d > 0.001 || d < -0.001) settle = t - ts
        }
    }
    END {
        printf "hold bench (shaker --hold input:1, dummy JACK 48 kHz / 2048 frames, plant 3 %% weak, gain -5 %% over 75 s)\n"
        printf "  held at %s, 60 s after 10 s: true gamma mean %+.3f %%, rms %.3f %%, worst %.3f %% (%d updates)\n",
               g, 100 * s / n, 100 * sqrt(s2 / n), 100 * worst, n
        printf "  1 %% step to %s: settled into +/- 0.1 %% in %.2f s, overshoot %.3f %% of gamma\n",
               st, settle, 100 * (peak / st - 1)
        printf "  open loop at %s: true gamma %+.2f %% at 10 s, %+.2f %% at 70 s (drift %.2f %%)\n",
               g, 100 * (o10 / g - 1), 100 * (o70 / g - 1), 100 * (o70 / o10 - 1)
        printf "  highest level sent %.4f (max_level 0.5); underflows %d; exit %d (closed), %d (open)\n",
               maxlev, under, rc, rco
    }' "$tmp/closed.truth"
