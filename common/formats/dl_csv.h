/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_CSV_H
#define DROPLAB_DL_CSV_H

/* CSV schemas shared by several commands. */

#include <stdio.h>

#include "dl_params.h"
#include "dl_sim.h"

/* The impacts CSV (droplab simulate --impacts, droplab run): the header
 * lines after dl_write_header, and one row per event. */
void dl_write_impact_header(FILE *fp);
void dl_write_impact_row(FILE *fp, const dl_params *p, const dl_event *ev);

#endif
