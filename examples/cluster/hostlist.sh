#!/bin/sh
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The same sweep on a plain list of machines (no batch system):
#   examples/cluster/hostlist.sh [HOSTFILE]
# Run it again after any failure (a machine lost, Ctrl-C, the network): it
# resumes from the checkpoint and ends with the bytes of an uninterrupted run.
set -eu
hosts=${1:-$(dirname "$0")/hosts.txt}
ranks=$(grep -v '^#' "$hosts" | grep -c .)
# -x passes the thread count to every host's ranks
OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)} \
mpirun --hostfile "$hosts" -n "$ranks" --bind-to none -x OMP_NUM_THREADS \
    droplab sweep --gamma 1.0000:1.0470:0.0001 --starts 10000 --T-max 10000 --dT 10 \
        --checkpoint sweep.ckpt --out sweep-out
