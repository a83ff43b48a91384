#!/bin/sh
# SPDX-License-Identifier: MIT
# make check: no test passes by returning early.  Inside every cmocka test
# function (static void test_*(void **state)) a bare `return;` must follow a
# skip() on the line before it (cmocka then reports the case as skipped);
# anything else would report "ok" for checks that never ran.
bad=0
for f in tests/test_*.c; do
    awk -v file="$f" '
        /^static void test_[A-Za-z0-9_]*\(void \*\*state\)/ { intest = 1; depth = 0; seen = 0 }
        intest {
            n = gsub(/{/, "{"); m = gsub(/}/, "}")
            if ($0 ~ /(^|[^A-Za-z0-9_])return[ \t]*;/ && prev !~ /skip\(\)/) {
                printf "make check: %s:%d returns early from a test without skip(): %s\n", file, NR, $0 > "/dev/stderr"
                bad = 1
            }
            depth += n - m
            if (n > 0) seen = 1
            if (seen && depth == 0) intest = 0
        }
        { if ($0 !~ /^[ \t]*$/) prev = $0 }
        END { exit bad }' "$f" || bad=1
done
exit $bad
