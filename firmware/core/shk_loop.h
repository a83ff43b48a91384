/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_SHK_LOOP_H
#define DROPLAB_SHK_LOOP_H

/* Holding gamma in the dish: a PI controller on the drive level, fed by a
 * measured peak acceleration (shk_lockin on an accelerometer).
 *
 * The law, in relative units so that one tuning fits any speaker:
 *
 *     m     = measured * ff x / level_window        (delay compensated)
 *     e     = (target - m) / target                 (gamma/gamma_F)
 *     I    += ki e dt                                (only while holding)
 *     level = ff (1 + kp e + I),   ff = target gamma_F / gain   (feed-forward)
 *
 * The measurement is a window's average (0.5 s by default): it lags the
 * level by a quarter second, which a plain PI at 10 Hz would integrate
 * into an overshoot after every change.  Scaling it by the level commanded
 * now over the mean level the window saw (a Smith predictor whose model is
 * the gain alone) removes that lag: what the loop integrates is the error
 * of the speaker's gain.  x = 1 + kp e + I is the last correction factor
 * and ff the present target's feed-forward, so that a new target gives no
 * error at all: it is met at once by the feed-forward with the gain
 * learned so far (no integral kick, no overshoot).  Without level_window (NaN)
 * the raw measurement is used.
 * `gain` is the open-loop calibration (g per unit level).  The level is
 * kept within ff (1 +/- trim) and under max_level; when it is clamped the
 * integral is set back so that it stays at the clamp (anti-windup: no
 * stored error to unwind later); the same for the slew limit.  The caller applies every level through
 * shk_ctl_set_level, so each change is one of the core's ramps and the
 * limiter still bounds every sample.
 *
 * Faults (shk_sense): no new sample for stall_s (stalled), a fundamental
 * under min_snr standard errors (silent), a relative standard error above
 * max_rel_se (noisy), clipped samples (clipping), a measured gain outside
 * [gain / plausible, gain * plausible] (implausible), and what the sensor
 * itself reports (stopped, gone, bad data).  On a fault the level is
 * frozen at the last good one (the last level commanded from a good
 * measurement, never raised), the integral frozen; after freeze_s in
 * fault the loop asks for a ramp down (SHK_LOOP_DOWN) and stays there:
 * it never hunts a lost sensor.  A good measurement before that resumes.
 *
 * Core code: no allocation, no I/O.  Not thread-safe (one control thread). */

#include "dl_error.h"

/* What the loop knows of its sensor and measurement. */
typedef enum shk_sense {
    SHK_SENSE_OK = 0,      /* measuring, within bounds */
    SHK_SENSE_WAIT,        /* no measurement yet (window filling, drive ramping) */
    SHK_SENSE_STALLED,     /* no new sample for stall_s */
    SHK_SENSE_SILENT,      /* samples arrive but the drive is not in them */
    SHK_SENSE_NOISY,       /* standard error too large to hold to */
    SHK_SENSE_CLIPPING,    /* samples at the sensor's full scale */
    SHK_SENSE_IMPLAUSIBLE, /* measured gain far from the open-loop calibration */
    SHK_SENSE_STOPPED,     /* the sensor stopped measuring (a phone's measurement) */
    SHK_SENSE_GONE,        /* the sensor is unreachable (device, network) */
    SHK_SENSE_BAD_DATA,    /* the sensor sent data that could not be used */
    SHK_SENSE_COUNT
} shk_sense;

/* A short lower-case name ("ok", "stalled", ...); "unknown" out of range. */
const char *shk_sense_name(shk_sense s);
/* A sentence for consoles and logs ("no new sample for 1 s"). */
const char *shk_sense_text(shk_sense s);
/* 1 for the states in which the loop must not act on the measurement. */
int shk_sense_is_fault(shk_sense s);

typedef struct shk_loop_cfg {
    double target;       /* gamma/gamma_F to hold; 1 */
    double threshold_g;  /* gamma_F, g; 4.29 */
    double gain_g_per_level; /* open-loop calibration, peak g per unit level (> 0) */
    double max_level;    /* never above, full scale; 0.5 */
    double kp;           /* proportional gain, level fraction per relative error; 0.1 */
    double ki;           /* integral gain, 1/s; 4 */
    double trim;         /* the level stays within ff (1 +/- trim); 0.25 */
    double plausible;    /* measured / expected gain must be within [1/p, p]; 1.5 */
    double max_rel_se;   /* relative standard error above this = noisy: a measurement that
                            cannot resolve the 0.1 % the hold is for; 0.001 */
    double min_snr;      /* fundamental under this many standard errors = silent; 10 */
    double stall_s;      /* no new sample for this long = stalled, s; 1 */
    double freeze_s;     /* frozen this long, then ramp down, s; 5 */
    double settle_s;     /* after the drive reaches its level, wait this long (a window) before
                            trusting a measurement, s; 0.5 */
    double slew_per_s;   /* the level moves at most this fast, full scale per s (a new
                            target far away is reached at the user's ramp rate, not in one
                            correction); 0 = no limit; 0 */
} shk_loop_cfg;

void shk_loop_default(shk_loop_cfg *c);
/* Names the field, its value and range on error. */
dl_status shk_loop_validate(const shk_loop_cfg *c, dl_err *err);

typedef enum shk_loop_mode {
    SHK_LOOP_OPEN = 0, /* not holding: the feed-forward level (before start, settling) */
    SHK_LOOP_HOLD,     /* closed: the level follows the measurement */
    SHK_LOOP_FROZEN,   /* fault: the level frozen at the last good value */
    SHK_LOOP_DOWN      /* fault outlasted freeze_s: the caller ramps down; latched */
} shk_loop_mode;

const char *shk_loop_mode_name(shk_loop_mode m);

/* One update's input. */
typedef struct shk_loop_in {
    double now_s;        /* controller clock, s (monotonic) */
    double sample_s;     /* controller-clock time the newest sample arrived, s
                            (NaN = none yet) */
    int fresh;           /* 1: a new measurement below (a new window end) */
    double amp_g;        /* measured peak acceleration, g */
    double amp_se_g;     /* its standard error, g */
    unsigned clipped;    /* clipped samples in the window */
    double level_now;    /* the drive's envelope now, full scale */
    double level_window; /* mean envelope over the measurement's window as the sensor saw
                            it (output latency included), full scale; NaN = unknown */
    int drive_steady;    /* 1: the drive is running at its target, no start ramp */
    shk_sense sensor;    /* the source's own verdict (OK, STOPPED, GONE, BAD_DATA) */
} shk_loop_in;

typedef struct shk_loop {
    shk_loop_cfg cfg;
    shk_loop_mode mode;
    shk_sense reason;    /* why not holding (SHK_SENSE_OK while holding) */
    double level;        /* level commanded, full scale */
    double good_level;   /* last level commanded from a good measurement */
    double integ;        /* integral term, relative */
    double mult;         /* the last correction factor level / ff (1 before any) */
    double ratio;        /* last measured gamma/gamma_F (NaN = none) */
    double ratio_se;     /* its standard error */
    double err;          /* last relative error (target - ratio) / target */
    double t_prev;       /* time of the last control step, s (NaN = none) */
    double t_steady;     /* since when the drive is steady, s (NaN = not) */
    double t_fault;      /* since when in fault, s (NaN = none) */
    int limited;         /* 1: the last level was clamped (trim or max_level) */
    unsigned long updates; /* control steps taken */
} shk_loop;

/* Validates c; the level starts at the feed-forward value. */
dl_status shk_loop_init(shk_loop *l, const shk_loop_cfg *c, dl_err *err);
/* Feed-forward level for the target: target gamma_F / gain, under max_level. */
double shk_loop_ff(const shk_loop *l);
/* A new target (gamma/gamma_F > 0): keeps the integral (the speaker's gain
 * error it learned) so that a step is met at once by the feed-forward.
 * While holding, l->level becomes ff x at once, within the trim and
 * max_level (and the slew limit, counted as one update): the caller sends
 * it to the drive right away.  Frozen or down: the level does not move. */
dl_status shk_loop_set_target(shk_loop *l, double target, dl_err *err);
/* Back to OPEN at the feed-forward level (after a stop or a reset). */
void shk_loop_restart(shk_loop *l);

/* One step: call at the update rate (about 10 Hz) whether or not a new
 * measurement came (stalls are seen this way).  Returns the level to
 * command (shk_ctl_set_level); when l->mode is SHK_LOOP_DOWN the caller
 * stops the drive instead.  Never above max_level, never raised while
 * not holding. */
double shk_loop_update(shk_loop *l, const shk_loop_in *in);

#endif
