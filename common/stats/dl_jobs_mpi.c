/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The MPI executor (built only when Open MPI is found; see dl_jobs.h).
 *
 * Rank 0 runs the command.  Each ensemble starts with a broadcast of its
 * specification; the workers (ranks 1..N-1) then ask for work with a
 * message that also carries the records of their previous batch, and
 * rank 0 answers with the next batch of job numbers (guided: about a
 * quarter of what is left per worker, between one and eight jobs per
 * worker thread) or with an empty batch when nothing is left.  Rank 0's
 * own threads but one run jobs from the same hand-out, one at a time; its
 * thread 0 receives, answers and takes.  Rank 0 puts every record into the
 * checkpoint as it arrives, keeps the records that came early and takes
 * them in job order.  It never hands out a job more than a window ahead of
 * the next one to take, so what it holds stays bounded whatever the mix of
 * long and short trajectories.
 *
 * MPI is called by the main thread only (MPI_THREAD_FUNNELED).  Waits poll
 * (MPI_Iprobe / MPI_Test) with a growing sleep, so that an idle rank 0 or a
 * worker between ensembles does not spin on a core its threads need. */
#include "dl_jobs.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <mpi.h>
#include <omp.h>

#include "dl_ensemble.h"

enum { TAG_WORK = 1, TAG_BATCH = 2 };
enum { HDR_STOP = 0, HDR_ENSEMBLE = 1 };
/* A batch holds at most MAX_BATCH jobs, and a worker's reply at most about
 * 1 GB of records (MPI counts are int). */
#define MAX_BATCH 4096
#define MAX_REPLY ((size_t)1 << 30)
#define WORK_HEAD 24

static int g_init, g_rank, g_size = 1, g_done;

int dl_cluster_available(void) { return 1; }

int dl_cluster_init(int *argc, char ***argv, dl_err *err)
{
    if (!dl_cluster_launched())
        return 0;
    int provided = 0;
    if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
        dl_fail(err, DL_EIO, "MPI_Init_thread failed");
        return -1;
    }
    g_init = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_size);
    return g_rank;
}

int dl_cluster_size(void) { return g_init ? g_size : 1; }

/* Polls instead of blocking: Open MPI's blocking calls spin. */
static void backoff(unsigned *spins)
{
    if (++*spins < 64)
        return;
    long ns = *spins < 1000 ? 20000L : 500000L; /* 20 us, then 0.5 ms */
    struct timespec ts = {0, ns};
    nanosleep(&ts, NULL);
}

static void wait_req(MPI_Request *rq)
{
    unsigned spins = 0;
    int flag = 0;
    for (;;) {
        MPI_Test(rq, &flag, MPI_STATUS_IGNORE);
        if (flag)
            return;
        backoff(&spins);
    }
}

static void bcast(void *buf, size_t len)
{
    MPI_Request rq;
    MPI_Ibcast(buf, (int)len, MPI_BYTE, 0, MPI_COMM_WORLD, &rq);
    wait_req(&rq);
}

static int probe(int src, int tag, MPI_Status *status)
{
    unsigned spins = 0;
    int flag = 0;
    for (;;) {
        MPI_Iprobe(src, tag, MPI_COMM_WORLD, &flag, status);
        if (flag) {
            int n = 0;
            MPI_Get_count(status, MPI_BYTE, &n);
            return n;
        }
        backoff(&spins);
    }
}

static int grow(unsigned char **buf, size_t *cap, size_t need)
{
    if (need <= *cap)
        return 0;
    unsigned char *p = realloc(*buf, need);
    if (!p)
        return -1;
    *buf = p;
    *cap = need;
    return 0;
}

/* ---- rank 0 ---------------------------------------------------------------- */

/* Rank 0's state, shared by its threads under `lock`: thread 0 talks MPI
 * (the funnelled thread) and takes records; the others run jobs from the
 * same hand-out as the remote workers, so rank 0's node computes too. */
typedef struct master {
    const dl_jobs *js;
    const dl_jobs_opts *o;
    omp_lock_t lock;
    size_t *todo, n_todo, next_todo; /* jobs to hand out, in job order */
    unsigned char **early;           /* records that came before their turn */
    size_t *early_len;
    size_t next_take, window, done;
    int *wthreads;                   /* threads of each worker (from its first message) */
    size_t *wcap;                    /* the largest batch each worker takes */
    int *waiting;                    /* workers waiting for the window to move */
    int n_waiting, active;           /* remote workers not yet told "done" */
    int local_running;               /* rank 0's computing threads still going */
    dl_status st;
    dl_err err;
    unsigned char *take_buf;
} master;

static void stop_handing_out(master *m) { m->next_todo = m->n_todo; }

static void take_ready(master *m)
{
    const dl_jobs *js = m->js;
    while (m->st == DL_OK && m->next_take < js->n) {
        size_t i = m->next_take, len;
        const unsigned char *rec;
        if (m->early[i]) {
            rec = m->early[i];
            len = m->early_len[i];
        } else if (m->o->ckpt && dl_ckpt_has(m->o->ckpt, i)) {
            if ((m->st = dl_ckpt_get(m->o->ckpt, i, m->take_buf, &len, &m->err)) != DL_OK)
                break;
            rec = m->take_buf;
        } else {
            break;
        }
        m->st = js->take(js->user, i, rec, len, &m->err);
        free(m->early[i]);
        m->early[i] = NULL;
        m->next_take++;
    }
    if (m->st != DL_OK)
        stop_handing_out(m);
}

/* A finished job's record: into the checkpoint, and kept until its turn. */
static void store(master *m, size_t id, const unsigned char *rec, size_t rl)
{
    if (m->o->ckpt && m->st == DL_OK && dl_ckpt_put(m->o->ckpt, id, rec, rl, &m->err) != DL_OK) {
        m->st = DL_EIO;
        stop_handing_out(m);
    }
    if (id >= m->next_take && !m->early[id]) {
        m->early[id] = malloc(rl ? rl : 1);
        if (!m->early[id]) {
            if (m->st == DL_OK)
                m->st = dl_fail(&m->err, DL_ENOMEM, "MPI: out of memory for early records");
            stop_handing_out(m);
            return;
        }
        memcpy(m->early[id], rec, rl);
        m->early_len[id] = rl;
    }
    m->done++;
}

/* Sends worker w its next batch; 0 when it has to wait for the window. */
static int send_batch(master *m, int w)
{
    uint64_t ids[1 + MAX_BATCH];
    size_t n = 0;
    if (m->next_todo < m->n_todo) {
        size_t t = (size_t)m->wthreads[w], left = m->n_todo - m->next_todo;
        size_t b = left / (4 * (size_t)(g_size - 1));
        if (b < t)
            b = t;
        if (b > 8 * t)
            b = 8 * t;
        if (b > m->wcap[w])
            b = m->wcap[w];
        while (n < b && m->next_todo < m->n_todo &&
               m->todo[m->next_todo] < m->next_take + m->window)
            ids[1 + n++] = m->todo[m->next_todo++];
        if (n == 0)
            return 0;
    } else {
        m->active--;
    }
    ids[0] = n;
    MPI_Send(ids, (int)((1 + n) * sizeof ids[0]), MPI_BYTE, w, TAG_BATCH, MPI_COMM_WORLD);
    return 1;
}

static void serve_waiting(master *m)
{
    int still = 0;
    for (int k = 0; k < m->n_waiting; k++)
        if (!send_batch(m, m->waiting[k]))
            m->waiting[still++] = m->waiting[k];
    m->n_waiting = still;
}

/* A worker's message: [u64 records][u64 threads][u64 largest batch] then
 * per record [u64 job][u64 length][bytes]. */
static void receive(master *m, const unsigned char *msg, size_t len, int w)
{
    const dl_jobs *js = m->js;
    uint64_t nrec, threads, cap;
    if (len < WORK_HEAD)
        goto bad;
    memcpy(&nrec, msg, 8);
    memcpy(&threads, msg + 8, 8);
    memcpy(&cap, msg + 16, 8);
    if (m->wthreads[w] == 0) {
        m->wthreads[w] = threads > 0 && threads < 65536 ? (int)threads : 1;
        m->wcap[w] = cap > 0 && cap <= MAX_BATCH ? (size_t)cap : 1;
    }
    size_t pos = WORK_HEAD;
    for (uint64_t r = 0; r < nrec; r++) {
        uint64_t id, rl;
        if (len - pos < 16)
            goto bad;
        memcpy(&id, msg + pos, 8);
        memcpy(&rl, msg + pos + 8, 8);
        pos += 16;
        if (id >= js->n || rl > js->rec_max || len - pos < rl)
            goto bad;
        store(m, (size_t)id, msg + pos, (size_t)rl);
        pos += rl;
    }
    return;
bad:
    if (m->st == DL_OK)
        m->st = dl_fail(&m->err, DL_EIO, "MPI: rank %d sent a malformed message", w);
    stop_handing_out(m);
}

/* Thread 0 of rank 0: messages, takes, progress. */
static void master_loop(master *m)
{
    unsigned char *msg = NULL;
    size_t msg_cap = 0, reported = (size_t)-1;
    unsigned spins = 0;
    for (;;) {
        omp_set_lock(&m->lock);
        take_ready(m);
        serve_waiting(m); /* local jobs may have moved the window */
        int finished = m->active == 0 && m->local_running == 0;
        size_t done = m->done;
        omp_unset_lock(&m->lock);
        if (m->o->progress && done != reported) {
            m->o->progress(m->o->progress_user, done, m->js->n);
            reported = done;
        }
        if (finished)
            break;
        int flag = 0;
        MPI_Status status;
        if (m->active > 0)
            MPI_Iprobe(MPI_ANY_SOURCE, TAG_WORK, MPI_COMM_WORLD, &flag, &status);
        if (!flag) {
            backoff(&spins);
            continue;
        }
        spins = 0;
        int len = 0, w = status.MPI_SOURCE;
        MPI_Get_count(&status, MPI_BYTE, &len);
        if (grow(&msg, &msg_cap, (size_t)len + 1) != 0) {
            fprintf(stderr, "droplab: MPI: out of memory for a %d-byte message\n", len);
            MPI_Abort(MPI_COMM_WORLD, 1);
        }
        MPI_Recv(msg, len, MPI_BYTE, w, TAG_WORK, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        omp_set_lock(&m->lock);
        receive(m, msg, (size_t)len, w);
        take_ready(m);
        if (!send_batch(m, w))
            m->waiting[m->n_waiting++] = w;
        omp_unset_lock(&m->lock);
    }
    free(msg);
}

/* Threads 1.. of rank 0: one job at a time from the same hand-out. */
static void local_loop(master *m, unsigned char *rec, void *scratch)
{
    const dl_jobs *js = m->js;
    unsigned spins = 0;
    for (;;) {
        omp_set_lock(&m->lock);
        if (m->next_todo >= m->n_todo) {
            m->local_running--;
            omp_unset_lock(&m->lock);
            return;
        }
        if (m->todo[m->next_todo] >= m->next_take + m->window) {
            omp_unset_lock(&m->lock);
            backoff(&spins);
            continue;
        }
        size_t id = m->todo[m->next_todo++];
        omp_unset_lock(&m->lock);
        spins = 0;
        size_t len = js->run(js->user, id, scratch, rec);
        omp_set_lock(&m->lock);
        store(m, id, rec, len);
        omp_unset_lock(&m->lock);
    }
}

dl_status dl_jobs_execute_mpi(const dl_jobs *js, const dl_jobs_opts *o, dl_err *err)
{
    master m;
    memset(&m, 0, sizeof m);
    m.js = js;
    m.o = o;
    int threads = o->threads > 0 ? o->threads : omp_get_max_threads();
    size_t rmax = js->rec_max ? js->rec_max : 1, smax = js->scratch ? js->scratch : 1;
    m.todo = malloc(js->n * sizeof *m.todo);
    m.early = calloc(js->n, sizeof *m.early);
    m.early_len = calloc(js->n, sizeof *m.early_len);
    m.wthreads = calloc((size_t)g_size, sizeof *m.wthreads);
    m.wcap = calloc((size_t)g_size, sizeof *m.wcap);
    m.waiting = calloc((size_t)g_size, sizeof *m.waiting);
    m.take_buf = malloc(rmax);
    unsigned char *lrec = malloc((size_t)threads * rmax), *lscr = malloc((size_t)threads * smax);
    if (!m.todo || !m.early || !m.early_len || !m.wthreads || !m.wcap || !m.waiting ||
        !m.take_buf ||
        !lrec || !lscr) {
        m.st = dl_fail(&m.err, DL_ENOMEM, "MPI: out of memory for %zu jobs", js->n);
        goto out;
    }
    for (size_t i = 0; i < js->n; i++)
        if (!(o->ckpt && dl_ckpt_has(o->ckpt, i)))
            m.todo[m.n_todo++] = i;
    m.done = js->n - m.n_todo;
    /* Records held early: about 256 MB of them at most, and never fewer
     * than 64 jobs per rank so that every rank keeps going. */
    m.window = ((size_t)256 << 20) / rmax;
    if (m.window < 64 * (size_t)g_size)
        m.window = 64 * (size_t)g_size;

    uint64_t hdr[3] = {HDR_ENSEMBLE, js->spec_len, (uint64_t)(o->threads > 0 ? o->threads : 0)};
    bcast(hdr, sizeof hdr);
    bcast((void *)js->spec, js->spec_len);
    m.active = g_size - 1;
    omp_init_lock(&m.lock);
#pragma omp parallel num_threads(threads)
    {
        int t = omp_get_thread_num();
#pragma omp single
        m.local_running = omp_get_num_threads() - 1;
        /* (the single's barrier: every thread sees the count) */
        if (t == 0)
            master_loop(&m);
        else
            local_loop(&m, lrec + (size_t)t * rmax, lscr + (size_t)t * smax);
    }
    omp_destroy_lock(&m.lock);
    if (m.st == DL_OK && m.next_take != js->n)
        m.st = dl_fail(&m.err, DL_EIO, "MPI: %zu of %zu jobs were not taken",
                       js->n - m.next_take, js->n);
out:
    if (m.st != DL_OK && err)
        *err = m.err;
    if (m.early)
        for (size_t i = 0; i < js->n; i++)
            free(m.early[i]);
    free(m.early);
    free(m.early_len);
    free(m.todo);
    free(m.wthreads);
    free(m.wcap);
    free(m.waiting);
    free(m.take_buf);
    free(lrec);
    free(lscr);
    return m.st;
}

/* ---- ranks 1..N-1 ---------------------------------------------------------- */

static int serve_jobs(const dl_jobs *js, int threads)
{
    size_t rmax = js->rec_max ? js->rec_max : 1, smax = js->scratch ? js->scratch : 1;
    size_t cap = 8 * (size_t)threads, fit = MAX_REPLY / (rmax + 16);
    if (cap > MAX_BATCH)
        cap = MAX_BATCH;
    if (cap > fit)
        cap = fit > 0 ? fit : 1;
    unsigned char *recs = malloc(cap * rmax), *scratch = malloc((size_t)threads * smax);
    size_t *lens = malloc(cap * sizeof *lens);
    uint64_t *ids = malloc((1 + cap) * sizeof *ids);
    unsigned char *out = NULL;
    size_t out_cap = 0;
    if (!recs || !scratch || !lens || !ids || grow(&out, &out_cap, WORK_HEAD)) {
        fprintf(stderr, "droplab: MPI rank %d: out of memory for %zu jobs\n", g_rank, cap);
        MPI_Abort(MPI_COMM_WORLD, 1);
    }
    uint64_t nrec = 0, th = (uint64_t)threads, cp = cap;
    size_t out_len = WORK_HEAD;
    for (;;) {
        memcpy(out, &nrec, 8);
        memcpy(out + 8, &th, 8);
        memcpy(out + 16, &cp, 8);
        MPI_Send(out, (int)out_len, MPI_BYTE, 0, TAG_WORK, MPI_COMM_WORLD);
        MPI_Status status;
        int len = probe(0, TAG_BATCH, &status);
        if (len < 8 || (size_t)len > (1 + cap) * sizeof *ids) {
            fprintf(stderr, "droplab: MPI rank %d: bad batch of %d bytes\n", g_rank, len);
            MPI_Abort(MPI_COMM_WORLD, 1);
        }
        MPI_Recv(ids, len, MPI_BYTE, 0, TAG_BATCH, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        size_t n = (size_t)ids[0];
        if (n == 0)
            break;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
        for (size_t q = 0; q < n; q++)
            lens[q] = js->run(js->user, (size_t)ids[1 + q],
                              scratch + (size_t)omp_get_thread_num() * smax, recs + q * rmax);
        out_len = WORK_HEAD;
        for (size_t q = 0; q < n; q++)
            out_len += 16 + lens[q];
        if (grow(&out, &out_cap, out_len)) {
            fprintf(stderr, "droplab: MPI rank %d: out of memory for %zu bytes\n", g_rank,
                    out_len);
            MPI_Abort(MPI_COMM_WORLD, 1);
        }
        size_t pos = WORK_HEAD;
        for (size_t q = 0; q < n; q++) {
            uint64_t id = ids[1 + q], rl = lens[q];
            memcpy(out + pos, &id, 8);
            memcpy(out + pos + 8, &rl, 8);
            memcpy(out + pos + 16, recs + q * rmax, lens[q]);
            pos += 16 + lens[q];
        }
        nrec = n;
    }
    free(recs);
    free(scratch);
    free(lens);
    free(ids);
    free(out);
    return 0;
}

int dl_cluster_serve(void)
{
    int rc = 0;
    for (;;) {
        uint64_t hdr[3];
        bcast(hdr, sizeof hdr);
        if (hdr[0] != HDR_ENSEMBLE)
            break;
        unsigned char *spec = malloc(hdr[1] ? hdr[1] : 1);
        if (!spec) {
            fprintf(stderr, "droplab: MPI rank %d: out of memory for the ensemble\n", g_rank);
            MPI_Abort(MPI_COMM_WORLD, 1);
        }
        bcast(spec, hdr[1]);
        dl_jobs js;
        dl_ens_spec_state *state = NULL;
        dl_err err;
        if (dl_ens_spec_open(spec, hdr[1], &js, &state, &err) != DL_OK) {
            /* rank 0 would wait for this rank forever: stop the whole run */
            fprintf(stderr, "droplab: MPI rank %d: %s\n", g_rank, err.msg);
            MPI_Abort(MPI_COMM_WORLD, 1);
        }
        int threads = hdr[2] > 0 ? (int)hdr[2] : omp_get_max_threads();
        rc |= serve_jobs(&js, threads);
        dl_ens_spec_close(state);
        free(spec);
    }
    g_done = 1;
    MPI_Finalize();
    return rc;
}

void dl_cluster_finish(void)
{
    if (!g_init || g_done)
        return;
    g_done = 1;
    if (g_rank == 0) {
        uint64_t hdr[3] = {HDR_STOP, 0, 0};
        bcast(hdr, sizeof hdr);
    }
    MPI_Finalize();
}
