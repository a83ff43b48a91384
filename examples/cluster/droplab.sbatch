#!/bin/bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# A D(gamma) sweep on a Slurm cluster: one MPI rank per node, every core of
# the node an OpenMP thread of that rank (docs/cluster.md says why).
#   sbatch examples/cluster/droplab.sbatch
# Resubmitting the same script after a time-out, a node failure or scancel
# resumes from the checkpoint and ends with the bytes of an uninterrupted run.
#SBATCH --job-name=droplab-sweep
#SBATCH --nodes=8
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=04:00:00
#SBATCH --output=droplab-%j.log
#SBATCH --requeue

set -eu
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
# The checkpoint and the output folder must be on a file system every node
# sees only for rank 0 (it alone writes them); $SLURM_SUBMIT_DIR usually is.
cd "${SLURM_SUBMIT_DIR:-.}"
# Rank 0 hands out jobs and gathers; leave its node's threads to the workers
# with --bind-to none (rank 0 mostly sleeps in its polls).
mpirun --bind-to none --map-by ppr:1:node \
    droplab sweep --gamma 1.0000:1.0470:0.0001 --starts 10000 --T-max 10000 --dT 10 \
        --checkpoint sweep.ckpt --out sweep-out
