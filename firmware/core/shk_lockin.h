/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_SHK_LOCKIN_H
#define DROPLAB_SHK_LOCKIN_H

/* Measuring the bath's acceleration while it is driven: least-squares
 * lock-in demodulation over a sliding window of an accelerometer's samples,
 *
 *     a(t) = c + sum_k [ s_k sin(2 pi k f t) + c_k cos(2 pi k f t) ],  k = 1..3,
 *
 * fitted on the samples' own timestamps (the sensor's clock).  It gives the
 * fundamental's peak amplitude and phase with standard errors (from the
 * residual variance, white noise assumed), the harmonics 2f and 3f in % of
 * the fundamental, and the horizontal/vertical ratio when three axes exist.
 *
 * Two input forms: uniform samples at a known rate (a sound card: sample i
 * at i / rate) and timestamped samples (a phone: its own clock).  Because
 * the fit uses the sample times, a rate below 2f works: 80 Hz sampled at
 * 100 Hz is fitted at its 20 Hz alias (dl_alias_hz, base layer: the same
 * reasoning as the calibration from files).  A harmonic whose alias falls
 * on 0 Hz, on fs/2 or on an earlier term (within 1/window) is dropped and
 * reported as not fitted; a fundamental that cannot be identified is an
 * error.  The nominal rate is only used for that prediction.
 *
 * The window is a ring of chunks of normal-equation sums (no sample is
 * stored): each sample costs one sine/cosine and ~60 multiply-adds, the
 * window any length, memory fixed (sizeof(shk_lockin) ~ 22 kB).  The
 * window holds the current chunk and the `chunks - 1` before it: its span
 * slides in steps of one chunk (window_s / chunks).
 *
 * Core code: no allocation, no I/O, no OS calls.  Not thread-safe on one
 * shk_lockin (one writer and reader; a sound card's samples are handed over
 * through the host's ring buffer first). */

#include <stddef.h>
#include <stdint.h>

#include "dl_error.h"

#define SHK_LOCKIN_AXES 3
#define SHK_LOCKIN_TERMS 7          /* offset + sine and cosine of 3 harmonics */
#ifndef SHK_LOCKIN_MAX_CHUNKS /* a microcontroller's build sets fewer (firmware/mcu: 10) */
#define SHK_LOCKIN_MAX_CHUNKS 32    /* chunks per window at most */
#endif

typedef struct shk_lockin_cfg {
    double f_hz;      /* demodulation frequency in the sensor's clock, Hz; 80 */
    double rate_hz;   /* nominal sampling rate, Hz (alias prediction; uniform input's
                         clock); 0 = far above 6 f, no aliasing; 0 */
    double window_s;  /* sliding window, s; 0.5 */
    int chunks;       /* chunks per window, 2..SHK_LOCKIN_MAX_CHUNKS; 10 (the frequency
                         fit's capture range is +/- chunks / (2 window_s)) */
    int axes;         /* axes per sample, 1 or 3; 1 */
    int vertical;     /* index of the vertical axis, 0..axes-1; 0 */
    double clip;      /* |a| at or above this counts as clipped (sensor units);
                         0 = no check; 0 */
} shk_lockin_cfg;

void shk_lockin_cfg_default(shk_lockin_cfg *c);
/* Names the field and its range on error. */
dl_status shk_lockin_cfg_validate(const shk_lockin_cfg *c, dl_err *err);

/* One chunk's sums (upper triangle of X'X, X'a per axis, sum a^2). */
typedef struct shk_lockin_chunk {
    int64_t index;     /* chunk number floor(t / chunk length); -1 = empty */
    uint32_t n;        /* samples */
    uint32_t clipped;  /* samples with |a| >= clip on any axis */
    double t_first, t_last; /* s, sensor clock */
    double xtx[SHK_LOCKIN_TERMS * (SHK_LOCKIN_TERMS + 1) / 2];
    double xta[SHK_LOCKIN_AXES][SHK_LOCKIN_TERMS];
    double aa[SHK_LOCKIN_AXES];
} shk_lockin_chunk;

typedef struct shk_lockin {
    shk_lockin_cfg cfg;
    double chunk_s;     /* window_s / chunks, s */
    int head;           /* ring slot of the newest chunk */
    double t_last;      /* newest accepted timestamp, s (-inf before the first) */
    uint64_t accepted;  /* samples taken since init or clear */
    uint64_t rejected;  /* samples refused: time not increasing, non-finite */
    shk_lockin_chunk ring[SHK_LOCKIN_MAX_CHUNKS];
} shk_lockin;

/* Validates c and empties the window. */
dl_status shk_lockin_init(shk_lockin *w, const shk_lockin_cfg *c, dl_err *err);
/* Empties the window (a new frequency, a restart). */
void shk_lockin_clear(shk_lockin *w);
/* Empties the window and demodulates at f_hz from now on (> 0, finite;
 * otherwise nothing changes and 0 is returned). */
int shk_lockin_retune(shk_lockin *w, double f_hz);

/* Timestamped input: one sample of cfg.axes values at t_s (sensor clock).
 * Returns 1 if taken, 0 if refused (t not after the previous sample, or a
 * non-finite value: counted in `rejected`).  A gap longer than the window
 * leaves only the new sample in it. */
int shk_lockin_push(shk_lockin *w, double t_s, const double *a);

/* Uniform input (a sound card): `frames` samples of the vertical axis, the
 * first being frame number `first_frame` of a stream at cfg.rate_hz (> 0);
 * x[i * stride] is frame first_frame + i.  Returns the samples taken. */
size_t shk_lockin_push_uniform(shk_lockin *w, const float *x, size_t frames, size_t stride,
                               uint64_t first_frame);

typedef struct shk_lockin_result {
    size_t n;              /* samples in the window */
    double span_s;         /* first to last timestamp, s */
    double t_end_s;        /* newest timestamp, s (sensor clock) */
    double f_hz;           /* demodulated at, Hz */
    double alias_hz[3];    /* where f, 2f, 3f show at the nominal rate, Hz (= k f if none) */
    int fitted[3];         /* term k+1 identifiable and fitted ([0] is always 1 on success) */
    double offset;         /* vertical axis's constant term (gravity + sensor offset) */
    double amp;            /* vertical fundamental, peak, sensor units */
    double amp_se;         /* its standard error */
    double phase_rad;      /* phi of amp sin(2 pi f t + phi), t in the sensor's clock, rad */
    double phase_se_rad;   /* its standard error, rad */
    double harm_pct[2];    /* 2f, 3f peak in % of the fundamental; NaN when not fitted */
    double harm_se_pct[2]; /* their standard errors, %; NaN when not fitted */
    double resid_rms;      /* vertical residual standard deviation, sensor units */
    double h_to_v;         /* hypot of the horizontal fundamentals / vertical; NaN, one axis */
    double h_to_v_se;      /* its standard error (first order); NaN, one axis */
    uint32_t clipped;      /* samples in the window at or above cfg.clip */
} shk_lockin_result;

/* Fits the window.  DL_ENUMERIC with the reason when there are too few
 * samples (under 2 chunks' worth or fewer than the unknowns + 2) or the
 * fundamental cannot be identified (its alias on 0 Hz or fs/2, or a
 * singular design); r is then filled with NaN amplitudes. */
dl_status shk_lockin_measure(const shk_lockin *w, shk_lockin_result *r, dl_err *err);

/* The drive frequency in the sensor's own clock, from the drift of the
 * fundamental's phase from chunk to chunk (a weighted straight line through
 * the unwrapped phases): *f_hz = cfg.f_hz + the drift, *se_hz its standard
 * error (from the chunks' phase errors).  Catches offsets up to
 * +/- chunks / (2 window_s) (5 Hz at 1 s / 10 chunks).  A phone whose clock
 * runs 2 % fast sees 80 Hz at 78.4 Hz: retune to it (shk_lockin_retune)
 * and the amplitude is no longer attenuated by the mismatch.  DL_ENUMERIC
 * when fewer than 3 chunks have enough signal. */
dl_status shk_lockin_frequency(const shk_lockin *w, double *f_hz, double *se_hz, dl_err *err);

/* The same for a recording in arrays (t strictly increasing, one axis):
 * fills the caller's scratch window (cfg's window_s is widened to the
 * record's span), estimates, retunes and repeats until the correction is
 * under its standard error (at most 5 times). */
dl_status shk_lockin_fit_frequency(shk_lockin *scratch, const shk_lockin_cfg *c,
                                   const double *t, const double *a, size_t n, double *f_hz,
                                   double *se_hz, dl_err *err);

#endif
