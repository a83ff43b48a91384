/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_SHK_CORE_H
#define DROPLAB_SHK_CORE_H

/* The shaker's portable signal core: a 64-bit phase-accumulator oscillator,
 * a slew-limited amplitude ramp, a hard limiter and the run state machine.
 * No allocation, no OS calls, no printing: it runs as is in a PortAudio
 * callback, in a WAV writer or in a test rendering to memory.
 *
 * Two halves:
 *  - shk_render() is the pure signal path: (shk_dsp state, shk_input
 *    parameters) in, samples out.  Tests call it directly.
 *  - shk_ctl is the control block shared between a control thread (console,
 *    signals) and the audio thread: plain C11 atomics, lock-free on every
 *    target we build for.  shk_ctl_render() snapshots it, calls
 *    shk_render() and publishes the state back.
 *
 * Levels are fractions of the sound card's full scale (1 = 0 dBFS); they
 * never exceed the configured max level, itself at most DL_LEVEL_CEILING
 * (common/params/dl_params.h). */

#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#include "dl_error.h"
#include "dl_params.h"

/* Every level change takes the ramp time, but never less than
 * SHK_RAMP_MIN_S for a full-ceiling swing: the per-sample step of the
 * envelope is at most shk_max_step(rate) = DL_LEVEL_CEILING /
 * (SHK_RAMP_MIN_S * rate).  50 ms keeps even an emergency stop click-free
 * (a 20 Hz cycle), yet short enough to be a stop. */
#define SHK_RAMP_MIN_S 0.05
#define SHK_RAMP_MAX_S 3600.0
/* A signal (Ctrl-C, SIGTERM) ramps down in the ramp time but at most this
 * long: the user wants out, the speaker wants no click. */
#define SHK_SIGNAL_RAMP_S 1.0
/* The detuned strobe's frequency f - delta is kept at least this far above
 * 0: lower, a sound card's AC-coupled output (and a strobe's sync input)
 * no longer passes it, and at 0 the phase would freeze into DC. */
#define SHK_STROBE_MIN_HZ 5.0
#define SHK_RATE_MIN_HZ 8000.0
#define SHK_RATE_MAX_HZ 384000.0
/* Output channels: 1 (drive) or 2 (drive + strobe/sync). */
#define SHK_MAX_CHANNELS 2

typedef enum shk_state {
    SHK_IDLE = 0,    /* never started, silent */
    SHK_RAMP_UP,     /* level rising from 0 to the target */
    SHK_RUNNING,     /* at (or slewing between) nonzero targets */
    SHK_RAMP_DOWN,   /* level falling to 0 after stop or signal */
    SHK_STOPPED,     /* silent after a run; start again allowed */
    SHK_FAULT_RAMP,  /* fault (estop, second signal, underflow): fast ramp to 0,
                        still sounding */
    SHK_FAULT        /* fault, silent, until reset */
} shk_state;

const char *shk_state_name(shk_state s);
/* True for the states in which the drive is silent (level 0, no ramp):
 * idle, stopped and fault; never while a ramp runs (fault-ramping
 * included).  The strobe channel may still be fading: shk_dsp.silent. */
int shk_state_is_safe(shk_state s);

typedef enum shk_strobe {
    SHK_STROBE_OFF = 0, /* channel 2 (if any) silent */
    SHK_STROBE_HALF,    /* sine at f/2: phase-locked sync for a stroboscope */
    SHK_STROBE_DETUNE   /* sine at f - delta: slow-motion stroboscope */
} shk_strobe;

/* Largest per-sample change of the envelope at this sample rate. */
double shk_max_step(double rate_hz);

/* ---- the pure signal path ------------------------------------------------ */

/* One block's parameters, a plain snapshot (no atomics).  The shk_ctl
 * setters validate them, but shk_render() trusts nothing: a NaN or an out
 * of range value still gives a signal under the limit and within the step
 * bound (NaN limit = silence, NaN ramp = the fastest ramp, NaN rate = the
 * highest rate). */
typedef struct shk_input {
    double rate_hz;        /* sample rate, Hz */
    double frequency_hz;   /* drive frequency f, Hz, 0 < f < rate/2 */
    double target_level;   /* requested level, full scale, 0..max_level */
    double max_level;      /* hard limit, full scale, <= DL_LEVEL_CEILING */
    double ramp_s;         /* duration of every level change, s */
    double trim_ramp_s;    /* duration of a level change while running (the hold's
                              corrections, every 0.1 s), s; 0 (or out of range) = ramp_s.
                              Starts, stops and faults keep their own ramps. */
    double strobe_level;   /* channel-2 amplitude, full scale (clamped to max_level) */
    double strobe_delta_hz;/* delta of SHK_STROBE_DETUNE, Hz */
    int strobe;            /* shk_strobe */
    int run;               /* 1: be on (start), 0: be off (stop) */
    int fault;             /* 1: fault: fast ramp to 0 and stay silent */
    int quick;             /* 1: ramps down last at most SHK_SIGNAL_RAMP_S */
    uint64_t stop_after;   /* frames after the start at which the run stops by
                              itself (0 = never); ramps down are extra */
} shk_input;

/* State owned by the thread that renders.  Fill with shk_dsp_init(). */
typedef struct shk_dsp {
    uint64_t phase;        /* drive phase, units of 2^-64 cycle */
    uint64_t phase2;       /* strobe phase, units of 2^-64 cycle */
    double level;          /* present envelope, full scale */
    double seg_from;       /* envelope at the start of the present ramp, full scale */
    double seg_to;         /* envelope the ramp goes to, full scale */
    uint64_t seg_n;        /* ramp length, frames (0 = no ramp in progress) */
    uint64_t seg_k;        /* frames done of the ramp */
    uint64_t inc2;         /* strobe phase increment being played, 2^-64 cycle */
    double s2_level;       /* channel-2 envelope, full scale (slewed, step bounded) */
    double s2_delta;       /* delta being played (SHK_STROBE_DETUNE), Hz */
    int s2_mode;           /* shk_strobe being played: a new mode waits for s2_level 0 */
    int silent;            /* 1: safe state and both channels at 0 */
    uint64_t frames;       /* frames rendered since init */
    uint64_t run_frames;   /* frames since the last start */
    uint64_t limit_hits;   /* samples the hard limiter had to clip */
    int state;             /* shk_state */
    int fault_req;         /* the block's fault request (a reset ends FAULT at 0) */
    int latched;           /* auto-stopped: ignore run = 1 until run = 0 */
    int autostopped;       /* set by shk_render when stop_after fired in this call */
} shk_dsp;

void shk_dsp_init(shk_dsp *d);

/* Renders `frames` interleaved frames of `channels` (2; any other value: 1) floats into
 * out: channel 1 the drive, channel 2 the strobe (silent when off).  If env
 * is non-NULL it receives the drive envelope of every frame (full scale).
 * Pure: depends only on *d and *in; never allocates or blocks.
 * Real-time safe; not thread-safe on one shk_dsp (one renderer). */
void shk_render(shk_dsp *d, const shk_input *in, float *out, size_t frames, int channels,
                float *env);

/* ---- the shared control block ------------------------------------------- */

typedef struct shk_ctl {
    _Atomic double rate_hz;
    _Atomic double frequency_hz;
    _Atomic double target_level;
    _Atomic double max_level;
    _Atomic double ramp_s;
    _Atomic double trim_ramp_s;
    _Atomic double strobe_level;
    _Atomic double strobe_delta_hz;
    atomic_int strobe;
    atomic_int run;
    atomic_int fault;
    atomic_int quick;
    _Atomic uint64_t stop_after;
    /* published by the renderer after every block */
    atomic_int state;
    atomic_int silent;   /* 1: safe state, both channels at 0 */
    _Atomic double level;
    _Atomic uint64_t frames;
    _Atomic uint64_t limit_hits;
    _Atomic uint64_t underflows; /* counted by a back-end */
} shk_ctl;

/* A copy of what the renderer published, for status lines and logs. */
typedef struct shk_status {
    shk_state state;
    double level;         /* envelope now, full scale */
    double target_level;  /* requested, full scale */
    double max_level;     /* limit, full scale */
    double frequency_hz;  /* Hz */
    double ramp_s;        /* s */
    double rate_hz;       /* Hz */
    double time_s;        /* frames rendered / rate, s */
    uint64_t frames;      /* frames rendered */
    uint64_t limit_hits;  /* samples clipped by the limiter */
    uint64_t underflows;  /* back-end underflows */
    int strobe;           /* shk_strobe */
    double strobe_delta_hz; /* Hz */
    int run;              /* requested on/off */
    int fault;            /* fault latched */
    int silent;           /* 1: safe state and both channels at 0 */
    double strobe_level;  /* requested channel-2 amplitude, full scale */
} shk_status;

/* Every shk_ctl_* function: thread-safe (any one control thread), lock-free,
 * not to be called from the audio callback except shk_ctl_render() and
 * shk_ctl_fault().  Setters validate and change nothing on error.
 * Ordering: writers store the parameters, then store run/fault with
 * release; the renderer loads run and fault first, with acquire, then the
 * parameters, so a start sees the level set before it. */
dl_status shk_ctl_init(shk_ctl *c, double rate_hz, double frequency_hz, double max_level,
                       double ramp_s, dl_err *err);
dl_status shk_ctl_set_level(shk_ctl *c, double level, dl_err *err);
/* With a detuned strobe, a frequency at or below delta + SHK_STROBE_MIN_HZ
 * is refused (the strobe frequency f - delta must stay a frequency). */
dl_status shk_ctl_set_frequency(shk_ctl *c, double frequency_hz, dl_err *err);
dl_status shk_ctl_set_ramp(shk_ctl *c, double ramp_s, dl_err *err);
/* The ramp of level changes while running (0 = the ramp time; else
 * SHK_RAMP_MIN_S to SHK_RAMP_MAX_S): the closed loop's small corrections
 * take its update period, while a start or stop keeps the ramp time. */
dl_status shk_ctl_set_trim_ramp(shk_ctl *c, double ramp_s, dl_err *err);
/* Lowers (or raises, up to DL_LEVEL_CEILING) the limit; a target above the
 * new limit is lowered to it. */
dl_status shk_ctl_set_max_level(shk_ctl *c, double max_level, dl_err *err);
/* Channel 2: off, f/2 (phase-locked to the drive) or f - delta (delta
 * above 0, f - delta >= SHK_STROBE_MIN_HZ).  A change fades the strobe out
 * at its old frequency, then in at the new one; the level is clamped to the
 * max level when rendered. */
dl_status shk_ctl_set_strobe(shk_ctl *c, shk_strobe mode, double delta_hz, double level,
                             dl_err *err);
/* Refused in the fault state and with a zero target level. */
dl_status shk_ctl_start(shk_ctl *c, dl_err *err);
void shk_ctl_stop(shk_ctl *c);
/* From the main loop after a signal flag: stop with a short ramp. */
void shk_ctl_signal(shk_ctl *c);
/* Latches a fault: fast ramp to 0, silent until shk_ctl_reset().  Safe from
 * the callback (one atomic store). */
void shk_ctl_fault(shk_ctl *c);
void shk_ctl_reset(shk_ctl *c);
/* Run for `frames` after the next start, then ramp down (0 = no limit). */
void shk_ctl_stop_after(shk_ctl *c, uint64_t frames);
void shk_ctl_status(shk_ctl *c, shk_status *s);

/* Snapshot, render, publish.  Real-time safe: atomics only. */
void shk_ctl_render(shk_ctl *c, shk_dsp *d, float *out, size_t frames, int channels,
                    float *env);

/* One device buffer, as a sound-card callback handles it: an underflow
 * (a gap already reached the speaker) is counted and latches a fault, which
 * ramps down; then the buffer is rendered.  Returns 1 when the stream may
 * complete: `finish` asked for it and the output is silent (a safe state,
 * both channels at 0: never in the middle of a fault's ramp down).
 * Real-time safe (atomics only): the whole of a PortAudio callback. */
int shk_device_block(shk_ctl *c, shk_dsp *d, float *out, size_t frames, int channels,
                     int underflow, int finish);

/* In-memory sink: renders into a caller-owned buffer (tests, benchmarks).
 * Not thread-safe; never allocates. */
typedef struct shk_mem_sink {
    float *buf;        /* interleaved, cap_frames * channels floats */
    size_t cap_frames; /* capacity, frames */
    size_t frames;     /* frames written so far */
    int channels;      /* 1 or 2 */
} shk_mem_sink;

/* Renders min(frames, space left) frames; returns the number rendered. */
size_t shk_mem_render(shk_mem_sink *m, shk_ctl *c, shk_dsp *d, size_t frames);

#endif
