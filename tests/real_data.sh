# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# Where the real classroom files are (sourced by tests/run.sh and the fuzz
# scripts).  The first of:
#   DROPLAB_REAL_DATA   a folder, or "none" to hide them (CI's second pass
#                       runs as a fresh clone with nothing beside it would)
#   real-data/          what `make real-data` fetched (git-ignored)
#   ../shared/real-data the project machines' shared copy
# Tests read them through $BUILD/real-data, a link real_data_link points
# at the folder found (or removes, so that the tests skip).
real_data_dir() {
    local d
    if [ -n "${DROPLAB_REAL_DATA+set}" ]; then
        d=$DROPLAB_REAL_DATA
        [ "$d" = none ] && return 0
        [ -r "$d/README.md" ] && (cd "$d" && pwd)
        return 0
    fi
    for d in real-data ../shared/real-data; do
        if [ -r "$d/README.md" ]; then (cd "$d" && pwd); return 0; fi
    done
}

real_data_link() { # real_data_link BUILD
    local d
    d=$(real_data_dir)
    mkdir -p "$1"
    rm -f "$1/real-data"
    [ -n "$d" ] && ln -s "$d" "$1/real-data"
    return 0
}

REAL_DATA_HOWTO="the real files are not here: 'make real-data' fetches them (pinned, checksummed; tests/real-data.txt)"
