#!/bin/sh
# SPDX-License-Identifier: MIT
# make check: no function over 150 lines in common/ and host/ (counted from
# the line after its opening brace to its closing brace; the house style
# puts both at column 0), but for the exceptions below, each with the reason
# it reads better whole.  An exception that no longer applies (the function
# split, gone or shorter) fails too, so the list stays true.
# usage: tests/check_functions.sh [FILE...]   (default: common/ and host/;
# CHECK_FUNCTIONS_ALLOWED replaces the exceptions, for tests/test_checks.sh)
limit=150
allowed=${CHECK_FUNCTIONS_ALLOWED-'common/sim/dl_certified_search.c dl_cert_first_crossing'}
# dl_cert_first_crossing: one stepping loop over one certified state, its
#   comment says why it is kept whole.
all=0
[ $# -gt 0 ] || { all=1; set -- common/*/*.c common/*/*.h host/*.c host/*.h host/live/*.c host/live/*.h; }
files=
for f in "$@"; do [ -f "$f" ] && files="$files $f"; done
long=$(awk -v limit=$limit '
    FNR == 1 { inbody = 0; sig = "" }
    !inbody && /^[A-Za-z_].*\(/ { sig = $0 }
    !inbody && /^\{[[:space:]]*$/ {
        s = sig; sub(/\(.*/, "", s); n = split(s, w, /[^A-Za-z0-9_]+/)
        name = w[n] != "" ? w[n] : w[n - 1]; inbody = 1; start = FNR; next
    }
    inbody && /^\}/ { inbody = 0; if (FNR - start > limit) print FILENAME, name, FNR - start }
' $files </dev/null)
bad=0
echo "$long" | while read -r f fn n; do
    [ -n "$f" ] || continue
    if ! printf '%s\n' "$allowed" | grep -qx "$f $fn"; then
        echo "make check: $f: $fn is $n lines (at most $limit): split it, or add it to the exceptions of tests/check_functions.sh with the reason it reads better whole" >&2
        echo bad
    fi
done | grep -q bad && bad=1
# stale exceptions (only when the whole tree is checked)
if [ $all = 1 ]; then
    printf '%s\n' "$allowed" | while read -r f fn; do
        [ -n "$f" ] || continue
        if ! echo "$long" | grep -q "^$f $fn "; then
            echo "make check: tests/check_functions.sh lists $f: $fn as an exception, but it is not over $limit lines (or gone): remove it" >&2
            echo bad
        fi
    done | grep -q bad && bad=1
fi
exit $bad
