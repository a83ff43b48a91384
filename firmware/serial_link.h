/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_SERIAL_LINK_H
#define DROPLAB_SERIAL_LINK_H

/* shaker --serial PORT: the host end of a shaker board's console
 * (firmware/mcu, protocol in firmware/mcu/link.h).  The board renders the
 * drive; the host sends the lab file's calibration and limit (with a
 * checksum), then the console's commands, one line at a time, each
 * waiting for its reply. */

#include "dl_params.h"

typedef struct shk_serial_opts {
    const char *gamma, *level, *ramp, *duration, *script; /* as given, or NULL */
} shk_serial_opts;

/* Runs a session; returns the exit status (0 done, 1 a refused line, a
 * board or port error, 2 a usage error). */
int shk_serial_run(const char *port, const dl_params *p, const shk_serial_opts *o);

#endif
