/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "plot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cairo-svg.h>
#include <cairo.h>
#include <fontconfig/fontconfig.h>

const double plot_colours[6][3] = {
    {0.00, 0.30, 0.65}, {0.85, 0.35, 0.05}, {0.15, 0.55, 0.20},
    {0.60, 0.10, 0.55}, {0.45, 0.45, 0.45}, {0.80, 0.10, 0.15},
};

enum { W = 800, H = 560, ML = 90, MR = 30, MT = 50, MB = 70 };

void plot_init(plot *p, const char *title, const char *xlabel, const char *ylabel)
{
    memset(p, 0, sizeof *p);
    p->title = title;
    p->xlabel = xlabel;
    p->ylabel = ylabel;
    p->legend = 1;
}

dl_status plot_add(plot *p, const plot_series *s, dl_err *err)
{
    if (p->n == p->cap) {
        size_t cap = p->cap ? 2 * p->cap : 8;
        plot_series *ns = realloc(p->s, cap * sizeof *ns);
        if (!ns)
            return dl_fail(err, DL_ENOMEM, "plot: out of memory");
        p->s = ns;
        p->cap = cap;
    }
    p->s[p->n++] = *s;
    return DL_OK;
}

void plot_free(plot *p)
{
    free(p->s);
    memset(p, 0, sizeof *p);
}

/* A 1-2-5 step giving about `target` intervals over the span. */
static double nice_step(double span, int target)
{
    double raw = span / target, mag = pow(10.0, floor(log10(raw))), f = raw / mag;
    return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * mag;
}

static void limits(const plot *p, double *x0, double *x1, double *y0, double *y1)
{
    double a = INFINITY, b = -INFINITY, c = INFINITY, d = -INFINITY;
    for (size_t i = 0; i < p->n; i++) {
        const plot_series *s = &p->s[i];
        for (size_t k = 0; k < s->n; k++) {
            /* a point with no finite y (an empty bin on a log scale) does
             * not stretch the x range */
            int y_ok = isfinite(s->y[k]) || (s->y2 && isfinite(s->y2[k]));
            if (s->style != PLOT_HLINE && isfinite(s->x[k]) && y_ok) {
                double hw = s->style == PLOT_BARS ? 0.5 * s->bar_width : 0.0;
                a = fmin(a, s->x[k] - hw);
                b = fmax(b, s->x[k] + hw);
            }
            if (isfinite(s->y[k])) {
                c = fmin(c, s->y[k]);
                d = fmax(d, s->y[k]);
            }
            if (s->y2 && isfinite(s->y2[k])) {
                c = fmin(c, s->y2[k]);
                d = fmax(d, s->y2[k]);
            }
            if (s->style == PLOT_BARS)
                c = fmin(c, 0.0);
        }
    }
    if (!isfinite(a)) { a = 0.0; b = 1.0; }
    if (!isfinite(c)) { c = 0.0; d = 1.0; }
    if (b <= a) { a -= 0.5; b += 0.5; }
    if (d <= c) { c -= 0.5; d += 0.5; }
    double py = 0.05 * (d - c);
    *x0 = p->fixed_x ? p->xmin : a;
    *x1 = p->fixed_x ? p->xmax : b;
    *y0 = p->fixed_y ? p->ymin : (c == 0.0 ? 0.0 : c - py);
    *y1 = p->fixed_y ? p->ymax : d + py;
}

typedef struct frame {
    double x0, x1, y0, y1;
    double px0, px1, py0, py1; /* pixel box: left, right, bottom, top */
} frame;

static double fx(const frame *f, double x) { return f->px0 + (x - f->x0) / (f->x1 - f->x0) * (f->px1 - f->px0); }
static double fy(const frame *f, double y) { return f->py0 + (y - f->y0) / (f->y1 - f->y0) * (f->py1 - f->py0); }

static void text_at(cairo_t *cr, double x, double y, const char *s, double ax, double ay)
{
    cairo_text_extents_t e;
    cairo_text_extents(cr, s, &e);
    cairo_move_to(cr, x - ax * e.width - e.x_bearing, y + ay * e.height);
    cairo_show_text(cr, s);
}

static void format_tick(char *buf, size_t n, double v, double step)
{
    if (fabs(v) < 1e-9 * step)
        v = 0.0;
    int dec = step >= 1.0 ? 0 : (int)ceil(-log10(step) - 1e-9);
    if (fabs(v) >= 1e5 || (fabs(v) < 1e-3 && v != 0.0))
        snprintf(buf, n, "%.3g", v);
    else
        snprintf(buf, n, "%.*f", dec, v);
}

static void draw_series(cairo_t *cr, const frame *f, const plot_series *s, int idx)
{
    const double *c = s->rgb;
    double alpha = s->alpha > 0.0 ? s->alpha : 1.0;
    if (c[0] == 0.0 && c[1] == 0.0 && c[2] == 0.0)
        c = plot_colours[idx % 6];
    cairo_set_source_rgba(cr, c[0], c[1], c[2], alpha);
    double w = s->width > 0.0 ? s->width : 2.0;
    cairo_set_line_width(cr, w);
    cairo_set_dash(cr, NULL, 0, 0);
    switch (s->style) {
    case PLOT_DASHED: {
        double dash[] = {8.0, 5.0};
        cairo_set_dash(cr, dash, 2, 0);
    }
        /* fall through */
    case PLOT_LINE: {
        int pen = 0;
        for (size_t k = 0; k < s->n; k++) {
            if (!isfinite(s->x[k]) || !isfinite(s->y[k])) {
                pen = 0;
                continue;
            }
            if (pen)
                cairo_line_to(cr, fx(f, s->x[k]), fy(f, s->y[k]));
            else
                cairo_move_to(cr, fx(f, s->x[k]), fy(f, s->y[k]));
            pen = 1;
        }
        cairo_stroke(cr);
        cairo_set_dash(cr, NULL, 0, 0);
        break;
    }
    case PLOT_POINTS:
        for (size_t k = 0; k < s->n; k++) {
            if (!isfinite(s->x[k]) || !isfinite(s->y[k]))
                continue;
            cairo_new_sub_path(cr);
            cairo_arc(cr, fx(f, s->x[k]), fy(f, s->y[k]), s->width > 0.0 ? s->width : 3.5, 0,
                      2 * M_PI);
        }
        cairo_fill(cr);
        break;
    case PLOT_BARS:
        for (size_t k = 0; k < s->n; k++) {
            double a = fx(f, s->x[k] - 0.5 * s->bar_width), b = fx(f, s->x[k] + 0.5 * s->bar_width);
            double y0 = fy(f, fmax(0.0, f->y0)), y1 = fy(f, s->y[k]);
            cairo_rectangle(cr, a, y1, b - a, y0 - y1);
        }
        cairo_fill_preserve(cr);
        cairo_set_source_rgba(cr, 1, 1, 1, 0.6);
        cairo_set_line_width(cr, 0.5);
        cairo_stroke(cr);
        break;
    case PLOT_BAND:
        if (s->n == 0)
            break;
        cairo_move_to(cr, fx(f, s->x[0]), fy(f, s->y[0]));
        for (size_t k = 1; k < s->n; k++)
            cairo_line_to(cr, fx(f, s->x[k]), fy(f, s->y[k]));
        for (size_t k = s->n; k-- > 0;)
            cairo_line_to(cr, fx(f, s->x[k]), fy(f, s->y2[k]));
        cairo_close_path(cr);
        cairo_fill(cr);
        break;
    case PLOT_HLINE: {
        double dash[] = {8.0, 5.0};
        cairo_set_dash(cr, dash, 2, 0);
        cairo_move_to(cr, f->px0, fy(f, s->y[0]));
        cairo_line_to(cr, f->px1, fy(f, s->y[0]));
        cairo_stroke(cr);
        cairo_set_dash(cr, NULL, 0, 0);
        break;
    }
    }
}

static void render(cairo_t *cr, const plot *p)
{
    frame f;
    limits(p, &f.x0, &f.x1, &f.y0, &f.y1);
    f.px0 = ML;
    f.px1 = W - MR;
    f.py0 = H - MB;
    f.py1 = MT;
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);

    /* ticks and grid */
    double xs = nice_step(f.x1 - f.x0, 6), ys = nice_step(f.y1 - f.y0, 6);
    char buf[64];
    cairo_set_font_size(cr, 14);
    cairo_set_line_width(cr, 1.0);
    for (double v = ceil(f.x0 / xs - 1e-9) * xs; v <= f.x1 + 1e-9 * xs; v += xs) {
        double X = fx(&f, v);
        cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
        cairo_move_to(cr, X, f.py0);
        cairo_line_to(cr, X, f.py1);
        cairo_stroke(cr);
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_move_to(cr, X, f.py0);
        cairo_line_to(cr, X, f.py0 + 6);
        cairo_stroke(cr);
        format_tick(buf, sizeof buf, v, xs);
        text_at(cr, X, f.py0 + 10, buf, 0.5, 1.0);
    }
    for (double v = ceil(f.y0 / ys - 1e-9) * ys; v <= f.y1 + 1e-9 * ys; v += ys) {
        double Y = fy(&f, v);
        cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
        cairo_move_to(cr, f.px0, Y);
        cairo_line_to(cr, f.px1, Y);
        cairo_stroke(cr);
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_move_to(cr, f.px0 - 6, Y);
        cairo_line_to(cr, f.px0, Y);
        cairo_stroke(cr);
        format_tick(buf, sizeof buf, v, ys);
        text_at(cr, f.px0 - 10, Y, buf, 1.0, 0.5);
    }

    /* data, clipped to the axes box */
    cairo_save(cr);
    cairo_rectangle(cr, f.px0, f.py1, f.px1 - f.px0, f.py0 - f.py1);
    cairo_clip(cr);
    for (size_t i = 0; i < p->n; i++)
        draw_series(cr, &f, &p->s[i], (int)i);
    cairo_restore(cr);

    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.2);
    cairo_rectangle(cr, f.px0, f.py1, f.px1 - f.px0, f.py0 - f.py1);
    cairo_stroke(cr);

    /* labels */
    cairo_set_font_size(cr, 16);
    if (p->xlabel)
        text_at(cr, 0.5 * (f.px0 + f.px1), H - 22, p->xlabel, 0.5, 0.5);
    if (p->ylabel) {
        cairo_save(cr);
        cairo_translate(cr, 22, 0.5 * (f.py0 + f.py1));
        cairo_rotate(cr, -M_PI / 2);
        text_at(cr, 0, 0, p->ylabel, 0.5, 0.5);
        cairo_restore(cr);
    }
    if (p->title) {
        cairo_set_font_size(cr, 17);
        text_at(cr, 0.5 * (f.px0 + f.px1), MT / 2.0, p->title, 0.5, 0.5);
    }

    /* legend */
    if (p->legend) {
        cairo_set_font_size(cr, 13);
        size_t rows = 0;
        double wmax = 0.0;
        for (size_t i = 0; i < p->n; i++)
            if (p->s[i].label) {
                cairo_text_extents_t e;
                cairo_text_extents(cr, p->s[i].label, &e);
                wmax = fmax(wmax, e.x_advance);
                rows++;
            }
        if (rows) {
            double bw = wmax + 50, bh = 20.0 * (double)rows + 10;
            double bx = p->legend == 2 ? f.px0 + 10 : f.px1 - bw - 10, by = f.py1 + 10;
            cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
            cairo_rectangle(cr, bx, by, bw, bh);
            cairo_fill_preserve(cr);
            cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
            cairo_set_line_width(cr, 0.8);
            cairo_stroke(cr);
            double y = by + 15;
            for (size_t i = 0; i < p->n; i++) {
                const plot_series *s = &p->s[i];
                if (!s->label)
                    continue;
                const double *c = s->rgb;
                if (c[0] == 0.0 && c[1] == 0.0 && c[2] == 0.0)
                    c = plot_colours[i % 6];
                cairo_set_source_rgba(cr, c[0], c[1], c[2], s->style == PLOT_BAND ? 0.4 : 1.0);
                if (s->style == PLOT_POINTS) {
                    cairo_arc(cr, bx + 20, y, 4, 0, 2 * M_PI);
                    cairo_fill(cr);
                } else if (s->style == PLOT_BARS || s->style == PLOT_BAND) {
                    cairo_rectangle(cr, bx + 8, y - 6, 24, 12);
                    cairo_fill(cr);
                } else {
                    cairo_set_line_width(cr, 2.0);
                    if (s->style != PLOT_LINE) {
                        double dash[] = {6.0, 4.0};
                        cairo_set_dash(cr, dash, 2, 0);
                    }
                    cairo_move_to(cr, bx + 8, y);
                    cairo_line_to(cr, bx + 32, y);
                    cairo_stroke(cr);
                    cairo_set_dash(cr, NULL, 0, 0);
                }
                cairo_set_source_rgb(cr, 0, 0, 0);
                text_at(cr, bx + 40, y, s->label, 0.0, 0.5);
                y += 20;
            }
        }
    }
}

dl_status plot_write(const plot *p, const char *png, const char *svg, dl_err *err)
{
    if (png) {
        cairo_surface_t *sf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, W, H);
        cairo_t *cr = cairo_create(sf);
        render(cr, p);
        cairo_status_t cs = cairo_status(cr);
        cairo_destroy(cr);
        if (cs == CAIRO_STATUS_SUCCESS)
            cs = cairo_surface_write_to_png(sf, png);
        cairo_surface_destroy(sf);
        if (cs != CAIRO_STATUS_SUCCESS)
            return dl_fail(err, DL_EIO, "%s: cannot write the figure: %s", png,
                           cairo_status_to_string(cs));
    }
    if (svg) {
        cairo_surface_t *sf = cairo_svg_surface_create(svg, W, H);
        cairo_t *cr = cairo_create(sf);
        render(cr, p);
        cairo_status_t cs = cairo_status(cr);
        cairo_destroy(cr);
        cairo_surface_finish(sf);
        if (cs == CAIRO_STATUS_SUCCESS)
            cs = cairo_surface_status(sf);
        cairo_surface_destroy(sf);
        if (cs != CAIRO_STATUS_SUCCESS)
            return dl_fail(err, DL_EIO, "%s: cannot write the figure: %s", svg,
                           cairo_status_to_string(cs));
    }
    return DL_OK;
}

void plot_shutdown(void)
{
    /* cairo and fontconfig keep font caches for the life of the process;
     * releasing them keeps the leak checker's report to real leaks. */
    cairo_debug_reset_static_data();
    FcFini();
}
