#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The statistics commands from the outside: JSON keys with units, results
# independent of the thread count, figures and CSV written, and bad input
# (empty gamma range, N = 0, unwritable folder) failing with a clear
# message, a non-zero exit and no partial files.
set -u
DROPLAB=${DROPLAB:-build/droplab}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# expect_fail NAME PATTERN CMD...: non-zero exit and PATTERN on stderr
expect_fail() {
    local name=$1 pat=$2
    shift 2
    if "$@" >"$tmp/out" 2>"$tmp/err"; then
        fail "$name: exit 0"
    elif ! grep -q -- "$pat" "$tmp/err"; then
        fail "$name: message lacks '$pat': $(cat "$tmp/err")"
    fi
}

small=(--starts 8 --T-max 12 --bootstrap 50)

# JSON keys carry units
"$DROPLAB" histogram "${small[@]}" --json >"$tmp/h.json" || fail "histogram --json"
for k in velocity_mean_cm_s velocity_std_cm_s velocity_std_lo_cm_s velocity_excess_kurtosis \
         jarque_bera_p; do
    grep -q "\"$k\": [-0-9]" "$tmp/h.json" || fail "histogram json lacks $k: $(cat "$tmp/h.json")"
done
"$DROPLAB" diffusion "${small[@]}" --json >"$tmp/d1.json" || fail "diffusion --json"
grep -q '"D_lambda2_per_TF": [0-9]' "$tmp/d1.json" || fail "diffusion json lacks D_lambda2_per_TF"
grep -q '"convention": "paper"' "$tmp/d1.json" || fail "diffusion json lacks the convention"

# a lab file's gamma is the default when --gamma is not given
printf '[bath]\ngamma_ratio = 1.03\n' >"$tmp/lab.ini"
"$DROPLAB" diffusion "${small[@]}" --lab "$tmp/lab.ini" --json | grep -q '"gamma_ratio": 1.03,' ||
    fail "diffusion ignores the lab file's gamma_ratio"

# results do not depend on the number of threads
"$DROPLAB" diffusion "${small[@]}" --json --threads 1 >"$tmp/t1.json"
"$DROPLAB" diffusion "${small[@]}" --json --threads 2 >"$tmp/t2.json"
cmp -s "$tmp/t1.json" "$tmp/t2.json" || fail "diffusion differs between 1 and 2 threads"
"$DROPLAB" sweep --gamma 1.040:1.047:0.007 "${small[@]}" --json --threads 1 >"$tmp/s1.json"
"$DROPLAB" sweep --gamma 1.040:1.047:0.007 "${small[@]}" --json --threads 2 >"$tmp/s2.json"
cmp -s "$tmp/s1.json" "$tmp/s2.json" || fail "sweep differs between 1 and 2 threads"
grep -o '"gamma_ratio"' "$tmp/s1.json" | wc -l | grep -qx 2 || fail "sweep: not 2 points"

# regimes: a gamma at threshold (A = 0: no wave, no horizontal motion) is trapped
"$DROPLAB" regimes --gamma 1.0 --starts 4 --T-max 20 --json >"$tmp/r.json" || fail "regimes"
grep -q '"regime": "trapped"' "$tmp/r.json" || fail "regimes at gamma = 1: $(cat "$tmp/r.json")"

# figures: every PNG, SVG and CSV, PNG signatures, CSV '#' header and units
"$DROPLAB" figures "${small[@]}" --sweep 1.040:1.047:0.007 --sweep-starts 6 --out "$tmp/fig" \
    >"$tmp/f.out" 2>&1 || fail "figures: $(cat "$tmp/f.out")"
for f in fig_trajectory_g1047 fig_trajectory_g1005 fig_velocity_histogram fig_log_density \
         fig_dispersion fig_diffusion fig_D_vs_forcing fig_residence_times; do
    [ -s "$tmp/fig/$f.png" ] || fail "figures: no $f.png"
    [ -s "$tmp/fig/$f.svg" ] || fail "figures: no $f.svg"
    head -c 8 "$tmp/fig/$f.png" | od -An -tx1 | grep -q '89 50 4e 47' || fail "$f.png is not a PNG"
    grep -q '<svg' "$tmp/fig/$f.svg" || fail "$f.svg is not SVG"
done
for f in velocity_histogram velocity_histogram_converged diffusion dispersion sweep regimes \
         residence_times trajectories; do
    csv="$tmp/fig/$f.csv"
    [ -s "$csv" ] || { fail "figures: no $f.csv"; continue; }
    head -1 "$csv" | grep -q '^# droplab' || fail "$f.csv lacks the '#' header"
    grep -v '^#' "$csv" | head -1 | grep -Eq '_(s|mm|TF|lambda|cm_per_s|per_TF)' ||
        fail "$f.csv: no units in the column names"
    grep -v '^#' "$csv" | grep -q ',$' && fail "$f.csv has a trailing delimiter"
done
ls -A "$tmp/fig" | grep -q '^\.droplab-tmp' && fail "figures left its temporary folder"
# the velocity figure's two histograms: paper mode's and the converged model's, each said
grep -q '^# numerics: paper mode' "$tmp/fig/velocity_histogram.csv" ||
    fail "velocity_histogram.csv does not say paper mode"
grep -q '^# numerics: the converged model' "$tmp/fig/velocity_histogram_converged.csv" ||
    fail "velocity_histogram_converged.csv does not say the converged model"
grep -q 'exactly at each boundary' "$tmp/fig/velocity_histogram_converged.csv" ||
    fail "velocity_histogram_converged.csv: wrong sampling rule"

# bad input: clear message, non-zero exit, nothing written
expect_fail "empty gamma range" "empty" "$DROPLAB" sweep --gamma 1.047:1.0:0.001 --out "$tmp/e1"
[ -e "$tmp/e1" ] && [ -n "$(ls -A "$tmp/e1")" ] && fail "empty range wrote files"
expect_fail "zero starts" "--starts" "$DROPLAB" histogram --starts 0 --out "$tmp/e2"
[ -e "$tmp/e2" ] && fail "N = 0 created the output folder"
expect_fail "one start" "--starts" "$DROPLAB" diffusion --starts 1
touch "$tmp/file"
expect_fail "unwritable folder" "cannot create the folder" \
    "$DROPLAB" diffusion "${small[@]}" --out "$tmp/file/sub"
expect_fail "bad gamma" "--gamma" "$DROPLAB" diffusion --gamma 3
expect_fail "bad solver" "unknown solver" "$DROPLAB" histogram --solver nope
expect_fail "bad convention" "--convention" "$DROPLAB" diffusion --convention median
expect_fail "dT beyond T" "--dT" "$DROPLAB" diffusion --T-max 5 --dT 10
# a failure after the folder is opened leaves it as it was: the bootstrap
# needs at least 2 velocity samples, T = 0.01 gives none
mkdir -p "$tmp/e3"
echo keep >"$tmp/e3/old.txt"
expect_fail "no samples" "velocity samples" "$DROPLAB" histogram --T-max 0.01 --out "$tmp/e3"
[ "$(ls -A "$tmp/e3")" = old.txt ] || fail "a failed run left files: $(ls -A "$tmp/e3")"
expect_fail "no samples, new folder" "velocity samples" \
    "$DROPLAB" histogram --T-max 0.01 --out "$tmp/e4"
[ -e "$tmp/e4" ] && fail "a failed run left the folder it created"

# interrupted (SIGTERM) mid-run: no files, no temporary folder (not SIGINT:
# a script's background job starts with SIGINT ignored, and droplab keeps an
# ignored signal ignored, as nohup expects).  The signal
# is sent once the run has opened its folder (its temporary folder exists,
# the handler is in place), not after a fixed sleep: on a loaded machine a
# signal before that would test nothing.  The full paper sweep takes
# seconds more: the signal comes long before the end.
"$DROPLAB" figures --out "$tmp/int" >/dev/null 2>&1 &
pid=$!
opened=0
for _ in $(seq 600); do
    if compgen -G "$tmp/int/.droplab-tmp-*" >/dev/null; then opened=1; break; fi
    sleep 0.05
done
[ "$opened" -eq 1 ] || fail "figures did not open its folder within 30 s"
kill -TERM "$pid"
wait "$pid"
rc=$?
[ "$rc" -ne 0 ] || fail "interrupted run exited 0 (the signal came after the end?)"
[ -e "$tmp/int" ] && fail "interrupted run left its folder: $(ls -A "$tmp/int")"

"$DROPLAB" histogram --help >/dev/null || fail "histogram --help"
"$DROPLAB" demo --help >/dev/null || fail "demo --help"
expect_fail "demo options" "embedded defaults" "$DROPLAB" demo --gamma 1.0

[ "$fails" -eq 0 ] && echo "stats cli: all checks passed"
[ "$fails" -eq 0 ]
