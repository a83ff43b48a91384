#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# Strong scaling of one ensemble over MPI ranks, side by side in one run:
#   examples/cluster/scaling.sh [RANKS...]        (default: 1 2 4)
# The same sweep runs as a plain process (one thread) and under
# `mpirun -n N` with one OpenMP thread per rank, so N ranks are N computing
# threads (rank 0 computes on all its threads but the one that talks MPI:
# with one thread it only hands out and gathers).  Every run must give the
# plain run's bytes.  Prints the wall time, the speed-up, the efficiency per
# rank (T_1 / (N T_N)) and per computing rank (T_1 / ((N - 1) T_N)), the
# per-job cost and the bytes gathered per job (from a checkpoint's log):
# the inputs of the projection in docs/cluster.md.
set -eu
cd "$(dirname "$0")/../.."
D=${DROPLAB:-build/droplab}
D=$(realpath "$D")
ranks=("$@")
[ ${#ranks[@]} -gt 0 ] || ranks=(1 2 4)
if ! command -v mpirun >/dev/null || ! "$D" --version | grep -q ', MPI'; then
    echo "scaling: needs mpirun and droplab built with Open MPI (make deps && make)"
    exit 0
fi
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl=self,vader
cores=$(nproc --all)
export DROPLAB_NO_PROGRESS=1 OMP_NUM_THREADS=1
job=(sweep --gamma 1.02:1.05:0.01 --starts ${SCALING_STARTS:-60} --T-max ${SCALING_T:-400} --threads 1)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# wall and CPU seconds (user + system, the ranks included) of a command
TIMEFORMAT='%R %U %S'
timed() { { time "$@" >"$out"; } 2>"$tmp/time"; read -r wall usr sys <"$tmp/time"; cpu=$(awk -v u="$usr" -v s="$sys" 'BEGIN { print u + s }'); }
out="$tmp/serial.txt"
timed "$D" "${job[@]}" --checkpoint "$tmp/ck"
T1=$wall C1=$cpu
njobs=$((4 * ${SCALING_STARTS:-60}))
bytes=$(stat -c %s "$tmp/ck/jobs.log")
echo "ensemble: droplab ${job[*]}  ($njobs jobs)"
echo "machine: $cores cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load $(cut -d' ' -f1-3 /proc/loadavg)"
awk -v t="$C1" -v n=$njobs -v b=$bytes 'BEGIN { printf "per job: %.2f ms CPU, %.0f bytes gathered (record + 24-byte frame)\n", 1000 * t / n, b / n }'
# rank 0's share: a resume of the complete checkpoint only reads and takes
out="$tmp/take.txt"
timed "$D" "${job[@]}" --checkpoint "$tmp/ck"
awk -v t="$cpu" -v n=$njobs 'BEGIN { if (t < 0.01) t = 0.01; printf "take only (resume of the complete checkpoint): at most %.1f us CPU per job, start-up and output included\n", 1e6 * t / n }'
printf '%-16s %8s %8s %8s %9s %11s %s\n' run wall_s cpu_s speedup eff/rank eff/worker output
printf '%-16s %8.2f %8.2f %8s %9s %11s %s\n' "plain process" "$T1" "$C1" 1.00 - - -
for n in "${ranks[@]}"; do
    out="$tmp/m$n.txt"
    timed mpirun --oversubscribe --bind-to none -n "$n" "$D" "${job[@]}"
    same=identical
    cmp -s "$tmp/serial.txt" "$tmp/m$n.txt" || same=DIFFERENT
    awk -v t="$wall" -v c="$cpu" -v T1="$T1" -v n="$n" -v s="$same" 'BEGIN {
        w = n > 1 ? n - 1 : 1;
        printf "%-16s %8.2f %8.2f %8.2f %9.2f %11.2f %s\n", "mpirun -n " n, t, c, T1 / t, T1 / (n * t), T1 / (w * t), s }'
    [ "$same" = identical ] || exit 1
done
