#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The one precedence of docs/scenes.md, every rung overriding the one below:
#
#     built-in scene (or the defaults) < scene file < lab file < command line
#
# for gamma, dt, starts and the solver, through the front ends: `run`
# (--explain: what would run, nothing is simulated), `histogram` and
# `diffusion` (--json of tiny ensembles), `converge` for gamma, `compare`
# (the comparison's gamma and dt, the measured band's starts and solver) and
# `live` (a recording's gamma and numerics, a followed log's band).  Each
# rung uses values no other rung uses, so a rung that is ignored shows.
# The lab file holds parameters only: no starts and no solver (a lab file
# with [ensemble] is refused); its rung for the solver is the tolerance,
# which outranks a scene's preset.
source "$(dirname "$0")/cli_lib.sh"

cat >"$tmp/scene.ini" <<'EOF'
[scene]
name = rungs
[bath]
gamma_ratio = 1.04
[numerics]
dt_TF = 0.0008
[ensemble]
starts = 20
starts_rule = histogram
T_max = 5
[outputs]
statistics = velocity
EOF
cat >"$tmp/exact.ini" <<'EOF'
[scene]
name = exact
[numerics]
preset = exact
[ensemble]
starts = 20
starts_rule = histogram
T_max = 5
[outputs]
statistics = velocity
EOF
printf '[bath]\ngamma_ratio = 1.03\n[numerics]\ndt_TF = 0.0005\n' >"$tmp/lab.ini"
printf '[numerics]\nsolver_tolerance = 1e-8\n' >"$tmp/labtol.ini"
printf '[ensemble]\nstarts = 3\n' >"$tmp/labstarts.ini"

# explain LABEL PATTERN... -- ARGS: `droplab run ARGS --explain` shows every PATTERN
explain() {
    local name=$1; shift
    local pats=()
    while [ "$1" != -- ]; do pats+=("$1"); shift; done
    shift
    checks=$((checks + 1))
    if ! $D run "$@" --explain >"$tmp/x" 2>"$tmp/xe"; then
        echo "FAIL: $name: run $* failed: $(cat "$tmp/xe")"; fails=$((fails + 1)); return
    fi
    for p in "${pats[@]}"; do
        if ! grep -qF -- "$p" "$tmp/x"; then
            echo "FAIL: $name: run $* --explain lacks '$p':"; sed 's/^/    /' "$tmp/x"
            fails=$((fails + 1)); return
        fi
    done
}

# json LABEL 'KEY: VALUE'... -- COMMAND ARGS: the command's --json holds each pair
json() {
    local name=$1; shift
    local pats=()
    while [ "$1" != -- ]; do pats+=("$1"); shift; done
    shift
    checks=$((checks + 1))
    if ! $D "$@" --json --threads 1 >"$tmp/j" 2>"$tmp/je"; then
        echo "FAIL: $name: $* failed: $(cat "$tmp/je")"; fails=$((fails + 1)); return
    fi
    for p in "${pats[@]}"; do
        if ! grep -qF -- "$p" "$tmp/j"; then
            echo "FAIL: $name: $* --json lacks '$p': $(head -c 300 "$tmp/j")"
            fails=$((fails + 1)); return
        fi
    done
}

# ---- droplab run: all four rungs -------------------------------------------
explain "run: built-in" "gamma/gamma_F = 1.047," "steps of 0.001 T_F" "299 start(s)" \
    -- histogram
explain "run: scene file over the defaults" "gamma/gamma_F = 1.04," "steps of 0.0008 T_F" \
    "20 start(s)" -- "$tmp/scene.ini"
explain "run: scene file's solver" "certified, tolerance 1e-12 T_F (preset)" -- "$tmp/exact.ini"
explain "run: lab file over the scene file" "gamma/gamma_F = 1.03," "steps of 0.0005 T_F" \
    "20 start(s)" -- "$tmp/scene.ini" --lab "$tmp/lab.ini"
explain "run: lab file over a built-in scene" "gamma/gamma_F = 1.03," "steps of 0.0005 T_F" \
    -- histogram --lab "$tmp/lab.ini"
explain "run: lab tolerance over the scene's preset" "certified, tolerance 1e-08 T_F" \
    -- "$tmp/exact.ini" --lab "$tmp/labtol.ini"
explain "run: command line over the lab file" "gamma/gamma_F = 1.02," "steps of 0.0002 T_F" \
    "5 start(s)" -- "$tmp/scene.ini" --lab "$tmp/lab.ini" --gamma 1.02 --dt 0.0002 --starts 5
explain "run: command-line solver over the preset" "paper: steps of 0.001 T_F" \
    -- "$tmp/exact.ini" --lab "$tmp/labtol.ini" --solver paper
explain "run: command-line tolerance over the lab file" "certified, tolerance 1e-06 T_F" \
    -- "$tmp/exact.ini" --lab "$tmp/labtol.ini" --tol 1e-6
expect_error "run: a lab file holds no starts" "labstarts.ini:2:" "[ensemble]" \
    -- $D run "$tmp/scene.ini" --lab "$tmp/labstarts.ini" --explain

# ---- histogram and diffusion: built-in < lab file < command line -----------
for cmd in histogram diffusion; do
    json "$cmd: built-in" '"gamma_ratio": 1.047,' '"dt_TF": 0.001,' '"solver": "paper"' \
        -- $cmd --T-max 5 --starts 4
    json "$cmd: lab file over the built-in" '"gamma_ratio": 1.03,' '"dt_TF": 0.0005,' \
        -- $cmd --T-max 5 --starts 4 --lab "$tmp/lab.ini"
    json "$cmd: command line over the lab file" '"gamma_ratio": 1.02,' '"dt_TF": 0.0002,' \
        '"starts": 3,' -- $cmd --T-max 5 --starts 3 --lab "$tmp/lab.ini" --gamma 1.02 --dt 0.0002
    json "$cmd: command-line solver" '"solver": "certified"' \
        -- $cmd --T-max 5 --starts 3 --lab "$tmp/lab.ini" --solver certified
    expect_error "$cmd: a lab file holds no starts" "labstarts.ini:2:" \
        -- $D $cmd --T-max 5 --lab "$tmp/labstarts.ini"
done
# the built-in scene's own starts (299: k/300) when nothing overrides them
json "histogram: built-in starts" '"starts": 299,' -- histogram --T-max 5

# ---- converge: the scene file, the lab file and --gamma --------------------
cv=(converge --starts 3 --T-max 2 --dts 1e-3 --tols 1e-6)
json "converge: defaults" '"gamma_ratio": 1.047,' -- "${cv[@]}"
json "converge: scene file" '"gamma_ratio": 1.04,' -- "${cv[@]}" --scene "$tmp/scene.ini"
json "converge: lab file over the scene file" '"gamma_ratio": 1.03,' \
    -- "${cv[@]}" --scene "$tmp/scene.ini" --lab "$tmp/lab.ini"
json "converge: --gamma over both" '"gamma_ratio": 1.02,' \
    -- "${cv[@]}" --scene "$tmp/scene.ini" --lab "$tmp/lab.ini" --gamma 1.02

# ---- simulate (one trajectory): defaults < lab file < command line ---------
# header LABEL LINE... -- ARGS: the impacts CSV's parameter lines hold each LINE
header() {
    local name=$1; shift
    local pats=()
    while [ "$1" != -- ]; do pats+=("$1"); shift; done
    shift
    checks=$((checks + 1))
    $D simulate --T-max 1 --impacts - "$@" 2>"$tmp/se" | grep '^#' >"$tmp/h"
    for p in "${pats[@]}"; do
        if ! grep -qxF -- "$p" "$tmp/h"; then
            echo "FAIL: $name: simulate $* lacks '$p': $(cat "$tmp/se")"; fails=$((fails + 1)); return
        fi
    done
}
header "simulate: defaults" "# bath.gamma_ratio = 1.047" "# numerics.dt_TF = 0.001 T_F" --
header "simulate: lab file" "# bath.gamma_ratio = 1.03" "# numerics.dt_TF = 0.0005 T_F" \
    -- --lab "$tmp/lab.ini"
header "simulate: command line over the lab file" "# bath.gamma_ratio = 1.02" \
    "# numerics.dt_TF = 0.0002 T_F" -- --lab "$tmp/lab.ini" --gamma 1.02 --dt 0.0002

# ---- compare: built-in (histogram) < scene file < lab file < command line ---
# gamma and dt are the comparison's; starts and the solver the measured
# band's ensemble (a flat hold log: one gamma).  A 1 s track, 20 recordings.
$D simulate --x0 0.43 --T-max 40 --positions "$tmp/track.csv" --rate 30 >/dev/null
{ printf '# sensor.window_s = 0.5 s\nt_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,'
  printf 'frequency_hz,measured_gamma_over_gammaF,measured_se,measured_g,harmonic2_pct,'
  printf 'harmonic3_pct,hold,sensor,event\n'
  for i in $(seq 10 40); do printf '%d.%d,running,1.047,0.2,0.2,80,1.047,4e-05,4.4,0,0,hold,ok,""\n' \
      $((i / 10)) $((i % 10)); done; } >"$tmp/flat.csv"
cmp=(compare --observed "$tmp/track.csv" --sims 20 --max-sims 20 --transient 0)
cjson() { # LABEL PATTERN... -- ARGS: compare --json holds each PATTERN
    local name=$1; shift
    local pats=()
    while [ "$1" != -- ]; do pats+=("$1"); shift; done
    shift
    checks=$((checks + 1))
    if ! $D "${cmp[@]}" "$@" --json >"$tmp/c" 2>"$tmp/ce"; then
        echo "FAIL: $name: compare $* failed: $(cat "$tmp/ce")"; fails=$((fails + 1)); return
    fi
    for p in "${pats[@]}"; do
        if ! grep -qF -- "$p" "$tmp/c"; then
            echo "FAIL: $name: compare $* --json lacks '$p'"; fails=$((fails + 1)); return
        fi
    done
}
cjson "compare: scene file" '"gamma_ratio": 1.04,' '"dt_TF": 0.0008,' -- --scene "$tmp/scene.ini"
cjson "compare: lab file over the scene file" '"gamma_ratio": 1.03,' '"dt_TF": 0.0005,' \
    -- --scene "$tmp/scene.ini" --lab "$tmp/lab.ini"
cjson "compare: command line over the lab file" '"gamma_ratio": 1.02,' '"dt_TF": 0.0002,' \
    -- --scene "$tmp/scene.ini" --lab "$tmp/lab.ini" --gamma 1.02 --dt 0.0002
cjson "compare: built-in" '"gamma_ratio": 1.047,' '"dt_TF": 0.001,' \
    '"model_solver": "paper", "model_starts": 299,' -- --session "$tmp/flat.csv" --T-max 10
cjson "compare: the scene file's starts and preset" '"model_solver": "certified", "model_starts": 20,' \
    -- --session "$tmp/flat.csv" --scene "$tmp/exact.ini" --T-max 10
cjson "compare: command-line starts and solver" '"model_solver": "paper", "model_starts": 5,' \
    -- --session "$tmp/flat.csv" --scene "$tmp/exact.ini" --lab "$tmp/labtol.ini" --starts 5 \
       --solver paper --T-max 10
expect_error "compare: a lab file holds no starts" "labstarts.ini:2:" \
    -- $D "${cmp[@]}" --lab "$tmp/labstarts.ini"

# ---- live: the page's scene < scene file < lab file < command line --------
# (--export: the recording's frames say gamma and the numerics; a followed
# flat hold log's band says the ensemble's starts and solver)
ljson() { # LABEL PATTERN... -- ARGS: live --export's recording holds each PATTERN
    local name=$1; shift
    local pats=()
    while [ "$1" != -- ]; do pats+=("$1"); shift; done
    shift
    checks=$((checks + 1))
    if ! $D live --export "$tmp/l.html" --seconds 0.1 --slow-seconds 0 --x0 0.25 "$@" \
        >/dev/null 2>"$tmp/le"; then
        echo "FAIL: $name: live $* failed: $(cat "$tmp/le")"; fails=$((fails + 1)); return
    fi
    for p in "${pats[@]}"; do
        if ! grep -qF -- "$p" "$tmp/l.html"; then
            echo "FAIL: $name: live $* lacks '$p'"; fails=$((fails + 1)); return
        fi
    done
}
ljson "live: the page's scene" '"gamma":1.047,' 'depend on dt = 0.001 T_F' --
ljson "live: scene file" '"gamma":1.04,' 'depend on dt = 0.0008 T_F' -- --scene-file "$tmp/scene.ini"
ljson "live: lab file over the scene file" '"gamma":1.03,' 'depend on dt = 0.0005 T_F' \
    -- --scene-file "$tmp/scene.ini" --lab "$tmp/lab.ini"
ljson "live: command line over the lab file" '"gamma":1.02,' 'depend on dt = 0.0002 T_F' \
    -- --scene-file "$tmp/scene.ini" --lab "$tmp/lab.ini" --gamma 1.02 --dt 0.0002
ljson "live: the scene file's preset" '"numerics":"converged model (dt -> 0)"' \
    -- --scene-file "$tmp/exact.ini"
ljson "live: command-line solver over the preset" 'depend on dt = 0.001 T_F' \
    -- --scene-file "$tmp/exact.ini" --solver paper
expect_error "live: a lab file holds no starts" "labstarts.ini:2:" \
    -- $D live --export "$tmp/l.html" --seconds 0.1 --lab "$tmp/labstarts.ini"
# starts: the band of a followed hold log (one server: --starts over the scene file)
lstarts() { # LABEL WANT ARGS...
    local name=$1 want=$2; shift 2
    checks=$((checks + 1))
    $D live --port 0 --duration 20 --follow "$tmp/flat.csv" --T-max 10 "$@" >"$tmp/lo" 2>"$tmp/le" &
    local lp=$! port=
    for _ in $(seq 100); do port=$(sed -n 's/.* port \([0-9]*\)$/\1/p' "$tmp/lo" | head -n 1)
        [ -n "$port" ] && break; sleep 0.1; done
    local ok=
    for _ in $(seq 100); do
        curl -s "http://127.0.0.1:$port/api/state" | grep -qF "\"starts\": $want," && { ok=1; break; }
        sleep 0.1
    done
    kill $lp 2>/dev/null; wait $lp 2>/dev/null
    [ -n "$ok" ] || { echo "FAIL: $name: no band with starts $want: $(tail -3 "$tmp/le")"; fails=$((fails + 1)); }
}
lstarts "live: command-line starts" 5 --scene-file "$tmp/scene.ini" --starts 5

# ---- the fixed disagreement: run histogram --lab = histogram --lab ---------
checks=$((checks + 1))
a=$($D run histogram --lab "$tmp/lab.ini" --starts 6 --T-max 20 --json --threads 1 |
    grep -o '"velocity_std_cm_s": [^,]*')
b=$($D histogram --lab "$tmp/lab.ini" --starts 6 --T-max 20 --json --threads 1 |
    grep -o '"velocity_std_cm_s": [^,]*')
if [ -z "$a" ] || [ "$a" != "$b" ]; then
    echo "FAIL: run histogram --lab ($a) differs from histogram --lab ($b)"; fails=$((fails + 1))
fi

finish
