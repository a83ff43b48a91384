/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_FIRMWARE_HOLD_H
#define DROPLAB_FIRMWARE_HOLD_H

/* `shaker --hold SOURCE`: the closed loop on the host.  Every step (the
 * shaker's 50 ms tick) reads the sensor (sensor.h) into a shk_lockin
 * window; every HOLD_UPDATE_S it measures, runs the shk_loop controller
 * and hands its level to the control block (shk_ctl_set_level: a ramp of
 * the update's length, under the limiter).  It reports the loop's mode
 * changes and faults, and gives the session log's hold columns.
 *
 * Control thread only. */

#include <stdio.h>

#include "dl_error.h"
#include "dl_params.h"
#include "sensor.h"
#include "shk_core.h"
#include "shk_lockin.h"
#include "shk_loop.h"

#define HOLD_UPDATE_S 0.1   /* the controller's period, s */
#ifndef HOLD_LEVEL_HIST /* a microcontroller's build sets smaller ones (firmware/mcu) */
#define HOLD_LEVEL_HIST 256 /* level history (one per tick): 12.8 s at 50 ms */
#define HOLD_BUF 8192       /* samples read per poll at most */
#endif

/* The session log's extra columns (before the event). */
#define HOLD_LOG_COLUMNS                                                                     \
    "measured_gamma_over_gammaF,measured_se,measured_g,harmonic2_pct,harmonic3_pct,"      \
    "hold,sensor"
/* ... and the one after the event (added later: readers of the columns
 * before it are unchanged): the horizontal/vertical ratio of the
 * fundamental, %; "-" for a one-axis sensor (it has no horizontal). */
#define HOLD_LOG_TAIL_COLUMNS "h_over_v_pct"

typedef struct hold {
    int on;               /* --hold given */
    int measure_only;     /* measure, never control (threshold finding) */
    int paused;           /* a level set by hand: open loop until the next 'gamma' */
    int freq_locked;      /* the drive frequency is known in the sensor's clock (always for a
                             uniform source; a clocked one after its first frequency fit) */
    shaker_sensor sensor;
    sensor_info info;
    shk_lockin win;
    shk_loop loop;
    double gamma_F_g;     /* gamma_F, g: the sensor's reading at the threshold when measured,
                             else [bath] threshold_g */
    double rate_hz;       /* the drive's sample rate, Hz */
    double next_update;   /* host clock of the next control step, s */
    double last_sample;   /* host clock of the last new sample, s (NaN = none) */
    double last_t_end;    /* sensor time of the last measured window's end, s */
    uint64_t newest_frame;/* drive frame at the poll that brought the newest sample */
    shk_sense sensor_status;
    char why[256];
    shk_lockin_result res;
    int res_ok;           /* res holds a measurement */
    double level_cmd;     /* last level handed to the control block */
    double level_window;  /* mean drive level over the last measured window (NaN = none) */
    shk_loop_mode last_mode;
    shk_sense last_reason;
    int down_reported;
    /* the drive level as the sensor saw it: (frame, level) every tick */
    uint64_t lh_frame[HOLD_LEVEL_HIST];
    double lh_level[HOLD_LEVEL_HIST];
    int lh_n, lh_k;
    /* the run's held measurements: mean and spread */
    double sum, sum2;
    unsigned long n_held, n_updates, n_faulted, n_running;
    /* the controller's clock, s (monotonic): dl_clock_s by default; a
     * simulation sets its own */
    double (*clock)(void *ctx);
    void *clock_ctx;
    sensor_sample buf[HOLD_BUF];
} hold;

/* Sets up the loop for target gamma/gamma_F from the lab parameters and
 * the opened sensor (taken over: closed by hold_close).  measure_only: the
 * threshold finder (the sweep is not controlled). */
dl_status hold_init(hold *h, const dl_params *p, double target, int measure_only,
                    shaker_sensor sensor, double rate_hz, dl_err *err);

/* One tick: read, and every HOLD_UPDATE_S measure and control.  Messages
 * (mode changes, faults) go to `say`; returns 1 when a log row is due
 * (an update happened). */
int hold_step(hold *h, shk_ctl *ctl, void (*say)(const char *line));

/* A new target gamma/gamma_F (the console's 'gamma'); resumes a pause.
 * The console has just set the open-loop level for it: the loop's own
 * (the feed-forward times the gain correction learned) replaces it at once. */
void hold_set_target(hold *h, shk_ctl *ctl, double target);

/* The columns of HOLD_LOG_COLUMNS for the present state, comma-separated,
 * no trailing comma. */
void hold_log_fields(const hold *h, char *buf, size_t n);
/* The column of HOLD_LOG_TAIL_COLUMNS: h/v in % ("%.4g"), "nan" when there
 * is no measurement, "-" for a one-axis sensor. */
void hold_log_tail(const hold *h, char *buf, size_t n);

/* The measured peak acceleration now, g (NaN when none). */
double hold_measured_g(const hold *h);
/* The same scaled to the drive level `level` (the window's lag behind a
 * sweep removed: measured x level / the window's mean level), g. */
double hold_measured_g_at(const hold *h, double level);

/* The run's summary line (mean and spread of the held gamma). */
void hold_summary(const hold *h, char *buf, size_t n);

void hold_close(hold *h);

#endif
