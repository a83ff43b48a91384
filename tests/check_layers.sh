#!/bin/sh
# SPDX-License-Identifier: MIT
# make check: the library's layers use only those before them, and the
# firmware only base and params (docs/architecture.md).  Reads the quoted
# includes of every file; a header found in no layer (a system or
# third-party header) is not a layer dependency.
# usage: tests/check_layers.sh "base params model ..." "base params"
layers=$1
fw_layers=$2
bad=0

rank_of_header() { # prints the layer index of common/*/$1, or nothing
    i=0
    for l in $layers; do
        [ -f "common/$l/$1" ] && { echo $i; return; }
        i=$((i + 1))
    done
}

check_file() { # file, highest allowed rank, what
    for h in $(sed -n 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*"\([^"]*\)".*/\1/p' "$1"); do
        r=$(rank_of_header "$h")
        if [ -n "$r" ] && [ "$r" -gt "$2" ]; then
            echo "make check: $1 includes $h, of a later layer than $3" >&2
            bad=1
        fi
    done
}

i=0
for l in $layers; do
    for f in common/$l/*.c common/$l/*.h; do
        [ -f "$f" ] && check_file "$f" $i "its own ($l)"
    done
    i=$((i + 1))
done
n=$(echo $fw_layers | wc -w)
for f in firmware/*.c firmware/*.h firmware/core/*.c firmware/core/*.h firmware/bench/*.c; do
    [ -f "$f" ] && check_file "$f" $((n - 1)) "the firmware may use ($fw_layers)"
done
# private headers (*_impl.h) are the library's own: no program includes one
for f in host/*.c host/*.h firmware/*.c firmware/*.h firmware/core/* firmware/bench/*.c examples/*.c; do
    [ -f "$f" ] || continue
    if grep -q '^[[:space:]]*#[[:space:]]*include[[:space:]]*"[^"]*_impl\.h"' "$f"; then
        echo "make check: $f includes a private header of the library (*_impl.h)" >&2
        bad=1
    fi
done
for d in common/*/; do
    case " $layers " in *" $(basename $d) "*) ;; *) echo "make check: $d is not a layer" >&2; bad=1 ;; esac
done
ls common/*.c common/*.h >/dev/null 2>&1 && { echo "make check: files outside a layer folder in common/" >&2; bad=1; }
exit $bad
