#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The lab commands end to end: calibrate on a generated phyphox recording
# (and the lab file updated in place, atomically, or refused), observe on a
# generated Tracker file, and bad input (a message naming the file and line,
# a non-zero exit, nothing half-written).
source "$(dirname "$0")/cli_lib.sh"

# A phyphox export: 80 Hz drive of 4.2 g peak on z at RATE Hz for SECS s,
# noise 0.3 m/s^2 (sum of uniforms), gravity 9.81 on z, a little on x.
phyphox() { # phyphox RATE SECS SEED [CLIP]
    awk -v fs="$1" -v secs="$2" -v seed="$3" -v clip="${4:-0}" 'BEGIN {
        srand(seed); pi = atan2(0, -1); A = 4.2 * 9.81
        print "\"Time (s)\",\"Acceleration x (m/s^2)\",\"Acceleration y (m/s^2)\",\"Acceleration z (m/s^2)\",\"Absolute acceleration (m/s^2)\""
        for (i = 0; i < fs * secs; i++) {
            t = i / fs + 0.0002 * (rand() - 0.5)
            n = (rand() + rand() + rand() - 1.5) * 0.6
            z = 9.81 + A * sin(2 * pi * 80 * t + 0.4) + n
            if (clip > 0 && z > clip) z = clip
            if (clip > 0 && z < -clip) z = -clip
            x = 0.02 * A * sin(2 * pi * 80 * t) + (rand() - 0.5) * 0.5
            y = (rand() - 0.5) * 0.5
            printf "%.9E,%.9E,%.9E,%.9E,%.9E\n", t, x, y, z, sqrt(x*x + y*y + z*z)
        }
    }'
}

phyphox 100 10 1 >"$tmp/rec100.csv"
# 4.2 g at level 0.49: gamma_F (4.29 g) needs level 0.5005, just above the
# lab file's max_level 0.5: the message names that limit, not the ceiling
phyphox 400 5 3 >"$tmp/near.csv"
printf '[shaker]\nmax_level = 0.5\n' >"$tmp/max05.ini"
check "calibrate: the lab file's max_level named" bash -c "$D calibrate --accel '$tmp/near.csv' --level 0.49 --lab '$tmp/max05.ini' 2>&1 | grep -qF 'above [shaker] max_level = 0.5'"
phyphox 400 5 2 >"$tmp/rec400.csv"
for f in rec100 rec400; do
    check "calibrate $f" bash -c "$D calibrate --accel '$tmp/$f.csv' --level 0.3 >'$tmp/$f.out'"
    # 4.2 g; the standard error is ~0.001 g here, the tolerance 0.01 g
    # (found: awk exits 0 when the line is missing, unless END says so)
    check "$f: 4.2 g" bash -c "awk '/peak acceleration/ { v = \$6 + 0; found = 1; exit } END { exit !(found && v > 4.19 && v < 4.21) }' '$tmp/$f.out'"
    check "$f: axis z" grep -q "vertical axis z" "$tmp/$f.out"
    check "$f: trusted" grep -q "trust: rate, length" "$tmp/$f.out"
    check "$f: h/v ratio" grep -q "horizontal / vertical at 80 Hz: 0.0[12]" "$tmp/$f.out"
    check "$f: loading note" grep -q "loads the shaker" "$tmp/$f.out"
done
check "calibrate --json" bash -c "$D calibrate --accel '$tmp/rec400.csv' --level 0.3 --json 2>/dev/null | grep -q '^{\"file\": .*\"trusted\": true, .*}\$'"
check "100 Hz aliasing explained" grep -q "shows aliased at 20 Hz" "$tmp/rec100.out"
check "100 Hz third harmonic dropped" grep -q "harmonic 3 (240 Hz): not fitted: at 100 Hz sampling it aliases onto 40 Hz" "$tmp/rec100.out"

# the lab file: updated in place, comments and other keys kept
printf '# our dish\n[bath]\n; the amplifier is tuned here\nfrequency_hz = 80\n\n[shaker]\nmax_level = 0.5\n' >"$tmp/lab.ini"
check "update" bash -c "$D calibrate --accel '$tmp/rec400.csv' --level 0.3 --lab '$tmp/lab.ini' --update >'$tmp/upd.out'"
check "gain stored" bash -c "awk -F' *= *' '\$1 == \"gain_g_per_level\" { v = \$2 + 0; found = 1 } END { exit !(found && v > 13.96 && v < 14.04) }' '$tmp/lab.ini'"
check "comments kept" grep -q '^# our dish$' "$tmp/lab.ini"
check "other keys kept" grep -q '^max_level = 0.5$' "$tmp/lab.ini"
check "lab file still loads" bash -c "$D params --lab '$tmp/lab.ini' | grep -q gain_g_per_level"
check "no temporary left" bash -c "! ls '$tmp' | grep -q '\.tmp'"

# an Android-style recording: steps of 3-7 ms at random, each sample stamped
# exactly; irregular sampling is no reason to distrust the fit
awk 'BEGIN { srand(7); pi = atan2(0, -1); A = 4.2 * 9.81; t = 0
    print "\"Time (s)\",\"Acceleration x (m/s^2)\",\"Acceleration y (m/s^2)\",\"Acceleration z (m/s^2)\""
    while (t < 10) {
        z = 9.81 + A * sin(2 * pi * 80 * t + 0.4) + (rand() - 0.5) * 0.6
        printf "%.9E,%.9E,%.9E,%.9E\n", t, (rand() - 0.5) * 0.5, (rand() - 0.5) * 0.5, z
        t += 0.003 + 0.004 * rand()
    } }' >"$tmp/android.csv"
cp "$tmp/lab.ini" "$tmp/lab.android"
check "android update" bash -c "$D calibrate --accel '$tmp/android.csv' --level 0.3 --lab '$tmp/lab.android' --update >'$tmp/android.out' 2>&1"
check "android: irregular note" grep -q "irregular sampling" "$tmp/android.out"

# untrustworthy data: reported, and the lab file is not touched
phyphox 100 1 3 >"$tmp/short.csv"
phyphox 400 5 4 30 >"$tmp/clipped.csv"
cp "$tmp/lab.ini" "$tmp/lab.before"
expect_error "short refused" "too short and too few samples: 0.99 s and 100 samples" "not updated" -- $D calibrate --accel "$tmp/short.csv" --level 0.3 --lab "$tmp/lab.ini" --update
expect_error "clipped refused" "clipped" "not updated" -- $D calibrate --accel "$tmp/clipped.csv" --level 0.3 --lab "$tmp/lab.ini" --update
# a flat recording (an all-zero WAV: a muted phone) is no calibration at
# all, not a gain of 0 with NaN ratios
# (a 44-byte PCM header by hand: 16-bit mono at 8 kHz, 3 s of zeros)
{ printf 'RIFF\x54\xbb\x00\x00WAVEfmt \x10\x00\x00\x00\x01\x00\x01\x00\x40\x1f\x00\x00'
  printf '\x80\x3e\x00\x00\x02\x00\x10\x00data\x00\xbb\x00\x00'
  head -c 48000 /dev/zero; } >"$tmp/flat.wav"
expect_error "flat WAV refused" "flat.wav:" "is flat" -- $D calibrate --accel "$tmp/flat.wav" --level 0.3 --scale 1 --lab "$tmp/lab.ini" --update
check "lab file untouched" cmp -s "$tmp/lab.ini" "$tmp/lab.before"

# bad calibrate input
printf '"Time (s)","Acceleration z (m/s^2)"\n0,9.8\n0.01,9,9.1\n' >"$tmp/bad.csv"
expect_error "bad row" "bad.csv:3:" "column 3" -- $D calibrate --accel "$tmp/bad.csv"
expect_error "missing file" "$tmp/none.csv" -- $D calibrate --accel "$tmp/none.csv"
expect_error "no --accel" "--accel FILE is required" -- $D calibrate --level 0.3
expect_error "bad level" "--level" "allowed" -- $D calibrate --accel "$tmp/rec100.csv" --level 2
expect_error "bad axis" "--axis" "allowed x, y, z, auto" -- $D calibrate --accel "$tmp/rec100.csv" --axis w
expect_error "update needs level" "--update needs" -- $D calibrate --accel "$tmp/rec100.csv" --lab "$tmp/lab.ini" --update

# observe: a Tracker export with a decimal comma, degrees, an unmarked frame
awk 'BEGIN { pi = atan2(0, -1); print "mass_A"; print "t;x;y;θ_{r}"
    for (i = 0; i < 90; i++) {
        t = i / 30; th = pi - 0.01 + 0.0004 * i         # crosses +-pi at frame 25
        x = 66.3 * cos(th); y = 66.3 * sin(th); a = atan2(y, x) * 180 / pi
        if (i == 40) line = sprintf("%.6f;;;", t)
        else line = sprintf("%.6f;%.6f;%.6f;%.6f", t, x, y, a)
        gsub(/\./, ",", line); print line
    } }' >"$tmp/track.txt"
check "observe" bash -c "$D observe '$tmp/track.txt' --out '$tmp/obs.csv' >'$tmp/obs.out'"
check "observe header" grep -q '^t_s,x_mm,x_lambda$' "$tmp/obs.csv"
check "observe parameters" grep -q '^# channel.channel_radius_mm = 66.3 mm$' "$tmp/obs.csv"
check "observe says how" grep -q 'degrees (detected' "$tmp/obs.csv"
check "observe rows" bash -c "test \$(grep -c '^[0-9]' '$tmp/obs.csv') -eq 89"
check "no trailing delimiter" bash -c "! grep -q ',\$' '$tmp/obs.csv'"
# unwrapped: steps of R_c * 0.0004 = 0.0265 mm, no jump of 2 pi R_c at +-pi
check "unwrapped" bash -c "awk -F, '/^[0-9]/ { if (n++ && ((\$2 - p) > 0.06 || (\$2 - p) < 0)) bad = 1; p = \$2 } END { exit bad }' '$tmp/obs.csv'"
# droplab reads its own output back (x_mm taken, x_lambda ignored)
check "re-read own output" bash -c "$D observe '$tmp/obs.csv' --out '$tmp/obs2.csv' >/dev/null && diff <(grep '^[0-9]' '$tmp/obs.csv') <(grep '^[0-9]' '$tmp/obs2.csv')"
# '.' decimal point whatever the locale: a private de_DE.UTF-8 built with
# localedef (as in test_cli.sh), so the check is real; without one it is
# skipped rather than passing against a locale that does not exist
if localedef -i de_DE -f UTF-8 "$tmp/de_DE.UTF-8" >/dev/null 2>&1 &&
   env LOCPATH="$tmp" LC_ALL=de_DE.UTF-8 /usr/bin/printf '%.1f' 1,5 2>/dev/null | grep -q '1,5'; then
    check "locale-proof" bash -c "LOCPATH=$tmp LC_ALL=de_DE.UTF-8 $D observe '$tmp/track.txt' 2>/dev/null | grep -q '^0.033333,[0-9]*\.[0-9]*,'"
else
    echo "skip: no de_DE.UTF-8 source for localedef (Debian package locales)"
fi

# bad observe input
printf 'mass_A\nt\tx\ty\n0\t66\t1\n0.1\t66,5\t2\n0.2\tx\t3\n' >"$tmp/badtrack.txt"
echo keep >"$tmp/keep.csv"
expect_error "observe bad cell" "badtrack.txt:5:" "column 2 ('x')" -- $D observe "$tmp/badtrack.txt" --out "$tmp/keep.csv"
check "output untouched" grep -qx keep "$tmp/keep.csv"
: >"$tmp/empty.txt"
expect_error "observe empty" "empty" -- $D observe "$tmp/empty.txt"
printf 't_s,theta_deg\n0,10\n0.033,12\n0.066,1e308\n0.1,15\n' >"$tmp/angle.csv"
expect_error "observe absurd angle" "angle.csv:4:" "theta_deg" "a million turns" -- $D observe "$tmp/angle.csv"
expect_error "observe wrong delimiter" "seems to use the semicolon" -- $D observe "$tmp/track.txt" --delimiter tab
expect_error "observe no file" "FILE" "required" -- $D observe
expect_error "observe bad centre" "--centre" -- $D observe "$tmp/track.txt" --centre 1
expect_error "observe bad unit" "--angle-unit" -- $D observe "$tmp/track.txt" --angle-unit grad

# compare: a model recording (20 s at 30 Hz, from simulate) against the model
$D simulate --x0 0.43 --T-max 800 --positions "$tmp/sim.csv" --rate 30 >/dev/null
check "compare matching" bash -c "$D compare --observed '$tmp/sim.csv' --session '$tmp/sim.csv' --sims 40 --figures '$tmp/cmp' >'$tmp/cmp.out'"
check "compare verdict" grep -q "verdict (as published): Consistent with the model at gamma/gamma_F = 1.047" "$tmp/cmp.out"
check "compare against the converged model too" grep -q "verdict (converged): " "$tmp/cmp.out"
check "compare table" grep -q "velocity sd (cm/s)" "$tmp/cmp.out"
check "compare figures" test -s "$tmp/cmp-velocity.png" -a -s "$tmp/cmp-velocity.svg" -a -s "$tmp/cmp-diffusion.png"
check "compare wrong gamma" bash -c "$D compare --observed '$tmp/sim.csv' --gamma 1.02 --sims 40 --json >'$tmp/cmp.json'"
check "compare json verdict" grep -q '"verdict": "inconsistent"' "$tmp/cmp.json"
expect_error "compare bad centre" "--centre" "not X,Y" -- $D compare --observed "$tmp/sim.csv" --centre 1,2junk --sims 20
expect_error "observe centre junk" "--centre" "not X,Y" -- $D observe "$tmp/track.txt" --centre 1,2junk
check "compare json one object" bash -c "test \$(wc -l <'$tmp/cmp.json') -eq 1 && grep -q '^{.*}\$' '$tmp/cmp.json'"
$D simulate --x0 0.43 --T-max 80 --positions "$tmp/short.csv" --rate 30 >/dev/null
check "compare too little" bash -c "$D compare --observed '$tmp/short.csv' --gamma 1.047 --sims 20 | grep -q 'Too little data to tell'"
expect_error "compare needs observed" "--observed FILE is required" -- $D compare --gamma 1.047
expect_error "compare session and gamma" "use one" -- $D compare --observed "$tmp/sim.csv" --gamma 1.0 --session "$tmp/sim.csv"
expect_error "compare bad session" "no '# section.key = value'" -- $D compare --observed "$tmp/sim.csv" --session "$tmp/track.txt"
expect_error "compare bad sims" "--sims" -- $D compare --observed "$tmp/sim.csv" --sims 3

finish
