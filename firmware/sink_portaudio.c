/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* PortAudio back-end.  The callback renders and nothing else (no locks,
 * allocation, I/O); a tone ends by frame count (the core's stop_after)
 * and the callback returning paComplete, never by sleeping. */
#include <fcntl.h>
#include <pa_jack.h>
#include <portaudio.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sensor.h"
#include "sink.h"

/* Longest wait for the device to ask for a buffer (real latencies are tens
 * of ms; Pa_Sleep may oversleep, so this counts generously). */
#define STALL_MS 3000

/* The input ring (full duplex): 2^17 samples, 2.7 s at 48 kHz, far more
 * than the hold's 0.1 s between polls. */
#define IN_RING (1u << 17)

typedef struct pa_sink {
    PaStream *stream;
    shk_ctl *ctl;
    shk_dsp dsp;          /* owned by the callback once the stream runs */
    int channels;
    atomic_int finish;    /* 1: complete the stream once stopped or faulted */
    atomic_int completed; /* set by the stream-finished callback */
    char name[256];
    /* full duplex: the input channel's samples, one writer (the callback),
     * one reader (the sensor's poll); sample j is frame j of the stream */
    int in_channels;      /* input channels opened (0: output only) */
    int in_channel;       /* 0-based channel read */
    double g_per_fs;      /* g at a full-scale sample */
    float *ring;          /* IN_RING samples */
    _Atomic uint64_t written;
    atomic_uint overflows; /* the device's input overflow flags */
    uint64_t read;        /* reader's position */
    double latency_s;     /* input + output latency the stream reports, s */
    char sensor_name[300];
} pa_sink;

/* ALSA and JACK print dozens of harmless lines on stderr while PortAudio
 * enumerates devices: hide them around the calls that enumerate or open,
 * unless SHAKER_AUDIO_DEBUG is set (then the user sees everything). */
static int quiet_fd = -1;

static void quiet_begin(void)
{
    if (getenv("SHAKER_AUDIO_DEBUG"))
        return;
    fflush(stderr);
    int devnull = open("/dev/null", O_WRONLY);
    if (devnull < 0)
        return;
    quiet_fd = dup(STDERR_FILENO);
    if (quiet_fd >= 0)
        dup2(devnull, STDERR_FILENO);
    close(devnull);
}

static void quiet_end(void)
{
    if (quiet_fd < 0)
        return;
    fflush(stderr);
    dup2(quiet_fd, STDERR_FILENO);
    close(quiet_fd);
    quiet_fd = -1;
}

static dl_status pa_start_lib(dl_err *err)
{
    /* never start a JACK server as a side effect of listing devices */
    setenv("JACK_NO_START_SERVER", "1", 0);
    /* the JACK client's name (PortAudio's default: "PortAudio"): JACK 2
     * names a client's socket after the client, not its server, so
     * shakers on servers of their own (a test bench running several side
     * by side) need names of their own */
    const char *jn = getenv("SHAKER_JACK_CLIENT");
    if (jn && *jn)
        PaJack_SetClientName(jn);
    quiet_begin();
    PaError e = Pa_Initialize();
    quiet_end();
    if (e != paNoError)
        return dl_fail(err, DL_EIO, "cannot initialise PortAudio: %s", Pa_GetErrorText(e));
    return DL_OK;
}

static int callback(const void *input, void *output, unsigned long frames,
                    const PaStreamCallbackTimeInfo *time_info, PaStreamCallbackFlags flags,
                    void *user)
{
    (void)time_info;
    pa_sink *s = user;
    if (s->in_channels > 0) {
        uint64_t w = atomic_load_explicit(&s->written, memory_order_relaxed);
        const float *in = input;
        for (unsigned long i = 0; i < frames; i++)
            s->ring[(w + i) % IN_RING] =
                in ? in[i * (unsigned long)s->in_channels + (unsigned long)s->in_channel] : 0.0f;
        /* release: the samples are in the ring before the count says so */
        atomic_store_explicit(&s->written, w + frames, memory_order_release);
        if (flags & paInputOverflow)
            atomic_fetch_add_explicit(&s->overflows, 1u, memory_order_relaxed);
    }
    /* an underflow: a gap reached the speaker; the core latches a fault
     * (ramp down) and the main loop reports it */
    int done = shk_device_block(s->ctl, &s->dsp, output, frames, s->channels,
                                (flags & paOutputUnderflow) != 0,
                                atomic_load_explicit(&s->finish, memory_order_acquire));
    return done ? paComplete : paContinue;
}

static void on_finished(void *user)
{
    pa_sink *s = user;
    atomic_store(&s->completed, 1);
}

static int pa_active(void *self)
{
    pa_sink *s = self;
    return !atomic_load(&s->completed) && Pa_IsStreamActive(s->stream) == 1;
}

static dl_status pa_play_until(void *self, uint64_t frames, dl_err *err)
{
    pa_sink *s = self;
    uint64_t last = atomic_load(&s->ctl->frames);
    int idle_ms = 0;
    while (last < frames) {
        PaError a = Pa_IsStreamActive(s->stream);
        if (a < 0)
            return dl_fail(err, DL_EIO, "device '%s': %s", s->name, Pa_GetErrorText(a));
        if (a == 0 || atomic_load(&s->completed))
            return DL_OK;
        Pa_Sleep(2);
        uint64_t now = atomic_load(&s->ctl->frames);
        /* a stream that says it runs but asks for nothing is a dead device */
        idle_ms = now == last ? idle_ms + 2 : 0;
        if (idle_ms > STALL_MS) {
            shk_ctl_fault(s->ctl);
            return dl_fail(err, DL_EIO, "device '%s' stalled: no buffer requested for %d ms",
                           s->name, STALL_MS);
        }
        last = now;
    }
    return DL_OK;
}

static void pa_finish_on_stop(void *self)
{
    pa_sink *s = self;
    atomic_store(&s->finish, 1);
}

static void pa_set_meta(void *self, const char *title, const char *comment)
{
    (void)self;
    (void)title;
    (void)comment;
}

static dl_status pa_close(void *self, dl_err *err)
{
    pa_sink *s = self;
    dl_status st = DL_OK;
    /* Pa_StopStream lets the queued buffers play (silence by now) */
    PaError e = Pa_IsStreamStopped(s->stream) == 1 ? paNoError : Pa_StopStream(s->stream);
    if (e != paNoError)
        st = dl_fail(err, DL_EIO, "device '%s': cannot stop the stream: %s", s->name,
                     Pa_GetErrorText(e));
    e = Pa_CloseStream(s->stream);
    if (e != paNoError && st == DL_OK)
        st = dl_fail(err, DL_EIO, "device '%s': cannot close the stream: %s", s->name,
                     Pa_GetErrorText(e));
    Pa_Terminate();
    free(s->ring);
    free(s);
    return st;
}

static void pa_abort(void *self)
{
    pa_sink *s = self;
    Pa_AbortStream(s->stream);
    Pa_CloseStream(s->stream);
    Pa_Terminate();
    free(s->ring);
    free(s);
}

static const sink_ops pa_ops = {"portaudio", 1, pa_play_until, pa_active, pa_finish_on_stop,
                                pa_set_meta, pa_close, pa_abort};

static void list_names(char *buf, size_t n)
{
    buf[0] = '\0';
    size_t used = 0;
    int count = Pa_GetDeviceCount();
    for (int i = 0; i < count; i++) {
        const PaDeviceInfo *d = Pa_GetDeviceInfo(i);
        if (!d || d->maxOutputChannels < 1)
            continue;
        int w = snprintf(buf + used, n - used, "%s'%s'", used ? ", " : "", d->name);
        if (w < 0 || (size_t)w >= n - used)
            break;
        used += (size_t)w;
    }
    if (!used)
        snprintf(buf, n, "none: no output device found");
}

dl_status sink_pa_list(FILE *out, dl_err *err)
{
    dl_status st = pa_start_lib(err);
    if (st != DL_OK)
        return st;
    int count = Pa_GetDeviceCount();
    if (count < 0) {
        st = dl_fail(err, DL_EIO, "cannot list devices: %s", Pa_GetErrorText(count));
        Pa_Terminate();
        return st;
    }
    int shown = 0;
    fprintf(out, "%-40s %8s %12s  %s\n", "device (--device NAME)", "channels", "default_Hz",
            "host API");
    for (int i = 0; i < count; i++) {
        const PaDeviceInfo *d = Pa_GetDeviceInfo(i);
        if (!d || d->maxOutputChannels < 1)
            continue;
        const PaHostApiInfo *h = Pa_GetHostApiInfo(d->hostApi);
        fprintf(out, "%-40s %8d %12.0f  %s\n", d->name, d->maxOutputChannels,
                d->defaultSampleRate, h ? h->name : "?");
        shown++;
    }
    if (!shown)
        fprintf(out, "(no output device: no sound card, or none PortAudio can open)\n");
    Pa_Terminate();
    return DL_OK;
}

/* ---- the input as a hold sensor ----------------------------------------- */

static size_t in_poll(void *self, sensor_sample *buf, size_t max, shk_sense *status, char *why,
                      size_t why_cap)
{
    pa_sink *s = self;
    *status = SHK_SENSE_OK;
    why[0] = '\0';
    uint64_t w = atomic_load_explicit(&s->written, memory_order_acquire);
    if (w - s->read > IN_RING) {
        /* the reader fell behind a whole ring: skip to what is still there
         * (the timestamps stay exact: sample j is frame j) */
        snprintf(why, why_cap, "input ring overrun: %llu samples skipped",
                 (unsigned long long)(w - IN_RING - s->read));
        s->read = w - IN_RING;
    }
    double rate = atomic_load(&s->ctl->rate_hz);
    size_t n = 0;
    for (; s->read < w && n < max; s->read++, n++) {
        buf[n].t_s = (double)s->read / rate;
        buf[n].a_g[0] = (double)s->ring[s->read % IN_RING] * s->g_per_fs;
        buf[n].a_g[1] = buf[n].a_g[2] = 0.0;
    }
    if (!pa_active(s)) {
        *status = SHK_SENSE_GONE;
        snprintf(why, why_cap, "device '%s': the stream ended", s->name);
    }
    return n;
}

static void in_info(void *self, sensor_info *info)
{
    pa_sink *s = self;
    info->name = s->sensor_name;
    info->axes = 1;
    info->vertical = 0;
    info->rate_hz = atomic_load(&s->ctl->rate_hz);
    info->uniform = 1;
    /* a sample at 0.999 of full scale or beyond: the input is clipping */
    info->clip_g = 0.999 * s->g_per_fs;
    info->latency_s = s->latency_s;
}

/* The sink owns the stream: closing the sensor only stops reading. */
static void in_close(void *self) { (void)self; }

static const sensor_ops in_ops = {in_poll, in_info, in_close};

static dl_status open_stream(shaker_sink *sk, const char *device, shk_ctl *ctl, int channels,
                             int in_channel, double g_per_fs, shaker_sensor *sensor,
                             dl_err *err);

dl_status sink_pa_open(shaker_sink *sk, const char *device, shk_ctl *ctl, int channels,
                       dl_err *err)
{
    return open_stream(sk, device, ctl, channels, -1, 0.0, NULL, err);
}

dl_status sink_pa_open_duplex(shaker_sink *sk, const char *device, shk_ctl *ctl, int channels,
                              int in_channel, double g_per_fs, shaker_sensor *sensor,
                              dl_err *err)
{
    if (in_channel < 1 || in_channel > 64)
        return dl_fail(err, DL_EINVAL, "--hold input:%d: the channel must be 1 to 64",
                       in_channel);
    if (!(g_per_fs > 0))
        return dl_fail(err, DL_EINVAL,
                       "--hold input: the lab file has no [sensor] g_per_full_scale (the "
                       "accelerometer's peak g at a full-scale sample): calibrate it first");
    return open_stream(sk, device, ctl, channels, in_channel - 1, g_per_fs, sensor, err);
}

static dl_status open_stream(shaker_sink *sk, const char *device, shk_ctl *ctl, int channels,
                             int in_channel, double g_per_fs, shaker_sensor *sensor,
                             dl_err *err)
{
    dl_status st = pa_start_lib(err);
    if (st != DL_OK)
        return st;
    char names[512];
    int count = Pa_GetDeviceCount(), found = -1;
    for (int i = 0; i < count && found < 0; i++) {
        const PaDeviceInfo *d = Pa_GetDeviceInfo(i);
        if (d && d->maxOutputChannels > 0 && strcmp(d->name, device) == 0)
            found = i;
    }
    if (found < 0) {
        list_names(names, sizeof names);
        Pa_Terminate();
        return dl_fail(err, DL_EINVAL,
                       "--device: no output device named '%s' (never falling back to the "
                       "default speakers); devices: %s (shaker --list-devices)",
                       device, names);
    }
    /* copies: the device info is freed by Pa_Terminate() */
    const PaDeviceInfo *info = Pa_GetDeviceInfo(found);
    const int max_channels = info->maxOutputChannels;
    const double default_rate = info->defaultSampleRate;
    double rate = atomic_load(&ctl->rate_hz);
    if (max_channels < channels) {
        Pa_Terminate();
        return dl_fail(err, DL_EINVAL, "--device '%s' has %d output channel(s); %d needed%s",
                       device, max_channels, channels, channels == 2 ? " for --strobe" : "");
    }
    const int max_in = info->maxInputChannels;
    const double in_latency = info->defaultHighInputLatency;
    if (in_channel >= 0 && max_in <= in_channel) {
        Pa_Terminate();
        return dl_fail(err, DL_EINVAL,
                       "--hold input:%d: device '%s' has %d input channel(s): the "
                       "accelerometer goes into the output device's own input (one clock)",
                       in_channel + 1, device, max_in);
    }
    PaStreamParameters op = {0}, ip = {0};
    op.device = found;
    op.channelCount = channels;
    op.sampleFormat = paFloat32;
    op.suggestedLatency = info->defaultHighOutputLatency;
    ip.device = found;
    ip.channelCount = in_channel + 1;
    ip.sampleFormat = paFloat32;
    ip.suggestedLatency = in_latency;
    const PaStreamParameters *ipp = in_channel >= 0 ? &ip : NULL;
    quiet_begin();
    PaError e = Pa_IsFormatSupported(ipp, &op, rate);
    quiet_end();
    if (e != paFormatIsSupported) {
        char host[256] = "";
        const PaHostErrorInfo *h = e == paUnanticipatedHostError ? Pa_GetLastHostErrorInfo() : NULL;
        if (h && h->errorText && h->errorText[0])
            snprintf(host, sizeof host, " (%s)", h->errorText);
        dl_fail(err, DL_EINVAL,
                "--device '%s' does not accept %.0f Hz with %d channel(s)%s: %s%s "
                "(its default rate is %.0f Hz: try --rate %.0f)",
                device, rate, channels, ipp ? " out and its input in full duplex" : "",
                Pa_GetErrorText(e), host, default_rate, default_rate);
        Pa_Terminate();
        return DL_EINVAL;
    }
    pa_sink *s = calloc(1, sizeof *s);
    if (!s) {
        Pa_Terminate();
        return dl_fail(err, DL_ENOMEM, "out of memory");
    }
    if (ipp && !(s->ring = calloc(IN_RING, sizeof *s->ring))) {
        free(s);
        Pa_Terminate();
        return dl_fail(err, DL_ENOMEM, "out of memory");
    }
    s->in_channels = ipp ? ip.channelCount : 0;
    s->in_channel = in_channel;
    s->g_per_fs = g_per_fs;
    atomic_init(&s->written, 0);
    atomic_init(&s->overflows, 0);
    snprintf(s->sensor_name, sizeof s->sensor_name, "input:%d of '%s'", in_channel + 1, device);
    s->ctl = ctl;
    s->channels = channels;
    shk_dsp_init(&s->dsp);
    atomic_init(&s->finish, 0);
    atomic_init(&s->completed, 0);
    snprintf(s->name, sizeof s->name, "%s", device);
    quiet_begin();
    e = Pa_OpenStream(&s->stream, ipp, &op, rate, paFramesPerBufferUnspecified, paClipOff,
                      callback, s);
    if (e == paNoError)
        e = Pa_SetStreamFinishedCallback(s->stream, on_finished);
    if (e == paNoError)
        e = Pa_StartStream(s->stream);
    quiet_end();
    if (e != paNoError) {
        st = dl_fail(err, DL_EIO, "--device '%s': cannot open the stream: %s", device,
                     Pa_GetErrorText(e));
        if (s->stream)
            Pa_CloseStream(s->stream);
        free(s->ring);
        free(s);
        Pa_Terminate();
        return st;
    }
    const PaStreamInfo *si = Pa_GetStreamInfo(s->stream);
    s->latency_s = si ? si->inputLatency + si->outputLatency : 0.0;
    sk->ops = &pa_ops;
    sk->self = s;
    if (sensor) {
        sensor->ops = &in_ops;
        sensor->self = s;
    }
    return DL_OK;
}
