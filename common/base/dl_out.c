/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_out.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <time.h>
#include <unistd.h>

/* Temporary files are "<stem>.dltmp-<pid>-XXXXXX" beside their target,
 * staging folders ".droplab-tmp-<pid>-XXXXXX" inside theirs: the pid tells
 * a later run whether the writer is gone. */
#define FILE_MARK ".dltmp-"
#define STAGE_MARK ".droplab-tmp-"
/* "<pid>-XXXXXX": a pid has at most 10 digits (pid_t is 32 bits) */
#define TAIL_MAX (10 + 1 + 6)
#define MAX_LINKS 40 /* as the kernel's own limit on a chain of links */

/* ---- the pending table and its one signal handler ------------------------ */

#define MAX_PENDING 32
typedef struct pending {
    volatile sig_atomic_t used;
    char file[DL_PATH_MAX]; /* a temporary file, or "" */
    dl_stage *stage;        /* a staging folder, or NULL */
} pending;
static pending table[MAX_PENDING];

static void remember(const char *file, dl_stage *stage)
{
    for (int i = 0; i < MAX_PENDING; i++)
        if (!table[i].used) {
            snprintf(table[i].file, sizeof table[i].file, "%s", file ? file : "");
            table[i].stage = stage;
            table[i].used = 1; /* last: the handler sees only whole entries */
            return;
        }
    /* full: the output still works; a signal would leave it for the next run */
}

static void forget(const char *file, const dl_stage *stage)
{
    for (int i = 0; i < MAX_PENDING; i++)
        if (table[i].used && ((file && strcmp(table[i].file, file) == 0) ||
                              (stage && table[i].stage == stage)))
            table[i].used = 0;
}

/* Fills the trailing XXXXXX of tmpl with a name of this process's and
 * creates it (a file, 0600, or a folder, 0700) with its entry in the table
 * made first: a signal between the two would otherwise leave it behind
 * (mkstemp, then remember, lost that race on a loaded machine).  A name
 * that exists is tried again; the handler may meanwhile unlink the
 * existing one, which carries our process id and so is a dead process's.
 * Returns the file's descriptor (0 for a folder) or -1 with errno. */
static int create_remembered(char *tmpl, int folder, dl_stage *stage)
{
    static unsigned long seq;
    static const char digits[] = "abcdefghijklmnopqrstuvwxyz0123456789";
    char *x = tmpl + strlen(tmpl) - 6;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    for (int attempt = 0; attempt < 1000; attempt++) {
        unsigned long v = (++seq * 2654435761ul) ^ (unsigned long)ts.tv_nsec ^ ((unsigned long)attempt << 20);
        for (int i = 0; i < 6; i++, v /= 36)
            x[i] = digits[v % 36];
        remember(folder ? NULL : tmpl, stage);
        int fd = folder ? mkdir(tmpl, 0700) : open(tmpl, O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
        if (fd >= 0)
            return fd;
        int saved = errno;
        forget(folder ? NULL : tmpl, stage);
        if (saved != EEXIST) {
            errno = saved;
            return -1;
        }
    }
    errno = EEXIST;
    return -1;
}

/* a/b into out without snprintf (async-signal-safe); truncates */
static void join_raw(char *out, size_t n, const char *a, const char *b)
{
    size_t k = 0;
    for (const char *c = a; *c && k + 1 < n; c++)
        out[k++] = *c;
    if (k + 1 < n)
        out[k++] = '/';
    for (const char *c = b; *c && k + 1 < n; c++)
        out[k++] = *c;
    out[k] = '\0';
}

/* Only async-signal-safe calls: unlink, rmdir, sigaction, raise. */
static void remove_stage_files(const dl_stage *s)
{
    char p[DL_PATH_MAX];
    for (int i = 0; i < s->n; i++) {
        join_raw(p, sizeof p, s->tmp, s->names[i]);
        unlink(p);
    }
    rmdir(s->tmp);
    if (s->created)
        rmdir(s->final); /* a folder this run made goes too (only if empty) */
}

static const int handled[] = {SIGINT,  SIGTERM, SIGHUP,  SIGPIPE,   SIGQUIT, SIGUSR1,
                              SIGUSR2, SIGALRM, SIGXCPU, SIGXFSZ, SIGVTALRM, SIGPROF};
#define N_HANDLED (sizeof handled / sizeof handled[0])

static void on_signal(int sig)
{
    for (int i = 0; i < MAX_PENDING; i++) {
        if (!table[i].used)
            continue;
        if (table[i].stage)
            remove_stage_files(table[i].stage);
        else
            unlink(table[i].file);
    }
    /* die of the same signal: it is blocked while this runs, so it arrives
     * with the default action as soon as the handler returns */
    struct sigaction dfl;
    memset(&dfl, 0, sizeof dfl);
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    sigaction(sig, &dfl, NULL);
    raise(sig);
}

void dl_out_cleanup_on_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    /* one cleanup at a time: every handled signal waits for it */
    sigemptyset(&sa.sa_mask);
    for (size_t i = 0; i < N_HANDLED; i++)
        sigaddset(&sa.sa_mask, handled[i]);
    for (size_t i = 0; i < N_HANDLED; i++) {
        struct sigaction old;
        if (sigaction(handled[i], NULL, &old) == 0 && old.sa_handler == SIG_IGN)
            continue; /* nohup's SIGHUP, a parent's ignored SIGPIPE: kept */
        sigaction(handled[i], &sa, NULL);
    }
}

/* ---- names ------------------------------------------------------------- */

static void split(const char *path, char *dir, size_t n, const char **base)
{
    const char *slash = strrchr(path, '/');
    if (!slash) {
        snprintf(dir, n, ".");
        *base = path;
    } else if (slash == path) {
        snprintf(dir, n, "/");
        *base = slash + 1;
    } else {
        snprintf(dir, n, "%.*s", (int)(slash - path), path);
        *base = slash + 1;
    }
}

static long name_max(const char *dir)
{
    long m = pathconf(dir, _PC_NAME_MAX);
    return m > 0 ? m : 255;
}

/* FNV-1a, to tell apart names cut to the same prefix */
static uint32_t hash32(const char *s)
{
    uint32_t h = 2166136261u;
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * 16777619u;
    return h;
}

/* The stem of the temporaries of `base`: the name itself when the whole
 * temporary name fits `limit`, else a prefix and a hash of the name, so
 * that the same output always has the same stem. */
static void stem_of(const char *base, long limit, char *out, size_t n)
{
    const size_t fixed = strlen(FILE_MARK) + TAIL_MAX;
    if (strlen(base) + fixed <= (size_t)limit) {
        snprintf(out, n, "%s", base);
        return;
    }
    const long keep = limit - (long)fixed - 9; /* "~" and 8 hex digits */
    snprintf(out, n, "%.*s~%08x", keep > 0 ? (int)keep : 0, base, (unsigned)hash32(base));
}

/* Whether `name` is "<prefix><pid>-<6 chars>" of a process that is gone. */
static int is_dead_temp(const char *name, const char *prefix)
{
    size_t pl = strlen(prefix);
    if (strncmp(name, prefix, pl) != 0)
        return 0;
    const char *p = name + pl;
    char *end;
    errno = 0;
    long pid = strtol(p, &end, 10);
    if (end == p || *p == '-' || *p == '+' || errno || *end != '-' || strlen(end + 1) != 6 ||
        pid <= 0 || pid == (long)getpid())
        return 0;
    return kill((pid_t)pid, 0) != 0 && errno == ESRCH;
}

/* Removes a dead staging folder's files (plain files only) and the folder. */
static void remove_dead_stage(const char *path)
{
    DIR *d = opendir(path);
    if (!d)
        return;
    int fd = dirfd(d);
    struct dirent *e;
    while ((e = readdir(d))) {
        struct stat sb;
        if (fstatat(fd, e->d_name, &sb, AT_SYMLINK_NOFOLLOW) == 0 &&
            (S_ISREG(sb.st_mode) || S_ISLNK(sb.st_mode)))
            unlinkat(fd, e->d_name, 0);
    }
    closedir(d);
    rmdir(path);
}

/* The temporaries in `dir` of dead processes whose name starts with prefix. */
static void remove_dead(const char *dir, const char *prefix, int folders)
{
    DIR *d = opendir(dir);
    if (!d)
        return;
    int fd = dirfd(d);
    struct dirent *e;
    while ((e = readdir(d))) {
        if (!is_dead_temp(e->d_name, prefix))
            continue;
        struct stat sb;
        if (fstatat(fd, e->d_name, &sb, AT_SYMLINK_NOFOLLOW) != 0)
            continue;
        if (!folders && S_ISREG(sb.st_mode)) {
            unlinkat(fd, e->d_name, 0);
        } else if (folders && S_ISDIR(sb.st_mode)) {
            char p[DL_PATH_MAX];
            if (snprintf(p, sizeof p, "%s/%s", dir, e->d_name) < (int)sizeof p)
                remove_dead_stage(p);
        }
    }
    closedir(d);
}

/* Follows symbolic links (a chain, relative or absolute targets) to the
 * path really written; *sb is that path's lstat, *exists 0 when nothing is
 * there yet (a new file, or a dangling link's target). */
static dl_status resolve(const char *path, char *out, size_t n, struct stat *sb, int *exists,
                         dl_err *err)
{
    char cur[DL_PATH_MAX];
    snprintf(cur, sizeof cur, "%s", path);
    for (int hops = 0;; hops++) {
        if (lstat(cur, sb) != 0) {
            if (errno != ENOENT)
                return dl_fail(err, DL_EIO, "%s: %s", path, strerror(errno));
            *exists = 0;
            break;
        }
        *exists = 1;
        if (!S_ISLNK(sb->st_mode))
            break;
        if (hops >= MAX_LINKS)
            return dl_fail(err, DL_EIO, "%s: too many symbolic links (a loop of links?)", path);
        char target[DL_PATH_MAX];
        ssize_t k = readlink(cur, target, sizeof target - 1);
        if (k < 0)
            return dl_fail(err, DL_EIO, "%s: %s", path, strerror(errno));
        target[k] = '\0';
        char next[DL_PATH_MAX];
        if (target[0] == '/') {
            snprintf(next, sizeof next, "%s", target);
        } else {
            char dir[DL_PATH_MAX];
            const char *base;
            split(cur, dir, sizeof dir, &base);
            if (snprintf(next, sizeof next, "%s/%s", dir, target) >= (int)sizeof next)
                return dl_fail(err, DL_EINVAL, "%s: the link's target path is too long", path);
        }
        memcpy(cur, next, sizeof cur);
    }
    if (strlen(cur) >= n)
        return dl_fail(err, DL_EINVAL, "%s: the path is too long", path);
    snprintf(out, n, "%s", cur);
    return DL_OK;
}

/* ---- files ------------------------------------------------------------- */

dl_status dl_out_open(dl_out *o, const char *path, dl_err *err)
{
    memset(o, 0, sizeof *o);
    if (strcmp(path, "-") == 0) {
        o->fp = stdout;
        o->is_stdout = 1;
        snprintf(o->path, sizeof o->path, "(standard output)");
        return DL_OK;
    }
    if (strlen(path) >= sizeof o->path - TAIL_MAX - sizeof FILE_MARK - 10)
        return dl_fail(err, DL_EINVAL, "%s: the path is too long (at most %zu characters)",
                       path, sizeof o->path - TAIL_MAX - sizeof FILE_MARK - 11);
    struct stat sb;
    int exists;
    dl_status st = resolve(path, o->path, sizeof o->path, &sb, &exists, err);
    if (st != DL_OK)
        return st;
    if (exists && S_ISDIR(sb.st_mode))
        return dl_fail(err, DL_EINVAL, "%s: is a folder, not a file", path);
    if (exists && !S_ISREG(sb.st_mode)) {
        /* a FIFO, a device, a socket: a stream, not a file to replace */
        o->fp = fopen(o->path, "w");
        if (!o->fp)
            return dl_fail(err, DL_EIO, "%s: %s", path, strerror(errno));
        o->direct = 1;
        return DL_OK;
    }
    char dir[DL_PATH_MAX], stem[512];
    const char *base;
    split(o->path, dir, sizeof dir, &base);
    const long limit = name_max(dir);
    if (base[0] == '\0')
        return dl_fail(err, DL_EINVAL, "%s: not a file name", path);
    if ((long)strlen(base) > limit)
        return dl_fail(err, DL_EINVAL,
                       "%s: the file name is too long (%zu characters; the file system allows %ld)",
                       path, strlen(base), limit);
    stem_of(base, limit, stem, sizeof stem);
    char prefix[sizeof stem + sizeof FILE_MARK];
    snprintf(prefix, sizeof prefix, "%.511s" FILE_MARK, stem);
    remove_dead(dir, prefix, 0);
    if (snprintf(o->tmp, sizeof o->tmp, "%s/%s%ld-XXXXXX", dir, prefix, (long)getpid()) >=
        (int)sizeof o->tmp)
        return dl_fail(err, DL_EINVAL, "%s: the path is too long", path);
    int fd = create_remembered(o->tmp, 0, NULL);
    if (fd < 0)
        return dl_fail(err, DL_EIO, "%s: cannot create a file there: %s", path, strerror(errno));
    if (exists) {
        /* an update keeps the file's permissions */
        (void)fchmod(fd, sb.st_mode & 07777);
    } else {
        /* created 0600; a new data file follows the umask like any other */
        mode_t mask = umask(0);
        umask(mask);
        (void)fchmod(fd, 0666 & ~mask);
    }
    o->fp = fdopen(fd, "w");
    if (!o->fp) {
        int saved = errno;
        forget(o->tmp, NULL);
        close(fd);
        unlink(o->tmp);
        return dl_fail(err, DL_EIO, "%s: %s", path, strerror(saved));
    }
    return DL_OK;
}

dl_status dl_out_commit(dl_out *o, dl_err *err)
{
    if (!o->fp)
        return dl_fail(err, DL_EIO, "%s: not open", o->path);
    if (o->is_stdout) {
        int bad = fflush(stdout) != 0 || ferror(stdout);
        o->fp = NULL;
        return bad ? dl_fail(err, DL_EIO, "standard output: write error") : DL_OK;
    }
    if (o->direct) {
        int bad = fflush(o->fp) != 0 || ferror(o->fp);
        int saved = errno;
        bad |= fclose(o->fp) != 0;
        o->fp = NULL;
        return bad ? dl_fail(err, DL_EIO, "%s: write error: %s", o->path, strerror(saved))
                   : DL_OK;
    }
    int bad = fflush(o->fp) != 0 || ferror(o->fp) || fsync(fileno(o->fp)) != 0;
    int saved = errno;
    if (fclose(o->fp) != 0)
        bad = 1;
    o->fp = NULL;
    if (bad) {
        unlink(o->tmp);
        forget(o->tmp, NULL);
        return dl_fail(err, DL_EIO, "%s: write error: %s", o->path, strerror(saved));
    }
    if (rename(o->tmp, o->path) != 0) {
        saved = errno;
        unlink(o->tmp);
        forget(o->tmp, NULL);
        return dl_fail(err, DL_EIO, "%s: cannot rename into place: %s", o->path, strerror(saved));
    }
    forget(o->tmp, NULL);
    return DL_OK;
}

void dl_out_abort(dl_out *o)
{
    if (o->fp && !o->is_stdout) {
        fclose(o->fp);
        if (!o->direct) {
            unlink(o->tmp);
            forget(o->tmp, NULL);
        }
    }
    o->fp = NULL;
}

/* ---- staging folders ------------------------------------------------------ */

int dl_mkdir_p(const char *path)
{
    char buf[DL_PATH_MAX];
    if (snprintf(buf, sizeof buf, "%s", path) >= (int)sizeof buf) {
        errno = ENAMETOOLONG;
        return -1;
    }
    for (char *q = buf + 1; *q; q++) {
        if (*q != '/')
            continue;
        *q = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST)
            return -1;
        *q = '/';
    }
    return mkdir(buf, 0777) != 0 && errno != EEXIST ? -1 : 0;
}

dl_status dl_stage_open(dl_stage *s, const char *folder, dl_err *err)
{
    memset(s, 0, sizeof *s);
    if (strlen(folder) >= sizeof s->final - sizeof STAGE_MARK - TAIL_MAX - DL_STAGE_NAME_MAX - 2)
        return dl_fail(err, DL_EINVAL, "%s: the path is too long", folder);
    snprintf(s->final, sizeof s->final, "%s", folder);
    struct stat sb;
    s->created = stat(folder, &sb) != 0;
    errno = 0;
    if (dl_mkdir_p(folder) != 0 || stat(folder, &sb) != 0 || !S_ISDIR(sb.st_mode))
        return dl_fail(err, DL_EIO, "%s: cannot create the folder: %s", folder,
                       errno ? strerror(errno) : "not a folder");
    remove_dead(folder, STAGE_MARK, 1);
    snprintf(s->tmp, sizeof s->tmp, "%s/" STAGE_MARK "%ld-XXXXXX", folder, (long)getpid());
    if (create_remembered(s->tmp, 1, s) < 0) {
        int saved = errno;
        if (s->created)
            rmdir(folder);
        return dl_fail(err, DL_EIO, "%s: cannot write into the folder: %s", folder,
                       strerror(saved));
    }
    s->active = 1;
    return DL_OK;
}

const char *dl_stage_file(dl_stage *s, const char *name)
{
    if (!s->active || strchr(name, '/') || strlen(name) >= DL_STAGE_NAME_MAX || !name[0] ||
        strcmp(name, ".") == 0 || strcmp(name, "..") == 0)
        return NULL;
    int known = 0;
    for (int i = 0; i < s->n; i++)
        known |= strcmp(s->names[i], name) == 0;
    if (!known) {
        if (s->n >= DL_STAGE_MAX_FILES)
            return NULL;
        snprintf(s->names[s->n], sizeof s->names[0], "%s", name);
        s->n++; /* after the name: a signal handler sees only whole names */
    }
    /* fits: open() left room for a name of DL_STAGE_NAME_MAX */
    return snprintf(s->path, sizeof s->path, "%s/%s", s->tmp, name) < (int)sizeof s->path
               ? s->path
               : NULL;
}

/* A staged file into a target that is a symlink or a special file: copied
 * through dl_out, which writes it where it really is. */
static dl_status copy_through(const char *from, const char *to, dl_err *err)
{
    FILE *in = fopen(from, "rb");
    if (!in)
        return dl_fail(err, DL_EIO, "%s: %s", from, strerror(errno));
    dl_out o;
    dl_status st = dl_out_open(&o, to, err);
    if (st != DL_OK) {
        fclose(in);
        return st;
    }
    char buf[65536];
    size_t k;
    while ((k = fread(buf, 1, sizeof buf, in)) > 0)
        if (fwrite(buf, 1, k, o.fp) != k)
            break;
    int bad = ferror(in);
    fclose(in);
    if (bad) {
        dl_out_abort(&o);
        return dl_fail(err, DL_EIO, "%s: read error", from);
    }
    return dl_out_commit(&o, err);
}

dl_status dl_stage_commit(dl_stage *s, dl_err *err)
{
    if (!s->active)
        return DL_OK;
    char from[DL_PATH_MAX], to[DL_PATH_MAX];
    for (int i = 0; i < s->n; i++) {
        if (snprintf(from, sizeof from, "%s/%s", s->tmp, s->names[i]) >= (int)sizeof from ||
            snprintf(to, sizeof to, "%s/%s", s->final, s->names[i]) >= (int)sizeof to ||
            access(from, F_OK) != 0)
            continue; /* named but never written */
        struct stat sb;
        dl_status st = DL_OK;
        if (lstat(to, &sb) == 0 && !S_ISREG(sb.st_mode) && !S_ISDIR(sb.st_mode)) {
            st = copy_through(from, to, err);
            if (st == DL_OK)
                unlink(from);
        } else if (rename(from, to) != 0) {
            st = dl_fail(err, DL_EIO, "%s: cannot move into place: %s", to, strerror(errno));
        }
        if (st != DL_OK) {
            dl_stage_abort(s);
            return st;
        }
    }
    rmdir(s->tmp);
    s->active = 0;
    forget(NULL, s);
    return DL_OK;
}

void dl_stage_abort(dl_stage *s)
{
    if (!s->active)
        return;
    remove_stage_files(s);
    s->active = 0;
    forget(NULL, s);
}
