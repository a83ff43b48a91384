/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_sheet.h"

#include <freexl.h>
#include <libxml/parser.h>
#include <libxml/tree.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zip.h>

#include "dl_table.h"
#include "dl_xls.h"

void dl_sheets_free(dl_sheet *sheets, size_t n)
{
    for (size_t i = 0; i < n && sheets; i++)
        free(sheets[i].text);
    free(sheets);
}

/* ---- the text rendering ------------------------------------------------- */

static void put_str(dl_strbuf *b, const char *p) { dl_strbuf_put(b, p, strlen(p)); }

/* A text cell, quoted for libcsv ("" for a quote); line breaks inside a
 * cell become spaces (one spreadsheet row stays one line). */
static void put_text(dl_strbuf *b, const char *p)
{
    dl_strbuf_put(b, "\"", 1);
    for (; *p; p++) {
        if (*p == '"')
            dl_strbuf_put(b, "\"\"", 2);
        else if (*p == '\n' || *p == '\r' || *p == '\t')
            dl_strbuf_put(b, " ", 1);
        else
            dl_strbuf_put(b, p, 1);
    }
    dl_strbuf_put(b, "\"", 1);
}

/* A grid filled cell by cell (rows and columns from 0), rendered at the end. */
typedef struct cell {
    unsigned row, col;
    char *text;
    int is_text;
} cell;

typedef struct grid {
    cell *c;
    size_t n, cap;
    int oom;
} grid;

static void grid_add(grid *g, unsigned row, unsigned col, const char *text, int is_text)
{
    if (g->oom)
        return;
    if (g->n == g->cap) {
        size_t cap = g->cap ? 2 * g->cap : 1024;
        cell *nc = realloc(g->c, cap * sizeof *nc);
        if (!nc) {
            g->oom = 1;
            return;
        }
        g->c = nc;
        g->cap = cap;
    }
    char *t = strdup(text);
    if (!t) {
        g->oom = 1;
        return;
    }
    g->c[g->n++] = (cell){row, col, t, is_text};
}

static void grid_free(grid *g)
{
    for (size_t i = 0; i < g->n; i++)
        free(g->c[i].text);
    free(g->c);
}

static int by_position(const void *a, const void *b)
{
    const cell *x = a, *y = b;
    if (x->row != y->row)
        return x->row < y->row ? -1 : 1;
    return (x->col > y->col) - (x->col < y->col);
}

/* The rendering's limit: a few bytes of XML can place a cell at row 1e6,
 * column 16384, which pads to 16 kB of tabs per row. */
#define SHEET_TEXT_MAX ((size_t)256 << 20)

/* One line per row (empty rows too: the line number is the sheet's row).
 * 0 on success, 1 out of memory, 2 over SHEET_TEXT_MAX. */
static int grid_render(grid *g, dl_sheet *sh)
{
    if (g->n) /* an empty sheet has no array at all (qsort wants one) */
        qsort(g->c, g->n, sizeof *g->c, by_position);
    dl_strbuf b = {0};
    unsigned row = 0, col = 0;
    for (size_t i = 0; i < g->n; i++) {
        const cell *c = &g->c[i];
        if (i > 0 && c->row == g->c[i - 1].row && c->col == g->c[i - 1].col)
            continue; /* a repeated cell: the first wins */
        if (b.n + (c->row - row) + (c->col - (c->row > row ? 0 : col)) > SHEET_TEXT_MAX) {
            free(b.s);
            return 2;
        }
        while (row < c->row) {
            put_str(&b, "\n");
            row++;
            col = 0;
        }
        while (col < c->col) {
            put_str(&b, "\t");
            col++;
        }
        if (c->is_text)
            put_text(&b, c->text);
        else
            put_str(&b, c->text);
    }
    put_str(&b, "\n");
    if (b.oom || g->oom) {
        free(b.s);
        return 1;
    }
    sh->text = b.s;
    sh->len = b.n;
    return 0;
}

static dl_status add_sheet(dl_sheet **v, size_t *n, size_t *cap, const char *sheet_name,
                           grid *g, const char *name, dl_err *err)
{
    if (*n == *cap) {
        size_t nc = *cap ? 2 * *cap : 4;
        dl_sheet *nv = realloc(*v, nc * sizeof *nv);
        if (!nv)
            return dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
        *v = nv;
        *cap = nc;
    }
    dl_sheet *sh = &(*v)[*n];
    memset(sh, 0, sizeof *sh);
    snprintf(sh->name, sizeof sh->name, "%s", sheet_name);
    int bad = grid_render(g, sh);
    if (bad == 2)
        return dl_fail(err, DL_EINVAL, "%s: sheet '%s' spreads over more than 256 MiB of cells",
                       name, sheet_name);
    if (bad)
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
    (*n)++;
    return DL_OK;
}

/* ---- .xlsx ------------------------------------------------------------- */

#define XLSX_MAX_ENTRY ((zip_uint64_t)256 << 20)

static int is_el(const xmlNode *n, const char *tag)
{
    return n && n->type == XML_ELEMENT_NODE && strcmp((const char *)n->name, tag) == 0;
}

/* The first element child named tag (any namespace prefix). */
static xmlNode *child(const xmlNode *n, const char *tag)
{
    for (xmlNode *c = n ? n->children : NULL; c; c = c->next)
        if (is_el(c, tag))
            return c;
    return NULL;
}

/* A zip entry's bytes (NULL-terminated copy); NULL if absent. */
static char *entry(zip_t *z, const char *ename, size_t *len, int *too_big)
{
    *too_big = 0;
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat(z, ename, ZIP_FL_ENC_GUESS, &st) != 0 || !(st.valid & ZIP_STAT_SIZE))
        return NULL;
    if (st.size > XLSX_MAX_ENTRY) {
        *too_big = 1;
        return NULL;
    }
    char *buf = malloc(st.size + 1);
    zip_file_t *f = buf ? zip_fopen(z, ename, 0) : NULL;
    zip_int64_t got = f ? zip_fread(f, buf, st.size) : -1;
    if (f)
        zip_fclose(f);
    if (got < 0 || (zip_uint64_t)got != st.size) {
        free(buf);
        return NULL;
    }
    buf[got] = '\0';
    *len = (size_t)got;
    return buf;
}

static xmlDoc *parse_xml(const char *data, size_t len)
{
    if (len > (size_t)INT_MAX)
        return NULL;
    return xmlReadMemory(data, (int)len, NULL, NULL,
                         XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING |
                             XML_PARSE_HUGE);
}

static xmlDoc *entry_xml(zip_t *z, const char *ename, int *too_big)
{
    size_t len;
    char *buf = entry(z, ename, &len, too_big);
    if (!buf)
        return NULL;
    xmlDoc *d = parse_xml(buf, len);
    free(buf);
    return d;
}

/* All text of <t> elements under n (a shared string may be split in runs). */
static void text_of(const xmlNode *n, dl_strbuf *b)
{
    for (const xmlNode *c = n ? n->children : NULL; c; c = c->next) {
        if (is_el(c, "t")) {
            xmlChar *s = xmlNodeGetContent(c);
            if (s)
                put_str(b, (const char *)s);
            xmlFree(s);
        } else if (is_el(c, "r")) {
            text_of(c, b);
        }
    }
}

/* "BC12" -> column 54 (from 0), row 11 (from 0); 0 on success. */
static int cell_ref(const char *r, unsigned *row, unsigned *col)
{
    unsigned long c = 0, w = 0;
    const char *p = r;
    for (; *p >= 'A' && *p <= 'Z'; p++) {
        c = c * 26 + (unsigned long)(*p - 'A' + 1);
        if (c > 16384)
            return 1;
    }
    if (p == r || c == 0)
        return 1;
    for (; *p >= '0' && *p <= '9'; p++) {
        w = w * 10 + (unsigned long)(*p - '0');
        if (w > 1048576)
            return 1;
    }
    if (*p || w == 0)
        return 1;
    *col = (unsigned)(c - 1);
    *row = (unsigned)(w - 1);
    return 0;
}

dl_status dl_zip_open_memory(const char *data, size_t len, const char *name, struct zip **out,
                             dl_err *err)
{
    zip_error_t ze;
    zip_error_init(&ze);
    zip_source_t *src = zip_source_buffer_create(data, len, 0, &ze);
    zip_t *z = src ? zip_open_from_source(src, ZIP_RDONLY, &ze) : NULL;
    if (!z) {
        dl_status st = dl_fail(err, DL_EINVAL, "%s: not a readable zip archive: %s", name,
                               zip_error_strerror(&ze));
        if (src)
            zip_source_free(src);
        zip_error_fini(&ze);
        return st;
    }
    zip_error_fini(&ze);
    *out = z;
    return DL_OK;
}

int dl_zip_is_xlsx(const char *data, size_t len)
{
    zip_t *z;
    if (dl_zip_open_memory(data, len, "", &z, NULL) != DL_OK)
        return 0;
    int yes = zip_name_locate(z, "xl/workbook.xml", 0) >= 0;
    zip_close(z);
    return yes;
}

/* The shared strings of xl/sharedStrings.xml (rich runs joined).  0, or 1
 * out of memory. */
static int xlsx_strings(xmlDoc *sst, char ***strings, size_t *nstrings)
{
    xmlNode *root = xmlDocGetRootElement(sst);
    for (xmlNode *si = root ? root->children : NULL; si; si = si->next) {
        if (!is_el(si, "si"))
            continue;
        dl_strbuf b = {0};
        put_str(&b, "");
        text_of(si, &b);
        char **ns = realloc(*strings, (*nstrings + 1) * sizeof *ns);
        if (!ns || b.oom) {
            if (ns)
                *strings = ns;
            free(b.s);
            return 1;
        }
        *strings = ns;
        (*strings)[(*nstrings)++] = b.s;
    }
    return 0;
}

/* The worksheet part of relationship `rid` ("" if none): "xl/..." or, for
 * an absolute target, the path without its '/'. */
static void xlsx_target(xmlNode *rroot, const xmlChar *rid, char *target, size_t size)
{
    for (xmlNode *r = rroot ? rroot->children : NULL; r && rid; r = r->next) {
        if (!is_el(r, "Relationship"))
            continue;
        xmlChar *id = xmlGetProp(r, (const xmlChar *)"Id");
        xmlChar *tg = xmlGetProp(r, (const xmlChar *)"Target");
        if (id && tg && strcmp((const char *)id, (const char *)rid) == 0) {
            const char *t = (const char *)tg;
            if (t[0] == '/')
                snprintf(target, size, "%s", t + 1);
            else
                snprintf(target, size, "xl/%s", t);
        }
        xmlFree(id);
        xmlFree(tg);
    }
}

/* A worksheet's cells into g: shared and inline strings, formulas' text,
 * numbers as written. */
static void xlsx_cells(xmlDoc *ws, const char *const *strings, size_t nstrings, grid *gp)
{
    grid g = *gp;
    xmlNode *sd = child(xmlDocGetRootElement(ws), "sheetData");
    unsigned next_row = 0;
    for (xmlNode *row = sd ? sd->children : NULL; row && !g.oom; row = row->next) {
        if (!is_el(row, "row"))
            continue;
        unsigned rowi = next_row, next_col = 0;
        xmlChar *rr = xmlGetProp(row, (const xmlChar *)"r");
        if (rr) {
            long v = strtol((const char *)rr, NULL, 10);
            if (v >= 1 && v <= 1048576)
                rowi = (unsigned)(v - 1);
        }
        xmlFree(rr);
        next_row = rowi + 1;
        for (xmlNode *c = row->children; c && !g.oom; c = c->next) {
            if (!is_el(c, "c"))
                continue;
            unsigned ri = rowi, ci = next_col;
            xmlChar *ref = xmlGetProp(c, (const xmlChar *)"r");
            if (ref && cell_ref((const char *)ref, &ri, &ci) != 0) {
                ri = rowi;
                ci = next_col;
            }
            xmlFree(ref);
            next_col = ci + 1;
            xmlChar *type = xmlGetProp(c, (const xmlChar *)"t");
            const char *t = type ? (const char *)type : "n";
            xmlNode *v = child(c, "v");
            xmlChar *vs = v ? xmlNodeGetContent(v) : NULL;
            if (strcmp(t, "s") == 0 && vs) {
                long k = strtol((const char *)vs, NULL, 10);
                if (k >= 0 && (size_t)k < nstrings)
                    grid_add(&g, ri, ci, strings[k], 1);
            } else if (strcmp(t, "inlineStr") == 0) {
                dl_strbuf b = {0};
                put_str(&b, "");
                text_of(child(c, "is"), &b);
                if (b.oom)
                    g.oom = 1;
                else
                    grid_add(&g, ri, ci, b.s, 1);
                free(b.s);
            } else if ((strcmp(t, "str") == 0 || strcmp(t, "e") == 0) && vs) {
                grid_add(&g, ri, ci, (const char *)vs, 1);
            } else if (vs && vs[0]) {
                /* numbers (and booleans) as written: C-locale text */
                grid_add(&g, ri, ci, (const char *)vs, 0);
            }
            xmlFree(vs);
            xmlFree(type);
        }
    }
    *gp = g;
}

dl_status dl_xlsx_sheets(const char *data, size_t len, const char *name, dl_sheet **sheets,
                         size_t *count, dl_err *err)
{
    *sheets = NULL;
    *count = 0;
    zip_t *z;
    dl_status st = dl_zip_open_memory(data, len, name, &z, err);
    if (st != DL_OK)
        return st;
    int big = 0;
    xmlDoc *wb = entry_xml(z, "xl/workbook.xml", &big);
    xmlDoc *rels = entry_xml(z, "xl/_rels/workbook.xml.rels", &big);
    xmlDoc *sst = entry_xml(z, "xl/sharedStrings.xml", &big); /* optional */
    char **strings = NULL;
    size_t nstrings = 0, cap = 0;
    if (!wb || !rels) {
        st = dl_fail(err, DL_EINVAL, "%s: an .xlsx workbook without a readable %s%s", name,
                     !wb ? "xl/workbook.xml" : "xl/_rels/workbook.xml.rels",
                     big ? " (larger than 256 MiB)" : "");
        goto out;
    }
    if (sst && xlsx_strings(sst, &strings, &nstrings) != 0) {
        st = dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
        goto out;
    }
    {
        xmlNode *sheets_el = child(xmlDocGetRootElement(wb), "sheets");
        xmlNode *rroot = xmlDocGetRootElement(rels);
        for (xmlNode *sh = sheets_el ? sheets_el->children : NULL; sh; sh = sh->next) {
            if (!is_el(sh, "sheet"))
                continue;
            xmlChar *sname = xmlGetProp(sh, (const xmlChar *)"name");
            /* r:id, in the relationships namespace */
            xmlChar *rid = xmlGetNsProp(
                sh, (const xmlChar *)"id",
                (const xmlChar *)"http://schemas.openxmlformats.org/officeDocument/2006/relationships");
            char target[512] = "";
            xlsx_target(rroot, rid, target, sizeof target);
            char sheet_name[128];
            snprintf(sheet_name, sizeof sheet_name, "%s", sname ? (const char *)sname : "?");
            xmlFree(sname);
            xmlFree(rid);
            if (!target[0]) {
                st = dl_fail(err, DL_EINVAL, "%s: sheet '%s' has no worksheet in the workbook's "
                             "relationships: a damaged .xlsx", name, sheet_name);
                goto out;
            }
            xmlDoc *ws = entry_xml(z, target, &big);
            if (!ws) {
                st = dl_fail(err, DL_EINVAL, "%s: sheet '%s': %s is missing or not well-formed "
                             "XML%s", name, sheet_name, target,
                             big ? " (larger than 256 MiB)" : "");
                goto out;
            }
            grid g = {0};
            xlsx_cells(ws, (const char *const *)strings, nstrings, &g);
            xmlFreeDoc(ws);
            st = g.oom ? dl_fail(err, DL_ENOMEM, "%s: out of memory", name)
                       : add_sheet(sheets, count, &cap, sheet_name, &g, name, err);
            grid_free(&g);
            if (st != DL_OK)
                goto out;
        }
    }
    if (*count == 0)
        st = dl_fail(err, DL_EINVAL, "%s: an .xlsx workbook with no sheets", name);
out:
    for (size_t i = 0; i < nstrings; i++)
        free(strings[i]);
    free(strings);
    xmlFreeDoc(wb);
    xmlFreeDoc(rels);
    xmlFreeDoc(sst);
    zip_close(z);
    if (st != DL_OK) {
        dl_sheets_free(*sheets, *count);
        *sheets = NULL;
        *count = 0;
    }
    return st;
}

/* ---- .xls --------------------------------------------------------------- */

/* Excel 5/95 (BIFF5) and older workbooks, through FreeXL (dl_xls reads
 * BIFF8, the format of Excel 97 on). */
static dl_status xls_freexl(const char *path, dl_sheet **sheets, size_t *count, dl_err *err)
{
    *sheets = NULL;
    *count = 0;
    const void *h = NULL;
    int rc = freexl_open(path, &h);
    /* FreeXL 1.0.6 can fail with FREEXL_OK and no handle */
    if (rc != FREEXL_OK || !h) {
        if (h)
            freexl_close(h);
        return dl_fail(err, DL_EINVAL,
                       "%s: an Excel 5/95 workbook (.xls) that the Excel reader (FreeXL %s) "
                       "cannot read (error %d%s); save it as .xlsx or CSV from a spreadsheet "
                       "program", path, freexl_version(), rc,
                       rc == FREEXL_OK ? ": no workbook found" : "");
    }
    dl_status st = DL_OK;
    size_t cap = 0;
    unsigned nsheets = 0;
    if (freexl_get_info(h, FREEXL_BIFF_SHEET_COUNT, &nsheets) != FREEXL_OK || nsheets == 0) {
        st = dl_fail(err, DL_EINVAL, "%s: an .xls workbook with no sheets", path);
        goto out;
    }
    for (unsigned s = 0; s < nsheets && s <= 0xFFFF; s++) {
        const char *sname = NULL;
        unsigned rows = 0;
        unsigned short cols = 0;
        if (freexl_get_worksheet_name(h, (unsigned short)s, &sname) != FREEXL_OK ||
            freexl_select_active_worksheet(h, (unsigned short)s) != FREEXL_OK ||
            freexl_worksheet_dimensions(h, &rows, &cols) != FREEXL_OK) {
            st = dl_fail(err, DL_EINVAL, "%s: sheet %u cannot be read", path, s + 1);
            goto out;
        }
        grid g = {0};
        for (unsigned r = 0; r < rows && !g.oom; r++)
            for (unsigned short c = 0; c < cols && !g.oom; c++) {
                FreeXL_CellValue v;
                if (freexl_get_cell_value(h, r, c, &v) != FREEXL_OK)
                    continue;
                char num[40];
                switch (v.type) {
                case FREEXL_CELL_INT:
                    snprintf(num, sizeof num, "%d", v.value.int_value);
                    grid_add(&g, r, c, num, 0);
                    break;
                case FREEXL_CELL_DOUBLE:
                    snprintf(num, sizeof num, "%.17g", v.value.double_value);
                    grid_add(&g, r, c, num, 0);
                    break;
                case FREEXL_CELL_TEXT:
                case FREEXL_CELL_SST_TEXT:
                case FREEXL_CELL_DATE:
                case FREEXL_CELL_DATETIME:
                case FREEXL_CELL_TIME:
                    if (v.value.text_value)
                        grid_add(&g, r, c, v.value.text_value, 1);
                    break;
                default:
                    break;
                }
            }
        st = g.oom ? dl_fail(err, DL_ENOMEM, "%s: out of memory", path)
                   : add_sheet(sheets, count, &cap, sname ? sname : "?", &g, path, err);
        grid_free(&g);
        if (st != DL_OK)
            goto out;
    }
out:
    freexl_close(h);
    if (st != DL_OK) {
        dl_sheets_free(*sheets, *count);
        *sheets = NULL;
        *count = 0;
    }
    return st;
}

/* Cells from dl_xls_read into one grid per worksheet. */
typedef struct xls_ctx {
    dl_sheet **v;
    size_t *n, cap;
    grid g;
    char sheet[128];
    const char *name;
    dl_status st; /* add_sheet's own verdict (a sheet too large), with msg */
    dl_err msg;
} xls_ctx;

static int xls_sheet(void *p, const char *sheet)
{
    xls_ctx *x = p;
    grid_free(&x->g);
    memset(&x->g, 0, sizeof x->g);
    snprintf(x->sheet, sizeof x->sheet, "%s", sheet);
    return 0;
}

static int xls_cell(void *p, unsigned row, unsigned col, const char *text, int is_text)
{
    xls_ctx *x = p;
    grid_add(&x->g, row, col, text, is_text);
    return x->g.oom;
}

static int xls_sheet_end(void *p)
{
    xls_ctx *x = p;
    x->st = x->g.oom ? DL_ENOMEM : add_sheet(x->v, x->n, &x->cap, x->sheet, &x->g, x->name,
                                             &x->msg);
    grid_free(&x->g);
    memset(&x->g, 0, sizeof x->g);
    return x->st != DL_OK;
}

dl_status dl_xls_sheets_mem(const char *data, size_t len, const char *name, dl_sheet **sheets,
                            size_t *count, int *old_biff, dl_err *err)
{
    *sheets = NULL;
    *count = 0;
    xls_ctx x = {.v = sheets, .n = count, .name = name};
    dl_xls_sink sink = {&x, xls_sheet, xls_cell, xls_sheet_end};
    dl_status st = dl_xls_read((const unsigned char *)data, len, name, &sink, old_biff, err);
    grid_free(&x.g);
    if (st != DL_OK && x.st != DL_OK && x.st != DL_ENOMEM) {
        *err = x.msg;
        st = x.st;
    }
    if (st == DL_OK && *count == 0)
        st = dl_fail(err, DL_EINVAL, "%s: an .xls workbook with no worksheets", name);
    if (st != DL_OK) {
        dl_sheets_free(*sheets, *count);
        *sheets = NULL;
        *count = 0;
    }
    return st;
}

dl_status dl_xls_sheets(const char *path, dl_sheet **sheets, size_t *count, dl_err *err)
{
    *sheets = NULL;
    *count = 0;
    char *data;
    size_t len;
    dl_status st = dl_read_file(path, &data, &len, err);
    if (st != DL_OK)
        return st;
    int old_biff = 0;
    st = dl_xls_sheets_mem(data, len, path, sheets, count, &old_biff, err);
    free(data);
    if (st != DL_OK && old_biff)
        st = xls_freexl(path, sheets, count, err);
    return st;
}
