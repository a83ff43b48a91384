/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_JOBS_H
#define DROPLAB_DL_JOBS_H

/* Independent jobs 0..n-1 and where they run: the distribution layer under
 * the ensembles (dl_ensemble.h), so every command that runs one gets it.
 *
 * A job writes a record (bytes); records are taken in job order by one
 * thread, whoever computed them and whenever they finished, so a result is
 * the same bits on one thread, many threads or many MPI ranks.  Records may
 * also come from a checkpoint (dl_ckpt.h): a resumed run takes the same
 * records in the same order as an uninterrupted one.
 *
 * Executors:
 *   - in process (always): blocks of jobs over OpenMP threads
 *     (schedule(dynamic, 1)), each block taken in order;
 *   - MPI (built when Open MPI is found, used when the program runs under
 *     an MPI launcher with more than one rank): rank 0 hands jobs out in
 *     batches on request, gathers the records and takes them in order; the
 *     other ranks run their batches over their own OpenMP threads
 *     (dl_cluster_serve).  docs/cluster.md has the protocol and its costs. */

#include <stddef.h>

#include "dl_ckpt.h"
#include "dl_error.h"

typedef struct dl_jobs {
    size_t n;            /* jobs */
    size_t rec_max;      /* bytes of a record at most */
    size_t scratch;      /* bytes of scratch one thread needs for a job */
    /* Runs job i; writes its record into rec (rec_max bytes) and returns its
     * length.  Called concurrently, each thread with its own scratch. */
    size_t (*run)(void *user, size_t i, void *scratch, unsigned char *rec);
    /* Takes job i's record: called for i = 0, 1, ..., n - 1 in order by one
     * thread.  A failure stops the run with its error. */
    dl_status (*take)(void *user, size_t i, const unsigned char *rec, size_t len, dl_err *err);
    void *user;
    /* What a worker rank needs to rebuild the jobs (dl_cluster_serve):
     * an ensemble specification (dl_ens_spec); NULL = run in process only. */
    const void *spec;
    size_t spec_len;
} dl_jobs;

typedef struct dl_jobs_opts {
    int threads;         /* OpenMP threads of this process; 0 = its default */
    size_t chunk;        /* in process: jobs per block (1 .. n) */
    dl_ckpt *ckpt;       /* finished jobs go there, done ones come from there */
    /* Called by the taking thread (never concurrently) as jobs finish. */
    void (*progress)(void *user, size_t done, size_t total);
    void *progress_user;
} dl_jobs_opts;

/* Runs every job not already in o->ckpt, puts each finished job's record
 * there, and takes all records in job order.  The first failing job in job
 * order (from take) stops the run with its error. */
dl_status dl_jobs_execute(const dl_jobs *js, const dl_jobs_opts *o, dl_err *err);

/* ---- MPI ------------------------------------------------------------------
 * MPI is initialised only when the process was started by a launcher
 * (OMPI_COMM_WORLD_SIZE, PMIX_RANK or PMI_RANK in the environment), so a
 * plain `droplab ...` never pays for it. */

/* 1 when started by an MPI launcher (from the environment alone). */
int dl_cluster_launched(void);
/* 1 when built with Open MPI. */
int dl_cluster_available(void);
/* Initialises MPI when launched; returns this process's rank (0 when not
 * launched) or -1 with err set (launched with more than one rank but built
 * without MPI, or MPI failing). */
int dl_cluster_init(int *argc, char ***argv, dl_err *err);
/* Ranks in the run (1 when not launched). */
int dl_cluster_size(void);
/* A worker rank: runs the ensembles rank 0 hands out until it says stop;
 * returns the exit status (0, or 1 after a failure, reported on stderr). */
int dl_cluster_serve(void);
/* Rank 0: tells the workers to stop and finalises MPI; idempotent, also
 * safe when MPI was never initialised. */
void dl_cluster_finish(void);

/* The MPI executor (rank 0's side of dl_jobs_execute; internal). */
dl_status dl_jobs_execute_mpi(const dl_jobs *js, const dl_jobs_opts *o, dl_err *err);

#endif
