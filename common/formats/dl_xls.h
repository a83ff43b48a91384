/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_XLS_H
#define DROPLAB_DL_XLS_H

/* Excel 97-2003 workbooks (.xls) from memory: the OLE2 compound file
 * (header, FAT with its DIFAT, directory, mini stream) around the
 * "Workbook" stream, and the BIFF8 records of that stream that carry
 * values: BOF, BOUNDSHEET, SST + CONTINUE, LABELSST, LABEL, RSTRING,
 * NUMBER, RK, MULRK, BOOLERR, FORMULA (+ STRING), EOF.  Formatting,
 * formulas' expressions, charts and macros are skipped.
 *
 * Why not FreeXL alone: FreeXL 1.0.6 (Debian 12) opens phyphox's own .xls
 * export with FREEXL_OK and no handle.  That file is a valid workbook; what
 * FreeXL trips on is an empty string (zero characters) in the shared-string
 * table (phyphox writes one for a device property with no value): with that
 * one string removed FreeXL opens the file.  Workbooks older than BIFF8
 * (Excel 5/95) are not read here: dl_xls_read says so (*old_biff) and the
 * caller may hand them to FreeXL, which reads BIFF2-5.
 *
 * Every offset, length and count in the file is checked against the bytes
 * there are; every sector chain is bounded by the number of sectors (a
 * longer chain has a cycle) and stops at the stream's stated size. */

#include <stddef.h>

#include "dl_error.h"

/* Where the cells go: sheet() when a worksheet starts (its name, UTF-8),
 * cell() for each value (rows and columns from 0; text in UTF-8 with
 * is_text 1, a number written so that it reads back to the same double with
 * is_text 0), sheet_end() when the worksheet is over.  A callback returning
 * non-zero stops the reading with DL_ENOMEM (the sink's only failure). */
typedef struct dl_xls_sink {
    void *ctx;
    int (*sheet)(void *ctx, const char *name);
    int (*cell)(void *ctx, unsigned row, unsigned col, const char *text, int is_text);
    int (*sheet_end)(void *ctx);
} dl_xls_sink;

/* Reads the workbook in data[0..len); `name` stands for the file in
 * messages.  Only worksheets are given (chart and macro sheets are not).
 * When the workbook is a valid compound file whose Workbook/Book stream is
 * older than BIFF8, returns DL_EINVAL with *old_biff = 1 (else 0). */
dl_status dl_xls_read(const unsigned char *data, size_t len, const char *name,
                      const dl_xls_sink *sink, int *old_biff, dl_err *err);

#endif
