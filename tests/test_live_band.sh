#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# live --follow on a shaker --hold log, through the JSON the page reads
# (/api/state's frame): the measured band and the model's sd and D over it
# (the library's dl_gamma_band, as compare --session), the model at the
# measured mean; a drive no longer held said so (the open-loop spread);
# the finished log's ramp down not replayed.  The band's model on a tiny
# ensemble (--starts 6 --T-max 10: scene overrides).
source tests/cli_lib.sh

log=$tmp/session.csv
hdr="t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,measured_gamma_over_gammaF,measured_se,measured_g,harmonic2_pct,harmonic3_pct,hold,sensor,event"
rows() { # FROM COUNT HOLD GAMMA0 STEP: rows every 0.1 s, measured GAMMA0 + STEP (i % 5)
    awk -v a="$1" -v n="$2" -v h="$3" -v g="$4" -v d="$5" 'BEGIN { for (i = 0; i < n; i++)
        printf "%.1f,running,1.047,0.2,0.2,80,%.6f,4e-05,4.4,0.01,0.07,%s,ok,\"\"\n", a + 0.1 * i, g + d * (i % 5), h }'
}
{ echo "# sensor.window_s = 0.5 s"; echo "$hdr"; rows 0 2 open 1.03 0; rows 0.2 60 hold 1.0462 0.0002; } >"$log"

"$D" live --port 0 --duration 60 --x0 0.25 --follow "$log" --starts 6 --T-max 10 \
    >"$tmp/srv.out" 2>"$tmp/srv.err" &
pid=$!
trap 'kill $pid 2>/dev/null; rm -rf "$tmp"' EXIT
for _ in $(seq 100); do grep -q '^  token: ' "$tmp/srv.out" && break; sleep 0.1; done
port=$(sed -n 's/.* port \([0-9]*\)$/\1/p' "$tmp/srv.out" | head -n 1)
[ -n "$port" ] || { echo "FAIL: no URL printed"; cat "$tmp/srv.out" "$tmp/srv.err"; exit 1; }
state() { curl -s "http://127.0.0.1:$port/api/state"; }
wait_for() { # REGEX COMMAND...: up to 10 s for COMMAND's output to match
    local re=$1; shift
    for _ in $(seq 100); do "$@" 2>/dev/null | grep -qE -- "$re" && return 0; sleep 0.1; done
    return 1
}

# 55 readings (5 settling) of 1.0462 .. 1.0470 (set: 1.047): mean 1.0466, the band
# 1.0462 .. 1.0470
check "the band is shown" wait_for '"band": \{"computing": 0, "ready": 1, "held": 1, "readings": 55,' state
check "its ends" wait_for '"gamma_lo": 1\.0462[0-9]*, "gamma_hi": 1\.047[0,]' state
check "the model over it, 5 gammas" wait_for '"gammas": 5, "starts": 6, "solver": "paper", "sd_min_cm_s": [0-9.]+, "sd_max_cm_s": [0-9.]+, "D_min_lambda2_TF": [0-9.e-]+, "D_max_lambda2_TF"' state
check "the model at the measured mean" wait_for '"driven": 1\.0466[0-9]*,' state
check "the terminal says it as compare does" grep -qF "follow: measured gamma/gamma_F 1.0466 +/- " "$tmp/srv.err"
# the loop lets go: 60 open-loop rows at 1.040: not held, the open-loop spread of
# every reading with the sensor ok (2 + 60 + 60)
rows 6.4 60 open 1.040 0 >>"$log"
check "not held, said in the frame" wait_for '"held": 0, "readings": 122,' state
check "not held, said as compare says it" wait_for "follow: the drive was NOT held \(held 6\.[0-9] s of 12\.[0-9] s running, under 90 %\): the band is the open-loop spread" cat "$tmp/srv.err"
before=$(state | grep -o '"driven": [^,]*')
# the ramp down and the end: not replayed down to the bath at rest
printf '12.4,ramping-down,0.3,0.06,0.2,80,0.2,4e-05,0.8,0.01,0.07,down,ok,""\n12.5,stopped,0,0,0,80,nan,nan,nan,nan,nan,down,ok,""\n' >>"$log"
check "the stop is said" wait_for "the shaker is ramping-down" cat "$tmp/srv.err"
sleep 0.5
check "the model keeps the measured state" [ "$(state | grep -o '"driven": [^,]*')" = "$before" ]
check "the band stays" wait_for '"held": 0, "readings": 122,' state
check "server alive" [ "$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port/api/state")" = 200 ]
kill $pid; wait $pid 2>/dev/null
finish
