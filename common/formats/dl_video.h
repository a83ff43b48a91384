/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_VIDEO_H
#define DROPLAB_DL_VIDEO_H

/* Video in and out through FFmpeg's libraries (libavformat, libavcodec,
 * libswscale, libavutil); nothing here decodes or encodes by hand.
 *
 * Reading gives 8-bit grey frames (the luma, full range) in display
 * orientation (the container's rotation metadata applied), each with its
 * time from the container's time stamps (variable frame rates and 240 fps
 * time bases kept as they are, time 0 at the stream's start) and its source
 * frame number.  A folder is read as an image sequence: the files named
 * PREFIX<number>.EXT (one prefix and extension for all), each through the
 * image2 demuxer, in the order of their numbers; the number is the frame
 * number (gaps allowed: every 44th frame is frames 0, 44, 88...), the time
 * number / fps.  Memory is one frame, whatever the clip's length.
 *
 * Writing encodes frames (BGRA as cairo draws them, or grey) into any
 * container FFmpeg guesses from the file name (.mp4, .mkv, .avi, .mov),
 * H.264 (libx264) when available, else MPEG-4 part 2; the file is written
 * beside its target and renamed only when complete (dl_out.h). */

#include <stddef.h>
#include <stdint.h>

#include "dl_error.h"

typedef struct dl_video dl_video;

typedef struct dl_video_info {
    int width, height;        /* display size, px (after rotation) */
    double fps;               /* nominal frame rate (container's average; the
                                 sequence's --fps), 0 = unknown */
    double duration_s;        /* 0 = unknown */
    long frames_declared;     /* the container's frame count, -1 = unknown */
    int rotation_deg;         /* clockwise rotation applied for display: 0, 90, 180, 270 */
    double time_base_s;       /* seconds per time-stamp tick (sequences: 1 / fps) */
    int is_sequence;          /* a folder of numbered images */
    char codec[32];
    char container[64];
} dl_video_info;

typedef struct dl_video_frame {
    const unsigned char *gray; /* width x height, row stride = width; valid until the next read */
    int width, height;
    double t_s;               /* from the time stamps, s */
    long number;              /* source frame number (decode order from 0; a sequence's file number) */
    int stamp_missing;        /* the frame had no time stamp: t is the previous + 1/fps */
} dl_video_frame;

/* Opens a video file or a folder of numbered images.  seq_fps is the frame
 * rate of a sequence (required for folders, ignored for files).  Errors say
 * why: not a video (FFmpeg's reason), no video stream, no codec, a folder
 * without numbered images or with names that clash. */
dl_status dl_video_open(dl_video **v, const char *path, double seq_fps, dl_err *err);
const dl_video_info *dl_video_get_info(const dl_video *v);
/* The next frame; *done = 1 (and DL_OK) at the end.  A frame that fails to
 * decode, or a file that ends before the frames its container declares
 * (truncated), is an error naming the frame. */
dl_status dl_video_read(dl_video *v, dl_video_frame *f, int *done, dl_err *err);
/* Files: decode only the key frames from now on (a quick look over a long
 * clip: a phone puts one every second or so); frame numbers and the
 * truncation check then no longer apply.  No-op for sequences. */
void dl_video_keyframes_only(dl_video *v);
/* The frames decoded so far. */
long dl_video_frames_read(const dl_video *v);
/* For sequences: how many images the folder has (-1 for files). */
long dl_video_sequence_length(const dl_video *v);
/* For sequences: reads image k (0-based in number order) without moving the
 * stream (random access for sampling a background). */
dl_status dl_video_read_image(dl_video *v, long k, dl_video_frame *f, dl_err *err);
void dl_video_close(dl_video *v);

typedef struct dl_video_writer dl_video_writer;

typedef enum dl_pixel_format { DL_PIX_BGRA = 0, DL_PIX_GRAY } dl_pixel_format;

typedef struct dl_video_write_opts {
    int width, height;        /* even, >= 16 */
    int tb_num, tb_den;       /* time base of the time stamps passed in, s (1/30, 1/240, 1/90000) */
    double fps;               /* nominal frame rate, for the encoder's rate control */
    int crf;                  /* quality: 0 (lossless) .. 51 (worst, strong block artefacts);
                                 -1 = 18 (visually lossless) */
    int rotation_deg;         /* display rotation to record (0, 90, 180, 270 clockwise): the
                                 frames passed in are the display image, stored rotated back */
    const char *codec;        /* NULL: libx264, else mpeg4; or "mpeg4", "mjpeg", "libx264" */
    const char *preset;       /* libx264's speed preset; NULL = "veryfast" */
} dl_video_write_opts;

void dl_video_write_opts_default(dl_video_write_opts *o);

dl_status dl_video_create(dl_video_writer **w, const char *path, const dl_video_write_opts *o,
                          dl_err *err);
/* One frame in display orientation; pts in the time base, increasing. */
dl_status dl_video_write(dl_video_writer *w, const unsigned char *pixels, size_t stride,
                         dl_pixel_format fmt, int64_t pts, dl_err *err);
/* Flushes the encoder, writes the trailer and renames into place; frees w. */
dl_status dl_video_finish(dl_video_writer *w, dl_err *err);
/* Discards the output (the target is left as it was); frees w.  NULL is a no-op. */
void dl_video_abort(dl_video_writer *w);
/* The encoder used ("libx264", "mpeg4"...). */
const char *dl_video_writer_codec(const dl_video_writer *w);

#endif
