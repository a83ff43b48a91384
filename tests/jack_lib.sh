# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# Sourced by the hold tests: dummy JACK servers of the test's own (their own
# names, so two tests never share one), started, waited for, and always
# killed on exit with the test's helper process ($ppid, if set) and its
# folder $tmp (kept with KEEP=1).  A period of 2048 frames: a dummy server
# without real-time scheduling misses shorter deadlines on a loaded 2-core
# machine (an underflow, which the shaker rightly treats as a fault).
# Several servers let a test run its independent runs side by side (each
# on its own server: JACK_DEFAULT_SERVER=$(jack_name TAG) for its
# processes): their checks follow the drive's clock, not each other.
jpids=
jack_cleanup() {
    [ -n "${ppid:-}" ] && kill "$ppid" 2>/dev/null && wait "$ppid" 2>/dev/null
    local p
    for p in $jpids; do kill "$p" 2>/dev/null; done
    for p in $jpids; do wait "$p" 2>/dev/null; done
    if [ -n "${KEEP:-}" ]; then echo "kept $tmp"; else rm -rf "$tmp"; fi
}

jack_name() { echo "droplab-$1-$$"; }

jack_start() { # jack_start TAG: 0 once the server answers; 1 (its log shown) if it never does
    # the last one started is the default for what follows
    export JACK_DEFAULT_SERVER=$(jack_name "$1") JACK_NO_START_SERVER=1
    jackd --no-realtime -d dummy -r 48000 -p 2048 >"$tmp/jackd-$1.log" 2>&1 &
    jpid=$!
    jpids="$jpids $jpid"
    trap jack_cleanup EXIT
    for _ in $(seq 100); do
        jack_lsp >/dev/null 2>&1 && return 0
        sleep 0.05
    done
    echo "the JACK dummy server did not start:"
    sed 's/^/    /' "$tmp/jackd-$1.log"
    return 1
}
