/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_LAB_H
#define DROPLAB_DL_LAB_H

/* Lab files: INI text that overrides any dl_params field, e.g.
 *
 *     [bath]
 *     gamma_ratio = 1.03
 *     [shaker]
 *     level_at_threshold = 0.21
 *
 * The host tool and the shaker read them with this one parser, so that the
 * simulated and the driven experiment cannot diverge.  Sections and keys are
 * those of the dl_field registry (droplab params --keys lists them). */

#include "dl_params.h"

/* Applies the file on top of *p (which the caller has filled, usually with
 * dl_params_default()), then validates the result.  On error *p is left
 * unchanged and err names the file, line, section, key and allowed range. */
dl_status dl_lab_load(const char *path, dl_params *p, dl_err *err);

/* The same for text in memory; `name` stands for the file in messages. */
dl_status dl_lab_load_string(const char *text, const char *name, dl_params *p,
                             dl_err *err);

/* Sets one key in a lab file in place: `value` is validated through the
 * registry (and the whole resulting file through dl_lab_load's checks),
 * then the file is rewritten atomically (temporary file + rename), keeping
 * every comment and other line as it was.  An existing `key = value` line in
 * the section is replaced; an absent key is added at the end of its section,
 * an absent section at the end of the file; a missing file is created.  On
 * error the file is untouched.  Not thread-safe for one path. */
dl_status dl_lab_update(const char *path, const char *section, const char *key,
                        const char *value, dl_err *err);

#endif
