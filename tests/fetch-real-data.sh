#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# make real-data: fetches the real classroom files of tests/real-data.txt
# at their pinned commits into real-data/ (or $1), checks each against its
# sha256 and keeps only those that match.  Files already there and right
# are not fetched again.  Nothing of droplab reads the network: only this
# script, and only when asked.
#   REAL_DATA_BASE  where REPOSITORY/COMMIT/PATH are served (default: the
#                   repositories' raw files on GitHub; a file:// mirror works)
#   REAL_DATA_MANIFEST  another manifest (the test's subset)
set -euo pipefail
cd "$(dirname "$0")/.."
dest=${1:-real-data}
base=${REAL_DATA_BASE:-https://raw.githubusercontent.com}
manifest=${REAL_DATA_MANIFEST:-tests/real-data.txt}
command -v curl >/dev/null || { echo "make real-data: curl is missing (make deps installs it)" >&2; exit 1; }
mkdir -p "$dest"
work=$(mktemp -d "$dest/.fetch.XXXXXX")
trap 'rm -rf "$work"' EXIT

# the rows of the files under DIR whose bytes match their checksum (one
# sha256sum for all: this runs over ~750 files)
matching() { # matching DIR ROW...
    local dir=$1
    shift
    printf '%s\n' "$@" | awk -v d="$dir" '{ print $2 "  " d "/" $1 }' |
        sha256sum -c --quiet 2>/dev/null | sed -n 's/: FAILED.*$//p' >"$work/failed" || true
    printf '%s\n' "$@" | awk -v d="$dir" -v f="$work/failed" 'FILENAME == f { bad[$0] = 1; next } !((d "/" $1) in bad)' \
        "$work/failed" -
}

# the rows after the first N whose file is not among those N rows
without() { # without N ROW... ROW...
    local n=$1
    shift
    printf '%s\n' "$@" | awk -v n="$n" 'NR <= n { h[$1] = 1; next } NF && !($1 in h)'
}

# round k tries the k-th candidate path of every file still missing
ok=0 bad=() round=0
mapfile -t rows < <(grep -v '^#' "$manifest" | awk 'NF == 5')
mapfile -t have < <(matching "$dest" "${rows[@]}")
ok=${#have[@]}
mapfile -t todo < <(without "${#have[@]}" "${have[@]}" "${rows[@]}")
[ -n "${todo[0]:-}" ] || todo=()
while [ ${#todo[@]} -gt 0 ] && [ $round -lt 4 ]; do
    : >"$work/curl.cfg"
    next=()
    for row in "${todo[@]}"; do
        read -r local sha repo commit paths <<<"$row"
        IFS='|' read -r -a cand <<<"$paths"
        [ $round -lt ${#cand[@]} ] || { bad+=("$local"); continue; }
        printf 'url = "%s/%s/%s/%s"\noutput = "%s"\n' "$base" "$repo" "$commit" "${cand[$round]}" \
            "$work/$local" >>"$work/curl.cfg"
        next+=("$row")
    done
    [ ${#next[@]} -gt 0 ] || break
    echo "make real-data: fetching ${#next[@]} files (try $((round + 1)))"
    curl --silent --show-error --fail --location --retry 2 --create-dirs --parallel \
        --parallel-max 8 --config "$work/curl.cfg" 2>"$work/curl.err" || true
    mapfile -t got < <(matching "$work" "${next[@]}")
    for row in "${got[@]}"; do
        [ -n "$row" ] || continue
        read -r local _ <<<"$row"
        mkdir -p "$dest/${local%/*}"
        mv "$work/$local" "$dest/$local"
        ok=$((ok + 1))
    done
    mapfile -t todo < <(without "${#got[@]}" "${got[@]}" "${next[@]}")
    [ -n "${todo[0]:-}" ] || todo=()
    round=$((round + 1))
done
for row in "${todo[@]}"; do read -r local _ <<<"$row"; bad+=("$local"); done
[ ${#todo[@]} -gt 0 ] || true
# the README the tests look for, with where the files come from
cp docs/real-data.md "$dest/README.md"
echo "make real-data: $ok of ${#rows[@]} files in $dest/, checked against their sha256"
if [ ${#bad[@]} -gt 0 ]; then
    echo "make real-data: ${#bad[@]} could not be fetched or did not match their checksum:" >&2
    printf '  %s\n' "${bad[@]:0:20}" >&2
    [ ${#bad[@]} -gt 20 ] && echo "  ... and $((${#bad[@]} - 20)) more" >&2
    head -n 5 "$work/curl.err" >&2 || true
    exit 1
fi
