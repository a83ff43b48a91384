/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_table.h"

#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>

#include <csv.h>
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dl_text.h"

/* One source line split into cells. */
typedef struct row {
    char **f;
    size_t n, cap;
    int oom;
} row;

typedef struct src_line {
    const char *s;
    size_t len;
    long no; /* 1-based */
} src_line;

static void row_clear(row *r)
{
    for (size_t i = 0; i < r->n; i++)
        free(r->f[i]);
    r->n = 0;
}

static void row_free(row *r)
{
    row_clear(r);
    free(r->f);
    memset(r, 0, sizeof *r);
}

static void on_field(void *s, size_t len, void *data)
{
    row *r = data;
    if (r->n == r->cap) {
        size_t cap = r->cap ? 2 * r->cap : 16;
        char **f = realloc(r->f, cap * sizeof *f);
        if (!f) {
            r->oom = 1;
            return;
        }
        r->f = f;
        r->cap = cap;
    }
    char *cell = NULL;
    if (s) {
        /* libcsv trims unquoted blanks; a cell of blanks only is empty. */
        const char *b = s;
        while (len > 0 && isspace((unsigned char)b[len - 1]))
            len--;
        while (len > 0 && isspace((unsigned char)*b)) {
            b++;
            len--;
        }
        if (len > 0) {
            cell = malloc(len + 1);
            if (!cell) {
                r->oom = 1;
                return;
            }
            memcpy(cell, b, len);
            cell[len] = '\0';
        }
    }
    r->f[r->n++] = cell;
}

static void on_row(int c, void *data)
{
    (void)c;
    (void)data;
}

/* With a space or tab delimiter that character must not be trimmed as
 * blank padding, or every cell would merge with the next. */
static int blank_not_space(unsigned char c) { return c == '\t'; }
static int blank_not_tab(unsigned char c) { return c == ' '; }

/* Splits one line (no line terminator) with libcsv in strict mode. */
static dl_status split(const src_line *L, char delim, const char *name, row *r, dl_err *err)
{
    row_clear(r);
    struct csv_parser p;
    if (csv_init(&p, CSV_STRICT | CSV_STRICT_FINI | CSV_APPEND_NULL | CSV_EMPTY_IS_NULL) != 0)
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
    csv_set_delim(&p, (unsigned char)delim);
    if (delim == ' ')
        csv_set_space_func(&p, blank_not_space);
    else if (delim == '\t')
        csv_set_space_func(&p, blank_not_tab);
    size_t used = csv_parse(&p, L->s, L->len, on_field, on_row, r);
    int bad = used != L->len;
    if (!bad && csv_fini(&p, on_field, on_row, r) != 0)
        bad = 1;
    int code = csv_error(&p);
    csv_free(&p);
    if (r->oom)
        return dl_fail(err, DL_ENOMEM, "%s:%ld: out of memory", name, L->no);
    if (bad)
        return dl_fail(err, DL_EINVAL, "%s:%ld: malformed line (%s): a quote that is not closed "
                       "or text after a closing quote",
                       name, L->no, csv_strerror(code));
    return DL_OK;
}

const char *dl_delim_name(char d)
{
    switch (d) {
    case '\t': return "tab";
    case ';': return "semicolon";
    case ',': return "comma";
    case ' ': return "space";
    default: return "custom";
    }
}

int dl_table_parse_number(const char *text, int decimal_comma, double *v)
{
    char buf[96];
    size_t n = strlen(text);
    if (n == 0 || n >= sizeof buf)
        return 1;
    memcpy(buf, text, n + 1);
    if (decimal_comma)
        for (char *c = buf; *c; c++)
            if (*c == ',')
                *c = '.';
    /* strtod in the C locale whatever setlocale() did (the decimal comma
     * was mapped above); reject hex and infinities, which no exporter
     * writes. */
    if (strchr(buf, 'x') || strchr(buf, 'X'))
        return 1;
    char *end;
    errno = 0;
    dl_locale old = dl_c_locale_push();
    double x = strtod(buf, &end);
    dl_c_locale_pop(old);
    if (end == buf || errno == ERANGE)
        return 1;
    while (isspace((unsigned char)*end))
        end++;
    if (*end != '\0' || !isfinite(x))
        return 1;
    *v = x;
    return 0;
}

static int is_nan_text(const char *s)
{
    return strcmp(s, "NaN") == 0 || strcmp(s, "nan") == 0 || strcmp(s, "NAN") == 0;
}

/* A cell that reads as a number with either decimal point (or a missing
 * value marker), used to find where the data begin. */
static int numberish(const char *s)
{
    double v;
    return s && (is_nan_text(s) || dl_table_parse_number(s, 0, &v) == 0 ||
                 dl_table_parse_number(s, 1, &v) == 0);
}

static int row_has_number(const row *r)
{
    for (size_t i = 0; i < r->n; i++)
        if (numberish(r->f[i]))
            return 1;
    return 0;
}

/* Cells in the row ignoring empty trailing ones (a trailing delimiter). */
static size_t row_width(const row *r)
{
    size_t n = r->n;
    while (n > 0 && r->f[n - 1] == NULL)
        n--;
    return n;
}

static dl_status collect_lines(const char *text, size_t len, src_line **out, size_t *count,
                               dl_err *err, const char *name)
{
    size_t cap = 256, n = 0;
    src_line *v = malloc(cap * sizeof *v);
    if (!v)
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
    size_t i = 0;
    long no = 0;
    if (len >= 3 && memcmp(text, "\xEF\xBB\xBF", 3) == 0) /* a UTF-8 byte order mark */
        i = 3;
    while (i < len) {
        size_t j = i;
        while (j < len && text[j] != '\n' && text[j] != '\r')
            j++;
        no++;
        const char *s = text + i;
        size_t l = j - i;
        if (memchr(s, '\0', l)) {
            free(v);
            return dl_fail(err, DL_EINVAL, "%s:%ld: a NUL byte: this is not a text file", name, no);
        }
        size_t k = 0;
        while (k < l && (s[k] == ' ' || s[k] == '\t'))
            k++;
        int blank = k == l;
        int comment = !blank && s[k] == '#';
        if (!blank && !comment) {
            if (n == cap) {
                cap *= 2;
                src_line *nv = realloc(v, cap * sizeof *nv);
                if (!nv) {
                    free(v);
                    return dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
                }
                v = nv;
            }
            v[n].s = s;
            v[n].len = l;
            v[n].no = no;
            n++;
        }
        /* \r\n, \n or a lone \r end a line */
        if (j < len && text[j] == '\r' && j + 1 < len && text[j + 1] == '\n')
            j++;
        i = j + 1;
    }
    *out = v;
    *count = n;
    return DL_OK;
}

/* Delimiter d splits the header and a data row alike: the header names at
 * least 2 columns and the data row has a cell for each, its last ones
 * possibly empty (Tracker leaves the velocities of the first frames empty
 * and ends the header with a delimiter). */
static int splits_alike(size_t width, size_t dwidth, size_t dcells)
{
    return width >= 2 && dwidth <= width && dcells >= width && dwidth >= 1;
}

/* Header index for delimiter d: the last row before the first numeric one
 * among the first few lines; -1 if none.  *width is the header's width
 * (trailing empty cells dropped); *data_width and *data_cells those of the
 * first data row, or of the first of the next two that splits like the
 * header (one malformed first row, a stray cell, must not hide the
 * delimiter). */
static long find_header(const src_line *L, size_t n, char d, const char *name, size_t *width,
                        size_t *data_width, size_t *data_cells)
{
    row r = {0};
    long header = -1;
    int found = 0;
    size_t lim = n < 64 ? n : 64;
    dl_err e;
    for (size_t i = 0; i < lim; i++) {
        if (split(&L[i], d, name, &r, &e) != DL_OK) {
            /* A malformed row after a header: let the full parse report
             * it with its line rather than fail the detection. */
            if (header >= 0) {
                *data_width = *data_cells = *width;
                found = 1;
            }
            break;
        }
        if (row_has_number(&r)) {
            *data_width = row_width(&r);
            *data_cells = r.n;
            found = 1;
            for (size_t j = i + 1; j < i + 3 && j < n && header >= 0 &&
                                   !splits_alike(*width, *data_width, *data_cells);
                 j++)
                if (split(&L[j], d, name, &r, &e) == DL_OK && row_has_number(&r) &&
                    splits_alike(*width, row_width(&r), r.n)) {
                    *data_width = row_width(&r);
                    *data_cells = r.n;
                }
            break;
        }
        header = (long)i;
        *width = row_width(&r);
    }
    if (!found)
        header = -1; /* no data row among the first lines */
    row_free(&r);
    return header;
}

void dl_table_free(dl_table *t)
{
    if (t->group)
        for (size_t i = 0; i < t->ncols; i++)
            free(t->group[i]);
    free(t->group);
    if (t->names)
        for (size_t i = 0; i < t->ncols; i++)
            free(t->names[i]);
    if (t->cells)
        for (size_t i = 0; i < t->nrows * t->ncols; i++)
            free(t->cells[i]);
    free(t->names);
    free(t->cells);
    free(t->line);
    memset(t, 0, sizeof *t);
}

dl_file_kind dl_file_sniff(const char *data, size_t len)
{
    const unsigned char *u = (const unsigned char *)data;
    if (len >= 4 && memcmp(u, "PK\x03\x04", 4) == 0)
        return DL_FILE_ZIP;
    if (len >= 8 && memcmp(u, "\xD0\xCF\x11\xE0\xA1\xB1\x1A\xE1", 8) == 0)
        return DL_FILE_OLE2;
    if ((len >= 3 && memcmp(u, "\xFF\xD8\xFF", 3) == 0) ||
        (len >= 8 && memcmp(u, "\x89PNG\r\n\x1a\n", 8) == 0) ||
        (len >= 6 && (memcmp(u, "GIF87a", 6) == 0 || memcmp(u, "GIF89a", 6) == 0)) ||
        (len >= 4 && (memcmp(u, "II*\0", 4) == 0 || memcmp(u, "MM\0*", 4) == 0)))
        return DL_FILE_IMAGE;
    if (len >= 4 && (memcmp(u, "RIFF", 4) == 0 || memcmp(u, "RIFX", 4) == 0 ||
                     memcmp(u, "FORM", 4) == 0 || memcmp(u, "fLaC", 4) == 0 ||
                     memcmp(u, "OggS", 4) == 0))
        return DL_FILE_SOUND;
    size_t i = len >= 3 && memcmp(u, "\xEF\xBB\xBF", 3) == 0 ? 3 : 0;
    while (i < len && isspace(u[i]))
        i++;
    if (i + 1 < len && u[i] == '<' && (u[i + 1] == '?' || isalpha(u[i + 1])))
        return DL_FILE_XML;
    if (memchr(data, '\0', len < 4096 ? len : 4096))
        return DL_FILE_BINARY;
    return DL_FILE_TEXT;
}

/* What a non-text file is, for the refusal of a text reader. */
static const char *kind_text(dl_file_kind k)
{
    switch (k) {
    case DL_FILE_ZIP: return "a zip archive (a phyphox zip export or an .xlsx workbook)";
    case DL_FILE_OLE2: return "an Excel 97-2003 workbook (.xls) or another Office file";
    case DL_FILE_XML: return "an XML file (a Tracker .trk project?)";
    case DL_FILE_SOUND: return "a sound file";
    case DL_FILE_IMAGE: return "an image (a video frame?): track it first (Tracker, trackpy)";
    default: return "a binary file";
    }
}

double dl_number_rounding(const char *text, int decimal_comma)
{
    double v;
    if (!text || dl_table_parse_number(text, decimal_comma, &v) != 0)
        return 0.0;
    const char point = decimal_comma ? ',' : '.';
    const char *p = text;
    long decimals = 0, expo = 0;
    int in_frac = 0;
    for (; *p && *p != 'e' && *p != 'E'; p++) {
        if (*p == point)
            in_frac = 1;
        else if (in_frac && isdigit((unsigned char)*p))
            decimals++;
    }
    if (*p == 'e' || *p == 'E')
        expo = strtol(p + 1, NULL, 10);
    if (expo > 300 || expo < -300 || decimals > 300)
        return 0.0;
    return 0.5 * pow(10.0, (double)(expo - decimals));
}

static const char delim_candidates[] = {'\t', ';', ',', ' '};

/* The delimiter given: the header row found with it, or the refusal (naming
 * the delimiter the file seems to use instead, when one splits it). */
static dl_status header_with_delim(const src_line *L, size_t n, char delim, const char *name,
                                   long *h_out, size_t *width_out, dl_err *err)
{
    size_t width = 0, dwidth = 0, dcells = 0;
    long h = find_header(L, n, delim, name, &width, &dwidth, &dcells);
    if (h >= 0 && splits_alike(width, dwidth, dcells)) {
        *h_out = h;
        *width_out = width;
        return DL_OK;
    }
    char seems = 0;
    long at = h >= 0 ? L[h].no : L[0].no;
    for (size_t c = 0; c < sizeof delim_candidates && !seems; c++) {
        size_t w2 = 0, d2 = 0, c2 = 0;
        long h2 = find_header(L, n, delim_candidates[c], name, &w2, &d2, &c2);
        if (h2 >= 0 && splits_alike(w2, d2, c2) && delim_candidates[c] != delim) {
            seems = delim_candidates[c];
            at = L[h2].no; /* the header line as the file's delimiter finds it */
        }
    }
    if (seems && seems != delim)
        return dl_fail(err, DL_EINVAL,
                       "%s:%ld: with the %s delimiter the header and the first data row "
                       "do not split into the same columns (%zu and %zu); the file seems "
                       "to use the %s delimiter",
                       name, at, dl_delim_name(delim), width, dwidth, dl_delim_name(seems));
    return dl_fail(err, DL_EINVAL,
                   "%s:%ld: with the %s delimiter the header has %zu column(s) and the "
                   "first data row %zu: need a header naming at least 2 columns",
                   name, at, dl_delim_name(delim), width, dwidth);
}

/* No delimiter splits the file: why, as precisely as the first lines tell
 * (YOLO annotations, numbers with no header, no numbers at all). */
static dl_status no_delim_refusal(const src_line *L, size_t n, const char *name, dl_err *err)
{
    long first = L[0].no;
    int any_number = 0;
    row r = {0};
    dl_err e;
    for (size_t i = 0; i < n && i < 64; i++)
        if (split(&L[i], ',', name, &r, &e) == DL_OK && row_has_number(&r))
            any_number = 1;
    int numbers_first = 0;
    for (size_t c0 = 0; c0 < sizeof delim_candidates && !numbers_first; c0++) {
        if (split(&L[0], delim_candidates[c0], name, &r, &e) != DL_OK || row_width(&r) < 2)
            continue;
        numbers_first = 1;
        for (size_t c = 0; c < r.n; c++)
            if (r.f[c] && !numberish(r.f[c]))
                numbers_first = 0;
    }
    /* YOLO annotations: "class xc yc w h", an integer class and
     * four fractions of the image */
    int yolo = 0;
    if (numbers_first && split(&L[0], ' ', name, &r, &e) == DL_OK && r.n == 5) {
        double v[5];
        yolo = 1;
        for (size_t c = 0; c < 5 && yolo; c++)
            yolo = r.f[c] && dl_table_parse_number(r.f[c], 0, &v[c]) == 0 &&
                   (c == 0 ? v[0] == floor(v[0]) && v[0] >= 0 : v[c] >= 0 && v[c] <= 1);
    }
    row_free(&r);
    if (yolo)
        return dl_fail(err, DL_EINVAL,
                       "%s:%ld: YOLO annotations (class, box centre and size as "
                       "fractions of the image), one file per video frame: not a track; "
                       "give droplab a track over time (Tracker's export, trackpy's CSV)",
                       name, first);
    if (numbers_first)
        return dl_fail(err, DL_EINVAL,
                       "%s:%ld: the file starts with numbers: no header line names the "
                       "columns, so none can be told from another (t from x); export "
                       "again with the column names (Tracker: File > Export > Data "
                       "writes them), or add a header line such as 't x y'",
                       name, first);
    if (!any_number)
        return dl_fail(err, DL_EINVAL,
                       "%s:%ld: no row of numbers found: expected a header line naming "
                       "the columns, then rows of numbers",
                       name, first);
    return dl_fail(err, DL_EINVAL,
                   "%s:%ld: cannot find the delimiter: no tab, semicolon, comma or space "
                   "splits the header and the first data row into the same columns "
                   "(at least 2); give it with --delimiter",
                   name, first);
}

/* The delimiter (given in o, else the first candidate that splits the
 * header and the first data row alike), the header's line and width. */
static dl_status find_layout(const src_line *L, size_t n, const char *name,
                             const dl_table_opts *o, char *delim_out, long *h, size_t *width,
                             dl_err *err)
{
    char delim = o ? o->delim : 0;
    if (delim) {
        *delim_out = delim;
        return header_with_delim(L, n, delim, name, h, width, err);
    }
    for (size_t c = 0; c < sizeof delim_candidates; c++) {
        size_t w2 = 0, d2 = 0, c2 = 0;
        long h2 = find_header(L, n, delim_candidates[c], name, &w2, &d2, &c2);
        if (h2 >= 0 && splits_alike(w2, d2, c2)) {
            *delim_out = delim_candidates[c];
            *h = h2;
            *width = w2;
            return DL_OK;
        }
    }
    return no_delim_refusal(L, n, name, err);
}

/* The title line right above the header (line h - 1) names the track(s):
 * the first non-empty cell is the title; each name covers its column and
 * those to its right up to the next name. */
static dl_status read_groups(dl_table *t, const src_line *title, row *r, const char *name,
                             dl_err *err)
{
    dl_status st = split(title, t->delim, name, r, err);
    if (st != DL_OK)
        return st;
    const char *cur = NULL;
    for (size_t c = 0; c < r->n; c++) {
        if (r->f[c] && !t->title[0])
            snprintf(t->title, sizeof t->title, "%s", r->f[c]);
        if (r->f[c]) {
            cur = r->f[c];
            t->ngroups++;
        }
        if (c < t->ncols && cur && !(t->group[c] = strdup(cur)))
            return dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
    }
    for (size_t c = r->n; c < t->ncols && cur; c++)
        if (!(t->group[c] = strdup(cur)))
            return dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
    return DL_OK;
}

/* The header's names (L[h]) and the rows after it into t. */
static dl_status read_cells(dl_table *t, const src_line *L, size_t n, long h, row *r,
                            const char *name, dl_err *err)
{
    const size_t width = t->ncols;
    const char delim = t->delim;
    dl_status st = split(&L[h], delim, name, r, err);
    if (st != DL_OK)
        return st;
    t->header_line = L[h].no;
    t->names = calloc(width, sizeof *t->names);
    size_t nrows = n - (size_t)h - 1;
    t->cells = calloc(nrows * width + 1, sizeof *t->cells);
    t->line = calloc(nrows + 1, sizeof *t->line);
    if (!t->names || !t->cells || !t->line)
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
    for (size_t c = 0; c < width; c++) {
        /* An unnamed column (pandas writes its index under an empty name)
         * gets "" so that lookups by name skip it. */
        t->names[c] = r->f[c] ? r->f[c] : calloc(1, 1);
        r->f[c] = NULL;
        if (!t->names[c])
            return dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
    }
    for (size_t i = 0; i < nrows; i++) {
        const src_line *l = &L[(size_t)h + 1 + i];
        if ((st = split(l, delim, name, r, err)) != DL_OK)
            return st;
        size_t w = row_width(r);
        if (r->n < width)
            return dl_fail(err, DL_EINVAL,
                           "%s:%ld: %zu cell(s) where the header (line %ld) names %zu: a "
                           "truncated line, or not %s delimited",
                           name, l->no, r->n, t->header_line, width, dl_delim_name(delim));
        if (r->n > width) {
            /* Cells past the header: no column to put them in.  Dropped and
             * counted, so that the reader can say so (a stray delimiter). */
            if (t->overfull++ == 0)
                t->overfull_line = l->no;
            if (w > width)
                t->overfull_text++;
        }
        for (size_t c = 0; c < width; c++) {
            t->cells[i * width + c] = r->f[c];
            r->f[c] = NULL;
        }
        t->line[i] = l->no;
        t->nrows = i + 1;
    }
    return DL_OK;
}

/* Decimal comma: as the options say, else when a cell of the first 200
 * rows reads as a number with one (only possible when the comma is not the
 * delimiter). */
static void find_decimal_comma(dl_table *t, const dl_table_opts *o)
{
    if (o && o->decimal_comma >= 0) {
        t->decimal_comma = o->decimal_comma;
    } else if (t->delim != ',') {
        size_t lim = t->nrows < 200 ? t->nrows : 200;
        for (size_t i = 0; i < lim * t->ncols && !t->decimal_comma; i++) {
            const char *s = t->cells[i];
            double v;
            if (s && strchr(s, ',') && dl_table_parse_number(s, 1, &v) == 0)
                t->decimal_comma = 1;
        }
    }
}

dl_status dl_table_parse(const char *text, size_t len, const char *name,
                         const dl_table_opts *o, dl_table *t, dl_err *err)
{
    memset(t, 0, sizeof *t);
    snprintf(t->name, sizeof t->name, "%s", name);
    {
        dl_file_kind k = dl_file_sniff(text, len);
        /* a NUL byte alone: collect_lines names its line */
        if (k != DL_FILE_TEXT && k != DL_FILE_BINARY)
            return dl_fail(err, DL_EINVAL, "%s: %s, not a text table", name, kind_text(k));
    }
    src_line *L = NULL;
    size_t n = 0;
    dl_status st = collect_lines(text, len, &L, &n, err, name);
    if (st != DL_OK)
        return st;
    if (n == 0) {
        free(L);
        return dl_fail(err, DL_EINVAL, "%s: the file is empty (no header, no data)", name);
    }
    char delim = 0;
    long h = -1;
    size_t width = 0;
    if ((st = find_layout(L, n, name, o, &delim, &h, &width, err)) != DL_OK) {
        free(L);
        return st;
    }
    t->delim = delim;
    t->ncols = width;
    row r = {0};
    t->group = calloc(width, sizeof *t->group);
    if (!t->group)
        st = dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
    else if (h > 0)
        st = read_groups(t, &L[h - 1], &r, name, err);
    if (st == DL_OK)
        st = read_cells(t, L, n, h, &r, name, err);
    row_free(&r);
    free(L);
    if (st != DL_OK) {
        dl_table_free(t);
        return st;
    }
    find_decimal_comma(t, o);
    return DL_OK;
}

dl_status dl_table_number(const dl_table *t, size_t row_i, size_t col, double *v, dl_err *err)
{
    const char *s = dl_table_cell(t, row_i, col);
    if (!s || is_nan_text(s)) {
        *v = NAN;
        return DL_OK;
    }
    if (dl_table_parse_number(s, t->decimal_comma, v) != 0)
        return dl_fail(err, DL_EINVAL, "%s:%ld: column %zu ('%s'): '%s' is not a number%s",
                       t->name, t->line[row_i], col + 1, t->names[col], s,
                       t->decimal_comma ? " (this file uses a decimal comma)" : "");
    return DL_OK;
}

dl_status dl_read_file(const char *path, char **text, size_t *len, dl_err *err)
{
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return dl_fail(err, DL_EIO, "%s: cannot open: %s", path, strerror(errno));
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    const size_t max = (size_t)256 << 20;
    while (buf) {
        if (n == cap) {
            if (cap >= max) {
                free(buf);
                fclose(fp);
                return dl_fail(err, DL_EINVAL, "%s: larger than 256 MiB", path);
            }
            char *nb = realloc(buf, cap * 2);
            if (!nb) {
                free(buf);
                fclose(fp);
                return dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
            }
            buf = nb;
            cap *= 2;
        }
        size_t got = fread(buf + n, 1, cap - n, fp);
        n += got;
        if (got == 0)
            break;
    }
    if (!buf) {
        fclose(fp);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
    }
    int bad = ferror(fp);
    fclose(fp);
    if (bad) {
        free(buf);
        return dl_fail(err, DL_EIO, "%s: read error", path);
    }
    *text = buf;
    *len = n;
    return DL_OK;
}

dl_status dl_table_unique(const dl_table *t, long col, dl_err *err)
{
    if (col < 0)
        return DL_OK;
    for (size_t c = 0; c < t->ncols; c++)
        if (c != (size_t)col && strcmp(t->names[c], t->names[col]) == 0)
            return dl_fail(err, DL_EINVAL,
                           "%s:%ld: columns %zu and %zu are both '%s': files with several "
                           "tracks or repeated columns are not supported (export one track)",
                           t->name, t->header_line, (c < (size_t)col ? c : (size_t)col) + 1,
                           (c < (size_t)col ? (size_t)col : c) + 1, t->names[col]);
    return DL_OK;
}

dl_status dl_median_step(const double *t, size_t n, double *step, dl_err *err)
{
    if (n < 2)
        return dl_fail(err, DL_EINVAL, "%zu time(s): at least 2 needed for a step", n);
    double *d = malloc((n - 1) * sizeof *d);
    if (!d)
        return dl_fail(err, DL_ENOMEM, "out of memory for %zu time steps", n - 1);
    for (size_t i = 1; i < n; i++)
        d[i - 1] = t[i] - t[i - 1];
    gsl_sort(d, 1, n - 1);
    *step = gsl_stats_median_from_sorted_data(d, 1, n - 1);
    free(d);
    return DL_OK;
}

void dl_strbuf_put(dl_strbuf *b, const char *p, size_t len)
{
    if (b->oom)
        return;
    if (b->n + len + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->n + len + 1) {
            if (cap > ((size_t)1 << 40)) {
                b->oom = 1;
                return;
            }
            cap *= 2;
        }
        char *ns = realloc(b->s, cap);
        if (!ns) {
            b->oom = 1;
            return;
        }
        b->s = ns;
        b->cap = cap;
    }
    memcpy(b->s + b->n, p, len);
    b->n += len;
    b->s[b->n] = '\0';
}

void dl_strbuf_printf(dl_strbuf *b, const char *fmt, ...)
{
    char small[256];
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (k < 0) {
        b->oom = 1;
        return;
    }
    if ((size_t)k < sizeof small) {
        dl_strbuf_put(b, small, (size_t)k);
        return;
    }
    char *big = malloc((size_t)k + 1);
    if (!big) {
        b->oom = 1;
        return;
    }
    va_start(ap, fmt);
    vsnprintf(big, (size_t)k + 1, fmt, ap);
    va_end(ap);
    dl_strbuf_put(b, big, (size_t)k);
    free(big);
}

void dl_vappendf(char *buf, size_t size, const char *fmt, va_list ap)
{
    size_t used = strlen(buf);
    if (used + 1 >= size)
        return;
    vsnprintf(buf + used, size - used, fmt, ap);
}

void dl_appendf(char *buf, size_t size, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    dl_vappendf(buf, size, fmt, ap);
    va_end(ap);
}
