/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_ACCEL_H
#define DROPLAB_DL_ACCEL_H

/* Shaker calibration by accelerometer: read a recording of the dish's
 * acceleration (a phone running phyphox, an accelerometer on a
 * microcontroller, or one wired into a sound card), fit the component at the
 * known drive frequency, and report the peak acceleration in g.
 *
 * The fit is linear least squares on the recorded timestamps (GSL multifit):
 *
 *     a(t) = c + sum_k [ s_k sin(2 pi k f t) + c_k cos(2 pi k f t) ],  k = 1..3
 *
 * c is gravity (plus the sensor's offset), removed; A_k = hypot(s_k, c_k) is
 * the peak acceleration of harmonic k.  Because the frequency is known and
 * the real sample times are used, this works below the Nyquist rate: an
 * 80 Hz shake sampled at 100 Hz shows at 20 Hz, and the sine and cosine at
 * 80 Hz evaluated at the sample times are exactly the 20 Hz alias's.  The fit
 * is identifiable as long as no two terms alias onto the same frequency
 * (within the resolution 1/duration) and none aliases onto 0 Hz (confused
 * with gravity) or onto the Nyquist frequency fs/2 (its sine vanishes at the
 * samples).  At 100 Hz, 2f = 160 Hz and 3f = 240 Hz both alias onto 40 Hz:
 * the third harmonic is then dropped and said so.  Aliasing is predicted
 * from the median rate and checked numerically by the design matrix's
 * reciprocal condition number. */

#include <stddef.h>

#include "dl_error.h"

#define DL_ACCEL_HARMONICS 3

/* A recording: samples of up to three axes at shared timestamps. */
typedef struct dl_accel_series {
    size_t n;
    double *t;           /* s, strictly increasing */
    double *a[3];        /* m/s^2 per axis x, y, z; NULL if absent; NaN = missing sample */
    char source[64];     /* "phyphox CSV", "phyphox zip", "CSV", "WAV" */
    char axis_name[3][64]; /* the column each axis came from */
    double clip_m_s2;    /* WAV: the full-scale level, m/s^2; 0 = unknown (CSV) */
    char notes[512];     /* what was assumed while reading (units, columns) */
} dl_accel_series;

typedef struct dl_accel_read_opts {
    double wav_scale_g;  /* WAV: acceleration at full-scale sample 1.0, g (required for WAV) */
    double g_m_s2;       /* gravity used for g units, m/s^2 (dl_params gravity / 1000) */
} dl_accel_read_opts;

/* Reads a phyphox CSV, zip or Excel (.xls, .xlsx) export, a Sensor Logger
 * CSV, a generic time/acceleration CSV, or a WAV (by its content, not its
 * name).  A container (zip, workbook) is read from the member with the
 * most acceleration axes, never by its order.  A column is an acceleration
 * only when its name says so (or is a bare axis x, y, z) and its unit, if
 * given, is one of acceleration.  Errors name the file, line and
 * column: a missing time or acceleration column, a cell that is not a
 * number, time that does not increase, an unreadable zip or WAV. */
dl_status dl_accel_read(const char *path, const dl_accel_read_opts *o, dl_accel_series *s,
                        dl_err *err);
/* The same for a file's bytes in memory, by content: CSV text, a phyphox
 * zip or an .xlsx workbook (a sound file and an .xls are read from their
 * path only).  Entry point for fuzzing the recording readers. */
dl_status dl_accel_parse(const char *data, size_t len, const char *name,
                         const dl_accel_read_opts *o, dl_accel_series *s, dl_err *err);
/* The same for CSV text in memory (`name` stands for the file). */
dl_status dl_accel_parse_csv(const char *text, size_t len, const char *name,
                             const dl_accel_read_opts *o, dl_accel_series *s, dl_err *err);
void dl_accel_free(dl_accel_series *s);

/* The fit of one axis. */
typedef struct dl_accel_fit {
    size_t n;                          /* samples used (non-NaN) */
    double offset_m_s2;                /* c: gravity + offset, m/s^2 */
    double offset_sd_m_s2;             /* its standard error, m/s^2 */
    double amp_m_s2[DL_ACCEL_HARMONICS];    /* A_k, peak, m/s^2 (index k-1) */
    double amp_sd_m_s2[DL_ACCEL_HARMONICS]; /* standard error of A_k, m/s^2 */
    double phase_rad[DL_ACCEL_HARMONICS];   /* phase of sin(2 pi k f (t - t0) + phase) */
    double alias_hz[DL_ACCEL_HARMONICS];    /* where k f shows at the median rate, Hz */
    int fitted[DL_ACCEL_HARMONICS];    /* 0 if harmonic k was dropped (see why) */
    char why[DL_ACCEL_HARMONICS][160]; /* reason a harmonic was dropped */
    double resid_sd_m_s2;              /* residual standard deviation, m/s^2 */
    double rcond;                      /* reciprocal condition number of the design */
    double peak_abs_m_s2;              /* largest |a - c| seen, m/s^2 */
} dl_accel_fit;

/* Fits a[i] at t[i] (NaN samples skipped) at drive frequency f_hz, with
 * `harmonics` in 1..3 harmonics.  fs_hz is the nominal rate for the alias
 * analysis (0 = from the median step).  DL_ENUMERIC, with the reason, when
 * the fundamental cannot be identified (aliases onto 0 Hz or fs/2, or fewer
 * samples than unknowns + 2). */
dl_status dl_accel_fit_axis(const double *t, const double *a, size_t n, double f_hz,
                            int harmonics, double fs_hz, dl_accel_fit *fit, dl_err *err);

/* Why the result may not be trusted (bit flags of dl_accel_report.flags). */
enum {
    DL_ACCEL_SHORT = 1 << 0,      /* under 2 s or under 200 samples */
    DL_ACCEL_CLIPPED = 1 << 1,    /* samples pinned at the sensor's range */
    DL_ACCEL_GAPS = 1 << 2,       /* steps over 3x the median step */
    DL_ACCEL_CONFOUNDED = 1 << 3, /* a harmonic aliases onto the fundamental */
    DL_ACCEL_WEAK = 1 << 4,       /* drive not clearly above the noise */
    DL_ACCEL_JITTER = 1 << 5,     /* the fit shows timestamp errors lowering the amplitude > 1 % */
    DL_ACCEL_LOW_RATE = 1 << 6    /* below 2f: aliased (informative, fine if nothing else) */
};

typedef struct dl_accel_report {
    double f_hz;             /* drive frequency, Hz */
    double rate_hz;          /* mean sampling rate (n - 1) / duration, Hz */
    double duration_s;       /* last - first timestamp, s */
    double jitter_s;         /* standard deviation of the time steps, s (irregular steps with
                              * exact timestamps are harmless: see timing_sd_s) */
    double timing_sd_s;      /* timestamp error sd seen in the vertical fit's residuals, s
                              * (0 when none is detected) */
    double max_gap_s;        /* longest step, s */
    int vertical;            /* axis used as vertical: 0, 1, 2 = x, y, z */
    int have[3];             /* axis present and fitted */
    dl_accel_fit fit[3];
    double peak_g;           /* vertical fundamental, peak, g */
    double peak_sd_g;        /* its standard error, g */
    double h_to_v;           /* hypot of the horizontal fundamentals / vertical; NaN if absent */
    double h_to_v_sd;        /* its standard error (first order) */
    int h_detected;          /* the horizontal amplitude is >= 3 of its standard errors; if
                              * not, h_to_v is noise and h_to_v_upper bounds it */
    double h_to_v_upper;     /* (H + 2 SE(H)) / V: a ~97.5 % upper bound, NaN if absent */
    unsigned flags;          /* DL_ACCEL_* */
    char warnings[1536];     /* one line per reason not to trust it, '\n' separated */
} dl_accel_report;

/* Fits every axis present; `vertical` is 0..2 or -1 (auto: the axis with
 * the largest fundamental).  g_m_s2 converts to g. */
dl_status dl_accel_analyse(const dl_accel_series *s, double f_hz, int vertical, double g_m_s2,
                           dl_accel_report *r, dl_err *err);

#endif
