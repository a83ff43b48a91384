# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# Sourced by the hold tests: a dummy JACK server of the test's own (its own
# name, so two tests never share one), started, waited for, and always
# killed on exit with the test's helper process ($ppid, if set) and its
# folder $tmp (kept with KEEP=1).  A period of 2048 frames: a dummy server
# without real-time scheduling misses shorter deadlines on a loaded 2-core
# machine (an underflow, which the shaker rightly treats as a fault).
jack_cleanup() {
    [ -n "${ppid:-}" ] && kill "$ppid" 2>/dev/null && wait "$ppid" 2>/dev/null
    kill "$jpid" 2>/dev/null
    wait "$jpid" 2>/dev/null
    if [ -n "${KEEP:-}" ]; then echo "kept $tmp"; else rm -rf "$tmp"; fi
}

jack_start() { # jack_start TAG: 0 once the server answers; 1 (its log shown) if it never does
    export JACK_DEFAULT_SERVER=droplab-$1-$$ JACK_NO_START_SERVER=1
    jackd --no-realtime -d dummy -r 48000 -p 2048 >"$tmp/jackd.log" 2>&1 &
    jpid=$!
    trap jack_cleanup EXIT
    for _ in $(seq 100); do
        jack_lsp >/dev/null 2>&1 && return 0
        sleep 0.05
    done
    echo "the JACK dummy server did not start:"
    sed 's/^/    /' "$tmp/jackd.log"
    return 1
}
