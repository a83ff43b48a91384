/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_OBSERVE_H
#define DROPLAB_DL_OBSERVE_H

/* Observed droplet tracks: Tracker text exports, trackpy CSV and generic CSV
 * (../shared/spec/formats.md) read into the position along the channel
 * centreline against time.
 *
 * The position s (mm) comes, in this order of preference, from
 *   - x, y about a centre given by the caller:   s = R_c * unwrap(atan2(y - cy, x - cx));
 *   - an angle column (Tracker's θ_{r}, theta):  s = R_c * unwrap(theta);
 *   - x, y about the file's origin (Tracker's origin is where the user put it);
 *   - a lone x column: the position itself (a straight or already unrolled channel).
 * R_c is the channel's centreline radius ([channel] channel_radius_mm).  The
 * angle grows counter-clockwise in the file's axes (y up); unwrapping
 * assumes less than half a turn between two marked frames.
 *
 * Columns are found by name, never by position.  Lengths are in mm, cm, m or
 * pixels (with a scale), from the caller, else the header ("x_mm", "x (m)"),
 * else inferred from the track's radius against R_c (and said so).  Angles
 * in degrees or radians: from the caller, else the header, else detected
 * when |theta| exceeds pi (degrees) or from x, y when both are there; an
 * angle that could be either is an error asking for the unit. */

#include <stddef.h>

#include "dl_error.h"
#include "dl_table.h"

typedef enum dl_obs_format {
    DL_OBS_AUTO = 0,
    DL_OBS_TRACKER,
    DL_OBS_TRACKPY,
    DL_OBS_CSV,
    DL_OBS_TRK /* a Tracker .trk project (by content; not a --format) */
} dl_obs_format;

typedef enum dl_angle_unit { DL_ANGLE_AUTO = 0, DL_ANGLE_DEG, DL_ANGLE_RAD } dl_angle_unit;

typedef enum dl_length_unit {
    DL_LEN_AUTO = 0,
    DL_LEN_MM,
    DL_LEN_CM,
    DL_LEN_M,
    DL_LEN_PX,
    DL_LEN_LAMBDA /* wavelengths: only from a header such as x_lambda */
} dl_length_unit;

typedef struct dl_obs_opts {
    dl_obs_format format;     /* DL_OBS_AUTO: from the columns */
    char delimiter;           /* 0 = detect */
    dl_angle_unit angle;      /* DL_ANGLE_AUTO: header, then detection */
    dl_length_unit length;    /* DL_LEN_AUTO: header, then inference */
    double px_per_mm;         /* pixels per mm, for pixel lengths; 0 = none */
    int have_centre;          /* centre_x, centre_y given */
    double centre_x, centre_y;/* channel centre, in the file's length unit */
    double radius_mm;         /* R_c, channel centreline radius, mm (> 0) */
    double fps;               /* frames per second: for files with frames only, and the
                                 frame period of a comparison (dl_frame_grid); 0 = none */
    double wavelength_mm;     /* lambda_F, for x_lambda columns, mm */
    char track[128];          /* the track of a multi-track Tracker export or a .trk
                                 project ("" = the only one; several are refused with
                                 their names) */
    int have_particle;        /* particle given */
    double particle;          /* trackpy's particle to read (several are refused with
                                 their lengths unless one is given) */
} dl_obs_opts;

/* Defaults: auto everything, R_c = 66.3 mm, lambda_F = 4.75 mm. */
void dl_obs_opts_default(dl_obs_opts *o);

typedef struct dl_obs {
    size_t n;
    double *t_s;              /* time, s, strictly increasing */
    double *x_mm;             /* position along the centreline, mm (arc length from angle 0) */
    dl_obs_format format;     /* the format read */
    char delim;               /* delimiter of the file */
    int decimal_comma;
    char title[256];          /* Tracker's track name, "" if none */
    size_t unmarked;          /* rows without a position (skipped) */
    double frame_rate_hz;     /* frames per second: from the whole span and the frame
                                 numbers (dl_frame_grid), else 1 / median step */
    double t_round_s;         /* how far the file's rounding of the times may have moved
                                 them (half a unit of their last digit), s; 0 = exact */
    int have_radius;          /* positions from x, y about a centre: their radii below */
    double radius_median_mm;  /* median distance from the centre, mm */
    double radius_p05_mm, radius_p95_mm; /* its 5 and 95 % quantiles, mm (the radial
                                 spread: a track wider than the channel is not in it) */
    char how[2048];           /* which columns and units were used, one sentence each,
                                 and the cautions (all of them fit) */
} dl_obs;

/* Frame numbers of marked times t[0..n) on a fixed frame rate: frame[i]
 * (frame[0] = 0) and the period *dt_s, from the whole span and the frame
 * numbers (least squares of t on the frame number), not from the median
 * step: a 30 fps track written to 3 decimals has steps of 0.033 and 0.034 s,
 * whose median (0.033 s) drifts by a quarter frame within 25 frames.  With
 * fps > 0 the period is 1/fps.  Each time must lie on the grid within a
 * quarter frame plus t_round_s (the rounding of the written times); else
 * DL_EINVAL naming the first time off the grid (irregular or wrong fps). */
dl_status dl_frame_grid(const double *t, size_t n, double fps, double t_round_s, long *frame,
                        double *dt_s, dl_err *err);

/* Reads and converts.  Errors name the file, line and column: a missing
 * column, a cell that is not a number, time that does not increase, no
 * marked frame, pixels without a scale, an ambiguous angle or length unit. */
dl_status dl_obs_read(const char *path, const dl_obs_opts *o, dl_obs *obs, dl_err *err);
/* The same for a file's bytes in memory: a text table or a Tracker .trk
 * project (by content).  `name` stands for the file in messages.  This is
 * the entry point for fuzzing the track readers. */
dl_status dl_obs_parse(const char *text, size_t len, const char *name,
                           const dl_obs_opts *o, dl_obs *obs, dl_err *err);
void dl_obs_free(dl_obs *obs);

const char *dl_obs_format_name(dl_obs_format f);

#endif
