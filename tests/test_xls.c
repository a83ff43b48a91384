/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The .xls reader (common/formats/dl_xls.h) on workbooks built here by an
 * independent writer (tests/xls_writer.h): every value record and string
 * form it reads, checked cell by cell; the same workbooks through FreeXL,
 * which must agree wherever it opens them; and damaged files (a looping
 * sector chain, cut files, flipped bytes, an older BIFF, encryption) refused
 * with a reason or read, never a crash.  The real phyphox .xls is in
 * test_realdata. */
#include <fcntl.h>
#include <freexl.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dl_sheet.h"
#include "dl_xls.h"
#include "test_util.h"
#include "xls_writer.h"

/* FreeXL 1.0.6 keeps 201 bytes of a workbook it opened and closed (seen
 * under the sanitizers' leak check); its leaks are not ours to fix. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:libfreexl.so\n"; }

/* RK values: an integer (bit 1), a double's high 30 bits, either / 100 (bit 0) */
static uint32_t rk_int(int32_t v) { return (uint32_t)v << 2 | 2; }

static uint32_t rk_double(double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    return (uint32_t)(u >> 32) & 0xFFFFFFFCu;
}

/* The strings, the second split over a CONTINUE in which it turns 16-bit. */
static void put_sst(xbuf *b, int with_empty)
{
    xbuf r = {0};
    const char *s[] = {"Time (s)", "Acceleration z (m/s^2)", "note"};
    uint32_t n = with_empty ? 4 : 3;
    xput32(&r, n + 1);
    xput32(&r, n);
    xput16(&r, (unsigned)strlen(s[0]));
    xput8(&r, 0);
    xput(&r, s[0], strlen(s[0]));
    /* "Acceleration z (m/s^2)": 12 bytes here, the rest wide in the CONTINUE */
    xput16(&r, (unsigned)strlen(s[1]));
    xput8(&r, 0);
    xput(&r, s[1], 12);
    xrec(b, 0x00FC, &r);
    xput8(&r, 1);
    for (const char *p = s[1] + 12; *p; p++)
        xput16(&r, (unsigned char)*p);
    /* "note" with a rich-text run and an extended block to be skipped */
    xput16(&r, 4);
    xput8(&r, 0x0C);
    xput16(&r, 1);
    xput32(&r, 3);
    xput(&r, "note", 4);
    xput32(&r, 0x00010000);
    xput(&r, "ext", 3);
    if (with_empty) { /* phyphox's empty value: what FreeXL 1.0.6 trips on */
        xput16(&r, 0);
        xput8(&r, 0);
    }
    xrec(b, 0x003C, &r);
    free(r.p);
}

/* What FreeXL 1.0.6 cannot open (FREEXL_OK, no handle): an empty shared
 * string, a chart embedded in a worksheet (a BOF..EOF inside it). */
enum { WITH_EMPTY = 1, WITH_CHART = 2, FREEXL_TRIPS = WITH_EMPTY | WITH_CHART };

/* A workbook: a chart sheet to skip, "Accelerometer" (rows of time and
 * acceleration in every numeric form), "Meta" (text forms).  `rows` extra
 * data rows make it as large as wanted (over 4096 bytes: out of the mini
 * stream).  biff 0x0500 makes an Excel 5 BOF. */
static void build_book(xbuf *wb, int rows, int what, unsigned biff)
{
    const int with_empty = what & WITH_EMPTY;
    xbuf r = {0}, sheets = {0};
    size_t off_at[3];
    xbof(wb, biff, 0x0005);
    xput16(&r, 1200);
    xrec(wb, 0x0042, &r);
    const char *names[3] = {"Chart1", "Accelerometer", "Meta"};
    for (int k = 0; k < 3; k++) {
        off_at[k] = wb->n + 4;
        xput32(&r, 0);
        xput8(&r, 0);
        xput8(&r, k == 0 ? 2 : 0);
        xput8(&r, (unsigned)strlen(names[k]));
        xput8(&r, 0);
        xput(&r, names[k], strlen(names[k]));
        xrec(wb, 0x0085, &r);
    }
    put_sst(wb, with_empty);
    xeof(wb);
    size_t start[3];
    /* the chart */
    start[0] = sheets.n;
    xbof(&sheets, 0x0600, 0x0020);
    xeof(&sheets);
    /* the data */
    start[1] = sheets.n;
    xbof(&sheets, 0x0600, 0x0010);
    xdimensions(&sheets, (uint32_t)(5 + rows), 2);
    xlabelsst(&sheets, 0, 0, 0);
    xlabelsst(&sheets, 0, 1, 1);
    xnumber(&sheets, 1, 0, 0.0);
    xnumber(&sheets, 1, 1, 9.81);
    xrk(&sheets, 2, 0, rk_int(1) | 1);        /* 0.01 */
    xrk(&sheets, 2, 1, rk_int(-981) | 1);     /* -9.81 */
    xrk(&sheets, 3, 0, rk_double(0.5));       /* 0.5 (exact in 30 bits) */
    xrk(&sheets, 3, 1, rk_double(-2.0) | 1);  /* -0.02 */
    /* MULRK: row 4, columns 0-1 */
    xcell_head(&r, 4, 0);
    r.n -= 2; /* MULRK: row, first column, then (XF, RK) pairs, last column */
    xput16(&r, 15);
    xput32(&r, rk_int(3));
    xput16(&r, 15);
    xput32(&r, rk_int(12345678));
    xput16(&r, 1);
    xrec(&sheets, 0x00BD, &r);
    if (what & WITH_CHART) { /* an embedded chart's substream: skipped */
        xbof(&sheets, 0x0600, 0x0020);
        xnumber(&sheets, 99, 0, 99.0);
        xeof(&sheets);
    }
    for (int i = 0; i < rows; i++) {
        xnumber(&sheets, (unsigned)(5 + i), 0, 0.04 + 0.01 * i);
        xnumber(&sheets, (unsigned)(5 + i), 1, 9.81 + 0.001 * i);
    }
    xeof(&sheets);
    /* the text forms */
    start[2] = sheets.n;
    xbof(&sheets, 0x0600, 0x0010);
    xdimensions(&sheets, 3, 3);
    xlabelsst(&sheets, 0, 0, 2);
    static const uint16_t mu[] = {0x00B5, 'm', ' ', 0xD83D, 0xDE00, ' ', 0x03B3};
    xlabel16(&sheets, 0, 1, mu, 7);
    if (with_empty)
        xlabelsst(&sheets, 0, 2, 3);
    /* a formula with a number, then one with text in the STRING after it */
    xcell_head(&r, 1, 0);
    xputd(&r, 2.5);
    xput16(&r, 0);
    xput32(&r, 0);
    xput16(&r, 0);
    xrec(&sheets, 0x0006, &r);
    xcell_head(&r, 1, 1);
    for (int i = 0; i < 6; i++)
        xput8(&r, 0);
    xput16(&r, 0xFFFF);
    xput16(&r, 0);
    xput32(&r, 0);
    xput16(&r, 0);
    xrec(&sheets, 0x0006, &r);
    xput16(&r, 2);
    xput8(&r, 0);
    xput(&r, "ok", 2);
    xrec(&sheets, 0x0207, &r);
    /* a boolean and an error value */
    xcell_head(&r, 2, 0);
    xput8(&r, 1);
    xput8(&r, 0);
    xrec(&sheets, 0x0205, &r);
    xcell_head(&r, 2, 1);
    xput8(&r, 0x2A);
    xput8(&r, 1);
    xrec(&sheets, 0x0205, &r);
    xeof(&sheets);
    for (int k = 0; k < 3; k++)
        xset32(wb, off_at[k], (uint32_t)(wb->n + start[k]));
    xput(wb, sheets.p, sheets.n);
    free(sheets.p);
    free(r.p);
}

static const char accel_text[] = "\"Time (s)\"\t\"Acceleration z (m/s^2)\"\n"
                                 "0\t9.81\n"
                                 "0.01\t-9.81\n"
                                 "0.5\t-0.02\n"
                                 "3\t12345678\n";

static void read_mem(const xbuf *f, dl_sheet **sh, size_t *n)
{
    dl_err err;
    int old = -1;
    assert_ok(dl_xls_sheets_mem((const char *)f->p, f->n, "book.xls", sh, n, &old, &err), err);
    assert_int_equal(old, 0);
}

/* Every value form, in the mini stream (a small file) and in 512- and
 * 4096-byte sectors (a larger one). */
static void test_xls_values_every_layout(void **state)
{
    (void)state;
    const struct {
        int rows;
        unsigned shift;
    } layouts[] = {{0, 9}, {0, 12}, {400, 9}, {400, 12}};
    for (size_t k = 0; k < sizeof layouts / sizeof layouts[0]; k++) {
        xbuf wb = {0}, f = {0};
        build_book(&wb, layouts[k].rows, FREEXL_TRIPS, 0x0600);
        assert_true((wb.n < 4096) == (layouts[k].rows == 0));
        xcfb(&wb, layouts[k].shift, &f);
        dl_sheet *sh;
        size_t n;
        read_mem(&f, &sh, &n);
        assert_int_equal(n, 2); /* the chart sheet is not a worksheet */
        assert_string_equal(sh[0].name, "Accelerometer");
        assert_string_equal(sh[1].name, "Meta");
        assert_int_equal(strncmp(sh[0].text, accel_text, strlen(accel_text)), 0);
        if (layouts[k].rows) {
            /* the last row: 0.04 + 0.01 * 399 as the shortest text reading back */
            char last[80];
            snprintf(last, sizeof last, "\n%.15g\t%.15g\n", 0.04 + 0.01 * 399,
                     9.81 + 0.001 * 399);
            assert_contains(sh[0].text, last);
        } else {
            assert_string_equal(sh[0].text, accel_text);
        }
        assert_string_equal(sh[1].text, "\"note\"\t\"\xc2\xb5m \xf0\x9f\x98\x80 \xce\xb3\"\t\"\"\n"
                                        "2.5\t\"ok\"\n"
                                        "1\n");
        dl_sheets_free(sh, n);
        free(wb.p);
        free(f.p);
    }
}

/* FreeXL reads the same workbook without what it trips on: the cells must
 * agree.  With an empty shared string or an embedded chart it gives no
 * handle (1.0.6); dl_xls_sheets reads those. */
static void test_xls_agrees_with_freexl(void **state)
{
    (void)state;
    xbuf wb = {0}, f = {0};
    build_book(&wb, 400, 0, 0x0600);
    xcfb(&wb, 9, &f);
    char path[] = "/tmp/droplab-xls-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, f.p, f.n), (ssize_t)f.n);
    close(fd);
    dl_sheet *sh;
    size_t n;
    read_mem(&f, &sh, &n);
    const void *h = NULL;
    assert_int_equal(freexl_open(path, &h), FREEXL_OK);
    assert_non_null(h);
    assert_int_equal(freexl_select_active_worksheet(h, 1), FREEXL_OK);
    unsigned rows = 0;
    unsigned short cols = 0;
    assert_int_equal(freexl_worksheet_dimensions(h, &rows, &cols), FREEXL_OK);
    /* our text, cell by cell, against FreeXL's values */
    const char *p = sh[0].text;
    size_t checked = 0;
    for (unsigned r = 0; r < 405; r++) {
        for (unsigned short c = 0; c < 2; c++) {
            size_t w = strcspn(p, "\t\n");
            char cell[64] = {0};
            memcpy(cell, p, w < 63 ? w : 63);
            p += w + (p[w] != '\0');
            FreeXL_CellValue v;
            assert_int_equal(freexl_get_cell_value(h, r, c, &v), FREEXL_OK);
            if (v.type == FREEXL_CELL_INT)
                assert_close_msg(strtod(cell, NULL), v.value.int_value, 0, cell);
            else if (v.type == FREEXL_CELL_DOUBLE)
                assert_close_msg(strtod(cell, NULL), v.value.double_value, 0, cell);
            else if (v.type == FREEXL_CELL_SST_TEXT || v.type == FREEXL_CELL_TEXT) {
                char q[80];
                snprintf(q, sizeof q, "\"%s\"", v.value.text_value);
                assert_string_equal(cell, q);
            } else
                fail_msg("row %u col %u: FreeXL type %d", r, c, v.type);
            checked++;
        }
    }
    assert_int_equal(checked, 810);
    assert_int_equal(*p, '\0');
    freexl_close(h);
    dl_sheets_free(sh, n);
    /* with what FreeXL trips on, through the path reader */
    wb.n = f.n = 0;
    build_book(&wb, 400, FREEXL_TRIPS, 0x0600);
    xcfb(&wb, 9, &f);
    fd = open(path, O_WRONLY | O_TRUNC);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, f.p, f.n), (ssize_t)f.n);
    close(fd);
    dl_err err;
    assert_ok(dl_xls_sheets(path, &sh, &n, &err), err);
    assert_int_equal(n, 2);
    dl_sheets_free(sh, n);
    /* (FreeXL 1.0.6 itself opens it with FREEXL_OK and no handle, and leaks
     * what it allocated: not called here, the sanitizer pass would fail) */
    unlink(path);
    free(wb.p);
    free(f.p);
}

static void expect_refusal(const xbuf *f, const char *what, int old_expected)
{
    dl_sheet *sh = NULL;
    size_t n = 0;
    dl_err err;
    err.msg[0] = '\0';
    int old = -1;
    dl_status st = dl_xls_sheets_mem((const char *)f->p, f->n, "bad.xls", &sh, &n, &old, &err);
    if (st == DL_OK)
        dl_sheets_free(sh, n);
    assert_int_not_equal(st, DL_OK);
    assert_null(sh);
    assert_contains(err.msg, "bad.xls: ");
    assert_contains(err.msg, what);
    assert_int_equal(old, old_expected);
}

/* Damaged files: a reason each, never a crash (the sanitizer pass checks). */
static void test_xls_damaged_files_refused(void **state)
{
    (void)state;
    xbuf wb = {0}, f = {0};
    build_book(&wb, 400, FREEXL_TRIPS, 0x0600);
    xcfb(&wb, 9, &f);
    /* a sector chain that loops: the Workbook's first data sector points to itself */
    uint32_t first = 0;
    for (size_t e = 0; e < 4; e++) /* the directory is sector 1 (one FAT sector) */
        if (f.p[512 + 512 + 128 * e + 66] == 2)
            first = (uint32_t)f.p[512 + 512 + 128 * e + 116];
    xbuf loop = {0};
    xput(&loop, f.p, f.n);
    xset32(&loop, 512 + 4 * first, first);
    expect_refusal(&loop, "loops", 0);
    /* a FAT sector outside the file */
    loop.n = 0;
    xput(&loop, f.p, f.n);
    xset32(&loop, 76, 100000);
    expect_refusal(&loop, "outside the file", 0);
    free(loop.p);
    /* cut short: the stream's chain breaks off */
    xbuf cut = {0};
    xput(&cut, f.p, f.n / 2);
    expect_refusal(&cut, "more than the file holds", 0);
    cut.n = 0;
    xput(&cut, f.p, f.n - 600); /* the last sector and some of the one before */
    expect_refusal(&cut, "breaks off", 0);
    /* not a compound file at all */
    cut.n = 0;
    xput(&cut, "PK\3\4 not an xls", 16);
    expect_refusal(&cut, "not an OLE2 compound file", 0);
    free(cut.p);
    /* an Excel 5 workbook: said so, for FreeXL to try */
    xbuf old = {0}, of = {0};
    build_book(&old, 0, 0, 0x0500);
    xcfb(&old, 9, &of);
    expect_refusal(&of, "older than Excel 97", 1);
    free(old.p);
    free(of.p);
    /* every 97th prefix and flipped bytes: refused or read */
    for (size_t k = 0; k < f.n; k += 97) {
        dl_sheet *sh;
        size_t n;
        dl_err err;
        int o;
        if (dl_xls_sheets_mem((const char *)f.p, k, "cut.xls", &sh, &n, &o, &err) == DL_OK)
            dl_sheets_free(sh, n);
        unsigned char c = f.p[k];
        f.p[k] = (unsigned char)(c ^ 0xA5);
        if (dl_xls_sheets_mem((const char *)f.p, f.n, "flip.xls", &sh, &n, &o, &err) == DL_OK)
            dl_sheets_free(sh, n);
        f.p[k] = c;
    }
    free(wb.p);
    free(f.p);
}

/* A text cell naming a string past the table, and an encrypted workbook. */
static void test_xls_bad_records_named(void **state)
{
    (void)state;
    xbuf wb = {0}, f = {0};
    build_book(&wb, 0, 0, 0x0600);
    /* the first LABELSST of "Meta" names string 2: make it 7 */
    for (size_t i = wb.n - 1; i > 20; i--)
        if (wb.p[i - 1] == 0xFD && wb.p[i] == 0x00 && wb.p[i + 1] == 10 &&
            wb.p[i + 9] == 2) {
            wb.p[i + 9] = 7;
            break;
        }
    xcfb(&wb, 9, &f);
    expect_refusal(&f, "sheet 'Meta': the text cell at row 1, column 1 names shared string 7 of 3",
                   0);
    /* FILEPASS right after the globals' BOF */
    xbuf enc = {0}, ef = {0}, r = {0};
    xbof(&enc, 0x0600, 0x0005);
    xput16(&r, 1);
    xrec(&enc, 0x002F, &r);
    xeof(&enc);
    xcfb(&enc, 9, &ef);
    expect_refusal(&ef, "password-protected", 0);
    free(enc.p);
    free(ef.p);
    free(r.p);
    free(wb.p);
    free(f.p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_xls_values_every_layout),
        cmocka_unit_test(test_xls_agrees_with_freexl),
        cmocka_unit_test(test_xls_damaged_files_refused),
        cmocka_unit_test(test_xls_bad_records_named),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
