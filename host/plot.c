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

#include "dl_out.h"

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

/* A log axis's limits: the data's decades with a margin (of a decade's
 * fraction), or the given ones; in log10 units. */
static void log_limits(double lo, double hi, int fixed, double flo, double fhi, double margin,
                       double *u0, double *u1)
{
    if (fixed) {
        *u0 = log10(flo);
        *u1 = log10(fhi);
        return;
    }
    if (!isfinite(lo)) {
        lo = 0.0;
        hi = 1.0;
    }
    *u0 = floor(lo - margin);
    *u1 = ceil(hi + margin);
    if (*u1 <= *u0)
        *u1 = *u0 + 1.0;
}

/* The smallest and largest log10 of the positive finite values of x. */
static void log_span(const plot *p, int y, double *lo, double *hi)
{
    *lo = INFINITY;
    *hi = -INFINITY;
    for (size_t i = 0; i < p->n; i++)
        for (size_t k = 0; k < p->s[i].n; k++) {
            double v = y ? p->s[i].y[k] : p->s[i].x[k];
            if (isfinite(v) && v > 0.0) {
                *lo = fmin(*lo, log10(v));
                *hi = fmax(*hi, log10(v));
            }
        }
}

static void limits(const plot *p, double *x0, double *x1, double *y0, double *y1)
{
    if (p->log_x || p->log_y) {
        double lo, hi, a, b, c, d;
        log_span(p, 0, &lo, &hi);
        log_limits(lo, hi, p->fixed_x, p->xmin, p->xmax, 0.2, &a, &b);
        log_span(p, 1, &lo, &hi);
        log_limits(lo, hi, p->fixed_y, p->ymin, p->ymax, 0.5, &c, &d);
        /* a linear axis beside a log one: as the linear plots' */
        if (!p->log_x || !p->log_y) {
            plot lin = *p;
            lin.log_x = lin.log_y = 0;
            double e, g, h, k;
            limits(&lin, &e, &g, &h, &k);
            if (!p->log_x) {
                a = e;
                b = g;
            } else {
                c = h;
                d = k;
            }
        }
        *x0 = a;
        *x1 = b;
        *y0 = c;
        *y1 = d;
        return;
    }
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
    double x0, x1, y0, y1;     /* limits (log10 of them on a log axis) */
    double px0, px1, py0, py1; /* pixel box: left, right, bottom, top */
    int lx, ly;                /* log axes */
} frame;

/* Pixels of an axis value (already log10 on a log axis). */
static double ux(const frame *f, double x) { return f->px0 + (x - f->x0) / (f->x1 - f->x0) * (f->px1 - f->px0); }
static double uy(const frame *f, double y) { return f->py0 + (y - f->y0) / (f->y1 - f->y0) * (f->py1 - f->py0); }
/* Pixels of a data value (NaN for a value <= 0 on a log axis). */
static double fx(const frame *f, double x) { return ux(f, f->lx ? (x > 0.0 ? log10(x) : nan("")) : x); }
static double fy(const frame *f, double y) { return uy(f, f->ly ? (y > 0.0 ? log10(y) : nan("")) : y); }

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
            if (!isfinite(s->x[k]) || !isfinite(s->y[k]) ||
                !isfinite(fx(f, s->x[k]) + fy(f, s->y[k])))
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

/* The labels of a series' points, each above right of its point, else
 * above left, below right, below left: the first spot inside the axes'
 * width that overlaps no label drawn before (box: x0, y0, x1, y1 each). */
static void draw_point_labels(cairo_t *cr, const frame *f, const plot_series *s, int idx,
                              double (*box)[4], size_t *nbox)
{
    const double *c = s->rgb;
    if (c[0] == 0.0 && c[1] == 0.0 && c[2] == 0.0)
        c = plot_colours[idx % 6];
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_set_font_size(cr, 12);
    for (size_t k = 0; k < s->n; k++) {
        double x = fx(f, s->x[k]), y = fy(f, s->y[k]);
        if (!s->point_labels[k] || !isfinite(x + y))
            continue;
        cairo_text_extents_t te;
        cairo_text_extents(cr, s->point_labels[k], &te);
        const double cx[4] = {x + 8, x - 8 - te.width, x + 8, x - 8 - te.width};
        const double cy[4] = {y - 6, y - 6, y + 6 + te.height, y + 6 + te.height};
        int pick = 0;
        for (int q = 0; q < 4; q++) {
            int ok = cx[q] >= f->px0 && cx[q] + te.width <= f->px1;
            for (size_t b = 0; ok && b < *nbox; b++)
                ok = cx[q] + te.width < box[b][0] || cx[q] > box[b][2] ||
                     cy[q] < box[b][1] || cy[q] - te.height > box[b][3];
            if (ok) {
                pick = q;
                break;
            }
        }
        double *bx = box[(*nbox)++];
        bx[0] = cx[pick];
        bx[1] = cy[pick] - te.height;
        bx[2] = cx[pick] + te.width;
        bx[3] = cy[pick];
        cairo_move_to(cr, cx[pick], cy[pick]);
        cairo_show_text(cr, s->point_labels[k]);
    }
}

/* The ticks and grid lines of the x axis (y = 0) or the y axis (y = 1). */
static void draw_ticks(cairo_t *cr, const frame *f, int y)
{
    const double lo = y ? f->y0 : f->x0, hi = y ? f->y1 : f->x1;
    const int lg = y ? f->ly : f->lx;
    const double step = lg ? 1.0 : nice_step(hi - lo, 6);
    char buf[64];
    for (double v = ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step) {
        if (lg)
            snprintf(buf, sizeof buf, "1e%+.0f", v);
        else
            format_tick(buf, sizeof buf, v, step);
        if (!y) {
            double X = ux(f, v);
            cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
            cairo_move_to(cr, X, f->py0);
            cairo_line_to(cr, X, f->py1);
            cairo_stroke(cr);
            cairo_set_source_rgb(cr, 0, 0, 0);
            cairo_move_to(cr, X, f->py0);
            cairo_line_to(cr, X, f->py0 + 6);
            cairo_stroke(cr);
            text_at(cr, X, f->py0 + 10, buf, 0.5, 1.0);
        } else {
            double Y = uy(f, v);
            cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
            cairo_move_to(cr, f->px0, Y);
            cairo_line_to(cr, f->px1, Y);
            cairo_stroke(cr);
            cairo_set_source_rgb(cr, 0, 0, 0);
            cairo_move_to(cr, f->px0 - 6, Y);
            cairo_line_to(cr, f->px0, Y);
            cairo_stroke(cr);
            text_at(cr, f->px0 - 10, Y, buf, 1.0, 0.5);
        }
    }
}

static void render(cairo_t *cr, const plot *p)
{
    frame f;
    limits(p, &f.x0, &f.x1, &f.y0, &f.y1);
    f.lx = p->log_x;
    f.ly = p->log_y;
    f.px0 = ML;
    f.px1 = W - MR;
    f.py0 = H - MB;
    f.py1 = MT;
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);

    /* ticks and grid */
    cairo_set_font_size(cr, 14);
    cairo_set_line_width(cr, 1.0);
    draw_ticks(cr, &f, 0);
    draw_ticks(cr, &f, 1);

    /* data, clipped to the axes box */
    cairo_save(cr);
    cairo_rectangle(cr, f.px0, f.py1, f.px1 - f.px0, f.py0 - f.py1);
    cairo_clip(cr);
    for (size_t i = 0; i < p->n; i++)
        draw_series(cr, &f, &p->s[i], (int)i);
    cairo_restore(cr);
    size_t nlab = 0, nbox = 0;
    for (size_t i = 0; i < p->n; i++)
        if (p->s[i].point_labels)
            nlab += p->s[i].n;
    double (*box)[4] = nlab ? malloc(nlab * sizeof *box) : NULL;
    for (size_t i = 0; box && i < p->n; i++)
        if (p->s[i].point_labels && p->s[i].style == PLOT_POINTS)
            draw_point_labels(cr, &f, &p->s[i], (int)i, box, &nbox);
    free(box);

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

static cairo_status_t to_file(void *closure, const unsigned char *data, unsigned int len)
{
    return fwrite(data, 1, len, closure) == len ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

/* One figure file: rendered into a temporary beside path, renamed when
 * complete (svg: 0 for the PNG, 1 for the SVG). */
static dl_status write_one(const plot *p, const char *path, int svg, dl_err *err)
{
    dl_out o;
    dl_status st = dl_out_open(&o, path, err);
    if (st != DL_OK)
        return st;
    cairo_status_t cs;
    if (!svg) {
        cairo_surface_t *sf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, W, H);
        cairo_t *cr = cairo_create(sf);
        render(cr, p);
        cs = cairo_status(cr);
        cairo_destroy(cr);
        if (cs == CAIRO_STATUS_SUCCESS)
            cs = cairo_surface_write_to_png_stream(sf, to_file, o.fp);
        cairo_surface_destroy(sf);
    } else {
        cairo_surface_t *sf = cairo_svg_surface_create_for_stream(to_file, o.fp, W, H);
        cairo_t *cr = cairo_create(sf);
        render(cr, p);
        cs = cairo_status(cr);
        cairo_destroy(cr);
        cairo_surface_finish(sf);
        if (cs == CAIRO_STATUS_SUCCESS)
            cs = cairo_surface_status(sf);
        cairo_surface_destroy(sf);
    }
    if (cs != CAIRO_STATUS_SUCCESS) {
        dl_out_abort(&o);
        return dl_fail(err, DL_EIO, "%s: cannot write the figure: %s", path,
                       cairo_status_to_string(cs));
    }
    return dl_out_commit(&o, err);
}

dl_status plot_write(const plot *p, const char *png, const char *svg, dl_err *err)
{
    dl_status st = png ? write_one(p, png, 0, err) : DL_OK;
    if (st == DL_OK && svg)
        st = write_one(p, svg, 1, err);
    return st;
}

void plot_shutdown(void)
{
    /* cairo and fontconfig keep font caches for the life of the process;
     * releasing them keeps the leak checker's report to real leaks. */
    cairo_debug_reset_static_data();
    FcFini();
}
