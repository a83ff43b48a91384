/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_FIRMWARE_SINK_H
#define DROPLAB_FIRMWARE_SINK_H

/* The shaker's back-ends behind one small interface: a sound card through
 * PortAudio (the callback only renders) or a WAV file through libsndfile
 * (the control thread renders).  Both render with shk_ctl_render(), so the
 * card and the file receive the same samples.  (The in-memory sink for
 * tests is in the core: shk_mem_render().)
 *
 * All functions: control thread only, not async-signal-safe. */

#include <stdint.h>
#include <stdio.h>

#include "dl_error.h"
#include "shk_core.h"

typedef struct sink_ops {
    const char *name;
    int realtime; /* 1: frames advance on their own (a device), 0: on play_until */
    /* Plays until the control block's frame counter reaches `frames` or the
     * sink ended (device: waits; file: renders). */
    dl_status (*play_until)(void *self, uint64_t frames, dl_err *err);
    /* 1 while the sink can still play (a stream that completed returns 0). */
    int (*active)(void *self);
    /* Asks the sink to end once the output is silent in a safe state
     * (stopped or fault, both channels at 0; never mid-ramp). */
    void (*finish_on_stop)(void *self);
    /* Metadata strings (file sinks; a no-op on devices). */
    void (*set_meta)(void *self, const char *title, const char *comment);
    /* Ends normally: stops the stream / completes and renames the file. */
    dl_status (*close)(void *self, dl_err *err);
    /* Ends on error: stops the stream / removes the temporary file. */
    void (*abort)(void *self);
} sink_ops;

typedef struct shaker_sink {
    const sink_ops *ops;
    void *self;
} shaker_sink;

/* Writes the drive to `path` (WAV, 24-bit PCM) atomically: temporary file,
 * renamed by close(). */
dl_status sink_wav_open(shaker_sink *s, const char *path, shk_ctl *ctl, int channels,
                        dl_err *err);

/* Opens the output device named exactly `device` (never a fallback) at the
 * control block's rate; fails naming the device and the reason (missing,
 * unsupported rate or channel count, device error). */
dl_status sink_pa_open(shaker_sink *s, const char *device, shk_ctl *ctl, int channels,
                       dl_err *err);

/* The same in full duplex: the device's input channel `in_channel`
 * (1-based) is recorded in the same stream, so input and drive share one
 * clock, and *sensor reads it (samples in g: times g_per_fs, the lab
 * file's [sensor] g_per_full_scale; sample j at frame j / rate).  The
 * sensor is valid until the sink is closed or aborted. */
struct shaker_sensor;
dl_status sink_pa_open_duplex(shaker_sink *s, const char *device, shk_ctl *ctl, int channels,
                              int in_channel, double g_per_fs, struct shaker_sensor *sensor,
                              dl_err *err);

/* Prints the output devices (name, channels, default rate, host API). */
dl_status sink_pa_list(FILE *out, dl_err *err);

#endif
