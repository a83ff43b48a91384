/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_MCU_LINK_H
#define DROPLAB_MCU_LINK_H

/* The serial link's one message of its own, shared by the board
 * (firmware/mcu/app.c) and the host (firmware/serial_link.c): the lab
 * file's calibration and limit, sent with a checksum so that a corrupted
 * line is refused, never half-applied:
 *
 *   lab shaker.level_at_threshold=0.25 shaker.max_level=0.5 ... crc=1a2b3c4d
 *
 * crc is the CRC-32 (IEEE 802.3, as zlib's) of every byte before " crc=".
 * Every other line is the shaker console's own language (shk_cmd.h).
 * Replies, one final line per command: "ok ..." or "error: ...";
 * "# ..." lines are help text, "event ..." lines are unsolicited.
 * A byte 0x03 (Ctrl-C) anywhere is a break: the board ramps down at once
 * (a second one: in 50 ms), drops the line it holds and cancels a wait. */

#include <stddef.h>
#include <stdint.h>

#include "dl_error.h"
#include "dl_params.h"

#define SHK_LINK_BREAK 0x03
/* A lab line may be longer than a console line (SHK_LINE_MAX). */
#define SHK_LINK_LINE_MAX 383

uint32_t shk_link_crc32(const char *s, size_t n);

/* The fields sent: the calibration, the limit and the frequency. */
extern const char *const shk_link_fields[];

/* Formats the lab line for p into buf (no newline); its length, or 0 if
 * it does not fit. */
size_t shk_link_lab_line(const dl_params *p, char *buf, size_t n);

/* Parses a lab line into *p (from the defaults, each value range-checked
 * by the parameter registry); on a bad checksum, an unknown key or a value
 * out of range returns DL_EINVAL naming it, and *p is untouched. */
dl_status shk_link_lab_parse(const char *line, dl_params *p, uint32_t *crc, dl_err *err);

#endif
