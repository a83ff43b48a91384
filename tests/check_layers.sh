#!/bin/sh
# SPDX-License-Identifier: MIT
# make check: the library's layers use only those before them, the
# firmware only base and params, and a private header (*_impl.h) only its
# own layer (docs/architecture.md).  Reads the quoted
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
# private headers (*_impl.h) stay inside their layer: a file of another
# layer, a program, a test or the web build that includes one is refused
layer_of_header() { # prints the layer holding common/*/$1, or nothing
    for l in $layers; do
        [ -f "common/$l/$1" ] && { echo "$l"; return; }
    done
}
# (one grep over every file: only the lines that include a *_impl.h)
priv=$(grep -H '^[[:space:]]*#[[:space:]]*include[[:space:]]*"[^"]*_impl\.h"' \
    common/*/*.c common/*/*.h host/*.c host/*.h host/live/*.c host/live/*.h \
    firmware/*.c firmware/*.h firmware/core/* firmware/bench/*.c examples/*.c \
    tests/*.c tests/*.h tests/fuzz/*.c web/*.c 2>/dev/null |
    sed 's/^\([^:]*\):.*"\([^"]*\)".*/\1 \2/')
while read -r f h; do
    [ -n "$f" ] || continue
    case "$f" in
    common/*/*)
        own=${f#common/}
        own=${own%%/*}
        hl=$(layer_of_header "$h")
        if [ -n "$hl" ] && [ "$hl" != "$own" ]; then
            echo "make check: $f includes $h, a private header of another layer ($hl)" >&2
            bad=1
        fi ;;
    *)
        echo "make check: $f includes a private header of the library ($h)" >&2
        bad=1 ;;
    esac
done <<EOF
$priv
EOF
for d in common/*/; do
    case " $layers " in *" $(basename $d) "*) ;; *) echo "make check: $d is not a layer" >&2; bad=1 ;; esac
done
ls common/*.c common/*.h >/dev/null 2>&1 && { echo "make check: files outside a layer folder in common/" >&2; bad=1; }
exit $bad
