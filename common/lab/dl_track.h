/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_TRACK_H
#define DROPLAB_DL_TRACK_H

/* The droplet tracked straight from a video or a folder of numbered images
 * (dl_video.h).
 *
 * 1. Background: the per-pixel temporal median of up to 31 frames spread
 *    over the clip (a first pass that also finds a damaged file before any
 *    output is written).  A droplet that moves is not in it; a droplet that
 *    never moves is, and is then not found (said per frame: lost).
 * 2. The bath: the channel's two edges found on the background (edge
 *    pixels vote for the centre along their gradients; the radial profile
 *    of radially oriented edges gives the circles; the pair whose radius
 *    ratio is the lab file's (R_c - w/2) / (R_c + w/2) is the channel; a
 *    least-squares fit of two concentric circles to their edge pixels
 *    (GSL's nonlinear least squares) refines it), or given (centre and
 *    centreline radius).  Pixels per mm = centreline radius in px / R_c.
 *    A disk-shaped bath: the strongest circle is its rim.
 * 3. Each frame: frame - background inside the mask (the channel, or the
 *    disk), the exposure drift (median difference) removed; blobs of one
 *    sign above threshold_sigma times the robust noise sd (interpolated
 *    MAD) grown down to half of it; the threshold-subtracted centroid of
 *    each (sub-pixel; pixel centres at integers, origin top left).  Blobs
 *    of one pixel, stretched (elongation > 4) or far larger than a droplet
 *    are not candidates.  The droplet is the candidate with the highest
 *    peak; a weaker one close to it is its reflection or shadow (ignored,
 *    noted); a place where candidates show in over half of the frames, or
 *    in a tenth of them at one place over half of the clip, is a fixed
 *    spot, ranked last (alone and far from the track: no position).  Rivals (within 70 % of the peak) are told
 *    apart by the droplet's size when it is known, else by continuity with
 *    the track, else the frame is "ambiguous" with no position; no
 *    candidate is "lost" (or "glare" when the droplet was last seen beside
 *    saturated background).  Positions kept but doubtful are "unsure" with
 *    the reason (weak, glare, jump, continuity, size, fixed spot).  The
 *    largest step allowed grows with the gap in frame numbers (in units of
 *    the usual spacing: every 44th frame is one).  No position is ever
 *    interpolated.
 * 4. Position along the channel: s = R_c * unwrap(atan2(-(y - cy), x - cx))
 *    (counter-clockwise on the screen, as droplab observe's angle with y up),
 *    assuming less than half a turn between two frames with a position. */

#include <stddef.h>
#include <stdio.h>

#include "dl_error.h"

typedef enum dl_bath_kind { DL_BATH_ANNULUS = 0, DL_BATH_DISK } dl_bath_kind;

typedef enum dl_frame_status {
    DL_FRAME_OK = 0,
    DL_FRAME_UNSURE,     /* a position, with a reason in the note */
    DL_FRAME_LOST,       /* no candidate */
    DL_FRAME_GLARE,      /* no candidate, last seen beside saturated background */
    DL_FRAME_AMBIGUOUS   /* two or more droplet-like candidates */
} dl_frame_status;

enum {
    DL_NOTE_REFLECTION = 1u << 0, /* a weaker blob beside the droplet ignored */
    DL_NOTE_CONTINUITY = 1u << 1, /* a second candidate far from the track ignored */
    DL_NOTE_BLUR = 1u << 2,       /* stretched blob (motion blur): elongation > 3 */
    DL_NOTE_WEAK = 1u << 3,       /* peak contrast under 2x the threshold */
    DL_NOTE_EDGE = 1u << 4,       /* blob touches the mask's border */
    DL_NOTE_NO_STAMP = 1u << 5,   /* the frame had no time stamp */
    DL_NOTE_FIXED = 1u << 6,      /* candidates at a fixed spot (in over half the frames) ranked last */
    DL_NOTE_SIZE = 1u << 7,       /* chosen among rivals for having the droplet's size */
    DL_NOTE_GLARE = 1u << 8,      /* beside saturated background: the centroid may be pulled */
    DL_NOTE_JUMP = 1u << 9        /* farther from the last position than the droplet moves */
};

typedef struct dl_track_opts {
    double fps;                /* image folders: frames per second (> 0) */
    dl_bath_kind bath;
    int have_ring;             /* centre and radius given */
    double cx, cy;             /* px */
    double radius_px;          /* annulus: centreline radius; disk: the bath's radius */
    double channel_radius_mm;  /* R_c (lab file) */
    double channel_width_mm;
    double wavelength_mm;
    double droplet_radius_mm;
    double disk_diameter_mm;   /* disk: the bath's diameter for a scale; 0 = pixels only */
    double droplet_px;         /* the droplet's apparent diameter, px; 0 = droplet radius x scale */
    int background_frames;     /* 31; 5..101 */
    double threshold_sigma;    /* 6 */
    /* progress: called now and then with frames done and the expected total
     * (0 if unknown) */
    void (*progress)(void *user, long done, long total);
    void *progress_user;
} dl_track_opts;

void dl_track_opts_default(dl_track_opts *o);

typedef struct dl_track_row {
    long frame;                /* source frame number */
    double t_s;
    double x_px, y_px;         /* NaN without a position */
    double s_mm;               /* annulus: along the centreline; NaN without a position */
    double xd_mm, yd_mm;       /* disk with a scale: about the centre, y up; else NaN */
    dl_frame_status status;
    unsigned notes;            /* DL_NOTE_* */
    int candidates;            /* droplet-like blobs above threshold in the mask */
    int comparable;            /* of them, within 70 % of the strongest's peak (0 unless rivals) */
    double contrast;           /* peak |difference| / noise sigma of the chosen blob; 0 */
} dl_track_row;

typedef struct dl_track_geometry {
    dl_bath_kind bath;
    int fitted;                /* 1 = found automatically, 0 = given */
    double cx, cy;             /* px */
    double r_in, r_out;        /* annulus: edges, px; disk: r_out = the rim */
    double r_centre;           /* annulus: centreline, px */
    double px_per_mm;          /* 0 = unknown (disk without a diameter) */
    double fit_rms_px;         /* rms distance of the edge pixels to the fitted circles */
    size_t fit_points;
} dl_track_geometry;

typedef struct dl_track_result {
    dl_track_row *rows;
    size_t n;
    dl_track_geometry geo;
    int width, height;
    double noise_sigma;        /* robust sd of frame - background, grey levels */
    double threshold;          /* grey levels */
    size_t background_used;    /* frames in the median */
    double glare_fraction;     /* of the mask saturated in the background */
    size_t count[5];           /* frames per dl_frame_status */
    char source[1200];         /* what was read: container, codec, size, rate, rotation */
    unsigned char *first;      /* first frame, width x height grey (for the ring PNG) */
    double channel_radius_mm, wavelength_mm;
} dl_track_result;

/* Tracks the whole clip.  Errors (nothing returned): not a video, a frame
 * that does not decode or a truncated file (named), a ring not found (with
 * the circles that were found), no droplet in any frame, two droplets in
 * most frames (the frames named). */
dl_status dl_track_run(const char *path, const dl_track_opts *o, dl_track_result *r,
                       dl_err *err);
void dl_track_free(dl_track_result *r);

const char *dl_frame_status_name(dl_frame_status s);
/* The notes as words joined by '+' ("reflection+blur"), "" for none. */
void dl_track_notes(unsigned notes, char *buf, size_t size);

/* The track as CSV (after the caller's '#' header lines): annulus
 * t_s,x_mm,x_lambda,frame,x_px,y_px,status,note,candidates,contrast; disk
 * t_s,x_mm,y_mm,... (x_mm, y_mm empty without a scale).  Cells are empty
 * for frames without a position. */
void dl_track_write_csv(FILE *fp, const dl_track_result *r);

/* The first frame with the fitted ring (edges, centreline, centre) and a
 * 10 mm scale bar drawn on it, as a PNG (written atomically). */
dl_status dl_track_ring_png(const dl_track_result *r, const char *path, dl_err *err);

/* The clip again with the track drawn on it (the position and the recent
 * trail, the status of each frame), written to out (atomically). */
dl_status dl_track_preview(const char *video, double fps, const dl_track_result *r,
                           const char *out, dl_err *err);

#endif
