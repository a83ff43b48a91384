/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_PLOT_H
#define DROPLAB_HOST_PLOT_H

/* The one plotter over cairo (the paper's figures, the benchmarks'): one
 * axes box with labelled axes (units in the labels), tick labels at 1-2-5
 * steps or at decades (log axes), labelled points, an optional legend,
 * written as PNG and SVG.  The
 * plot keeps pointers to the caller's arrays: they must outlive the plot. */

#include <stddef.h>

#include "dl_error.h"

typedef enum plot_style {
    PLOT_LINE,   /* polyline through (x, y) */
    PLOT_POINTS, /* filled circles */
    PLOT_BARS,   /* bars of width `bar_width` centred on x, from y = 0 */
    PLOT_BAND,   /* filled area between y and y2 */
    PLOT_HLINE,  /* a horizontal line at y[0] across the axes */
    PLOT_DASHED  /* dashed polyline */
} plot_style;

typedef struct plot_series {
    plot_style style;
    const char *label;        /* legend entry, NULL for none */
    const double *x, *y, *y2; /* n points (y2: PLOT_BAND only) */
    size_t n;
    double rgb[3];            /* colour, 0..1; {0, 0, 0} picks the series' default */
    double alpha;             /* opacity; 0 means 1 */
    double width;             /* line width (px at 1x) or point radius; 0 = default */
    double bar_width;         /* PLOT_BARS, x units */
    const char *const *point_labels; /* PLOT_POINTS: a label beside each point (NULL:
                                        none), in the series' colour, placed where it
                                        overlaps no earlier label */
} plot_series;

typedef struct plot {
    const char *title;
    const char *xlabel, *ylabel; /* with units, e.g. "t (s)" */
    int fixed_x, fixed_y;        /* use the given limits instead of the data's */
    int log_x, log_y;            /* logarithmic axis: ticks at the decades, 1e+N
                                    (values <= 0 are not drawn) */
    double xmin, xmax, ymin, ymax;
    int legend;                  /* 0 none, 1 top right, 2 top left */
    plot_series *s;
    size_t n, cap;
} plot;

void plot_init(plot *p, const char *title, const char *xlabel, const char *ylabel);
/* Copies the series descriptor (not the data).  DL_ENOMEM on failure. */
dl_status plot_add(plot *p, const plot_series *s, dl_err *err);
void plot_free(plot *p);

/* Writes the figure to `png` (800 x 560 px) and `svg` (either may be NULL),
 * each through a temporary renamed when complete (dl_out). */
dl_status plot_write(const plot *p, const char *png, const char *svg, dl_err *err);

/* Releases cairo's and fontconfig's static caches: call once, after the
 * last figure, when no cairo object is alive (the commands call it before
 * they return). */
void plot_shutdown(void);

/* A few distinguishable colours. */
extern const double plot_colours[6][3];

#endif
