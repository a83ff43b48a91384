#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# droplab converge and bench --suite converge at smoke size: the table, the
# files of --out (units in the CSV header, parameter lines, both figures),
# the JSON summary, and bad input refused with the reason.
cd "$(dirname "$0")/.."
. tests/cli_lib.sh
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
checks=$((checks + 12)) # the fail-style checks below
export LSAN_OPTIONS="suppressions=$PWD/tests/lsan-fontconfig.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"

small=(--starts 24 --T-max 10 --bootstrap 100 --dts 1e-3,3e-4 --tols 1e-6,1e-10)
out=$($D converge "${small[@]}" --out "$tmp/cv" 2>"$tmp/err") || fail "converge exited $?: $(cat "$tmp/err")"
grep -q "reference: certified tol=1e-10" <<<"$out" || fail "no reference line: $out"
grep -q "paper dt=0.001 (paper)" <<<"$out" || fail "the paper's setting is not marked"
grep -q "cheapest within 1 %\|no setting cheaper" <<<"$out" || fail "no verdict line"
for f in converge.csv converge.json fig_converge_sd.png fig_converge_sd.svg fig_converge_D.png \
         fig_converge_D.svg; do
    [ -s "$tmp/cv/$f" ] || fail "--out wrote no $f"
done
hdr=$(grep -v '^#' "$tmp/cv/converge.csv" | head -1)
for col in dt_TF tolerance_TF cpu_s velocity_sd_cm_per_s D_lambda2_per_TF_rel_error; do
    grep -q "$col" <<<"$hdr" || fail "converge.csv header lacks $col: $hdr"
done
grep -q '^# bath.gamma_ratio = 1.047' "$tmp/cv/converge.csv" || fail "no parameter lines"
rows=$(grep -v '^#' "$tmp/cv/converge.csv" | tail -n +2 | wc -l)
[ "$rows" -eq 4 ] || fail "converge.csv has $rows rows, want 4"
grep -q '"settings": \[{' "$tmp/cv/converge.json" || fail "converge.json has no settings array"
json=$($D converge "${small[@]}" --json 2>/dev/null)
grep -q '^{"gamma_ratio": 1.047, .*"reference": "certified tol=1e-10"' <<<"$json" ||
    fail "--json summary: $json"
# a decimal-comma locale changes nothing (a private de_DE.UTF-8 built with
# localedef, as in test_cli.sh, so the check is real without root)
if localedef -i de_DE -f UTF-8 "$tmp/de_DE.UTF-8" >/dev/null 2>&1 &&
   env LOCPATH="$tmp" LC_ALL=de_DE.UTF-8 /usr/bin/printf '%.1f' 1,5 2>/dev/null | grep -q '1,5'; then
    LOCPATH="$tmp" LC_ALL=de_DE.UTF-8 $D converge "${small[@]}" --out "$tmp/cvde" >/dev/null 2>&1 &&
        grep -q '"gamma_ratio": 1.047,' "$tmp/cvde/converge.json" &&
        grep -q '^paper,0.001,0,[0-9]*\.[0-9]*,' "$tmp/cvde/converge.csv" ||
        fail "converge under a decimal-comma locale"
else
    echo "skip: no de_DE.UTF-8 source for localedef (Debian package locales)"
fi

# bad input: named, refused, nothing written
expect_error "bad --dts" "--dts" -- $D converge --dts 1e-3,abc
expect_error "dt below the range" "--dts" -- $D converge --dts 1e-9
expect_error "empty --tols" "--tols" -- $D converge --tols ,
expect_error "scene with another law" "law = paper" -- $D converge --scene bouncing-ball
# --gamma overrides the scene's (the precedence of docs/scenes.md; tests/test_precedence.sh)
expect_error "scene, bad gamma" "--gamma: " -- $D converge --scene erratic --gamma 3
expect_error "too few starts" "--starts" -- $D converge --starts 2

# the bench suite at smoke size, JSON
b=$($D bench --suite converge --quick --json 2>"$tmp/berr") || fail "bench converge exited $?: $(cat "$tmp/berr")"
grep -q '"suite": "converge"' <<<"$b" || fail "bench converge JSON: $b"
grep -q '"cheaper_than_dt1e-5"' <<<"$b" || fail "bench converge: no cost ratio"
finish
