/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_CKPT_H
#define DROPLAB_DL_CKPT_H

/* The checkpoint format.  A checkpoint of a job list (dl_jobs.h) is a folder
 * holding
 *   manifest  - what the jobs are (command, parameters, starts): text
 *               lines "key = value", written once, atomically (dl_out);
 *   jobs.log  - one frame per finished job, appended as jobs complete.
 * A frame is a header (magic, job, length, CRC-32 of all of it) and the
 * job's record.  A frame counts only when complete with its CRC: a write
 * cut by a kill (or a lost node's unflushed tail) is detected on open and
 * truncated, so the log is always a list of whole records, and a job is
 * either done or redone.  The log is fdatasync'ed at most once a second
 * (a killed process loses nothing; a lost node at most the last second).
 *
 * One writer at a time: the log is locked (flock) while open, and a second
 * run on the same folder is refused.  Not thread-safe: callers serialise. */

#include <stddef.h>

#include "dl_error.h"

typedef struct dl_ckpt dl_ckpt;

/* Opens (creating the folder and the manifest) or resumes the checkpoint
 * in `dir` for `n_jobs` jobs of at most `rec_max` bytes each.  An existing
 * manifest different from `manifest` is refused (DL_EINVAL) naming the
 * first differing line ("T_max: checkpoint 80, this run 100"). */
dl_status dl_ckpt_open(dl_ckpt **out, const char *dir, const char *manifest, size_t n_jobs,
                       size_t rec_max, dl_err *err);
/* Jobs done (whole frames found on open plus those put since). */
size_t dl_ckpt_done(const dl_ckpt *ck);
/* Jobs found in the log when it was opened. */
size_t dl_ckpt_resumed(const dl_ckpt *ck);
int dl_ckpt_has(const dl_ckpt *ck, size_t job);
/* Reads job's record into buf (rec_max bytes); *len its length. */
dl_status dl_ckpt_get(dl_ckpt *ck, size_t job, unsigned char *buf, size_t *len, dl_err *err);
/* Appends job's record (a job already there is not written again). */
dl_status dl_ckpt_put(dl_ckpt *ck, size_t job, const unsigned char *rec, size_t len,
                      dl_err *err);
/* Flushes to disk and closes; NULL is fine. */
void dl_ckpt_close(dl_ckpt *ck);

/* The manifest of an ensemble (dl_ens_run, dl_ckpt_manifest.c): one "key =
 * value" line for each thing its results depend on, so that a refusal names
 * the field (the command, the configuration, the first model's parameters,
 * each model's gamma, the starts), then a CRC-32 over every model in full
 * and every start.  Threads, output folders and progress are not in it.
 * Allocated text (free it); NULL when out of memory. */
struct dl_ens_config;
struct dl_model;
char *dl_ckpt_manifest(const struct dl_ens_config *c, const struct dl_model *models,
                       size_t n_models, const double *x0, size_t n_starts);

#endif
