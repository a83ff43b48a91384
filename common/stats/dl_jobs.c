/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_jobs.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

int dl_cluster_launched(void)
{
    /* Open MPI's mpirun, PMIx launchers (srun --mpi=pmix, prterun), PMI-1/2. */
    return getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMIX_RANK") || getenv("PMI_RANK");
}

#ifndef DL_HAVE_MPI
int dl_cluster_available(void) { return 0; }

static long env_long(const char *name, long def)
{
    const char *s = getenv(name);
    char *end;
    long v = s ? strtol(s, &end, 10) : def;
    return s && (end == s || *end) ? def : v;
}

int dl_cluster_init(int *argc, char ***argv, dl_err *err)
{
    (void)argc;
    (void)argv;
    /* Without MPI every rank would run the whole command and write the same
     * files: refuse rather than do the work N times. */
    long size = env_long("OMPI_COMM_WORLD_SIZE", env_long("PMI_SIZE", 1));
    if (size > 1) {
        dl_fail(err, DL_EINVAL,
                "launched as %ld MPI ranks, but this droplab was built without MPI "
                "(install libopenmpi-dev and rebuild: make deps && make)",
                size);
        return -1;
    }
    return 0;
}
int dl_cluster_size(void) { return 1; }
int dl_cluster_serve(void) { return 0; }
void dl_cluster_finish(void) {}
dl_status dl_jobs_execute_mpi(const dl_jobs *js, const dl_jobs_opts *o, dl_err *err)
{
    (void)js;
    (void)o;
    return dl_fail(err, DL_EINVAL, "jobs: built without MPI");
}
#endif

/* Blocks of `chunk` jobs over the OpenMP threads; each block's records are
 * taken in order once the block is done, so memory is chunk x rec_max. */
static dl_status execute_local(const dl_jobs *js, const dl_jobs_opts *o, dl_err *err)
{
    const size_t n = js->n;
    dl_ckpt *ck = o->ckpt;
    int threads = o->threads > 0 ? o->threads : omp_get_max_threads();
    size_t chunk = o->chunk ? o->chunk : 256;
    if (chunk > n)
        chunk = n;
    size_t rmax = js->rec_max ? js->rec_max : 1, smax = js->scratch ? js->scratch : 1;
    unsigned char *recs = malloc(chunk * rmax);
    size_t *lens = malloc(chunk * sizeof *lens);
    unsigned char *from_ck = malloc(chunk);
    unsigned char *scratch = malloc((size_t)threads * smax);
    if (!recs || !lens || !from_ck || !scratch) {
        free(recs);
        free(lens);
        free(from_ck);
        free(scratch);
        return dl_fail(err, DL_ENOMEM, "jobs: out of memory for a block of %zu jobs", chunk);
    }
    size_t done = ck ? dl_ckpt_done(ck) : 0;
    if (o->progress)
        o->progress(o->progress_user, done, n);
    dl_status st = DL_OK;
    dl_err put_err;
    int put_failed = 0;
    for (size_t first = 0; first < n && st == DL_OK; first += chunk) {
        size_t m = n - first < chunk ? n - first : chunk;
        for (size_t q = 0; q < m; q++)
            from_ck[q] = ck && dl_ckpt_has(ck, first + q);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
        for (size_t q = 0; q < m; q++) {
            if (from_ck[q])
                continue;
            unsigned char *rec = recs + q * rmax;
            lens[q] = js->run(js->user, first + q,
                              scratch + (size_t)omp_get_thread_num() * smax, rec);
#pragma omp critical
            {
                if (ck && !put_failed &&
                    dl_ckpt_put(ck, first + q, rec, lens[q], &put_err) != DL_OK)
                    put_failed = 1;
                done++;
                if (o->progress)
                    o->progress(o->progress_user, done, n);
            }
        }
        if (put_failed) {
            st = DL_EIO;
            if (err)
                *err = put_err;
            break;
        }
        for (size_t q = 0; q < m && st == DL_OK; q++) {
            unsigned char *rec = recs + q * rmax;
            if (from_ck[q] && (st = dl_ckpt_get(ck, first + q, rec, &lens[q], err)) != DL_OK)
                break;
            st = js->take(js->user, first + q, rec, lens[q], err);
        }
    }
    free(recs);
    free(lens);
    free(from_ck);
    free(scratch);
    return st;
}

dl_status dl_jobs_execute(const dl_jobs *js, const dl_jobs_opts *o, dl_err *err)
{
    if (js->n == 0)
        return DL_OK;
    if (js->spec && dl_cluster_size() > 1)
        return dl_jobs_execute_mpi(js, o, err);
    return execute_local(js, o, err);
}
