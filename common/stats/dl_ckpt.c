/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_ckpt.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <unistd.h>

#include <zlib.h>

#include "dl_out.h"
#include "dl_time.h"

#define FRAME_MAGIC 0x524a4c44u /* "DLJR" little-endian */

typedef struct frame {
    uint32_t magic;
    uint32_t len;   /* record bytes after the header */
    uint64_t job;
    uint32_t crc;   /* CRC-32 of job, len and the record */
    uint32_t zero;
} frame;

struct dl_ckpt {
    int fd;
    char path[1100];       /* jobs.log */
    size_t n, rec_max;
    int64_t *off;          /* record offset per job, -1 = not done */
    uint32_t *len;
    size_t done, resumed;
    int64_t end;           /* bytes of whole frames */
    double last_sync;      /* dl_clock_s(0) of the last fdatasync */
};

static uint32_t frame_crc(uint64_t job, uint32_t len, const unsigned char *rec)
{
    unsigned char head[12];
    memcpy(head, &job, 8);
    memcpy(head + 8, &len, 4);
    uLong c = crc32(0L, Z_NULL, 0);
    c = crc32(c, head, sizeof head);
    c = crc32(c, rec, len);
    return (uint32_t)c;
}

static int mkdir_p(const char *path)
{
    char buf[1024];
    if (snprintf(buf, sizeof buf, "%s", path) >= (int)sizeof buf) {
        errno = ENAMETOOLONG;
        return -1;
    }
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/')
            continue;
        *p = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST)
            return -1;
        *p = '/';
    }
    if (mkdir(buf, 0777) != 0 && errno != EEXIST)
        return -1;
    return 0;
}

static char *read_text(const char *path, dl_err *err, dl_status *st)
{
    *st = DL_OK;
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        if (errno != ENOENT)
            *st = dl_fail(err, DL_EIO, "checkpoint: %s: %s", path, strerror(errno));
        return NULL;
    }
    size_t cap = 4096, n = 0;
    char *s = malloc(cap);
    for (;;) {
        if (!s) {
            fclose(fp);
            *st = dl_fail(err, DL_ENOMEM, "checkpoint: %s: out of memory", path);
            return NULL;
        }
        n += fread(s + n, 1, cap - 1 - n, fp);
        if (n < cap - 1)
            break;
        char *t = realloc(s, cap *= 2);
        if (!t)
            free(s);
        s = t;
    }
    int bad = ferror(fp);
    fclose(fp);
    if (bad) {
        free(s);
        *st = dl_fail(err, DL_EIO, "checkpoint: %s: read error", path);
        return NULL;
    }
    s[n] = '\0';
    return s;
}

/* The first line where a and b differ, named by its key. */
static dl_status manifest_diff(const char *dir, const char *old, const char *now, dl_err *err)
{
    const char *a = old, *b = now;
    for (int line = 1;; line++) {
        const char *ea = strchr(a, '\n'), *eb = strchr(b, '\n');
        size_t la = ea ? (size_t)(ea - a) : strlen(a), lb = eb ? (size_t)(eb - b) : strlen(b);
        if (la != lb || memcmp(a, b, la) != 0) {
            const char *eq = memchr(la ? a : b, '=', la ? la : lb);
            size_t kl = eq ? (size_t)(eq - (la ? a : b)) : 0;
            while (kl > 0 && (la ? a : b)[kl - 1] == ' ')
                kl--;
            return dl_fail(err, DL_EINVAL,
                           "checkpoint %s belongs to another run: manifest line %d%s%.*s%s: "
                           "checkpoint '%.*s', this run '%.*s' (use the same command and "
                           "parameters, or another folder)",
                           dir, line, kl ? " (" : "", (int)kl, la ? a : b, kl ? ")" : "",
                           (int)(la > 200 ? 200 : la), a, (int)(lb > 200 ? 200 : lb), b);
        }
        if (!ea || !eb)
            return DL_OK; /* both ended together: equal */
        a = ea + 1;
        b = eb + 1;
    }
}

static dl_status write_manifest(const char *path, const char *text, dl_err *err)
{
    dl_out o;
    dl_status st = dl_out_open(&o, path, err);
    if (st != DL_OK)
        return st;
    fputs(text, o.fp);
    return dl_out_commit(&o, err);
}

/* Reads the log's whole frames; truncates a torn or corrupt tail. */
static dl_status scan(dl_ckpt *ck, dl_err *err)
{
    unsigned char *buf = malloc(ck->rec_max ? ck->rec_max : 1);
    if (!buf)
        return dl_fail(err, DL_ENOMEM, "checkpoint: out of memory");
    int64_t pos = 0;
    for (;;) {
        frame f;
        ssize_t r = pread(ck->fd, &f, sizeof f, pos);
        if (r != (ssize_t)sizeof f || f.magic != FRAME_MAGIC || f.len > ck->rec_max ||
            f.job >= ck->n || f.zero != 0)
            break;
        if (pread(ck->fd, buf, f.len, pos + (int64_t)sizeof f) != (ssize_t)f.len ||
            frame_crc(f.job, f.len, buf) != f.crc)
            break;
        if (ck->off[f.job] < 0) {
            ck->off[f.job] = pos + (int64_t)sizeof f;
            ck->len[f.job] = f.len;
            ck->done++;
        }
        pos += (int64_t)sizeof f + f.len;
    }
    free(buf);
    ck->end = pos;
    ck->resumed = ck->done;
    struct stat sb;
    if (fstat(ck->fd, &sb) == 0 && sb.st_size > pos && ftruncate(ck->fd, pos) != 0)
        return dl_fail(err, DL_EIO, "checkpoint: %s: cannot cut the torn last frame: %s",
                       ck->path, strerror(errno));
    return DL_OK;
}

dl_status dl_ckpt_open(dl_ckpt **out, const char *dir, const char *manifest, size_t n_jobs,
                       size_t rec_max, dl_err *err)
{
    *out = NULL;
    if (rec_max > UINT32_MAX)
        return dl_fail(err, DL_EINVAL, "checkpoint: records of %zu bytes are too large",
                       rec_max);
    if (mkdir_p(dir) != 0)
        return dl_fail(err, DL_EIO, "checkpoint: cannot create folder %s: %s", dir,
                       strerror(errno));
    char mpath[1100];
    if (snprintf(mpath, sizeof mpath, "%s/manifest", dir) >= (int)sizeof mpath)
        return dl_fail(err, DL_EINVAL, "checkpoint: folder name too long: %s", dir);
    dl_ckpt *ck = calloc(1, sizeof *ck);
    if (!ck)
        return dl_fail(err, DL_ENOMEM, "checkpoint: out of memory");
    ck->fd = -1;
    ck->n = n_jobs;
    ck->rec_max = rec_max;
    snprintf(ck->path, sizeof ck->path, "%s/jobs.log", dir);
    dl_status st;
    char *old = read_text(mpath, err, &st);
    if (st != DL_OK)
        goto fail;
    if (old) {
        st = manifest_diff(dir, old, manifest, err);
        free(old);
        if (st != DL_OK)
            goto fail;
    } else {
        /* A log without its manifest is not ours to extend. */
        if (access(ck->path, F_OK) == 0) {
            st = dl_fail(err, DL_EINVAL,
                         "checkpoint %s: jobs.log without a manifest: not a droplab "
                         "checkpoint (use another folder)",
                         dir);
            goto fail;
        }
        if ((st = write_manifest(mpath, manifest, err)) != DL_OK)
            goto fail;
    }
    ck->off = malloc((n_jobs ? n_jobs : 1) * sizeof *ck->off);
    ck->len = malloc((n_jobs ? n_jobs : 1) * sizeof *ck->len);
    if (!ck->off || !ck->len) {
        st = dl_fail(err, DL_ENOMEM, "checkpoint: out of memory for %zu jobs", n_jobs);
        goto fail;
    }
    for (size_t i = 0; i < n_jobs; i++)
        ck->off[i] = -1;
    ck->fd = open(ck->path, O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (ck->fd < 0) {
        st = dl_fail(err, DL_EIO, "checkpoint: %s: %s", ck->path, strerror(errno));
        goto fail;
    }
    if (flock(ck->fd, LOCK_EX | LOCK_NB) != 0) {
        st = dl_fail(err, DL_EIO, "checkpoint %s is in use by another run (%s)", dir,
                     errno == EWOULDBLOCK ? "locked" : strerror(errno));
        goto fail;
    }
    if ((st = scan(ck, err)) != DL_OK)
        goto fail;
    ck->last_sync = dl_clock_s(0);
    *out = ck;
    return DL_OK;
fail:
    dl_ckpt_close(ck);
    return st;
}

size_t dl_ckpt_done(const dl_ckpt *ck) { return ck->done; }
size_t dl_ckpt_resumed(const dl_ckpt *ck) { return ck->resumed; }

int dl_ckpt_has(const dl_ckpt *ck, size_t job) { return job < ck->n && ck->off[job] >= 0; }

dl_status dl_ckpt_get(dl_ckpt *ck, size_t job, unsigned char *buf, size_t *len, dl_err *err)
{
    if (!dl_ckpt_has(ck, job))
        return dl_fail(err, DL_EINVAL, "checkpoint: job %zu is not in %s", job, ck->path);
    if (pread(ck->fd, buf, ck->len[job], ck->off[job]) != (ssize_t)ck->len[job])
        return dl_fail(err, DL_EIO, "checkpoint: %s: cannot read job %zu: %s", ck->path, job,
                       strerror(errno));
    *len = ck->len[job];
    return DL_OK;
}

dl_status dl_ckpt_put(dl_ckpt *ck, size_t job, const unsigned char *rec, size_t len,
                      dl_err *err)
{
    if (job >= ck->n || len > ck->rec_max)
        return dl_fail(err, DL_EINVAL, "checkpoint: job %zu (%zu bytes) out of range", job, len);
    if (ck->off[job] >= 0)
        return DL_OK;
    frame f = {FRAME_MAGIC, (uint32_t)len, job, 0, 0};
    f.crc = frame_crc(f.job, f.len, rec);
    /* One write per frame: a kill leaves it whole or detectably short. */
    struct iovec iov[2] = {{&f, sizeof f}, {(void *)rec, len}};
    size_t want = sizeof f + len, got = 0;
    while (got < want) {
        ssize_t w = pwritev(ck->fd, iov, 2, ck->end + (int64_t)got);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return dl_fail(err, DL_EIO, "checkpoint: %s: write failed: %s", ck->path,
                           w < 0 ? strerror(errno) : "no space");
        got += (size_t)w;
        /* a short write: go on from where it stopped */
        size_t skip = got;
        iov[0].iov_base = (unsigned char *)&f + (skip < sizeof f ? skip : sizeof f);
        iov[0].iov_len = skip < sizeof f ? sizeof f - skip : 0;
        skip = skip > sizeof f ? skip - sizeof f : 0;
        iov[1].iov_base = (void *)(rec + skip);
        iov[1].iov_len = len - skip;
    }
    ck->off[job] = ck->end + (int64_t)sizeof f;
    ck->len[job] = (uint32_t)len;
    ck->end += (int64_t)want;
    ck->done++;
    double now = dl_clock_s(0);
    if (now - ck->last_sync >= 1.0) {
        (void)fdatasync(ck->fd);
        ck->last_sync = now;
    }
    return DL_OK;
}

void dl_ckpt_close(dl_ckpt *ck)
{
    if (!ck)
        return;
    if (ck->fd >= 0) {
        (void)fdatasync(ck->fd);
        close(ck->fd);
    }
    free(ck->off);
    free(ck->len);
    free(ck);
}
