/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The figures' text is UTF-8 (γ/γ_F, λ_F²/T_F, √, →, ±, x₀, log₁₀, τ) drawn
 * through cairo's text API, which takes one font for a whole string: a
 * character that font lacks is drawn as an empty box, silently.  So every
 * non-ASCII character of the files that write figures must have a glyph in
 * the font that fontconfig picks for the family host/plot.c asks for
 * ("sans-serif"; DejaVu Sans on Debian, fonts-dejavu-core in make deps). */
#include <cairo.h>
#include <fontconfig/fontconfig.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "test_util.h"

/* The files whose strings are figure text (titles, axis labels, legends). */
static const char *const sources[] = {"host/stats_write.c", "host/cmd_compare.c",
                                      "host/converge_cli.c", "host/cmd_run.c"};

/* The glyph of one code point in the figures' font: 0 when it has none. */
static unsigned long glyph_of(cairo_scaled_font_t *sf, unsigned cp)
{
    char u[5] = {0};
    if (cp < 0x80) {
        u[0] = (char)cp;
    } else if (cp < 0x800) {
        u[0] = (char)(0xc0 | (cp >> 6));
        u[1] = (char)(0x80 | (cp & 0x3f));
    } else if (cp < 0x10000) {
        u[0] = (char)(0xe0 | (cp >> 12));
        u[1] = (char)(0x80 | ((cp >> 6) & 0x3f));
        u[2] = (char)(0x80 | (cp & 0x3f));
    } else {
        u[0] = (char)(0xf0 | (cp >> 18));
        u[1] = (char)(0x80 | ((cp >> 12) & 0x3f));
        u[2] = (char)(0x80 | ((cp >> 6) & 0x3f));
        u[3] = (char)(0x80 | (cp & 0x3f));
    }
    cairo_glyph_t *g = NULL;
    int n = 0;
    unsigned long idx = 0;
    if (cairo_scaled_font_text_to_glyphs(sf, 0, 0, u, -1, &g, &n, NULL, NULL, NULL) ==
            CAIRO_STATUS_SUCCESS &&
        n == 1)
        idx = g[0].index;
    cairo_glyph_free(g);
    return idx;
}

static cairo_scaled_font_t *figure_font(cairo_t **cr, cairo_surface_t **s)
{
    *s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 10, 10);
    *cr = cairo_create(*s);
    cairo_select_font_face(*cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(*cr, 14);
    return cairo_get_scaled_font(*cr);
}

static void font_done(cairo_t *cr, cairo_surface_t *s)
{
    cairo_destroy(cr);
    cairo_surface_destroy(s);
    cairo_debug_reset_static_data();
    FcFini();
}

/* Every non-ASCII code point of the file, each once, into cps (at most max). */
static size_t code_points(const char *path, unsigned *cps, size_t max)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        fail_msg("%s: cannot open (run from the repository root)", path);
    size_t n = 0;
    int c;
    while ((c = fgetc(f)) != EOF) {
        if (c < 0x80)
            continue;
        int more = c >= 0xf0 ? 3 : c >= 0xe0 ? 2 : 1;
        unsigned cp = (unsigned)c & (more == 3 ? 0x07u : more == 2 ? 0x0fu : 0x1fu);
        for (int k = 0; k < more; k++) {
            int d = fgetc(f);
            assert_true(d != EOF && (d & 0xc0) == 0x80); /* the sources are UTF-8 */
            cp = (cp << 6) | ((unsigned)d & 0x3f);
        }
        size_t i = 0;
        while (i < n && cps[i] != cp)
            i++;
        if (i == n && n < max)
            cps[n++] = cp;
    }
    fclose(f);
    return n;
}

static void test_every_character_has_a_glyph(void **state)
{
    (void)state;
    cairo_t *cr;
    cairo_surface_t *s;
    cairo_scaled_font_t *sf = figure_font(&cr, &s);
    assert_int_equal(cairo_scaled_font_status(sf), CAIRO_STATUS_SUCCESS);
    size_t total = 0;
    int missing = 0;
    for (size_t f = 0; f < sizeof sources / sizeof sources[0]; f++) {
        unsigned cps[256];
        size_t n = code_points(sources[f], cps, 256);
        total += n;
        for (size_t i = 0; i < n; i++)
            if (glyph_of(sf, cps[i]) == 0) {
                print_message("%s: U+%04X has no glyph in the figures' font\n", sources[f],
                              cps[i]);
                missing++;
            }
    }
    /* the figures do use non-ASCII text: γ at least */
    assert_true(total >= 5);
    assert_int_equal(missing, 0);
    font_done(cr, s);
}

/* The check can fail: a private-use code point no font has, and a known
 * character for contrast. */
static void test_the_check_sees_a_missing_glyph(void **state)
{
    (void)state;
    cairo_t *cr;
    cairo_surface_t *s;
    cairo_scaled_font_t *sf = figure_font(&cr, &s);
    assert_int_equal(glyph_of(sf, 0x10fffdu), 0);
    assert_true(glyph_of(sf, 0x3b3u) != 0); /* γ */
    assert_true(glyph_of(sf, 'A') != 0);
    font_done(cr, s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_character_has_a_glyph),
        cmocka_unit_test(test_the_check_sees_a_missing_glyph),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
