#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# droplab animate and droplab track end to end: model runs filmed by animate
# (30 and 240 fps, 720p and 1080p, noise, blur, variable frame rate,
# rotation metadata, glare, a reflection) read back by track against the
# truth animate wrote; compare on a tracked film; the real frames of
# ../shared/real-data/walkers/ against the authors' hand annotations; bad
# input (a message naming the reason or the frame, nothing written).
#
# The heavy cases (1080p, 240 fps, the 20 s film for compare, the real
# sets) run in the normal pass only: under the sanitizers they are skipped
# (said with a skip: line).
source "$(dirname "$0")/cli_lib.sh"
# the ring PNG and the preview draw text: fontconfig's caches are kept
# until exit (the sanitizer build is told so, see tests/lsan-fontconfig.supp)
export LSAN_OPTIONS="suppressions=$PWD/tests/lsan-fontconfig.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
REAL=${BUILD:-build}/real-data/walkers
SAN=${DROPLAB_SANITIZED:-0}

# rms and max error along the channel (wavelengths), rows, positions,
# frames missing: truth and track joined on the frame number.  The track's
# position is the unwrapped angle from its first frame: it may differ from
# the truth's by whole turns (2 pi R_c / lambda_F).
cmp_track() { # cmp_track TRUTH TRACK [STATUS: only rows of this status]
    awk -F, -v only="${3:-}" '
        FNR == 1 { file++ }
        /^#/ || $1 == "t_s" { next }
        file == 1 { tx[$4] = $3; tt[$4] = $1; px[$4] = $5; py[$4] = $6; nt++; next }
        only != "" && $7 != only { next }
        {
            rows++
            if (!($4 in tx)) { extra++; next }
            seen[$4] = 1
            dt = $1 - tt[$4]; if (dt < 0) dt = -dt; if (dt > mdt) mdt = dt
            if ($3 == "") next
            d = $3 - tx[$4]
            if (!have) { C = 2 * 3.141592653589793 * 66.3 / 4.75; k = int(d / C + (d > 0 ? 0.5 : -0.5)); have = 1 }
            d -= k * C; s += d * d; if (d < 0) d = -d; if (d > mx) mx = d; n++
            e = ($5 - px[$4])^2 + ($6 - py[$4])^2; sp += e
        }
        END {
            for (f in tx) if (!(f in seen)) missing++
            printf "rms %.5f max %.5f rows %d truth %d positions %d missing %d extra %d maxdt %.3g pxrms %.4f\n",
                   n ? sqrt(s / n) : 99, mx, rows, nt, n, missing + 0, extra + 0, mdt, n ? sqrt(sp / n) : 99
        }' "$1" "$2"
}
# field NAME of cmp_track's line
fld() { awk -v k="$1" '{ for (i = 1; i < NF; i++) if ($i == k) print $(i + 1) }' "$2"; }
# every frame accounted for: a row per frame of the truth, no other
all_frames() { # all_frames CMPFILE
    [ "$(fld rows "$1")" = "$(fld truth "$1")" ] && [ "$(fld missing "$1")" = 0 ] &&
        [ "$(fld extra "$1")" = 0 ]
}
lt() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 < b + 0) }'; }

# round trip: NAME SIZE FPS SECONDS [animate options]
round_trip() {
    local name=$1 size=$2 fps=$3 secs=$4; shift 4
    check "$name: animate" bash -c "$D animate --out '$tmp/$name.mp4' --truth '$tmp/$name.truth.csv' --size $size --fps $fps --duration $secs $* >/dev/null"
    check "$name: track" bash -c "$D track '$tmp/$name.mp4' --out '$tmp/$name.csv' --ring-png '$tmp/$name.png' >'$tmp/$name.out'"
    cmp_track "$tmp/$name.truth.csv" "$tmp/$name.csv" >"$tmp/$name.cmp"
    # 0.05 lambda_F is the issue's bound (0.24 mm: 1 px at 720p); the
    # centroid of a blurred 3 px droplet is good to ~0.1 px, so errors near
    # the bound mean a wrong ring, scale or time base, not noise
    check "$name: rms < 0.05 lambda_F ($(cat "$tmp/$name.cmp"))" lt "$(fld rms "$tmp/$name.cmp")" 0.05
    check "$name: every frame accounted for" all_frames "$tmp/$name.cmp"
    check "$name: every frame has a position" bash -c "[ \$(fld positions '$tmp/$name.cmp') = \$(fld truth '$tmp/$name.cmp') ]"
    check "$name: ring PNG" bash -c "head -c 8 '$tmp/$name.png' | od -An -c | grep -q 'P   N   G'"
}
export -f fld

round_trip r720 1280x720 30 3 --noise 4 --blur 1 --crf 23 --preset ultrafast
# the time stamps are the container's: frame k at k / 30 s
check "r720: times k/30" lt "$(fld maxdt "$tmp/r720.cmp")" 1e-9
check "r720: the channel found" grep -q "channel fitted: centre (639.5" "$tmp/r720.out"
check "r720: columns" grep -q "^t_s,x_mm,x_lambda,frame,x_px,y_px,status,note,candidates,contrast$" "$tmp/r720.csv"
check "r720: parameter lines" grep -q "^# bath.gamma_ratio = 1.047" "$tmp/r720.csv"
# the same track through observe: the x_mm column, not x_mm against y_px
check "r720: observe reads it" bash -c "$D observe '$tmp/r720.csv' --out '$tmp/r720.obs.csv' >/dev/null 2>&1"
check "r720: observe keeps x" bash -c "awk -F, '!/^#/ && \$1 != \"t_s\" { n++ } END { exit !(n == 90) }' '$tmp/r720.obs.csv' && paste -d, <(grep -v '^#' '$tmp/r720.csv' | cut -d, -f2) <(grep -v '^#' '$tmp/r720.obs.csv' | cut -d, -f2) | awk -F, 'NR > 1 { d = \$1 - \$2; if (d < 0) d = -d; if (d > 1e-9) bad++ } END { exit bad > 0 }'"

# variable frame rate (time base 1/90000 s) and a phone's rotation
# metadata (frames stored sideways; positions in the display's pixels)
round_trip vfr 640x480 30 2 --noise 2 --blur 1 --vfr 0.6 --preset ultrafast
check "vfr: the container's irregular times" lt "$(fld maxdt "$tmp/vfr.cmp")" 1e-9
round_trip rot 640x360 30 1 --noise 2 --rotate 90 --preset ultrafast
check "rot: rotation applied" grep -q "rotated 90 degrees clockwise" "$tmp/rot.out"
check "rot: display pixels" lt "$(fld pxrms "$tmp/rot.cmp")" 0.5
check "rot: preview" bash -c "$D track '$tmp/rot.mp4' --out '$tmp/rot2.csv' --preview '$tmp/rot.preview.mp4' >/dev/null && head -c 12 '$tmp/rot.preview.mp4' | grep -q ftyp"

if [ "$SAN" = 1 ]; then
    echo "skip: 1080p, 240 fps, compare on a 20 s film, glare, tilt and the real frames (heavy under the sanitizers; run in the normal pass)"
else
    round_trip r1080 1920x1080 30 1 --noise 4 --blur 1.5 --crf 23 --preset ultrafast
    round_trip s240 1280x720 240 1 --noise 3 --blur 1 --exposure 0.9 --preset ultrafast
    check "s240: times k/240 from the time base" lt "$(fld maxdt "$tmp/s240.cmp")" 1e-9
    # a tilted phone, vignetting, strong compression and a reflection: the
    # ring is then an ellipse fitted as a circle (4 degrees: 0.25 % of the
    # radius), and the reflection is set aside
    # (strong compression makes blocks that come and go: frames where one
    # is taken for the droplet are flagged, so the bound is on the ok rows)
    check "hard: animate" bash -c "$D animate --out '$tmp/hard.mp4' --truth '$tmp/hard.truth.csv' --size 960x720 --duration 2 --noise 4 --blur 1 --tilt 3 --vignette 0.3 --crf 28 --reflection 0.5 --preset ultrafast >/dev/null"
    check "hard: track" bash -c "$D track '$tmp/hard.mp4' --out '$tmp/hard.csv' >/dev/null"
    cmp_track "$tmp/hard.truth.csv" "$tmp/hard.csv" ok >"$tmp/hard.cmp"
    check "hard: ok rows rms < 0.05 lambda_F ($(cat "$tmp/hard.cmp"))" lt "$(fld rms "$tmp/hard.cmp")" 0.05
    check "hard: 90 % of the frames ok" awk -v n="$(fld positions "$tmp/hard.cmp")" 'BEGIN { exit !(n >= 54) }'
    check "hard: reflection noted" grep -q "reflection" "$tmp/hard.csv"

    # glare: frames under it are reported as such, never given a position
    check "glare: animate" bash -c "$D animate --out '$tmp/glare.mp4' --truth '$tmp/glare.truth.csv' --size 640x480 --duration 3 --noise 2 --glare 1 --x0 9.37 --preset ultrafast >/dev/null"
    check "glare: track" bash -c "$D track '$tmp/glare.mp4' --out '$tmp/glare.csv' >/dev/null"
    cmp_track "$tmp/glare.truth.csv" "$tmp/glare.csv" >"$tmp/glare.cmp"
    check "glare: every frame accounted for" all_frames "$tmp/glare.cmp"
    cmp_track "$tmp/glare.truth.csv" "$tmp/glare.csv" ok >"$tmp/glare.cmp"
    check "glare: frames marked glare" grep -q ",glare," "$tmp/glare.csv"
    check "glare: no position under glare" bash -c "! grep -v '^#' '$tmp/glare.csv' | awk -F, '\$7 == \"glare\" && \$5 != \"\"' | grep -q ."
    check "glare: near it, unsure" grep -q ",unsure,glare," "$tmp/glare.csv"
    check "glare: ok positions are right ($(cat "$tmp/glare.cmp"))" lt "$(fld rms "$tmp/glare.cmp")" 0.05

    # compare takes the tracked file unchanged and finds it consistent with
    # the gamma it was filmed at (20 s at 30 fps, like test_lab.sh's
    # simulated recording; 40 simulated recordings)
    check "compare: animate 20 s" bash -c "$D animate --out '$tmp/long.mp4' --size 640x480 --duration 20 --noise 2 --blur 1 --preset ultrafast >/dev/null"
    check "compare: track" bash -c "$D track '$tmp/long.mp4' --out '$tmp/long.csv' >/dev/null"
    check "compare: consistent" bash -c "$D compare --observed '$tmp/long.csv' --gamma 1.047 --sims 40 >'$tmp/cmp.out' && grep -q 'verdict (as published): Consistent with the model at gamma/gamma_F = 1.047' '$tmp/cmp.out'"
    check "compare: wrong gamma" bash -c "$D compare --observed '$tmp/long.csv' --gamma 1.02 --sims 40 --json | grep -q '\"verdict\": \"inconsistent\"'"

    # real frames: the authors' YOLO boxes (class xc yc w h, fractions of
    # the image; xc * W - 0.5 is the centre with pixel centres at integers)
    yolo() { # yolo SET TRACK W H -> "within N of M frames; positions P"
        for f in "$REAL/$1"/labels/*.txt; do
            n=$(basename "$f" .txt); [ "$n" = classes ] && continue
            awk -v n="$n" -v W="$3" -v H="$4" 'NR == 1 { printf "%s,%.4f,%.4f\n", n, $2 * W - 0.5, $3 * H - 0.5 }' "$f"
        done >"$tmp/$1.labels"
        awk -F, 'FNR == NR { lx[$1] = $2; ly[$1] = $3; next }
                 /^#/ || $1 == "t_s" { next }
                 ($4 in lx) { n++; if ($5 == "") next; p++
                              good = ($5 - lx[$4])^2 + ($6 - ly[$4])^2 <= 4; ok += good
                              if ($7 == "ok") { nok++; okgood += good } }
                 END { printf "within %d of %d frames; positions %d; ok %d; ok-within %d\n", ok, n, p, nok, okgood }' "$tmp/$1.labels" "$2"
    }
    if [ -d "$REAL/control/frames" ]; then
        check "control: track" bash -c "$D track '$REAL/control/frames' --fps 30 --bath disk --out '$tmp/control.csv' >/dev/null"
        yolo control "$tmp/control.csv" 388 378 >"$tmp/control.score"
        echo "control: $(cat "$tmp/control.score")"
        check "control: every frame" bash -c "[ \$(grep -v '^#' '$tmp/control.csv' | wc -l) = 172 ]"
        check "control: >= 95 % within 2 px ($(cat "$tmp/control.score"))" \
            awk '{ exit !($2 >= 0.95 * $4) }' "$tmp/control.score"
        check "control: frame numbers and times from the file names" grep -q "^29.333333333333332,,,880," "$tmp/control.csv"
        # every 44th frame: a step of 44 frame numbers is the usual one, not a
        # jump (once 155 of the 171 frames were "unsure, jump"); measured 169 ok,
        # 167 of them within 2 px (the other two 2.25 and 2.30 px off: the
        # centroids sit 0.7 px below the boxes' centres on median)
        check "control: >= 90 % of the frames ok ($(cat "$tmp/control.score"))" \
            awk '{ exit !($9 + 0 >= 0.9 * $4) }' "$tmp/control.score"
        check "control: >= 98 % of the ok frames within 2 px ($(cat "$tmp/control.score"))" \
            awk '{ exit !($9 + 0 > 0 && $11 >= 0.98 * $9) }' "$tmp/control.score"
        # and consistent with the 99 % that "ok" promises: k misses of n ok
        # frames are no evidence against a 1 % miss rate while P(X >= k) >=
        # 0.05 for X ~ Binomial(n, 0.01).  The misses sit at the hand boxes'
        # own noise floor (docs/findings.md, section 10): 2 of 169, P = 0.50
        check "control: ok frames consistent with 99 % within 2 px ($(cat "$tmp/control.score"))" \
            awk '{ n = $9 + 0; k = n - $11; c = 0
                   for (i = 0; i < k; i++) {   # P(X < k)
                       l = 0; for (j = 1; j <= i; j++) l += log(n - j + 1) - log(j)
                       c += exp(l + i * log(0.01) + (n - i) * log(0.99)) }
                   exit !(n > 0 && 1 - c >= 0.05) }' "$tmp/control.score"
        # faraday: reflections brighter than the droplet; with the droplet's
        # size (7 px, as it looks) the tracker picks it among them (status
        # unsure, note size) or says ambiguous; without it, ambiguous
        check "faraday: track" bash -c "$D track '$REAL/faraday/frames' --fps 30 --bath disk --droplet-px 7 --out '$tmp/faraday.csv' >/dev/null"
        yolo faraday "$tmp/faraday.csv" 384 388 >"$tmp/faraday.score"
        echo "faraday: $(cat "$tmp/faraday.score")"
        check "faraday: every frame" bash -c "[ \$(grep -v '^#' '$tmp/faraday.csv' | wc -l) = 186 ]"
        check "faraday: no frame ok without a doubt" bash -c "! grep -v '^#' '$tmp/faraday.csv' | awk -F, 'NR > 1 && \$7 == \"ok\"' | grep -q ."
        # the positions it does give are right (a tracker that is unsure
        # should still not be wrong): 90 % of them within 2 px
        check "faraday: positions given are right ($(cat "$tmp/faraday.score"))" \
            awk '{ exit !($6 > 0 && $2 >= 0.9 * $6) }' "$tmp/faraday.score"
        check "faraday without the size: no guess" bash -c "$D track '$REAL/faraday/frames' --fps 30 --bath disk --out '$tmp/far0.csv' >/dev/null && ! grep -v '^#' '$tmp/far0.csv' | awk -F, 'NR > 1 && \$5 != \"\"' | grep -q ."
    else
        echo "skip: the real walker frames: make real-data fetches them"
    fi
fi

# ---- bad input: a reason, a non-zero exit, no output -------------------------
echo "not a video" >"$tmp/text.mp4"
expect_error "not a video" "text.mp4" "not a video FFmpeg can read" -- $D track "$tmp/text.mp4" --out "$tmp/bad.csv"
check "not a video: nothing written" test ! -e "$tmp/bad.csv"
head -c $(($(stat -c %s "$tmp/vfr.mp4") / 2)) "$tmp/vfr.mp4" >"$tmp/cut.mp4"
expect_error "truncated" "cut.mp4" "frame" "truncated" -- $D track "$tmp/cut.mp4" --out "$tmp/bad.csv"
check "truncated: nothing written" test ! -e "$tmp/bad.csv"
check "empty dish: animate" bash -c "$D animate --out '$tmp/empty.mp4' --size 480x320 --duration 1 --noise 2 --droplets 0 --preset ultrafast >/dev/null"
expect_error "no droplet" "no droplet" "30 frames" -- $D track "$tmp/empty.mp4" --out "$tmp/bad.csv"
check "two droplets: animate" bash -c "$D animate --out '$tmp/two.mp4' --size 480x320 --duration 1 --noise 2 --droplets 2 --preset ultrafast >/dev/null"
expect_error "two droplets" "two or more droplets" "frames 0, 1, 2" -- $D track "$tmp/two.mp4" --out "$tmp/bad.csv"
check "two droplets: nothing written" test ! -e "$tmp/bad.csv"
printf '[channel]\nchannel_width_mm = 20\n' >"$tmp/wide.ini"
expect_error "ring not found" "ring not found" "width ratio" "--centre X,Y --radius PX" -- $D track "$tmp/empty.mp4" --lab "$tmp/wide.ini" --out "$tmp/bad.csv"
check "ring not found: nothing written" test ! -e "$tmp/bad.csv"
# the ring given instead: the empty dish still has no droplet
expect_error "ring given" "no droplet" -- $D track "$tmp/empty.mp4" --centre 239.5,159.5 --radius 135 --out "$tmp/bad.csv"
expect_error "centre without radius" "--centre and --radius go together" -- $D track "$tmp/empty.mp4" --centre 1,2 --out "$tmp/bad.csv"
expect_error "no --out" "--out FILE is required" -- $D track "$tmp/empty.mp4"
mkdir -p "$tmp/seq" "$tmp/noimg"
expect_error "folder without --fps" "--fps" -- $D track "$tmp/seq" --out "$tmp/bad.csv"
expect_error "folder without images" "no numbered images" -- $D track "$tmp/noimg" --fps 30 --out "$tmp/bad.csv"
echo x >"$tmp/seq/3.jpg"
expect_error "broken image" "3.jpg" "frame 3" -- $D track "$tmp/seq" --fps 30 --out "$tmp/bad.csv"
expect_error "animate bad size" "--size" -- $D animate --out "$tmp/x.mp4" --size 641x480
expect_error "animate bad container" "no video container" -- $D animate --out "$tmp/x.what" --duration 0.1
check "animate bad container: nothing written" test ! -e "$tmp/x.what"
finish
