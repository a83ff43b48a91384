/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_GAMMA_BAND_H
#define DROPLAB_DL_GAMMA_BAND_H

/* The band of gamma/gamma_F a shaker --hold session measured, and the
 * model's velocity sd and D over it (docs/statistics.md, "The measured band").
 *
 * Which readings count.  A row of the session log is a reading of the
 * held drive when its state is "running", its `hold` column is "hold",
 * its `sensor` column is "ok", its set gamma_over_gammaF is the run's last
 * one (a target changed by the console starts another experiment: the
 * rows at earlier targets are left out), and it is not within one
 * measurement window ([sensor] window_s from the log's '#' lines, 0.5 s
 * when absent) of the loop's entering hold or of a target change: those
 * windows still average the level before.  Every other running row is
 * left out and counted by its reason (open loop: warm-up before the loop
 * closes, or never closed; frozen or down: a sensor fault; paused: a level
 * set by hand; settling; another target).
 *
 * Held or not.  The drive was held when at least 2 readings count and
 * the loop held (settling included) over DL_BAND_HELD_SHARE of the running
 * time at the last target.
 * Otherwise the band is the open-loop spread: the readings of every
 * running row at the last target whose sensor is "ok" (the sensor measures
 * with the loop open too), and the text says the drive was NOT held.  With
 * no reading at all there is no band (lo = hi = NaN).
 *
 * The band.  lo and hi are the 2.5 and 97.5 % quantiles of the readings
 * (GSL's linear interpolation between order statistics): the range of
 * forcing the droplet spent 95 % of the time in.  Quantiles, not mean +/-
 * 2 sd: a loop following a drifting gain gives a flat, not a normal,
 * spread.  A flat log gives lo = hi = the mean.  The mean's standard error
 * is sd sqrt(tau / n), tau the readings' integrated autocorrelation time
 * (the readings come every 0.1 s from overlapping windows).  The sensor's
 * scale: when gamma_F is the same sensor's reading at the threshold
 * ([sensor] threshold_measured_g > 0 in the log) the scale cancels in the
 * ratio; otherwise the band holds the loop's spread only and says so (no
 * lab key carries a calibration uncertainty). */

#include <stddef.h>

#include "dl_ensemble.h"
#include "dl_error.h"

#define DL_BAND_HELD_SHARE 0.9 /* share of the running time held for "held" */
/* gammas sampled over the band: lo, hi and the points between at equal
 * steps (D is not monotone in gamma: 0.072 at 1.040, 0.046 at 1.045, so
 * the band of D is the min/max over the samples, not the two ends) */
#define DL_BAND_SAMPLES 5
/* the readings' range kept (so a held hour, 36000 rows, fits) */
#define DL_BAND_MAX_ROWS 2000000

typedef struct dl_band_model {
    double gamma;
    dl_interval sd;   /* velocity sd, cm/s, 95 % bootstrap over the starts */
    dl_interval D;    /* D, lambda_F^2/T_F (the paper's convention), 95 % bootstrap */
} dl_band_model;

typedef struct dl_gamma_band {
    char path[512];
    int hold_log;         /* the file has the hold columns (set before any row is read) */
    size_t rows;          /* data rows read */
    size_t running;       /* running rows at the last target */
    size_t used;          /* readings the band is made of */
    /* running rows left out, by reason */
    size_t out_open, out_fault, out_paused, out_settling, out_target, out_sensor;
    double run_s;         /* running time at the last target, s */
    double held_s;        /* of it, held (the loop closed, the sensor ok; settling included), s */
    double used_s;        /* of it, the readings' (held, settled), s */
    double target;        /* the set gamma_over_gammaF at the end (NaN: none running) */
    double window_s;      /* the measurement window, s */
    int held;             /* 1 held, 0 not (the band is the open-loop spread) */
    int scale_cancels;    /* gamma_F measured by the same sensor */
    double mean, sd, se;  /* of the readings (se: of the mean, with their correlation) */
    double tau;           /* integrated autocorrelation time of the readings, rows */
    double sensor_se;     /* median of the readings' own standard error (measured_se) */
    double lo, hi;        /* the band (NaN: no readings) */
    /* the model over the band (dl_gamma_band_model) */
    size_t n_model;
    dl_band_model model[DL_BAND_SAMPLES];
    double sd_min, sd_max, D_min, D_max;         /* of the estimates over the samples */
    double sd_ci_lo, sd_ci_hi, D_ci_lo, D_ci_hi; /* the widest of their 95 % intervals */
    double at_mean_sd, at_mean_D;                /* the model at the mean (interpolated) */
} dl_gamma_band;

/* Reads a session log's hold columns (t_s, state, gamma_over_gammaF,
 * measured_gamma_over_gammaF, measured_se, hold, sensor; others are
 * ignored) into b.  Fails naming the file, line and field: no such
 * column, a reading that is not a number (a NaN is a number only where
 * the loop was not holding), fewer than 2 data rows. */
dl_status dl_gamma_band_read(const char *path, dl_gamma_band *b, dl_err *err);
/* The same from text in memory (`name` in messages). */
dl_status dl_gamma_band_parse(const char *text, size_t len, const char *name, dl_gamma_band *b,
                              dl_err *err);

/* The gammas to run the model at: DL_BAND_SAMPLES from lo to hi at equal
 * steps, or 1 (lo) when lo = hi.  Returns the count; 0 without a band. */
size_t dl_gamma_band_gammas(const dl_gamma_band *b, double *g);

/* The model over the band: one ensemble of each model (models[i] at
 * gammas[i] of dl_gamma_band_gammas, built by the caller through the scene)
 * with configuration c and starts x0[0..n_starts), its velocity sd and D
 * with 95 % bootstrap intervals (`boot` resamples, seed 1). */
dl_status dl_gamma_band_model(dl_gamma_band *b, const dl_model *models, size_t n,
                              const dl_ens_config *c, const double *x0, size_t n_starts,
                              long boot, dl_err *err);

/* One paragraph for a student: the measured gamma with its standard error
 * and how long it was held, what was left out, the band and (when run)
 * the model's sd and D over it; or that the drive was not held. */
void dl_gamma_band_text(const dl_gamma_band *b, char *text, size_t size);

/* The model's value of statistic `sd` (1) or D (0) over the band divided
 * by its value at the mean: *lo, *hi (1, 1 without a model run). */
void dl_gamma_band_ratio(const dl_gamma_band *b, int sd, double *lo, double *hi);

#endif
