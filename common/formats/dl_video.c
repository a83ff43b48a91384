/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_video.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/display.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>

#include "dl_ffmpeg_impl.h"

#include "dl_out.h"

/* ---- FFmpeg's messages ------------------------------------------------------ */

/* FFmpeg logs to stderr by default; its warnings about a user's file are
 * noise next to droplab's own messages, so the last error line is kept and
 * quoted in the message that names the frame.  (One buffer: the library
 * decodes one video at a time per process.) */
static char last_log[256];

static void log_cb(void *avcl, int level, const char *fmt, va_list ap)
{
    (void)avcl;
    if (level > AV_LOG_ERROR)
        return;
    char buf[256];
    vsnprintf(buf, sizeof buf, fmt, ap);
    size_t n = strlen(buf);
    while (n > 0 && (buf[n - 1] == '\n' || buf[n - 1] == '\r'))
        buf[--n] = '\0';
    if (n > 0)
        snprintf(last_log, sizeof last_log, "%s", buf);
}

static void quiet_ffmpeg(void)
{
    av_log_set_callback(log_cb);
    last_log[0] = '\0';
}

static const char *averr(int code, char *buf, size_t size)
{
    av_strerror(code, buf, size);
    if (last_log[0]) {
        size_t l = strlen(buf);
        snprintf(buf + l, size - l, " (%s)", last_log);
    }
    return buf;
}

/* ---- reading --------------------------------------------------------------- */

typedef struct seq_item {
    long number;
    char *path;
} seq_item;

typedef struct decoder {
    AVFormatContext *fmt;
    AVCodecContext *dec;
    int stream;
    AVPacket *pkt;
    AVFrame *frame;
    int flushing, finished;
} decoder;

struct dl_video {
    dl_video_info info;
    char path[1024];
    decoder d;                /* the file (or the current image) */
    struct SwsContext *sws;
    unsigned char *gray;      /* display frame */
    unsigned char *raw;       /* stored (unrotated) frame */
    size_t gray_cap, raw_cap;
    long read;                /* frames delivered */
    double t_prev, t0;
    int have_t0;
    int keyframes_only;
    int64_t start_pts;
    /* sequences */
    seq_item *items;
    long n_items;
};

static void decoder_close(decoder *d)
{
    av_frame_free(&d->frame);
    av_packet_free(&d->pkt);
    avcodec_free_context(&d->dec);
    avformat_close_input(&d->fmt);
    memset(d, 0, sizeof *d);
}

static dl_status decoder_open(decoder *d, const char *path, const AVInputFormat *ifmt,
                              dl_err *err)
{
    char eb[512];
    memset(d, 0, sizeof *d);
    last_log[0] = '\0';
    int rc = avformat_open_input(&d->fmt, path, ifmt, NULL);
    if (rc < 0)
        return dl_fail(err, DL_EINVAL, "%s: not a video FFmpeg can read (or a truncated one): %s",
                       path, averr(rc, eb, sizeof eb));
    if ((rc = avformat_find_stream_info(d->fmt, NULL)) < 0) {
        decoder_close(d);
        return dl_fail(err, DL_EINVAL, "%s: not a readable video: %s", path,
                       averr(rc, eb, sizeof eb));
    }
    const AVCodec *codec = NULL;
    rc = av_find_best_stream(d->fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    if (rc < 0) {
        decoder_close(d);
        return dl_fail(err, DL_EINVAL, "%s: no video stream in the file%s", path,
                       rc == AVERROR_DECODER_NOT_FOUND ? " that this FFmpeg can decode" : "");
    }
    d->stream = rc;
    AVStream *st = d->fmt->streams[rc];
    d->dec = avcodec_alloc_context3(codec);
    if (!d->dec || avcodec_parameters_to_context(d->dec, st->codecpar) < 0) {
        decoder_close(d);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory for the decoder", path);
    }
    d->dec->thread_count = 0; /* FFmpeg picks: the cores there are */
    d->dec->pkt_timebase = st->time_base;
    if ((rc = avcodec_open2(d->dec, codec, NULL)) < 0) {
        decoder_close(d);
        return dl_fail(err, DL_EINVAL, "%s: cannot open the %s decoder: %s", path, codec->name,
                       averr(rc, eb, sizeof eb));
    }
    d->pkt = av_packet_alloc();
    d->frame = av_frame_alloc();
    if (!d->pkt || !d->frame) {
        decoder_close(d);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
    }
    return DL_OK;
}

/* The next decoded frame into d->frame: 1 = a frame, 0 = the end, < 0 an
 * FFmpeg error. */
static int decoder_next(decoder *d)
{
    for (;;) {
        int rc = avcodec_receive_frame(d->dec, d->frame);
        if (rc == 0)
            return 1;
        if (rc == AVERROR_EOF)
            return 0;
        if (rc != AVERROR(EAGAIN))
            return rc;
        if (d->flushing)
            return 0;
        for (;;) {
            rc = av_read_frame(d->fmt, d->pkt);
            if (rc < 0) {
                if (rc != AVERROR_EOF && !d->fmt->pb->eof_reached)
                    return rc;
                d->flushing = 1;
                rc = avcodec_send_packet(d->dec, NULL);
                if (rc < 0 && rc != AVERROR_EOF)
                    return rc;
                break;
            }
            if (d->pkt->stream_index != d->stream) {
                av_packet_unref(d->pkt);
                continue;
            }
            rc = avcodec_send_packet(d->dec, d->pkt);
            av_packet_unref(d->pkt);
            if (rc < 0 && rc != AVERROR(EAGAIN))
                return rc;
            break;
        }
    }
}

static int rotation_of(const AVStream *st)
{
    size_t size = 0;
    const uint8_t *m = av_stream_get_side_data(st, AV_PKT_DATA_DISPLAYMATRIX, &size);
    if (!m || size < 9 * sizeof(int32_t))
        return 0;
    double theta = -av_display_rotation_get((const int32_t *)(const void *)m);
    if (isnan(theta))
        return 0;
    long r = lround(theta / 90.0) * 90;
    r %= 360;
    if (r < 0)
        r += 360;
    return (int)r;
}

static int grow(unsigned char **buf, size_t *cap, size_t need)
{
    if (*cap >= need)
        return 0;
    unsigned char *p = realloc(*buf, need);
    if (!p)
        return -1;
    *buf = p;
    *cap = need;
    return 0;
}

/* d->frame (any pixel format, any size) to v->gray in display orientation. */
static dl_status to_gray(dl_video *v, const AVFrame *fr, int rotation, dl_video_frame *f,
                         const char *where, dl_err *err)
{
    int w = fr->width, h = fr->height;
    size_t n = (size_t)w * (size_t)h;
    if (w <= 0 || h <= 0)
        return dl_fail(err, DL_EINVAL, "%s: a frame of size %dx%d", where, w, h);
    if (grow(&v->raw, &v->raw_cap, n) || grow(&v->gray, &v->gray_cap, n))
        return dl_fail(err, DL_ENOMEM, "%s: out of memory for a %dx%d frame", where, w, h);
    v->sws = sws_getCachedContext(v->sws, w, h, (enum AVPixelFormat)fr->format, w, h,
                                  AV_PIX_FMT_GRAY8, SWS_BILINEAR, NULL, NULL, NULL);
    if (!v->sws)
        return dl_fail(err, DL_EINVAL, "%s: cannot convert pixel format %s to grey", where,
                       av_get_pix_fmt_name((enum AVPixelFormat)fr->format));
    uint8_t *dst[4] = {rotation ? v->raw : v->gray, NULL, NULL, NULL};
    int dst_stride[4] = {w, 0, 0, 0};
    sws_scale(v->sws, (const uint8_t *const *)fr->data, fr->linesize, 0, h, dst, dst_stride);
    int W = w, H = h;
    if (rotation == 90 || rotation == 270) {
        W = h;
        H = w;
    }
    const unsigned char *s = v->raw;
    unsigned char *g = v->gray;
    /* display pixel (X, Y) from stored (x, y) */
    if (rotation == 90) { /* clockwise: X = h - 1 - y, Y = x */
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                g[(size_t)x * (size_t)W + (size_t)(h - 1 - y)] = s[(size_t)y * (size_t)w + (size_t)x];
    } else if (rotation == 270) { /* X = y, Y = w - 1 - x */
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                g[(size_t)(w - 1 - x) * (size_t)W + (size_t)y] = s[(size_t)y * (size_t)w + (size_t)x];
    } else if (rotation == 180) {
        for (size_t i = 0; i < n; i++)
            g[n - 1 - i] = s[i];
    }
    f->gray = v->gray;
    f->width = W;
    f->height = H;
    return DL_OK;
}

static int cmp_item(const void *a, const void *b)
{
    long x = ((const seq_item *)a)->number, y = ((const seq_item *)b)->number;
    return (x > y) - (x < y);
}

static int image_ext(const char *e)
{
    static const char *const ok[] = {"jpg", "jpeg", "png", "bmp", "tif", "tiff", "pgm", "ppm",
                                     "pbm", "webp", "gif", NULL};
    char l[16];
    size_t n = strlen(e);
    if (n == 0 || n >= sizeof l)
        return 0;
    for (size_t i = 0; i <= n; i++)
        l[i] = (char)tolower((unsigned char)e[i]);
    for (size_t i = 0; ok[i]; i++)
        if (strcmp(l, ok[i]) == 0)
            return 1;
    return 0;
}

static dl_status open_sequence(dl_video *v, const char *path, double fps, dl_err *err)
{
    if (!(fps > 0))
        return dl_fail(err, DL_EINVAL,
                       "%s: a folder of images needs its frame rate (--fps): the time of image "
                       "N is N / fps",
                       path);
    DIR *dir = opendir(path);
    if (!dir)
        return dl_fail(err, DL_EIO, "%s: %s", path, strerror(errno));
    struct dirent *de;
    size_t cap = 0;
    char prefix[256] = "", ext[32] = "", first[256] = "";
    dl_status st = DL_OK;
    while ((de = readdir(dir)) != NULL) {
        const char *name = de->d_name;
        const char *dot = strrchr(name, '.');
        if (name[0] == '.' || !dot || !image_ext(dot + 1))
            continue;
        const char *d = dot;
        while (d > name && isdigit((unsigned char)d[-1]))
            d--;
        if (d == dot || dot - d > 12)
            continue; /* no number (or an absurd one) before the extension */
        size_t pl = (size_t)(d - name);
        if (pl >= sizeof prefix || strlen(dot + 1) >= sizeof ext)
            continue;
        if (v->n_items == 0) {
            memcpy(prefix, name, pl);
            prefix[pl] = '\0';
            snprintf(ext, sizeof ext, "%s", dot + 1);
            snprintf(first, sizeof first, "%s", name);
        } else if (strlen(prefix) != pl || strncmp(prefix, name, pl) != 0 ||
                   strcmp(ext, dot + 1) != 0) {
            st = dl_fail(err, DL_EINVAL,
                         "%s: images of two sequences ('%s' and '%s'): keep one sequence "
                         "(PREFIX<number>.EXT) per folder",
                         path, first, name);
            break;
        }
        if ((size_t)v->n_items == cap) {
            cap = cap ? 2 * cap : 256;
            seq_item *p = realloc(v->items, cap * sizeof *p);
            if (!p) {
                st = dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
                break;
            }
            v->items = p;
        }
        size_t plen = strlen(path) + strlen(name) + 2;
        char *full = malloc(plen);
        if (!full) {
            st = dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
            break;
        }
        snprintf(full, plen, "%s/%s", path, name);
        v->items[v->n_items].number = strtol(d, NULL, 10);
        v->items[v->n_items].path = full;
        v->n_items++;
    }
    closedir(dir);
    if (st != DL_OK)
        return st;
    if (v->n_items == 0)
        return dl_fail(err, DL_EINVAL,
                       "%s: no numbered images (NAME<number>.jpg, .png, ...) in the folder", path);
    qsort(v->items, (size_t)v->n_items, sizeof *v->items, cmp_item);
    for (long i = 1; i < v->n_items; i++)
        if (v->items[i].number == v->items[i - 1].number)
            return dl_fail(err, DL_EINVAL, "%s: '%s' and '%s' have the same frame number %ld",
                           path, v->items[i - 1].path, v->items[i].path, v->items[i].number);
    /* the first image gives the size */
    v->info.is_sequence = 1;
    v->info.fps = fps;
    dl_video_frame f;
    if ((st = dl_video_read_image(v, 0, &f, err)) != DL_OK)
        return st;
    v->info.width = f.width;
    v->info.height = f.height;
    v->info.fps = fps;
    v->info.time_base_s = 1.0 / fps;
    v->info.frames_declared = v->n_items;
    v->info.duration_s = (double)(v->items[v->n_items - 1].number - v->items[0].number + 1) / fps;
    v->info.is_sequence = 1;
    snprintf(v->info.container, sizeof v->info.container, "image sequence (image2, %s)", ext);
    return DL_OK;
}

dl_status dl_video_open(dl_video **out, const char *path, double seq_fps, dl_err *err)
{
    *out = NULL;
    if (dl_ff_load(err) != DL_OK)
        return DL_EIO;
    quiet_ffmpeg();
    struct stat sb;
    if (stat(path, &sb) != 0)
        return dl_fail(err, DL_EIO, "%s: %s", path, strerror(errno));
    dl_video *v = calloc(1, sizeof *v);
    if (!v)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    snprintf(v->path, sizeof v->path, "%s", path);
    v->info.frames_declared = -1;
    dl_status st;
    if (S_ISDIR(sb.st_mode)) {
        st = open_sequence(v, path, seq_fps, err);
    } else {
        st = decoder_open(&v->d, path, NULL, err);
        if (st == DL_OK) {
            AVStream *s = v->d.fmt->streams[v->d.stream];
            v->info.rotation_deg = rotation_of(s);
            int w = v->d.dec->width, h = v->d.dec->height;
            if (v->info.rotation_deg == 90 || v->info.rotation_deg == 270) {
                int t = w;
                w = h;
                h = t;
            }
            v->info.width = w;
            v->info.height = h;
            AVRational r = s->avg_frame_rate.num ? s->avg_frame_rate : s->r_frame_rate;
            v->info.fps = r.num && r.den ? av_q2d(r) : 0;
            v->info.time_base_s = av_q2d(s->time_base);
            if (s->duration != AV_NOPTS_VALUE)
                v->info.duration_s = (double)s->duration * v->info.time_base_s;
            else if (v->d.fmt->duration != AV_NOPTS_VALUE)
                v->info.duration_s = (double)v->d.fmt->duration / AV_TIME_BASE;
            v->info.frames_declared = s->nb_frames > 0 ? (long)s->nb_frames : -1;
            snprintf(v->info.codec, sizeof v->info.codec, "%s", v->d.dec->codec->name);
            snprintf(v->info.container, sizeof v->info.container, "%s", v->d.fmt->iformat->name);
            v->start_pts = s->start_time;
        }
    }
    if (st != DL_OK) {
        dl_video_close(v);
        return st;
    }
    *out = v;
    return DL_OK;
}

const dl_video_info *dl_video_get_info(const dl_video *v) { return &v->info; }
long dl_video_frames_read(const dl_video *v) { return v->read; }

void dl_video_keyframes_only(dl_video *v)
{
    if (v->info.is_sequence || !v->d.dec)
        return;
    v->d.dec->skip_frame = AVDISCARD_NONKEY;
    v->keyframes_only = 1;
}
long dl_video_sequence_length(const dl_video *v) { return v->info.is_sequence ? v->n_items : -1; }

dl_status dl_video_read_image(dl_video *v, long k, dl_video_frame *f, dl_err *err)
{
    if (!v->info.is_sequence || k < 0 || k >= v->n_items)
        return dl_fail(err, DL_EINVAL, "%s: no image %ld", v->path, k);
    decoder d;
    const char *p = v->items[k].path;
    dl_status st = decoder_open(&d, p, av_find_input_format("image2"), err);
    if (st != DL_OK)
        return st;
    int rc = decoder_next(&d);
    char eb[512];
    if (rc <= 0) {
        decoder_close(&d);
        return dl_fail(err, DL_EINVAL, "%s (frame %ld): the image does not decode: %s", p,
                       v->items[k].number, rc == 0 ? "no picture in it" : averr(rc, eb, sizeof eb));
    }
    st = to_gray(v, d.frame, 0, f, p, err);
    decoder_close(&d);
    if (st != DL_OK)
        return st;
    if (v->info.width && (f->width != v->info.width || f->height != v->info.height))
        return dl_fail(err, DL_EINVAL, "%s (frame %ld): %dx%d, the sequence's first image is %dx%d",
                       p, v->items[k].number, f->width, f->height, v->info.width, v->info.height);
    f->number = v->items[k].number;
    f->t_s = (double)f->number / v->info.fps;
    f->stamp_missing = 0;
    return DL_OK;
}

dl_status dl_video_read(dl_video *v, dl_video_frame *f, int *done, dl_err *err)
{
    *done = 0;
    if (v->info.is_sequence) {
        if (v->read >= v->n_items) {
            *done = 1;
            return DL_OK;
        }
        dl_status st = dl_video_read_image(v, v->read, f, err);
        if (st == DL_OK)
            v->read++;
        return st;
    }
    int rc = decoder_next(&v->d);
    char eb[512];
    if (rc < 0)
        return dl_fail(err, DL_EINVAL,
                       "%s: frame %ld (after %.6g s) does not decode: %s (a damaged or truncated "
                       "file?)",
                       v->path, v->read, v->have_t0 ? v->t_prev : 0.0, averr(rc, eb, sizeof eb));
    if (rc == 0) {
        long decl = v->info.frames_declared;
        if (decl > 0 && v->read < decl && !v->keyframes_only)
            return dl_fail(err, DL_EINVAL,
                           "%s: truncated: the file ends after frame %ld (%.6g s) but its "
                           "container declares %ld frames",
                           v->path, v->read - 1, v->t_prev, decl);
        if (v->read == 0)
            return dl_fail(err, DL_EINVAL, "%s: no frame decodes (%s)", v->path,
                           last_log[0] ? last_log : "empty or truncated file");
        *done = 1;
        return DL_OK;
    }
    AVFrame *fr = v->d.frame;
    dl_status st = to_gray(v, fr, v->info.rotation_deg, f, v->path, err);
    int64_t pts = fr->best_effort_timestamp;
    av_frame_unref(fr);
    if (st != DL_OK)
        return st;
    f->number = v->read;
    f->stamp_missing = 0;
    double t;
    if (pts == AV_NOPTS_VALUE) {
        f->stamp_missing = 1;
        t = v->have_t0 ? v->t_prev + (v->info.fps > 0 ? 1.0 / v->info.fps : 0) : 0.0;
    } else {
        if (!v->have_t0 && v->start_pts == AV_NOPTS_VALUE)
            v->start_pts = pts;
        t = (double)(pts - v->start_pts) * v->info.time_base_s;
    }
    if (v->have_t0 && !(t > v->t_prev) && !v->keyframes_only)
        return dl_fail(err, DL_EINVAL,
                       "%s: frame %ld: time stamp %.9g s does not increase (frame %ld has %.9g s)",
                       v->path, v->read, t, v->read - 1, v->t_prev);
    v->have_t0 = 1;
    v->t_prev = t;
    f->t_s = t;
    v->read++;
    return DL_OK;
}

void dl_video_close(dl_video *v)
{
    if (!v)
        return;
    decoder_close(&v->d);
    sws_freeContext(v->sws);
    for (long i = 0; i < v->n_items; i++)
        free(v->items[i].path);
    free(v->items);
    free(v->gray);
    free(v->raw);
    free(v);
}

/* ---- writing --------------------------------------------------------------- */

struct dl_video_writer {
    dl_out out;
    AVFormatContext *fmt;
    AVIOContext *io;
    unsigned char *io_buf;
    AVCodecContext *enc;
    AVStream *st;
    AVFrame *frame;
    AVPacket *pkt;
    struct SwsContext *sws;
    enum AVPixelFormat sws_src;
    unsigned char *rot;
    dl_video_write_opts o;
    int64_t last_pts;
    long frames;
};

void dl_video_write_opts_default(dl_video_write_opts *o)
{
    memset(o, 0, sizeof *o);
    o->tb_num = 1;
    o->tb_den = 30;
    o->fps = 30;
    o->crf = -1;
}

static int io_write(void *opaque, uint8_t *buf, int n)
{
    FILE *fp = opaque;
    return fwrite(buf, 1, (size_t)n, fp) == (size_t)n ? n : AVERROR(EIO);
}

static int64_t io_seek(void *opaque, int64_t off, int whence)
{
    FILE *fp = opaque;
    if (whence & AVSEEK_SIZE) {
        off_t here = ftello(fp);
        if (fseeko(fp, 0, SEEK_END) != 0)
            return AVERROR(EIO);
        off_t end = ftello(fp);
        fseeko(fp, here, SEEK_SET);
        return end;
    }
    if (fseeko(fp, (off_t)off, whence & ~AVSEEK_FORCE) != 0)
        return AVERROR(EIO);
    return ftello(fp);
}

static void writer_free(dl_video_writer *w)
{
    avcodec_free_context(&w->enc);
    av_frame_free(&w->frame);
    av_packet_free(&w->pkt);
    sws_freeContext(w->sws);
    if (w->io) {
        av_freep(&w->io->buffer);
        avio_context_free(&w->io);
    }
    avformat_free_context(w->fmt);
    free(w->rot);
    free(w);
}

void dl_video_abort(dl_video_writer *w)
{
    if (!w)
        return;
    dl_out_abort(&w->out);
    writer_free(w);
}

const char *dl_video_writer_codec(const dl_video_writer *w) { return w->enc->codec->name; }

dl_status dl_video_create(dl_video_writer **out, const char *path, const dl_video_write_opts *o,
                          dl_err *err)
{
    *out = NULL;
    if (dl_ff_load(err) != DL_OK)
        return DL_EIO;
    quiet_ffmpeg();
    char eb[512];
    if (o->width < 16 || o->height < 16 || (o->width & 1) || (o->height & 1) ||
        o->width > 8192 || o->height > 8192)
        return dl_fail(err, DL_EINVAL, "%s: frame size %dx%d: even numbers from 16 to 8192", path,
                       o->width, o->height);
    if (o->tb_num <= 0 || o->tb_den <= 0)
        return dl_fail(err, DL_EINVAL, "%s: time base %d/%d", path, o->tb_num, o->tb_den);
    if (strcmp(path, "-") == 0)
        return dl_fail(err, DL_EINVAL, "a video cannot go to standard output: name a file");
    if (o->rotation_deg % 90 != 0 || o->rotation_deg < 0 || o->rotation_deg >= 360)
        return dl_fail(err, DL_EINVAL, "%s: rotation %d: 0, 90, 180 or 270", path, o->rotation_deg);
    dl_video_writer *w = calloc(1, sizeof *w);
    if (!w)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    w->o = *o;
    w->last_pts = INT64_MIN;
    int rc = avformat_alloc_output_context2(&w->fmt, NULL, NULL, path);
    if (rc < 0 || !w->fmt) {
        free(w);
        return dl_fail(err, DL_EINVAL,
                       "%s: no video container for this file name (use .mp4, .mkv, .mov or .avi)",
                       path);
    }
    const AVCodec *codec = NULL;
    if (o->codec)
        codec = avcodec_find_encoder_by_name(o->codec);
    else if (!(codec = avcodec_find_encoder_by_name("libx264")))
        codec = avcodec_find_encoder(AV_CODEC_ID_MPEG4);
    if (!codec) {
        writer_free(w);
        return dl_fail(err, DL_EINVAL, "%s: no encoder '%s' in this FFmpeg", path,
                       o->codec ? o->codec : "libx264 or mpeg4");
    }
    int sideways = o->rotation_deg == 90 || o->rotation_deg == 270;
    w->enc = avcodec_alloc_context3(codec);
    w->frame = av_frame_alloc();
    w->pkt = av_packet_alloc();
    w->st = avformat_new_stream(w->fmt, NULL);
    if (!w->enc || !w->frame || !w->pkt || !w->st) {
        writer_free(w);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory for the encoder", path);
    }
    w->enc->width = sideways ? o->height : o->width;
    w->enc->height = sideways ? o->width : o->height;
    w->enc->time_base = (AVRational){o->tb_num, o->tb_den};
    w->enc->framerate = av_d2q(o->fps > 0 ? o->fps : (double)o->tb_den / o->tb_num, 1 << 20);
    w->enc->pix_fmt = codec->id == AV_CODEC_ID_MJPEG ? AV_PIX_FMT_YUVJ420P : AV_PIX_FMT_YUV420P;
    w->enc->gop_size = 60;
    if (w->fmt->oformat->flags & AVFMT_GLOBALHEADER)
        w->enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    int crf = o->crf >= 0 ? o->crf : 18;
    AVDictionary *opts = NULL;
    if (strcmp(codec->name, "libx264") == 0) {
        char b[16];
        snprintf(b, sizeof b, "%d", crf);
        av_dict_set(&opts, "crf", b, 0);
        av_dict_set(&opts, "preset", o->preset ? o->preset : "veryfast", 0);
    } else {
        /* MPEG-4 and MJPEG: a fixed quantiser, from crf's 0..51 onto 1..31 */
        w->enc->flags |= AV_CODEC_FLAG_QSCALE;
        w->enc->global_quality = FF_QP2LAMBDA * (1 + crf * 30 / 51);
    }
    rc = avcodec_open2(w->enc, codec, &opts);
    av_dict_free(&opts);
    if (rc < 0) {
        writer_free(w);
        return dl_fail(err, DL_EINVAL, "%s: cannot open the %s encoder: %s", path, codec->name,
                       averr(rc, eb, sizeof eb));
    }
    w->st->time_base = w->enc->time_base;
    avcodec_parameters_from_context(w->st->codecpar, w->enc);
    if (o->rotation_deg) {
        uint8_t *m = av_stream_new_side_data(w->st, AV_PKT_DATA_DISPLAYMATRIX, 9 * sizeof(int32_t));
        if (!m) {
            writer_free(w);
            return dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
        }
        /* read back (dl_video_open, as FFmpeg's players do) as the
         * clockwise rotation -av_display_rotation_get() = rotation_deg */
        av_display_rotation_set((int32_t *)(void *)m, (double)o->rotation_deg);
    }
    w->frame->format = w->enc->pix_fmt;
    w->frame->width = w->enc->width;
    w->frame->height = w->enc->height;
    if (av_frame_get_buffer(w->frame, 0) < 0) {
        writer_free(w);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory for a frame", path);
    }
    if (dl_out_open(&w->out, path, err) != DL_OK) {
        writer_free(w);
        return DL_EIO;
    }
    w->io_buf = av_malloc(1 << 16);
    w->io = w->io_buf ? avio_alloc_context(w->io_buf, 1 << 16, 1, w->out.fp, NULL, io_write, io_seek)
                      : NULL;
    if (!w->io) {
        av_free(w->io_buf);
        dl_video_abort(w);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
    }
    w->fmt->pb = w->io;
    /* avio has its own buffer; stdio's would hide bytes from the muxer's
     * second look at the file (faststart reads it back by name) */
    setvbuf(w->out.fp, NULL, _IONBF, 0);
    av_freep(&w->fmt->url);
    w->fmt->url = av_strdup(w->out.tmp[0] ? w->out.tmp : path);
    AVDictionary *mux = NULL;
    /* MP4/MOV: the index (moov) first, so that a clip cut short still says
     * how many frames it should have had */
    if (strstr(w->fmt->oformat->name, "mp4") || strstr(w->fmt->oformat->name, "mov"))
        av_dict_set(&mux, "movflags", "+faststart", 0);
    rc = avformat_write_header(w->fmt, &mux);
    av_dict_free(&mux);
    if (rc < 0) {
        dl_video_abort(w);
        return dl_fail(err, DL_EIO, "%s: cannot write the header: %s", path,
                       averr(rc, eb, sizeof eb));
    }
    *out = w;
    return DL_OK;
}

static dl_status drain(dl_video_writer *w, dl_err *err)
{
    char eb[512];
    for (;;) {
        int rc = avcodec_receive_packet(w->enc, w->pkt);
        if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF)
            return DL_OK;
        if (rc < 0)
            return dl_fail(err, DL_EIO, "%s: encoding failed: %s", w->out.path,
                           averr(rc, eb, sizeof eb));
        av_packet_rescale_ts(w->pkt, w->enc->time_base, w->st->time_base);
        w->pkt->stream_index = w->st->index;
        rc = av_interleaved_write_frame(w->fmt, w->pkt);
        if (rc < 0)
            return dl_fail(err, DL_EIO, "%s: writing failed: %s", w->out.path,
                           averr(rc, eb, sizeof eb));
    }
}

dl_status dl_video_write(dl_video_writer *w, const unsigned char *pixels, size_t stride,
                         dl_pixel_format fmt, int64_t pts, dl_err *err)
{
    if (pts <= w->last_pts)
        return dl_fail(err, DL_EINVAL, "%s: frame time stamps must increase (%lld after %lld)",
                       w->out.path, (long long)pts, (long long)w->last_pts);
    int W = w->o.width, H = w->o.height, bpp = fmt == DL_PIX_BGRA ? 4 : 1;
    const unsigned char *src = pixels;
    size_t sstride = stride;
    int rot = w->o.rotation_deg;
    if (rot) {
        /* stored = display rotated counter-clockwise by rot, so that a
         * player's clockwise rotation gives the display image back */
        int sw = w->enc->width, sh = w->enc->height;
        if (!w->rot && !(w->rot = malloc((size_t)sw * (size_t)sh * (size_t)bpp)))
            return dl_fail(err, DL_ENOMEM, "out of memory");
        for (int Y = 0; Y < H; Y++)
            for (int X = 0; X < W; X++) {
                int x, y;
                if (rot == 90) { /* display X = sh - 1 - y, Y = x */
                    x = Y;
                    y = sh - 1 - X;
                } else if (rot == 270) { /* X = y, Y = sw - 1 - x */
                    x = sw - 1 - Y;
                    y = X;
                } else {
                    x = sw - 1 - X;
                    y = sh - 1 - Y;
                }
                memcpy(w->rot + ((size_t)y * (size_t)sw + (size_t)x) * (size_t)bpp,
                       pixels + (size_t)Y * stride + (size_t)X * (size_t)bpp, (size_t)bpp);
            }
        src = w->rot;
        sstride = (size_t)sw * (size_t)bpp;
    }
    enum AVPixelFormat sf = fmt == DL_PIX_BGRA ? AV_PIX_FMT_BGRA : AV_PIX_FMT_GRAY8;
    w->sws = sws_getCachedContext(w->sws, w->enc->width, w->enc->height, sf, w->enc->width,
                                  w->enc->height, w->enc->pix_fmt, SWS_BILINEAR, NULL, NULL, NULL);
    if (!w->sws)
        return dl_fail(err, DL_EINVAL, "%s: no pixel conversion", w->out.path);
    if (av_frame_make_writable(w->frame) < 0)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    const uint8_t *sp[4] = {src, NULL, NULL, NULL};
    int ss[4] = {(int)sstride, 0, 0, 0};
    sws_scale(w->sws, sp, ss, 0, w->enc->height, w->frame->data, w->frame->linesize);
    w->frame->pts = pts;
    w->last_pts = pts;
    char eb[512];
    int rc = avcodec_send_frame(w->enc, w->frame);
    if (rc < 0)
        return dl_fail(err, DL_EIO, "%s: frame %ld: encoding failed: %s", w->out.path, w->frames,
                       averr(rc, eb, sizeof eb));
    w->frames++;
    return drain(w, err);
}

dl_status dl_video_finish(dl_video_writer *w, dl_err *err)
{
    char eb[512];
    dl_status st = DL_OK;
    int rc = avcodec_send_frame(w->enc, NULL);
    if (rc < 0 && rc != AVERROR_EOF)
        st = dl_fail(err, DL_EIO, "%s: flushing the encoder: %s", w->out.path,
                     averr(rc, eb, sizeof eb));
    if (st == DL_OK)
        st = drain(w, err);
    if (st == DL_OK && (rc = av_write_trailer(w->fmt)) < 0)
        st = dl_fail(err, DL_EIO, "%s: writing the trailer: %s", w->out.path,
                     averr(rc, eb, sizeof eb));
    if (st == DL_OK) {
        avio_flush(w->io);
        if (w->io->error < 0)
            st = dl_fail(err, DL_EIO, "%s: writing failed: %s", w->out.path,
                         averr(w->io->error, eb, sizeof eb));
    }
    if (st != DL_OK) {
        dl_video_abort(w);
        return st;
    }
    st = dl_out_commit(&w->out, err);
    writer_free(w);
    return st;
}
