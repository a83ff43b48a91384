#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The droplab command line: outputs, help, and bad input (a clear message
# naming the file, line and field, a non-zero exit, no file half-written).
source "$(dirname "$0")/cli_lib.sh"

# --help on every command, and the command list
check "droplab --help" $D --help >/dev/null
for c in $($D --help | awk '/^commands:/ {on = 1; next} on && NF {print $1}'); do
    check "$c --help" $D "$c" --help >/dev/null
done
check "--version" bash -c "$D --version | grep -q '^droplab [0-9]'"
expect_error "unknown command" "unknown command 'fly'" -- $D fly

# simulate: impacts and positions
check "simulate impacts" $D simulate --x0 0.25 --T-max 5 --impacts "$tmp/imp.csv" --positions "$tmp/pos.csv" --rate 100
check "impacts header has units" grep -q '^kind,T_TF,x_lambda,y_Y,vx_lambda_per_TF,vy_Y_per_TF,t_s,x_mm,vx_mm_per_s,vy_mm_per_s,We,C_N,C_T,shadow_start$' "$tmp/imp.csv"
check "impacts carry the parameters" grep -q '^# bath.gamma_ratio = 1.047$' "$tmp/imp.csv"
check "impacts carry the version" grep -q '^# droplab [0-9.]* (' "$tmp/imp.csv"
# the second conformance block: its first rows, as printed
check "impacts reproduce the author's first rows" bash -c "grep -c '^first,0.2592382813,0.250000000000' '$tmp/imp.csv' | grep -q 1"
check "positions header" grep -q '^t_s,T_TF,x_lambda,x_mm$' "$tmp/pos.csv"
# 5 T_F = 0.125 s at 100 Hz: samples at 0, 0.01, ..., 0.12 (13 rows)
check "positions rows" bash -c "test \$(grep -vc '^#' '$tmp/pos.csv') -eq 14"
check "no trailing delimiter" bash -c "! grep -q ',\$' '$tmp/imp.csv' '$tmp/pos.csv'"
check "stdout output" bash -c "$D simulate --T-max 2 --impacts - 2>/dev/null | grep -q '^first,'"
# '.' decimal point whatever the locale: a private de_DE.UTF-8 (decimal
# comma) built with localedef, so the check is real without root
if localedef -i de_DE -f UTF-8 "$tmp/de_DE.UTF-8" >/dev/null 2>&1 &&
   env LOCPATH="$tmp" LC_ALL=de_DE.UTF-8 /usr/bin/printf '%.1f' 1,5 2>/dev/null | grep -q '1,5'; then
    check "locale-proof" bash -c "LOCPATH=$tmp LC_ALL=de_DE.UTF-8 $D simulate --T-max 2 --impacts - 2>/dev/null | grep -q '^first,[0-9]*\.[0-9]*,[0-9]*\.'"
else
    echo "skip: no de_DE.UTF-8 source for localedef (Debian package locales)"
fi
check "params prints A*" bash -c "$D params | grep -q 'A\*  *= 12.87777'"
check "params --gamma" bash -c "$D params --gamma 1.0 | grep -q 'A\*  *= 0$'"
check "params --keys" bash -c "$D params --keys | grep -q 'gamma_ratio'"

# bad command-line values
expect_error "negative T-max" "--T-max" "-5" "allowed" -- $D simulate --T-max -5
expect_error "T-max not a number" "--T-max" "abc" "not a number" -- $D simulate --T-max abc
expect_error "gamma out of range" "--gamma" "gamma_ratio" "allowed 0 to 2" -- $D simulate --gamma 3
expect_error "decimal comma" "--gamma" "not a number" -- $D simulate --gamma 1,03
expect_error "rate without positions" "--rate needs --positions" -- $D simulate --rate 10
expect_error "unknown solver" "unknown solver 'rk4'" "paper" -- $D simulate --solver rk4
expect_error "unknown option" "--wobble" "--help" -- $D simulate --wobble

# bad lab files: file, line and field named
printf '[bath]\ngamma_ratio = 1.03\nwobble = 2\n' >"$tmp/unknown.ini"
expect_error "lab unknown key" "unknown.ini:3:" "wobble" -- $D simulate --lab "$tmp/unknown.ini"
printf '[bath]\n\nfrequency_hz = 8O\n' >"$tmp/malformed.ini"
expect_error "lab malformed number" "malformed.ini:3:" "frequency_hz" "not a number" -- $D params --lab "$tmp/malformed.ini"
printf '[droplet]\nradius_mm = 50\n' >"$tmp/range.ini"
expect_error "lab out of range" "range.ini:2:" "radius_mm" "allowed 0.01 to 5" -- $D simulate --lab "$tmp/range.ini"
expect_error "lab missing" "$tmp/none.ini" "cannot open" -- $D simulate --lab "$tmp/none.ini"
# a key after a long comment must not be read as a line of its own (inih's
# buffer is ~200 characters), and a folder is not an empty lab file
{ printf '[bath]\n; note: '; printf 'x%.0s' $(seq 191); printf 'frequency_hz = 500\n'; } >"$tmp/long.ini"
expect_error "lab long line" "long.ini:2:" "line longer than" -- $D params --lab "$tmp/long.ini"
expect_error "lab folder" "cannot read the lab file" -- $D params --lab "$tmp"

# nothing half-written: a run that fails after opening its outputs leaves
# the old file intact and no temporary behind
echo keep >"$tmp/keep.csv"
printf '[numerics]\nmax_flight_TF = 0.01\n' >"$tmp/short.ini"
expect_error "failing run" "no contact within the flight window" -- $D simulate --lab "$tmp/short.ini" --impacts "$tmp/keep.csv"
check "old file intact" grep -qx keep "$tmp/keep.csv"
check "no temporary left" bash -c "! ls -A '$tmp' | grep -q '\.dltmp-'"
expect_error "unwritable output" "$tmp/nodir/x.csv" "cannot create" -- $D simulate --impacts "$tmp/nodir/x.csv"

# outputs that are not regular files are written where they are (issue 16,
# fault 1): a device node stays one, a FIFO's reader gets the rows, a
# symlinked file is updated behind its link
mkdir -p "$tmp/sp/real"
if mknod "$tmp/sp/null" c 1 3 2>/dev/null; then
    check "device output" $D simulate --T-max 5 --impacts "$tmp/sp/null"
    check "device stays a device" test -c "$tmp/sp/null"
else
    echo "skip: device output (mknod needs root)"
fi
mkfifo "$tmp/sp/fifo"
timeout 30 cat "$tmp/sp/fifo" >"$tmp/sp/from_fifo" &
reader=$!
check "fifo output" timeout 20 $D simulate --T-max 5 --impacts "$tmp/sp/fifo"
wait "$reader"
check "fifo reader got the rows" grep -q '^first,' "$tmp/sp/from_fifo"
check "fifo stays a fifo" test -p "$tmp/sp/fifo"
echo old >"$tmp/sp/real/imp.csv"
ln -s real/imp.csv "$tmp/sp/link.csv"
check "symlinked output" $D simulate --T-max 5 --impacts "$tmp/sp/link.csv"
check "the link stays a link" test -L "$tmp/sp/link.csv"
check "its target is updated" grep -q '^first,' "$tmp/sp/real/imp.csv"
check "no temporary beside the link or the target" \
    bash -c "! ls -A '$tmp/sp' '$tmp/sp/real' | grep -q 'dltmp'"

# a legal 250-character file name is written (issue 16, fault 12)
long=$(printf 'n%.0s' $(seq 246)).csv
check "250-character output name" $D simulate --T-max 5 --impacts "$tmp/$long"
check "250-character output written" grep -q '^first,' "$tmp/$long"

# every catchable terminating signal removes the temporaries (fault 10):
# SIGHUP, SIGUSR1 and SIGPIPE here, the whole list in test_out (not INT or
# QUIT: a background job of a script starts with them ignored, and an
# ignored signal stays ignored)
for sig in HUP USR1; do
    rm -rf "$tmp/sig"; mkdir "$tmp/sig"
    $D simulate --T-max 1e6 --impacts "$tmp/sig/imp.csv" &
    pid=$!
    for _ in $(seq 400); do compgen -G "$tmp/sig/imp.csv.dltmp-*" >/dev/null && break; sleep 0.05; done
    kill -$sig "$pid"
    wait "$pid"
    check "SIG$sig: the run died of it" test $? -gt 128
    check "SIG$sig: no temporary left" test -z "$(ls -A "$tmp/sig")"
done
rm -rf "$tmp/sig"; mkdir "$tmp/sig"
$D simulate --T-max 1e6 --impacts "$tmp/sig/imp.csv" --positions - --rate 1000 | head -c 100 >/dev/null
check "SIGPIPE: no temporary left" test -z "$(ls -A "$tmp/sig")"

# hardware --check: a closed tetrahedron (volume 1/6 mm^3, outward faces) is
# ready to slice; an open triangle, inward faces and a missing file are not
stl() { # solid of the triangles given as "x y z x y z x y z" arguments
    echo "solid t"
    for t in "$@"; do
        set -- $t
        printf 'facet normal 0 0 0\nouter loop\nvertex %s %s %s\nvertex %s %s %s\nvertex %s %s %s\nendloop\nendfacet\n' "$@"
    done
    echo "endsolid t"
}
O="0 0 0" A="1 0 0" B="0 1 0" C="0 0 1"
tet() { stl "$O $B $A" "$O $A $C" "$O $C $B" "$A $B $C"; }
tet_in() { stl "$O $A $B" "$O $C $A" "$O $B $C" "$A $C $B"; }
tet > "$tmp/tet.stl"
check "hardware --check: a closed part" bash -c "$D hardware --check '$tmp/tet.stl' | grep -q 'volume 0.166667 mm^3' && $D hardware --check '$tmp/tet.stl' | grep -q 'ready to slice'"
tet_in > "$tmp/tet-in.stl"
expect_error "hardware --check: faces inwards" "face inwards" -- $D hardware --check "$tmp/tet-in.stl"
head -8 "$tmp/tet.stl" > "$tmp/open.stl"; echo endsolid >> "$tmp/open.stl"
expect_error "hardware --check: an open surface" "not a closed surface" -- $D hardware --check "$tmp/open.stl"
expect_error "hardware --check: no file" "no-such.stl" -- $D hardware --check "$tmp/no-such.stl"

finish
