/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_TRK_H
#define DROPLAB_DL_TRK_H

/* Tracker (Open Source Physics) project files, .trk: XML (read with
 * libxml2) holding the video clip (start frame, step size, start time, the
 * frame duration), the coordinate system (origin, angle and scale, per key
 * frame), the length unit, and the tracks.  A point-mass track (class
 * ...tracker.PointMass) stores the marked positions in image pixels under
 * its frame numbers; they are converted here to Tracker's world
 * coordinates (y up, in the project's length unit), exactly as Tracker's
 * own data table shows them:
 *
 *     dx = x_px - xorigin,  dy = y_px - yorigin,
 *     x  =   cos(angle) dx / xscale - sin(angle) dy / yscale,
 *     y  = -(sin(angle) dx / xscale + cos(angle) dy / yscale),
 *
 * the inverse of Tracker's image transform (ImageCoordSystem: rotate by
 * the angle, scale by xscale and -yscale, translate to the origin),
 * with the coordinate system of the frame (the last key frame at or before
 * it).  Model tracks (DynamicParticle, AnalyticParticle...) are computed by
 * Tracker, not measured: they are listed, not read. */

#include <stddef.h>

#include "dl_error.h"

typedef struct dl_trk_track {
    char name[128];
    size_t n;            /* marked frames */
    long *frame;         /* video frame numbers, increasing */
    double *t_s;         /* time of each frame, s */
    double *x, *y;       /* world coordinates, in dl_trk.length_unit (or px) */
} dl_trk_track;

typedef struct dl_trk {
    size_t ntracks;
    dl_trk_track *tracks;  /* the point-mass tracks, in file order */
    char models[256];      /* names of the model tracks skipped, "" if none */
    double frame_dt_s;     /* duration of one video frame, s */
    double start_time_s;   /* time of the start frame, s */
    long start_frame, step_size;
    char length_unit[16];  /* "m", "cm", "mm", ... as Tracker writes it; "px" when the
                              project is not calibrated (scale 1) */
    double xscale;         /* pixels per length unit (first key frame) */
    double xorigin, yorigin, angle_rad; /* first key frame */
    char version[32];      /* Tracker's semantic_version, "" if absent */
} dl_trk;

/* Parses a .trk file's bytes data[0..len).  `name` stands for the file in
 * messages.  Fails (DL_EINVAL) on XML that is not well formed, on XML that
 * is not a Tracker project, and on a project without a frame duration or a
 * coordinate system; a project without point-mass tracks parses with
 * ntracks = 0 (the caller says what it holds instead).  Entities are not
 * expanded and nothing is fetched from the network.  Entry point for
 * fuzzing the .trk reader. */
dl_status dl_trk_parse(const char *data, size_t len, const char *name, dl_trk *trk,
                       dl_err *err);
void dl_trk_free(dl_trk *trk);

#endif
