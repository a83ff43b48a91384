#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# make real-data's script against a local mirror (file://) laid out as the
# repositories are, built from the real files where they are here: every
# file fetched and checked, a file whose bytes differ from its checksum
# refused by name, a second run fetching nothing.  CI has no network, so
# the script's own fetch from the repositories is not run here.
source "$(dirname "$0")/cli_lib.sh"
source "$(dirname "$0")/real_data.sh"
src=$(real_data_dir)
if [ -z "$src" ]; then
    echo "skip: test_real_data_fetch.sh: $REAL_DATA_HOWTO"
    exit 77
fi
command -v curl >/dev/null || { echo "skip: test_real_data_fetch.sh: no curl"; exit 77; }
# the manifest describes the files here, byte for byte
check "every file here has its checksum in tests/real-data.txt" bash -c "grep -v '^#' tests/real-data.txt | awk 'NF == 5 { print \$2 \"  $src/\" \$1 }' | sha256sum -c --quiet"
check "no file here missing from the manifest" bash -c "[ \$(cd '$src' && find . -type f ! -name README.md | wc -l) = \$(grep -vc '^#' tests/real-data.txt) ]"
mirror=$tmp/mirror
# every file but the walker frames, and a few of those (their candidate
# paths are the same for all 356)
{ grep -v '^#' tests/real-data.txt | awk 'NF == 5 && $1 !~ /^walkers/'
  grep -v '^#' tests/real-data.txt | awk 'NF == 5 && $1 ~ /^walkers/' | sed -n '1~60p'; } >"$tmp/manifest"
export REAL_DATA_MANIFEST=$tmp/manifest
# lay each file at REPO/COMMIT/PATH (its last candidate path, so that the
# fallback over candidates is exercised for the walker frames)
awk -v m="$mirror" -v s="$src" 'NF == 5 {
    n = split($5, c, "|"); p = c[n]; gsub(/%20/, " ", p)
    printf "%s\t%s/%s/%s/%s\n", s "/" $1, m, $3, $4, p }' "$tmp/manifest" >"$tmp/lay"
while IFS=$'\t' read -r from to; do
    mkdir -p "${to%/*}" && cp "$from" "$to"
done <"$tmp/lay"
check "fetch from a mirror" bash -c "REAL_DATA_BASE='file://$mirror' tests/fetch-real-data.sh '$tmp/rd' >'$tmp/f1.out' 2>&1"
n=$(wc -l <"$tmp/manifest")
check "every file fetched ($n)" grep -qF "$n of $n files in $tmp/rd/" "$tmp/f1.out"
check "bytes as in the source" bash -c "awk '{ print \$1 }' '$tmp/manifest' | while read -r f; do cmp -s '$src/'\$f '$tmp/rd/'\$f || { echo \$f differs; exit 1; }; done"
check "a README for the tests to find" test -r "$tmp/rd/README.md"
check "second run fetches nothing" bash -c "REAL_DATA_BASE='file://$mirror' tests/fetch-real-data.sh '$tmp/rd' >'$tmp/f2.out' 2>&1 && ! grep -q fetching '$tmp/f2.out'"
# a changed file in the mirror: refused by name, the good copy kept
one=$(awk '$1 ~ /^tracker\// { print; exit }' "$tmp/manifest")
read -r local sha repo commit paths <<<"$one"
rm -f "$tmp/rd/$local"
echo "tampered" >>"$mirror/$repo/$commit/${paths##*|}"
expect_error "a checksum mismatch is named" "could not be fetched or did not match" "$local" -- \
    env REAL_DATA_BASE="file://$mirror" tests/fetch-real-data.sh "$tmp/rd"
check "the bad file is not kept" test ! -e "$tmp/rd/$local"
finish
