#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# make install into a staging root (DESTDIR): the two programs run from
# there, every command has its man page made from its --help, the built-in
# scenes are files the installed droplab runs, and uninstall removes it all.
source "$(dirname "$0")/cli_lib.sh"
B=${BUILD:-build}
if [ "${DROPLAB_SANITIZED:-0}" = 1 ]; then
    echo "skip: test_install.sh: packaging, not memory: run once, in the normal pass"
    exit 77
fi
if ! command -v help2man >/dev/null; then
    echo "skip: test_install.sh: help2man is not installed (make deps installs it)"
    exit 77
fi
root=$tmp/root
check "make install" bash -c "make --no-print-directory -s install BUILD='$B' DESTDIR='$root' PREFIX=/usr >'$tmp/inst.out' 2>&1 || { cat '$tmp/inst.out'; exit 1; }"
check "droplab installed and runs" bash -c "'$root/usr/bin/droplab' --version | grep -q '^droplab '"
check "shaker installed and runs" bash -c "'$root/usr/bin/shaker' --version | grep -q '^shaker '"
for c in $($D --help | awk '/^commands:/ { on = 1; next } on && NF { print $1 }'); do
    check "man page of droplab $c" bash -c "grep -q '^\.TH DROPLAB-${c^^} ' '$root/usr/share/man/man1/droplab-$c.1' && grep -q 'usage: droplab $c' '$root/usr/share/man/man1/droplab-$c.1'"
done
check "man pages of droplab and shaker" test -s "$root/usr/share/man/man1/droplab.1" -a -s "$root/usr/share/man/man1/shaker.1"
n=$($D scenes | awk 'NR > 1 && NF' | wc -l)
check "every built-in scene as a file ($n)" bash -c "[ \$(ls '$root/usr/share/droplab/scenes'/*.ini | wc -l) = $n ]"
check "an installed scene runs" bash -c "'$root/usr/bin/droplab' run '$root/usr/share/droplab/scenes/bouncing-ball.ini' --out '$tmp/ball' >/dev/null 2>&1"
check "make uninstall" bash -c "make --no-print-directory -s uninstall BUILD='$B' DESTDIR='$root' PREFIX=/usr >/dev/null 2>&1 && [ -z \"\$(find '$root' -type f)\" ]"
finish
