#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# droplab scenes / droplab run: built-in scenes, --explain, outputs, and bad
# scene files (the line named, a non-zero exit, nothing written).
source "$(dirname "$0")/cli_lib.sh"

scenes=$($D scenes | awk 'NR > 1 {print $1}')
for s in erratic confinement histogram diffusion sweep bouncing-ball ring; do
    check "built-in $s listed" grep -qx "$s" <<<"$scenes"
done
for s in $scenes; do
    check "$s --explain" bash -c "$D run $s --explain | grep -q '^  left out:'"
    check "$s --show parses back" bash -c "$D scenes --show $s > '$tmp/$s.ini' && $D run '$tmp/$s.ini' --explain >/dev/null"
done
check "flat bath: no wave, no horizontal motion" bash -c "$D run bouncing-ball --explain | grep -q 'no wave evaluations'"
check "diffusion records displacements only" bash -c "$D run diffusion --explain | grep -A3 '^  recorded:' | grep -q displacements && ! $D run diffusion --explain | grep -A3 '^  recorded:' | grep -q samples"

# the default scene runs and reports the paper's quantities
check "run (default) json" bash -c "$D run --json > '$tmp/d.json'"
check "json keys carry units" grep -q '"velocity_std_cm_s": [0-9]' "$tmp/d.json"
check "json D" grep -q '"D_lambda2_per_TF": 0\.' "$tmp/d.json"
check "json regime" grep -q '"regime": "erratic"' "$tmp/d.json"
# the same from a file is the same run
$D scenes --show erratic >"$tmp/e.ini"
check "file = built-in" bash -c "$D run '$tmp/e.ini' --json | sed 's/\"scene\": \"[^\"]*\"//' > '$tmp/f.json'; sed 's/\"scene\": \"[^\"]*\"//' '$tmp/d.json' | cmp -s - '$tmp/f.json'"
# thread count does not change results
check "threads 1 = threads 2" bash -c "cmp -s <($D run --json --threads 1) <($D run --json --threads 2)"

# outputs
check "bouncing ball writes impacts and paths" $D run bouncing-ball --out "$tmp/bb"
check "impacts.csv" grep -q '^kind,T_TF,x_lambda' "$tmp/bb/impacts.csv"
check "trajectories figure" test -s "$tmp/bb/fig_trajectories.png"
check "x never moves on a flat bath" bash -c "grep -v '^#' '$tmp/bb/impacts.csv' | awk -F, 'NR > 1 && \$3 != 0.25 {bad = 1} END {exit bad}'"

# without --out a path scene still reports what happened
check "bouncing ball summary without --out" bash -c "$D run bouncing-ball | grep -q 'impacts in 40 T_F'"
# the confinement scene shows its regime
check "confinement regime" bash -c "$D run confinement --json | grep -q '\"regime\": \"transient confinement\"'"
# the ring reports positions modulo its circumference (88 x 4.7338089 mm)
check "ring positions wrapped" bash -c "$D run ring --out '$tmp/ring' >/dev/null && grep -v '^#' '$tmp/ring/trajectories.csv' | awk -F, 'NR > 1 && (\$4 < 0 || \$4 >= 416.576) {bad = 1} END {exit bad}'"
check "ring wraps at least once" bash -c "grep -v '^#' '$tmp/ring/trajectories.csv' | awk -F, 'NR > 1 && \$4 > 400 {n++} END {exit !(n > 0)}'"
# a lab file under a scene: the lab's values, the scene's own settings on top
printf '[bath]\ngamma_ratio = 1.02\nwavelength_mm = 4.8\n' >"$tmp/lab.ini"
check "--lab under a built-in" bash -c "$D run erratic --lab '$tmp/lab.ini' --explain | grep -q 'gamma/gamma_F = 1.047.*' && $D run erratic --lab '$tmp/lab.ini' --explain | grep -q 'lambda_F = 4.8 mm'"
expect_error "--lab errors named" "nolab.ini" -- $D run --lab "$tmp/nolab.ini"

# figures only when the scene asks for them
$D scenes --show diffusion | sed 's/^figures = yes/figures = no/' >"$tmp/nofig.ini"
check "figures = no: CSV only" bash -c "$D run '$tmp/nofig.ini' --out '$tmp/nf' >/dev/null && test -s '$tmp/nf/diffusion.csv' && ! ls '$tmp/nf' | grep -q '\.png'"
check "figures = yes: PNG and SVG" bash -c "$D run diffusion --out '$tmp/yf' >/dev/null && test -s '$tmp/yf/fig_diffusion.png' && test -s '$tmp/yf/fig_diffusion.svg'"

# bad scenes: line named, nothing written
printf '[scene]\nname = x\n[physics]\ngeometry = ring\nring_wavelengths = 87.7\n' >"$tmp/ring.ini"
expect_error "non-integer ring" "ring.ini:5:" -- $D run "$tmp/ring.ini" --out "$tmp/no1"
check "nothing written" test ! -e "$tmp/no1"
# a path that cannot be held is refused before the run, with the reason and
# the limit (issue 16, fault 2: a 7.5 GB allocation failed with no message)
printf '[ensemble]\nT_max = 1e9\n[outputs]\nstatistics = trajectories\n' >"$tmp/huge.ini"
expect_error "path too long to hold" "huge.ini" "T_max = 1e+09" "GiB allowed" "at most" -- $D run "$tmp/huge.ini" --out "$tmp/huge"
check "path too long: nothing written" test ! -e "$tmp/huge"
printf '[outputs]\nstatistics = histogram\nvelocity_rate_hz = 0\n' >"$tmp/hist.ini"
expect_error "histogram without sampling" "hist.ini:3:" -- $D run "$tmp/hist.ini"
printf '[physics]\nwobble = 1\n' >"$tmp/key.ini"
expect_error "unknown key" "key.ini:2: unknown key 'wobble'" -- $D run "$tmp/key.ini"
# the variants run on the paper solver, and say what they modelled
printf '[bath]\ngamma_ratio = 1.047\n[physics]\ndrag = on\n[outputs]\nstatistics = velocity, diffusion\n[ensemble]\nstarts = 4\nx0_first = 0.1\nx0_step = 0.2\nT_max = 40\n' >"$tmp/drag.ini"
check "drag runs" bash -c "$D run '$tmp/drag.ini' --json > '$tmp/drag.json'"
check "drag json D" grep -q '"D_lambda2_per_TF": ' "$tmp/drag.json"
check "drag explained" bash -c "$D run '$tmp/drag.ini' --explain | grep -q 'closed-form Stokes drag, nu\* = .* = 0.0277'"
check "drag changes the run" bash -c "sed 's/drag = on/drag = off/' '$tmp/drag.ini' > '$tmp/nodrag.ini' && ! cmp -s <($D run '$tmp/nodrag.ini' --json | grep -o '\"D_lambda2_per_TF\": [^,]*') <(grep -o '\"D_lambda2_per_TF\": [^,]*' '$tmp/drag.json')"
printf '[bath]\ngamma_ratio = 1.047\n[physics]\nradius_offset = normal\n[outputs]\nstatistics = velocity, diffusion\n[ensemble]\nstarts = 4\nx0_first = 0.1\nx0_step = 0.2\nT_max = 40\n' >"$tmp/normal.ini"
check "normal offset runs" bash -c "$D run '$tmp/normal.ini' --json | grep -q '\"D_lambda2_per_TF\": '"
check "normal offset explained" bash -c "$D run '$tmp/normal.ini' --explain | grep -q 'R\* along the surface normal'"
printf '[physics]\ndrag = on\n[numerics]\npreset = exact\n[outputs]\nstatistics = diffusion\n[ensemble]\nstarts = 4\nx0_step = 0.25\n' >"$tmp/dragc.ini"
expect_error "certified + drag refused" "dragc.ini:2: [physics] Stokes drag in flight needs the paper solver" -- $D run "$tmp/dragc.ini" --out "$tmp/no2"
check "nothing written" test ! -e "$tmp/no2"
printf '[physics]\nradius_offset = normal\n[numerics]\npreset = fast\n[outputs]\nstatistics = diffusion\n[ensemble]\nstarts = 4\nx0_step = 0.25\n' >"$tmp/normc.ini"
expect_error "certified + normal offset refused" "normc.ini:2: [physics] the normal radius offset needs the paper solver" -- $D run "$tmp/normc.ini"
expect_error "unknown scene" "neither a built-in scene" -- $D run no-such-scene
expect_error "unknown built-in for --show" "no built-in scene" -- $D scenes --show nope

finish
