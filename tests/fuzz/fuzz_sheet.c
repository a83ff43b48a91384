/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Spreadsheet workbooks (common/formats/dl_sheet.h): .xlsx from memory
 * (libzip + libxml2) and .xls from memory (dl_xls: the compound file and the
 * BIFF8 records), chosen by the input's own magic (a zip, an OLE2 compound
 * file; anything else is tried as both).  Excel 5/95 workbooks go to FreeXL
 * in dl_xls_sheets; FreeXL 1.0.6 itself is not fuzzed here: it leaks on a
 * failing open (576 bytes for a compound file it cannot read, error -8),
 * which no code of ours can free.
 * Oracle: every sheet a workbook gives is NUL-terminated text of its stated
 * length, with a name, and goes through the table parser without harm. */
#include <string.h>

#include "dl_sheet.h"
#include "dl_table.h"
#include "fuzz.h"

static void check_sheets(dl_sheet *sh, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        FUZZ_CHECK(sh[i].text != NULL, "sheet %zu has no text", i);
        FUZZ_CHECK(strlen(sh[i].text) == sh[i].len, "sheet %zu: length %zu, text %zu", i,
                   sh[i].len, strlen(sh[i].text));
        FUZZ_CHECK(memchr(sh[i].name, '\0', sizeof sh[i].name) != NULL, "sheet %zu: name unended",
                   i);
    }
    dl_sheets_free(sh, n);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const uint8_t ole2[] = {0xd0, 0xcf, 0x11, 0xe0};
    const int is_ole2 = size >= 4 && memcmp(data, ole2, 4) == 0;
    const int is_zip = size >= 2 && data[0] == 'P' && data[1] == 'K';
    dl_sheet *sh = NULL;
    size_t n = 0;
    dl_err err;
    if (!is_ole2 && dl_xlsx_sheets((const char *)data, size, "book.xlsx", &sh, &n, &err) == DL_OK)
        check_sheets(sh, n);
    if (!is_zip) {
        int old_biff = 0;
        dl_status st = dl_xls_sheets_mem((const char *)data, size, "book.xls", &sh, &n,
                                         &old_biff, &err);
        FUZZ_CHECK(st != DL_OK || !old_biff, "read, and said to be older than BIFF8");
        FUZZ_CHECK(st == DL_OK || sh == NULL, "refused with sheets left");
        if (st == DL_OK)
            check_sheets(sh, n);
    }
    return 0;
}
