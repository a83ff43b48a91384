/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_SHEET_H
#define DROPLAB_DL_SHEET_H

/* Spreadsheet workbooks (phyphox's "Excel" export: one sheet per sensor)
 * turned into delimited text, one tab-separated line per spreadsheet row
 * (text cells quoted, numbers as written), so that every workbook goes
 * through dl_table_parse like a CSV and its messages name the sheet and
 * the spreadsheet's row as the line.
 *
 *   - .xlsx (Office Open XML): read with libzip and libxml2 (the workbook,
 *     its relationships, the shared strings, each worksheet's cells).
 *     Debian 12's FreeXL (1.0.6) reads only .xls; freexl_open_xlsx came
 *     with FreeXL 2.0.
 *   - .xls (Excel 97-2003, BIFF8 in an OLE2 compound file): read from
 *     memory by dl_xls (FreeXL 1.0.6 refuses phyphox's own .xls, see
 *     dl_xls.h); older workbooks (Excel 5/95) through FreeXL, which opens
 *     files by path only. */

#include <stddef.h>

#include "dl_error.h"

typedef struct dl_sheet {
    char name[128]; /* the sheet's name */
    char *text;     /* tab-separated rendering, NUL-terminated */
    size_t len;
} dl_sheet;

/* The sheets of an .xlsx workbook in data[0..len) (a zip).  `name` stands
 * for the file in messages.  Entry point for fuzzing the .xlsx reader. */
dl_status dl_xlsx_sheets(const char *data, size_t len, const char *name, dl_sheet **sheets,
                         size_t *n, dl_err *err);

/* The sheets of an .xls workbook at path (BIFF8 by dl_xls, older through
 * FreeXL). */
dl_status dl_xls_sheets(const char *path, dl_sheet **sheets, size_t *n, dl_err *err);

/* The worksheets of a BIFF8 .xls workbook in data[0..len); `name` for
 * messages.  *old_biff is set (and DL_EINVAL returned) for a workbook older
 * than BIFF8, which only dl_xls_sheets (through FreeXL) reads.  Entry point
 * for fuzzing the .xls reader. */
dl_status dl_xls_sheets_mem(const char *data, size_t len, const char *name, dl_sheet **sheets,
                            size_t *n, int *old_biff, dl_err *err);

/* A zip archive in memory data[0..len) opened with libzip (read only; the
 * bytes must outlive *z, closed with zip_close).  `name` for messages. */
struct zip;
dl_status dl_zip_open_memory(const char *data, size_t len, const char *name, struct zip **z,
                             dl_err *err);

/* 1 if the zip in data[0..len) is an .xlsx workbook (holds xl/workbook.xml). */
int dl_zip_is_xlsx(const char *data, size_t len);

void dl_sheets_free(dl_sheet *sheets, size_t n);

#endif
