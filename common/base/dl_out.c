/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_out.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- temporary files removed on SIGINT/SIGTERM ------------------------ */

#define MAX_PENDING 32
static char pending[MAX_PENDING][1060];
static volatile sig_atomic_t pending_used[MAX_PENDING];

static void remember(const char *tmp)
{
    for (int i = 0; i < MAX_PENDING; i++)
        if (!pending_used[i]) {
            snprintf(pending[i], sizeof pending[i], "%s", tmp);
            pending_used[i] = 1;
            return;
        }
}

static void forget(const char *tmp)
{
    for (int i = 0; i < MAX_PENDING; i++)
        if (pending_used[i] && strcmp(pending[i], tmp) == 0)
            pending_used[i] = 0;
}

static void on_signal(int sig)
{
    /* unlink() is async-signal-safe; then die of the same signal. */
    for (int i = 0; i < MAX_PENDING; i++)
        if (pending_used[i])
            unlink(pending[i]);
    signal(sig, SIG_DFL);
    raise(sig);
}

void dl_out_cleanup_on_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

dl_status dl_out_open(dl_out *o, const char *path, dl_err *err)
{
    memset(o, 0, sizeof *o);
    if (strcmp(path, "-") == 0) {
        o->fp = stdout;
        o->is_stdout = 1;
        snprintf(o->path, sizeof o->path, "(standard output)");
        return DL_OK;
    }
    if (strlen(path) >= sizeof o->path)
        return dl_fail(err, DL_EINVAL, "%s: the path is too long", path);
    snprintf(o->path, sizeof o->path, "%s", path);
    snprintf(o->tmp, sizeof o->tmp, "%s.tmp.XXXXXX", path);
    int fd = mkstemp(o->tmp);
    if (fd < 0)
        return dl_fail(err, DL_EIO, "%s: cannot create a file there: %s", path, strerror(errno));
    /* mkstemp creates 0600; a data file should follow the umask like any other */
    mode_t mask = umask(0);
    umask(mask);
    fchmod(fd, 0666 & ~mask);
    remember(o->tmp);
    o->fp = fdopen(fd, "w");
    if (!o->fp) {
        forget(o->tmp);
        close(fd);
        unlink(o->tmp);
        return dl_fail(err, DL_EIO, "%s: %s", path, strerror(errno));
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
    int bad = fflush(o->fp) != 0 || ferror(o->fp) || fsync(fileno(o->fp)) != 0;
    int saved = errno;
    if (fclose(o->fp) != 0)
        bad = 1;
    o->fp = NULL;
    if (bad) {
        unlink(o->tmp);
        forget(o->tmp);
        return dl_fail(err, DL_EIO, "%s: write error: %s", o->path, strerror(saved));
    }
    if (rename(o->tmp, o->path) != 0) {
        saved = errno;
        unlink(o->tmp);
        forget(o->tmp);
        return dl_fail(err, DL_EIO, "%s: cannot rename into place: %s", o->path, strerror(saved));
    }
    forget(o->tmp);
    return DL_OK;
}

void dl_out_abort(dl_out *o)
{
    if (o->fp && !o->is_stdout) {
        fclose(o->fp);
        unlink(o->tmp);
        forget(o->tmp);
    }
    o->fp = NULL;
}
