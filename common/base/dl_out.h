/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_OUT_H
#define DROPLAB_DL_OUT_H

/* Outputs that are never half-written, the one mechanism of the project
 * (droplab and the shaker):
 *  - a file (dl_out): data goes to a temporary file beside the target,
 *    renamed over it only by dl_out_commit();
 *  - a staging folder (dl_stage): the files of one run are written into a
 *    temporary folder inside the target folder and moved into place
 *    together by dl_stage_commit().
 * Both are registered in one pending table that one signal handler
 * (dl_out_cleanup_on_signals) empties on every catchable terminating
 * signal.  After SIGKILL (or a crash) nothing can clean up: temporaries
 * carry their process id in their name, and the next open of the same
 * output (the same file, or a staging folder in the same folder) removes
 * those of processes that no longer exist (kill(pid, 0) fails with ESRCH).
 *
 * What is not a regular file is written where it is:
 *  - "-" is standard output;
 *  - a FIFO, a device node or a socket is written directly (a temporary
 *    and a rename would replace /dev/null by a regular file, or leave a
 *    FIFO's reader waiting forever);
 *  - a symbolic link is followed (chains included): the file it points to
 *    is updated where it really is, and the link stays a link.
 *
 * Names: the temporary's name fits the file system's limit on a name
 * (NAME_MAX): a legal name of the target is never refused because of it.
 * Not thread-safe: open and commit outputs from one thread. */

#include <stdio.h>

#include "dl_error.h"

/* Longest path handled, bytes with the terminator (Linux's PATH_MAX; a
 * constant of its own so that the struct is the same with or without the
 * POSIX headers' feature macros). */
#define DL_PATH_MAX 4096

typedef struct dl_out {
    FILE *fp;
    char path[DL_PATH_MAX]; /* the file really written (a symlink resolved) */
    char tmp[DL_PATH_MAX];  /* the temporary beside it ("" when written directly) */
    int is_stdout;
    int direct;          /* a FIFO, device or socket: written in place */
} dl_out;

dl_status dl_out_open(dl_out *o, const char *path, dl_err *err);
/* Flushes, checks for write errors, fsyncs and renames; on failure removes
 * the temporary file. */
dl_status dl_out_commit(dl_out *o, dl_err *err);
/* Discards the temporary file (no-op for stdout or an unopened dl_out; a
 * file written directly is closed). */
void dl_out_abort(dl_out *o);

/* ---- staging folders ------------------------------------------------------ */

#define DL_STAGE_MAX_FILES 48
#define DL_STAGE_NAME_MAX 64

/* Registered by address while open: do not copy an open dl_stage. */
typedef struct dl_stage {
    char final[DL_PATH_MAX]; /* the target folder */
    char tmp[DL_PATH_MAX];   /* the staging folder inside it */
    char path[DL_PATH_MAX];  /* scratch for dl_stage_file */
    char names[DL_STAGE_MAX_FILES][DL_STAGE_NAME_MAX];
    volatile int n;       /* names recorded (read by the signal handler) */
    int active;
    int created;          /* the target folder did not exist before this run */
} dl_stage;

/* Creates the folder (and its parents) if needed and a staging folder in
 * it; removes the staging folders that dead processes left there. */
dl_status dl_stage_open(dl_stage *s, const char *folder, dl_err *err);
/* The staging path of `name` (valid until the next call); the name is
 * recorded, so that commit moves it and a signal removes it.  NULL when
 * the name is not a plain file name (a '/', too long) or the table is full. */
const char *dl_stage_file(dl_stage *s, const char *name);
/* Moves every staged file into the folder (a symlink or special file there
 * is written where it really is, as dl_out does), removes the staging
 * folder.  On failure the files not yet moved are removed. */
dl_status dl_stage_commit(dl_stage *s, dl_err *err);
/* Removes the staged files and the staging folder, and the target folder
 * if this run made it and it is empty. */
void dl_stage_abort(dl_stage *s);

/* Creates a folder and its parents (mkdir -p); 0 or -1 with errno. */
int dl_mkdir_p(const char *path);

/* Installs the one handler (call once from a program's main) on every
 * catchable signal whose default is to terminate: INT, TERM, HUP, PIPE,
 * QUIT, USR1, USR2, ALRM, VTALRM, PROF, XCPU, XFSZ.  It removes the
 * temporaries of every pending file and staging folder, then the process
 * dies of the same signal.  A signal ignored at start (nohup) stays
 * ignored.  A program with its own handler for some of them (the shaker
 * ramps down on INT, TERM and HUP) installs it afterwards and commits or
 * aborts its outputs itself.  The program-error signals (SEGV, BUS, FPE,
 * ILL, ABRT) are left to the default and to sanitizers: what a crash
 * leaves, the next run of the same output removes. */
void dl_out_cleanup_on_signals(void);

#endif
