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
    char title[256];    /* first title line before the header, "" if none */
    char delim;         /* the delimiter used */
    int decimal_comma;  /* 1 if numbers use a decimal comma */
} dl_table;

/* Parses text[0..len) (need not be NUL-terminated).  `name` stands for the
 * file in messages.  Errors name the line (and column where one applies):
 * an empty file, no header, no data rows, a row with fewer or more cells
 * than the header, a malformed quote. */
dl_status dl_table_parse(const char *text, size_t len, const char *name,
                         const dl_table_opts *o, dl_table *t, dl_err *err);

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
