#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# droplab live against bad input (both passes): malformed requests, an
# oversized body, a wrong or missing token, path traversal, a gamma out of
# range, too many connections and requests, a shaker session log cut
# mid-line, junk in it, replaced.  Each is a refusal or a logged skip and
# the server keeps running.
source tests/cli_lib.sh

log=$tmp/session.csv
"$D" live --port 0 --duration 120 --max-per-ip 6 --timeout 2 --x0 0.25 --follow "$log" \
    >"$tmp/srv.out" 2>"$tmp/srv.err" &
pid=$!
trap 'kill $pid 2>/dev/null; rm -rf "$tmp"' EXIT
for _ in $(seq 100); do grep -q '^  token: ' "$tmp/srv.out" && break; sleep 0.1; done
port=$(sed -n 's/.* port \([0-9]*\)$/\1/p' "$tmp/srv.out" | head -n 1)
token=$(sed -n 's/^  token: //p' "$tmp/srv.out")
base=http://127.0.0.1:$port
[ -n "$port" ] && [ -n "$token" ] || { echo "FAIL: no URL printed"; cat "$tmp/srv.out" "$tmp/srv.err"; exit 1; }

status() { curl -s -o "$tmp/body" -w '%{http_code}' "$@"; }
is() { # NAME WANT COMMAND...: the HTTP status of COMMAND is WANT
    local name=$1 want=$2; shift 2
    local got; got=$(status "$@")
    check "$name ($got)" [ "$got" = "$want" ]
}
body_has() { check "$1" grep -qF -- "$2" "$tmp/body"; }
alive() { check "server alive after $1" [ "$(status "$base/api/state")" = 200 ]; }
raw() { # sends bytes on a raw connection, prints the status line
    exec 3<>"/dev/tcp/127.0.0.1/$port" || return 1
    printf "$1" >&3
    timeout 3 head -n 1 <&3 | tr -d '\r'
    exec 3<&-
}
state() { curl -s "$base/api/state"; }
wait_for() { # TEXT-REGEX COMMAND...: up to 5 s for COMMAND's output to match
    local re=$1; shift
    for _ in $(seq 50); do "$@" 2>/dev/null | grep -qE -- "$re" && return 0; sleep 0.1; done
    return 1
}

# the page and its own files; nothing else
is "page" 200 "$base/"
is "script" 200 "$base/app.js"
is "index by name" 200 "$base/index.html"
for p in '/../../etc/passwd' '/%2e%2e/%2e%2e/etc/passwd' '/app.js/../../etc/passwd' '//etc/passwd' \
         '/page/app.js' '/host/live/page/index.html' '/index.html%00.js' '/.git/config'; do
    is "path traversal $p" 404 --path-as-is "$base$p"
    check "nothing of the file system in $p" bash -c "! grep -q 'root:\|\[core\]' '$tmp/body'"
done
is "unknown method" 405 -X DELETE "$base/"
is "POST to the stream" 405 -X POST --data x "$base/stream"
is "GET of the control" 405 "$base/api/control"

# malformed requests on a raw socket: the library answers 400 (or 505) or hangs up
r=$(raw 'GARBAGE\r\n\r\n'); check "request line of junk: $r" bash -c "[[ '$r' == *' 400 '* || -z '$r' ]]"
r=$(raw 'GET / HTTP/7.3\r\nHost: x\r\n\r\n'); check "bad HTTP version: $r" bash -c "[[ '$r' == *' 505 '* || '$r' == *' 400 '* || -z '$r' ]]"
r=$(raw 'GET / HTTP/1.1\r\nHost: x\r\nNo-colon-here\r\n\r\n'); check "header without a colon: $r" bash -c "[[ '$r' == *' 400 '* || -z '$r' ]]"
big=$(head -c 100000 /dev/zero | tr '\0' a)
r=$(raw "GET / HTTP/1.1\r\nHost: x\r\nX-Big: $big\r\n\r\n"); check "100 kB header: $r" bash -c "[[ '$r' == *' 431 '* || '$r' == *' 413 '* || '$r' == *' 400 '* || -z '$r' ]]"
head -c 8192 /dev/urandom > "$tmp/junk"
r=$( { exec 3<>"/dev/tcp/127.0.0.1/$port"; cat "$tmp/junk" >&3; timeout 3 head -c 200 <&3 | head -n 1 | tr -d '\r'; } 2>/dev/null )
check "8 kB of random bytes: ${r:0:40}" bash -c "[[ '$r' == *' 400 '* || -z '$r' || '$r' != *' 200 '* ]]"
alive "malformed requests"

# the token
is "no token" 403 --data 'gamma=1.03' "$base/api/control"
body_has "no token: the reason" "no token"
# the token with its last digit changed (never equal to it)
wrong=${token%?}$([ "${token: -1}" = 0 ] && echo 1 || echo 0)
is "wrong token" 403 -H "X-Droplab-Token: $wrong" --data 'gamma=1.03' "$base/api/control"
body_has "wrong token: the reason" "wrong token"
is "a token too long" 403 -H "X-Droplab-Token: ${token}0" --data 'gamma=1.03' "$base/api/control"
is "the token in the URL is not enough" 403 --data 'gamma=1.03' "$base/api/control?token=$token"
ctl() { curl -s -o "$tmp/body" -w '%{http_code}' -H "X-Droplab-Token: $token" --data "$1" "$base/api/control"; }

# bodies
head -c 2000 /dev/zero | tr '\0' x > "$tmp/2k"
is "oversized body" 413 -H "X-Droplab-Token: $token" --data-binary @"$tmp/2k" "$base/api/control"
is "oversized body, chunked" 413 -H "X-Droplab-Token: $token" -H 'Transfer-Encoding: chunked' \
    --data-binary @"$tmp/2k" "$base/api/control"
is "empty body" 400 -H "X-Droplab-Token: $token" -X POST "$base/api/control"
for bad in 'gamma=2.5' 'gamma=-0.1' 'gamma=nan' 'gamma=1e999' 'gamma=abc' 'gamma=' 'gamma=1.01&gamma=1.02' \
           'colour=red' 'speed=fast' 'scene=../../etc' 'pause=2' 'restart=1e9' 'gamma=0x1p0' \
           'step=0' 'step=2' 'reset=yes' 'step=1&step=1'; do
    check "refused: $bad" [ "$(ctl "$bad")" = 400 ]
done
ctl 'gamma=2.5' >/dev/null; body_has "gamma out of range names the range" "allowed 0 to 2"
check "no bad value reached the model" wait_for '"gamma": 1.047' state
check "a good gamma is accepted" [ "$(ctl 'gamma=1.03')" = 202 ]
check "the model takes it" wait_for '"gamma": 1.03,' state
check "url-encoded fields" [ "$(ctl 'speed=slow100&scene=converged&restart=random')" = 202 ]
check "scene and speed in force" wait_for '"speed": "slow100".*"scene": "converged"' state
check "reset accepted" [ "$(ctl 'reset=1')" = 202 ]
check "reset: the start's gamma, speed and scene" wait_for '"gamma": 1.047,.*"paused": 0, "speed": "slow10".*"scene": "paper"' state
check "step accepted" [ "$(ctl 'step=1')" = 202 ]
check "step: paused" wait_for '"paused": 1,' state
alive "bad controls"

# the session log: missing, then rows, a cut line, junk, a value out of range, replaced
hdr='t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,event'
check "a missing log is said" wait_for "not there \(yet\)" cat "$tmp/srv.err"
printf '# droplab shaker session log\n%s\n0.000000,running,1.02,0.2,0.2,80,""\n' "$hdr" > "$log.tmp"
mv "$log.tmp" "$log"
check "the shaker's gamma drives the model" wait_for '"driven": 1.02,' state
printf '0.100000,running,1.0' >> "$log"
sleep 0.5
check "a row cut mid-line is not used yet" wait_for '"driven": 1.02,' state
printf '35,0.2,0.2,80,""\n' >> "$log"
check "the cut row is used once complete" wait_for '"driven": 1.035,' state
printf 'this is not a row\n0.2,running,7.5,0.2,0.2,80,""\n0.3,running,1.04,0.2,0.2,80\n' >> "$log"
check "junk is a logged skip with its line" wait_for 'session.csv:5: skipped' cat "$tmp/srv.err"
check "out of range is a logged skip" wait_for 'session.csv:6: skipped: gamma_over_gammaF = 7.5 outside' cat "$tmp/srv.err"
check "a short row is a logged skip" wait_for 'session.csv:7: skipped: 6 fields' cat "$tmp/srv.err"
check "skipped rows change nothing" wait_for '"driven": 1.035,' state
printf '0.4,running,1.0' >> "$log"
sleep 0.4
printf '%s\n0.000000,running,1.01,0.2,0.2,80,""\n' "$hdr" > "$log.new"
mv "$log.new" "$log"
check "a replaced log is read from its start" wait_for '"driven": 1.01,' state
check "the line cut by the replacement is a logged skip" wait_for 'cut mid-line' cat "$tmp/srv.err"
# a shaker still running writes SESSION.csv.tmp.XXXXXX (dl_out): followed too
printf '%s\n0.000000,running,1.025,0.2,0.2,80,""\n' "$hdr" > "$log.tmp.AbC123"
touch -d '+2 seconds' "$log.tmp.AbC123"
check "the shaker's file in progress is followed" wait_for '"driven": 1.025,' state
: > "$log.tmp.AbC123"
check "a file that shrinks is read again" wait_for 'shrank' cat "$tmp/srv.err"
rm -f "$log.tmp.AbC123"
# the real shaker's log (the producer of the contract): a calibrated lab
# file, a 1 s run at 1.03 rendered to a WAV; every row is used, none skipped
if [ -x "${SHAKER:-build/shaker}" ]; then
    printf '[shaker]\nlevel_at_threshold = 0.25\nthreshold_frequency_hz = 80\n' > "$tmp/lab.ini"
    "${SHAKER:-build/shaker}" --wav "$tmp/drive.wav" --lab "$tmp/lab.ini" --gamma 1.03 --duration 1 \
        --ramp 0.2 --session "$tmp/real.csv" >/dev/null 2>&1
    check "the shaker wrote its log" grep -q ',running,1.03,' "$tmp/real.csv"
    skips=$(grep -c 'skipped' "$tmp/srv.err")
    cp "$tmp/real.csv" "$log.real" && mv "$log.real" "$log"
    check "the real shaker's gamma drives the model" wait_for 'the shaker set gamma/gamma_F = 1.03,' cat "$tmp/srv.err"
    check "its end said, not followed down to the bath at rest" wait_for "the shaker's log ended" cat "$tmp/srv.err"
    check "the model keeps the last driven state" wait_for '"driven": 1.03,' state
    check "no row of the real log skipped" [ "$(grep -c 'skipped' "$tmp/srv.err")" = "$skips" ]
else
    echo "skip: no shaker binary for the real session log"
fi
alive "the session log's faults"

# bounds: connections from one address, and the request rate
for i in 1 2 3 4 5 6; do curl -s -N -o /dev/null "$base/stream" & done
sleep 1
r=$(curl -s -m 3 -o /dev/null -w '%{http_code}' "$base/api/state" || true)
check "a 7th connection from one address is refused ($r)" [ "$r" = 000 ]
kill $(jobs -p | grep -v "^$pid$") 2>/dev/null
wait_for '"viewers": 0,' state
# the request rate, on a server of its own allowing 1 a second (bursts of 6)
"$D" live --port 0 --duration 20 --rate 1 --quiet >"$tmp/srv2.out" 2>&1 &
pid2=$!
for _ in $(seq 100); do grep -q '^  token: ' "$tmp/srv2.out" && break; sleep 0.1; done
port2=$(sed -n 's/.* port \([0-9]*\)$/\1/p' "$tmp/srv2.out" | head -n 1)
codes=$(for i in $(seq 12); do curl -s -o /dev/null -w '%{http_code}\n' "http://127.0.0.1:$port2/api/state"; done | sort | uniq -c)
# the burst of 6 passes, then one a second: 12 requests within 2 s get at
# most 8 answers and the rest a 429
n200=$(awk '$2 == 200 { print $1 }' <<<"$codes"); n429=$(awk '$2 == 429 { print $1 }' <<<"$codes")
check "a burst of requests is rate limited: $(echo $codes)" [ "${n200:-0}" -ge 6 -a "${n200:-0}" -le 8 ]
check "the rest are 429" [ $((${n200:-0} + ${n429:-0})) = 12 ]
kill $pid2
sleep 0.3
alive "the bounds"

# --listen: the viewers' URL and its QR code; a bad address refused
"$D" live --listen 127.0.0.2 --port 0 --duration 3 --quiet >"$tmp/srv3.out" 2>&1 &
pid3=$!
for _ in $(seq 100); do grep -q 'Ctrl-C' "$tmp/srv3.out" && break; sleep 0.1; done
url3=$(sed -n "s/.*viewers (students' phones on this network): //p" "$tmp/srv3.out")
check "--listen prints the viewers' URL ($url3)" bash -c "[[ '$url3' == http://127.0.0.2:*/ ]]"
check "the viewers' URL serves the page" [ "$(status "$url3")" = 200 ]
qr=$(grep -c '^  [█▀▄ ]*$' "$tmp/srv3.out")
# a QR code of version v is 17 + 4 v modules wide, plus 2 of quiet zone a
# side, two module rows a line: (21 + 4 + 1)/2 = 13 lines at least
check "--listen prints a QR code ($qr lines)" [ "$qr" -ge 13 ]
wait $pid3
expect_error "--listen junk" "not a numeric IPv4 or IPv6 address" -- "$D" live --listen my-laptop --duration 1
expect_error "--port out of range" "--port" -- "$D" live --port 70000
expect_error "--follow with --export" "--export writes a file" -- "$D" live --export "$tmp/x.html" --follow "$log"
expect_error "a lesson too long for its speed" "is 180000 frames (at most 40000)" -- "$D" live --export "$tmp/x.html" \
    --speed slow100 --seconds 60 --slow-seconds 60
check "and no file written" [ ! -e "$tmp/x.html" ]
expect_error "--slow-seconds out of range" "slow-seconds" -- "$D" live --export "$tmp/x.html" --slow-seconds -1
expect_error "unknown scene" "scene 'nope'" -- "$D" live --scene nope --duration 1

kill -TERM $pid
wait $pid
rc=$?
check "stops cleanly on SIGTERM (exit $rc)" [ $rc = 0 ]
check "stop summary printed" grep -q 'stopped after' "$tmp/srv.out"
finish
