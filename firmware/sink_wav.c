/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* WAV back-end: renders on the control thread and writes with libsndfile
 * into a temporary file that close() renames over the target. */
#include <errno.h>
#include <sndfile.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dl_out.h"
#include "dl_text.h"
#include "sink.h"

#define BLOCK 1024

typedef struct wav_sink {
    dl_out out;
    SNDFILE *sf;
    shk_ctl *ctl;
    shk_dsp dsp;
    int channels;
    int finish;
    float buf[BLOCK * SHK_MAX_CHANNELS];
} wav_sink;

/* Ends like a device stream: once asked to and silent (never in the middle
 * of a fault's ramp down). */
static int wav_active(void *self)
{
    wav_sink *w = self;
    return !(w->finish && w->dsp.silent && w->dsp.state != SHK_IDLE);
}

static dl_status wav_play_until(void *self, uint64_t frames, dl_err *err)
{
    wav_sink *w = self;
    while (w->dsp.frames < frames) {
        if (!wav_active(w))
            return DL_OK;
        uint64_t left = frames - w->dsp.frames;
        sf_count_t n = left < BLOCK ? (sf_count_t)left : BLOCK;
        shk_ctl_render(w->ctl, &w->dsp, w->buf, (size_t)n, w->channels, NULL);
        if (sf_writef_float(w->sf, w->buf, n) != n)
            return dl_fail(err, DL_EIO, "%s: write error: %s", w->out.path, sf_strerror(w->sf));
    }
    return DL_OK;
}

static void wav_finish_on_stop(void *self) { ((wav_sink *)self)->finish = 1; }

static void wav_set_meta(void *self, const char *title, const char *comment)
{
    wav_sink *w = self;
    /* WAV accepts strings after the data (a LIST chunk written at close),
     * so the comment can describe the whole run. */
    sf_set_string(w->sf, SF_STR_TITLE, title);
    sf_set_string(w->sf, SF_STR_COMMENT, comment);
    sf_set_string(w->sf, SF_STR_SOFTWARE, "droplab shaker " DROPLAB_VERSION " (" DROPLAB_GIT ")");
}

/* libsndfile 1.2 writes the strings of a WAV with no audio frames as a
 * LIST chunk before `data` but leaves it out of the RIFF size (36 for a
 * 448-byte file: Python's wave module and strict readers refuse it).  The
 * RIFF size is by definition the file's size less 8: set it so, whatever
 * the chunks.  Only on a regular file (a FIFO cannot seek back). */
static int fix_riff_size(int fd)
{
    struct stat sb;
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode))
        return 0;
    if (sb.st_size < 12 || sb.st_size - 8 > (off_t)UINT32_MAX)
        return -1;
    unsigned char tag[4], le[4];
    if (pread(fd, tag, 4, 0) != 4 || memcmp(tag, "RIFF", 4) != 0)
        return -1;
    const uint32_t n = (uint32_t)(sb.st_size - 8);
    for (int i = 0; i < 4; i++)
        le[i] = (unsigned char)(n >> (8 * i));
    return pwrite(fd, le, 4, 4) == 4 ? 0 : -1;
}

static dl_status wav_close(void *self, dl_err *err)
{
    wav_sink *w = self;
    int rc = sf_close(w->sf);
    w->sf = NULL;
    dl_status s = DL_OK;
    if (rc == 0 && fix_riff_size(fileno(w->out.fp)) != 0) {
        s = dl_fail(err, DL_EIO, "%s: cannot complete the WAV header: %s", w->out.path,
                    strerror(errno));
        dl_out_abort(&w->out);
    } else if (rc != 0) {
        s = dl_fail(err, DL_EIO, "%s: %s", w->out.path, sf_error_number(rc));
        dl_out_abort(&w->out);
    } else {
        s = dl_out_commit(&w->out, err);
    }
    free(w);
    return s;
}

static void wav_abort(void *self)
{
    wav_sink *w = self;
    if (w->sf)
        sf_close(w->sf);
    dl_out_abort(&w->out);
    free(w);
}

static const sink_ops wav_ops = {"wav", 0, wav_play_until, wav_active, wav_finish_on_stop,
                                 wav_set_meta, wav_close, wav_abort};

dl_status sink_wav_open(shaker_sink *s, const char *path, shk_ctl *ctl, int channels,
                        dl_err *err)
{
    if (strcmp(path, "-") == 0)
        return dl_fail(err, DL_EINVAL, "--wav: give a file name (a WAV header needs seeking)");
    wav_sink *w = calloc(1, sizeof *w);
    if (!w)
        return dl_fail(err, DL_ENOMEM, "--wav: out of memory");
    dl_status st = dl_out_open(&w->out, path, err);
    if (st != DL_OK) {
        free(w);
        return st;
    }
    SF_INFO info = {0};
    info.samplerate = (int)atomic_load(&ctl->rate_hz);
    info.channels = channels;
    /* 24-bit PCM: plays on phones and players (float WAV often does not),
     * quantisation ~ -140 dBFS, far below any distortion of the speaker. */
    info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_24;
    w->sf = sf_open_fd(fileno(w->out.fp), SFM_WRITE, &info, 0);
    if (!w->sf) {
        st = dl_fail(err, DL_EIO, "%s: cannot write a WAV file: %s", path, sf_strerror(NULL));
        dl_out_abort(&w->out);
        free(w);
        return st;
    }
    sf_command(w->sf, SFC_SET_CLIPPING, NULL, SF_TRUE);
    w->ctl = ctl;
    w->channels = channels;
    shk_dsp_init(&w->dsp);
    s->ops = &wav_ops;
    s->self = w;
    return DL_OK;
}
