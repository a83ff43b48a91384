/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_RENDER_H
#define DROPLAB_DL_RENDER_H

/* A top view of the printed dish as a camera would film it, for test clips
 * and slides (droplab animate): the dish, its shelves and the channel drawn
 * with cairo once, then per frame the droplet (a bright anti-aliased disc
 * at its position along the centreline, averaged over the exposure for
 * motion blur) and what a phone adds: Gaussian blur, sensor noise,
 * vignetting, a glare patch from the lid, the droplet's reflection and a
 * tilted camera (foreshortening along an axis).
 *
 * Geometry: world x, y in mm about the dish centre (y up); the dish fills
 * 92 % of the frame's smaller side; the position s along the centreline is
 * at angle s / R_c counter-clockwise from the +x axis.  A tilt of t degrees
 * shortens the world by cos t along the direction at tilt_azimuth_deg.
 * Image coordinates: origin top left, pixel centres at integers. */

#include "dl_error.h"

typedef struct dl_render_opts {
    int width, height;
    double channel_radius_mm, channel_width_mm, dish_diameter_mm, shelf_width_mm;
    double droplet_radius_mm;
    double droplet_min_px;    /* drawn radius at least this, px (a real droplet's bright
                                 spot is larger than the droplet); 1.5 */
    double noise_sd;          /* grey levels; 0 */
    double blur_px;           /* Gaussian optical blur sd, px; 0 */
    double glare;             /* 0..1: a saturating lid reflection over part of the channel */
    double vignette;          /* 0..1: darkening at the corners */
    double reflection;        /* 0..1: the droplet's faint second image beside it */
    double tilt_deg, tilt_azimuth_deg;
    int droplets;             /* 0 (an empty dish), 1, or 2 (a second one half a turn away) */
    unsigned long seed;
} dl_render_opts;

void dl_render_opts_default(dl_render_opts *o);

typedef struct dl_render {
    dl_render_opts o;
    float *bg;                /* static scene, grey levels */
    float *shade;             /* vignetting factor per pixel */
    float *work;              /* one frame being drawn */
    double k;                 /* px per mm */
    double a11, a12, a21, a22;/* world mm (y up) -> image px offset */
    double cx, cy;
    unsigned long long rng;
} dl_render;

dl_status dl_render_init(dl_render *r, const dl_render_opts *o, dl_err *err);
void dl_render_free(dl_render *r);

/* World mm to image px. */
void dl_render_map(const dl_render *r, double X, double Y, double *x, double *y);

/* One frame into gray (width x height): the droplet at the positions
 * s_mm[0..n-1] along the centreline during the exposure (n >= 1, equally
 * weighted); *x_px, *y_px get its true centroid in the image. */
void dl_render_frame(dl_render *r, const double *s_mm, int n, unsigned char *gray,
                     double *x_px, double *y_px);

#endif
