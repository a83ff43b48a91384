/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_TABLE_H
#define DROPLAB_DL_TABLE_H

/* Delimited text tables as the lab's tools export them (Tracker, trackpy,
 * phyphox, spreadsheets): parsed with libcsv one line at a time, so that
 * every cell keeps its source line and column for error messages.
 *
 * Layout understood: optional '#' comment lines and blank lines anywhere;
 * optional title lines (Tracker's track name) before the header; one header
 * row naming the columns; then data rows.  The header is the last text row
 * before the first row holding a number.  The delimiter (tab, ';', ',' or
 * space) is detected from the header and the first data row unless given,
 * and a decimal comma is detected when the delimiter is not a comma.
 * Numbers are parsed in the C locale whatever the process locale. */

#include <stdarg.h>
#include <stddef.h>

#include "dl_error.h"

typedef struct dl_table_opts {
    char delim;        /* '\t', ';', ',', ' ' or 0 = detect */
    int decimal_comma; /* 1 = ',' is the decimal point, 0 = '.', -1 = detect */
} dl_table_opts;

typedef struct dl_table {
    char name[256];     /* the file, for messages */
    size_t ncols, nrows;
    char **names;       /* ncols header names (trimmed, unquoted) */
    char **cells;       /* nrows * ncols, row-major; NULL for an empty cell */
    long *line;         /* 1-based source line of each row */
    long header_line;   /* 1-based line of the header */
    char title[256];    /* first non-empty cell of the title line before the header
                           (Tracker's track name), "" if none */
    char **group;       /* ncols: the title-line name over each column, carried right
                           until the next name (Tracker's track of a multi-track
                           export); NULL where none (a shared t column) or no title */
    size_t ngroups;     /* distinct names in group */
    char delim;         /* the delimiter used */
    int decimal_comma;  /* 1 if numbers use a decimal comma */
    size_t overfull;    /* rows with more cells than the header names (the cells past
                           the header dropped: a stray delimiter in the exporter) */
    size_t overfull_text; /* of those, rows whose dropped cells held text */
    long overfull_line; /* the first such row's line, 0 if none */
} dl_table;

/* Parses text[0..len) (need not be NUL-terminated).  `name` stands for the
 * file in messages.  Errors name the line (and column where one applies):
 * an empty file, a binary file, no header, no data rows, a row with fewer
 * cells than the header, a malformed quote.  Rows with more cells than the
 * header are kept with the extra cells dropped and counted (overfull):
 * Tracker writes a stray empty cell now and then; the caller says so.  The
 * first data row may end early (empty trailing cells without their
 * delimiters) only when the header ends with a delimiter of its own. */
dl_status dl_table_parse(const char *text, size_t len, const char *name,
                         const dl_table_opts *o, dl_table *t, dl_err *err);

/* What a file's first bytes say it is: reading a spreadsheet or a project
 * file as text gives nonsense errors, so readers dispatch on this. */
typedef enum dl_file_kind {
    DL_FILE_TEXT = 0,
    DL_FILE_ZIP,   /* PK\3\4: a phyphox zip, or an .xlsx (holds xl/workbook.xml) */
    DL_FILE_OLE2,  /* D0 CF 11 E0: Excel 97-2003 .xls (and other Office files) */
    DL_FILE_XML,   /* <?xml or <: a Tracker .trk project, or other XML */
    DL_FILE_SOUND, /* RIFF, RIFX, FORM, fLaC, OggS */
    DL_FILE_IMAGE, /* JPEG, PNG, GIF, TIFF: a video frame, not data */
    DL_FILE_BINARY /* a NUL byte in the first 4 KiB: some other binary file */
} dl_file_kind;
dl_file_kind dl_file_sniff(const char *data, size_t len);

/* Reads a whole file into memory (at most 256 MiB) for dl_table_parse. */
dl_status dl_read_file(const char *path, char **text, size_t *len, dl_err *err);

void dl_table_free(dl_table *t);

/* The cell (NULL if empty). */
static inline const char *dl_table_cell(const dl_table *t, size_t row, size_t col)
{
    return t->cells[row * t->ncols + col];
}

/* The number in a cell: *v = NaN for an empty cell or a "NaN" text (a
 * missing value, as Tracker and phyphox write them).  Any other text that
 * is not a whole finite number fails with "name:LINE: column C ('NAME'):
 * 'TEXT' is not a number". */
dl_status dl_table_number(const dl_table *t, size_t row, size_t col, double *v, dl_err *err);

/* Parses one number with the table's decimal point; 0 on success. */
int dl_table_parse_number(const char *text, int decimal_comma, double *v);

/* Half a unit of the last digit written in a number ("0.033" -> 0.0005,
 * "1.25E-2" -> 0.005e-2, "3" -> 0.5): how far the exporter's rounding may
 * have moved it.  0 for text that is not a number. */
double dl_number_rounding(const char *text, int decimal_comma);

/* A printable name of a delimiter ("tab", "semicolon", ...). */
const char *dl_delim_name(char d);

/* Fails when another column has the same header name as column col (a
 * two-track Tracker export "t x y x y", a CSV "t,z,z"): taking the first
 * would silently mix or drop a track.  col < 0 passes. */
dl_status dl_table_unique(const dl_table *t, long col, dl_err *err);

/* The median of the n - 1 steps t[i] - t[i-1] (the frame or sample
 * period, robust to a few gaps), s or whatever unit t is in.  Fails on
 * n < 2 and when out of memory; never returns NaN for finite t. */
dl_status dl_median_step(const double *t, size_t n, double *step, dl_err *err);

/* A growing NUL-terminated text: the tables other readers (a workbook, a
 * Tracker project) build for dl_table_parse.  oom is set, and the text
 * left as it was, when memory runs out. */
typedef struct dl_strbuf {
    char *s;
    size_t n, cap;
    int oom;
} dl_strbuf;
void dl_strbuf_put(dl_strbuf *b, const char *p, size_t len);
void dl_strbuf_printf(dl_strbuf *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Appends printf-formatted text to the NUL-terminated buf of size bytes,
 * truncating (never overflowing) when full: the notes, "how it was read"
 * and verdict texts of the lab commands. */
void dl_appendf(char *buf, size_t size, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
void dl_vappendf(char *buf, size_t size, const char *fmt, va_list ap)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 0)))
#endif
    ;

#endif
