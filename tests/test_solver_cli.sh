#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# droplab simulate with --solver certified, --law classic, constant
# restitution and an explicit launch state: a bouncing ball started on its
# period-1 orbit stays on it; bad values are refused with a message naming
# the option and the allowed range.
set -u
DROPLAB=${DROPLAB:-build/droplab}
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# must_fail EXPECTED_TEXT ARGS...: exit status 2 and the text on stderr
must_fail() {
    local want=$1; shift
    local err rc
    err=$("$DROPLAB" simulate "$@" 2>&1 >/dev/null); rc=$?
    [ "$rc" -eq 2 ] || fail "simulate $* exited $rc (want 2)"
    grep -qF -- "$want" <<<"$err" || fail "simulate $*: message lacks '$want': $err"
}
must_fail "allowed: paper, classic" --law bogus
must_fail "allowed: paper, certified" --solver bogus
must_fail "--restitution-normal: 1.5 is out of range: allowed 0 to 1" \
    --law classic --restitution-normal 1.5
must_fail "need --law classic" --restitution-tangential 0.5
must_fail "give both or neither" --law classic --restitution-normal 0.5
must_fail "--vy0: 'fast' is not a number" --vy0 fast
must_fail "--T0: -1 is out of range" --T0 -1

# The period-1 orbit at gamma* = 1.3, e = 0.5 (A* = 0 below the Faraday
# threshold): impact phase sin(theta) = -Gamma_1/gamma with Gamma_1 = pi/3,
# launch speed 4 pi^2, flight 1/2 T_F (see tests/test_solver_ball.c).
read -r T0 y0 vy0 ratio <<<"$(awk 'BEGIN {
    pi = atan2(0, -1); g = 1.3; G1 = pi / 3; s = G1 / g;
    th = -atan2(s, sqrt(1 - s * s));
    phi = 0.66370614359172954;                  # frac(40 pi)
    T = 0.5 * (phi + th / (2 * pi)); if (T < 0) T += 0.5;
    Y = 9810 / (2 * pi * 80) ^ 2; R = 0.28 / Y;
    printf "%.17g %.17g %.17g %.17g\n", T, g * cos(th) + R, 4 * pi * pi, g / 4.29 }')"
out=$("$DROPLAB" simulate --solver certified --shadowing stick --tol 1e-12 --law classic \
    --restitution-normal 0.5 --restitution-tangential 0.5 --gamma "$ratio" \
    --T0 "$T0" --y0 "$y0" --vy0 "$vy0" --x0 0.3 --T-max 10 --impacts - 2>/dev/null)
rc=$?
[ "$rc" -eq 0 ] || fail "orbit run exited $rc"
grep -q '^# launch: T0 = ' <<<"$out" || fail "no '# launch' header line"
# CSV columns: kind,T_TF,x_lambda,y_Y,vx_lambda_per_TF,vy_Y_per_TF,...
# 1e-6: the CSV prints T with 10 decimals and vy with 10 (the C test checks 1e-9)
bad=$(awk -F, -v T0="$T0" -v v="$vy0" '
    /^#/ || /^kind/ { next }
    { n++; dT = $2 - (T0 + 0.5 * n); dv = $6 - v;
      if (dT < 0) dT = -dT; if (dv < 0) dv = -dv;
      if ($1 != "impact" || dT > 1e-6 || dv > 1e-6) print "row " n ": " $0 }
    END { if (n < 19) print "only " n " impacts" }' <<<"$out")
[ -z "$bad" ] || fail "the period-1 orbit was not reproduced: $bad"

dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

# Regression: a launch leaving the surface (gap rate 0.508 Y/T_F) whose hop
# returns within ~tol used to be taken for a contact at t = 0, which the
# classic law handed back unchanged: the event loop repeated it for ever.
# It must finish (timeout is only a safety net: the exit status is checked,
# no time is measured) with time advancing over the whole run.
# (the sticking physics; the converged paper model from the same launch below)
out=$(timeout ${HOP_TIMEOUT:-120} "$DROPLAB" simulate --solver certified --shadowing stick \
    --tol 0.00600805 --law classic \
    --restitution-normal 0.81732 --restitution-tangential 0.981666 \
    --gamma 0.17580276820808649 --T0 12.153632354563742 --x0 -122.00889010876762 \
    --y0 6.7439229874998841 --vx0 -0.047337161131611363 --vy0 7.9439360689166412 \
    --T-max 1 --impacts - 2>"$dir/hop.err")
rc=$?
[ "$rc" -eq 0 ] || fail "the hop-within-tol launch exited $rc (124: it hung): $(cat "$dir/hop.err")"
# The bath accelerates at 0.75 g here, so with e = 0.817 the bouncing may
# also collapse into a stick, whose ride (reported every max_flight = 4 T_F)
# covers the rest of the run: either way time has to reach the end.
last=$(awk -F, '/^#/ || /^kind/ { next } /^[a-z]/ { T = $2; k = $1 } END { print T, k }' <<<"$out")
read -r lastT lastk <<<"$last"
awk -v T="$lastT" -v k="$lastk" 'BEGIN { exit !(T >= 12.153632354563742 + 0.9 ||
                                            (k == "stick" && T + 4 >= 12.153632354563742 + 1)) }' ||
    fail "the hop-within-tol run stopped at T = $lastT ($lastk; want >= T0 + 0.9)"
# The converged paper model is derived for the paper law: with the classic
# law (whose chatter converges to the summed settling of shadowing = stick)
# the run is refused with the reason, not left to run an endless collapse.
out=$(timeout ${HOP_TIMEOUT:-120} "$DROPLAB" simulate --solver certified --tol 0.00600805 \
    --law classic --restitution-normal 0.81732 --restitution-tangential 0.981666 \
    --gamma 0.17580276820808649 --T0 12.153632354563742 --x0 -122.00889010876762 \
    --y0 6.7439229874998841 --vx0 -0.047337161131611363 --vy0 7.9439360689166412 \
    --T-max 1 --impacts - 2>"$dir/hop2.err")
rc=$?
[ "$rc" -ne 0 ] && grep -q "shadowing stick" "$dir/hop2.err" ||
    fail "classic law on the converged model: want a refusal naming --shadowing stick, got $rc: $(cat "$dir/hop2.err")"
# The same launch with the paper law on the converged model finishes.
out=$(timeout ${HOP_TIMEOUT:-120} "$DROPLAB" simulate --solver certified --tol 0.00600805 \
    --gamma 0.17580276820808649 --T0 12.153632354563742 --x0 -122.00889010876762 \
    --y0 6.7439229874998841 --vx0 -0.047337161131611363 --vy0 7.9439360689166412 \
    --T-max 1 --impacts - 2>"$dir/hop2.err")
rc=$?
[ "$rc" -eq 0 ] || fail "the hop-within-tol launch, converged model, exited $rc: $(cat "$dir/hop2.err")"

# The bench suite (smoke size): JSON on stdout, CSV and PNG in --out, and
# the certified settings never miss a grazing dip deeper than their threshold.
# (fontconfig's cache, loaded by cairo for the labels, is never freed: the
# sanitizer build is told so, see tests/lsan-fontconfig.supp)
export LSAN_OPTIONS="suppressions=$PWD/tests/lsan-fontconfig.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
json=$("$DROPLAB" bench --suite solver --quick --json --out "$dir" 2>/dev/null) ||
    fail "bench --suite solver exited $?"
grep -q '"suite": "solver"' <<<"$json" || fail "bench JSON lacks the suite name"
n_cert=$(grep -o '"missed_deeper_than_threshold": 0' <<<"$json" | wc -l)
[ "$n_cert" -eq 4 ] || fail "certified settings with no deep miss: $n_cert of 4: $json"
[ -s "$dir/bench_solver.csv" ] || fail "no bench_solver.csv"
head -c 8 "$dir/bench_solver.png" | od -An -c | grep -q 'P   N   G' || fail "no PNG written"
grep -q '^setting,solver,dt_TF,tol_TF,' "$dir/bench_solver.csv" || fail "CSV header row missing"

if [ "$fails" -gt 0 ]; then echo "$fails failure(s)"; exit 1; fi
echo "ok"
