/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_FFMPEG_IMPL_H
#define DROPLAB_DL_FFMPEG_IMPL_H

/* FFmpeg's libraries, loaded when a video is first opened or created, not
 * at every droplab start: linked, they and their ~130 dependencies cost
 * each start of droplab 60 ms of dynamic linking, whatever the command
 * (docs/findings.md, section 12).  Private to dl_video.c: include it after
 * FFmpeg's headers; every FFmpeg function dl_video.c calls is then a
 * pointer in dl_ff, filled by dl_ff_load() from the libraries whose major
 * versions the headers name.  A function missing from this list is a link
 * error (it would pull the libraries back in): `nm -u dl_video.o` shows. */

#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/display.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>

#include "dl_error.h"

#define DL_FF_FUNCS(X) \
    X(av_d2q) \
    X(av_dict_free) \
    X(av_dict_set) \
    X(av_display_rotation_get) \
    X(av_display_rotation_set) \
    X(av_find_best_stream) \
    X(av_find_input_format) \
    X(av_frame_alloc) \
    X(av_frame_free) \
    X(av_frame_get_buffer) \
    X(av_frame_make_writable) \
    X(av_frame_unref) \
    X(av_free) \
    X(av_freep) \
    X(av_get_pix_fmt_name) \
    X(av_interleaved_write_frame) \
    X(av_log_set_callback) \
    X(av_malloc) \
    X(av_packet_alloc) \
    X(av_packet_free) \
    X(av_packet_rescale_ts) \
    X(av_packet_unref) \
    X(av_read_frame) \
    X(av_strdup) \
    X(av_stream_get_side_data) \
    X(av_stream_new_side_data) \
    X(av_strerror) \
    X(av_write_trailer) \
    X(avcodec_alloc_context3) \
    X(avcodec_find_encoder) \
    X(avcodec_find_encoder_by_name) \
    X(avcodec_free_context) \
    X(avcodec_open2) \
    X(avcodec_parameters_from_context) \
    X(avcodec_parameters_to_context) \
    X(avcodec_receive_frame) \
    X(avcodec_receive_packet) \
    X(avcodec_send_frame) \
    X(avcodec_send_packet) \
    X(avformat_alloc_output_context2) \
    X(avformat_close_input) \
    X(avformat_find_stream_info) \
    X(avformat_free_context) \
    X(avformat_new_stream) \
    X(avformat_open_input) \
    X(avformat_write_header) \
    X(avio_alloc_context) \
    X(avio_context_free) \
    X(avio_flush) \
    X(sws_freeContext) \
    X(sws_getCachedContext) \
    X(sws_scale) \

#define DL_FF_MEMBER(name) __typeof__(&name) name;
static struct {
    DL_FF_FUNCS(DL_FF_MEMBER)
} dl_ff __attribute__((unused));

static int dl_ff_state __attribute__((unused)); /* 1 loaded, -1 not */
static char dl_ff_why[320] __attribute__((unused));
static pthread_once_t dl_ff_once __attribute__((unused)) = PTHREAD_ONCE_INIT;

__attribute__((unused)) static void dl_ff_load_once(void)
{
    static const char *const libs[] = {
        "libavutil.so." AV_STRINGIFY(LIBAVUTIL_VERSION_MAJOR),
        "libswscale.so." AV_STRINGIFY(LIBSWSCALE_VERSION_MAJOR),
        "libavcodec.so." AV_STRINGIFY(LIBAVCODEC_VERSION_MAJOR),
        "libavformat.so." AV_STRINGIFY(LIBAVFORMAT_VERSION_MAJOR)};
    enum { NLIB = sizeof libs / sizeof libs[0] };
    void *h[NLIB];
    for (int i = 0; i < NLIB; i++)
        if (!(h[i] = dlopen(libs[i], RTLD_NOW | RTLD_LOCAL))) {
            snprintf(dl_ff_why, sizeof dl_ff_why, "%s", dlerror());
            dl_ff_state = -1;
            return;
        }
    /* dlsym's object pointer into the function pointer: memcpy, which ISO
     * C allows, where a cast would not be */
#define DL_FF_FIND(name)                                                            \
    {                                                                                \
        void *p = NULL;                                                              \
        for (int i = 0; i < NLIB && !p; i++)                                         \
            p = dlsym(h[i], #name);                                                  \
        if (!p) {                                                                    \
            snprintf(dl_ff_why, sizeof dl_ff_why, "no %s in %s ... %s", #name, libs[0], \
                     libs[NLIB - 1]);                                                \
            dl_ff_state = -1;                                                        \
            return;                                                                  \
        }                                                                            \
        memcpy(&dl_ff.name, &p, sizeof p);                                           \
    }
    DL_FF_FUNCS(DL_FF_FIND)
#undef DL_FF_FIND
    dl_ff_state = 1;
}

/* FFmpeg ready, or why not (a clear message naming the library). */
__attribute__((unused)) static dl_status dl_ff_load(dl_err *err)
{
    pthread_once(&dl_ff_once, dl_ff_load_once);
    if (dl_ff_state > 0)
        return DL_OK;
    return dl_fail(err, DL_EIO, "FFmpeg's libraries could not be loaded (%s): make deps installs them",
                   dl_ff_why);
}

#define av_d2q (dl_ff.av_d2q)
#define av_dict_free (dl_ff.av_dict_free)
#define av_dict_set (dl_ff.av_dict_set)
#define av_display_rotation_get (dl_ff.av_display_rotation_get)
#define av_display_rotation_set (dl_ff.av_display_rotation_set)
#define av_find_best_stream (dl_ff.av_find_best_stream)
#define av_find_input_format (dl_ff.av_find_input_format)
#define av_frame_alloc (dl_ff.av_frame_alloc)
#define av_frame_free (dl_ff.av_frame_free)
#define av_frame_get_buffer (dl_ff.av_frame_get_buffer)
#define av_frame_make_writable (dl_ff.av_frame_make_writable)
#define av_frame_unref (dl_ff.av_frame_unref)
#define av_free (dl_ff.av_free)
#define av_freep (dl_ff.av_freep)
#define av_get_pix_fmt_name (dl_ff.av_get_pix_fmt_name)
#define av_interleaved_write_frame (dl_ff.av_interleaved_write_frame)
#define av_log_set_callback (dl_ff.av_log_set_callback)
#define av_malloc (dl_ff.av_malloc)
#define av_packet_alloc (dl_ff.av_packet_alloc)
#define av_packet_free (dl_ff.av_packet_free)
#define av_packet_rescale_ts (dl_ff.av_packet_rescale_ts)
#define av_packet_unref (dl_ff.av_packet_unref)
#define av_read_frame (dl_ff.av_read_frame)
#define av_strdup (dl_ff.av_strdup)
#define av_stream_get_side_data (dl_ff.av_stream_get_side_data)
#define av_stream_new_side_data (dl_ff.av_stream_new_side_data)
#define av_strerror (dl_ff.av_strerror)
#define av_write_trailer (dl_ff.av_write_trailer)
#define avcodec_alloc_context3 (dl_ff.avcodec_alloc_context3)
#define avcodec_find_encoder (dl_ff.avcodec_find_encoder)
#define avcodec_find_encoder_by_name (dl_ff.avcodec_find_encoder_by_name)
#define avcodec_free_context (dl_ff.avcodec_free_context)
#define avcodec_open2 (dl_ff.avcodec_open2)
#define avcodec_parameters_from_context (dl_ff.avcodec_parameters_from_context)
#define avcodec_parameters_to_context (dl_ff.avcodec_parameters_to_context)
#define avcodec_receive_frame (dl_ff.avcodec_receive_frame)
#define avcodec_receive_packet (dl_ff.avcodec_receive_packet)
#define avcodec_send_frame (dl_ff.avcodec_send_frame)
#define avcodec_send_packet (dl_ff.avcodec_send_packet)
#define avformat_alloc_output_context2 (dl_ff.avformat_alloc_output_context2)
#define avformat_close_input (dl_ff.avformat_close_input)
#define avformat_find_stream_info (dl_ff.avformat_find_stream_info)
#define avformat_free_context (dl_ff.avformat_free_context)
#define avformat_new_stream (dl_ff.avformat_new_stream)
#define avformat_open_input (dl_ff.avformat_open_input)
#define avformat_write_header (dl_ff.avformat_write_header)
#define avio_alloc_context (dl_ff.avio_alloc_context)
#define avio_context_free (dl_ff.avio_context_free)
#define avio_flush (dl_ff.avio_flush)
#define sws_freeContext (dl_ff.sws_freeContext)
#define sws_getCachedContext (dl_ff.sws_getCachedContext)
#define sws_scale (dl_ff.sws_scale)

#endif
