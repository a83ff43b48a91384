/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_LIVE_FOLLOW_H
#define DROPLAB_HOST_LIVE_FOLLOW_H

/* `droplab live --follow SESSION.csv`: tails the shaker's session log (the
 * format is the contract, firmware/README.md: '#' lines, the header
 * t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,event,
 * then a row every 0.1 s and at every change of state; shaker --hold adds
 * seven measurement columns before the event and says when the drive is
 * not held) and reports each new gamma/gamma_F and f.  The shaker writes the log through dl_out: into
 * SESSION.csv.tmp.XXXXXX while it runs, renamed to SESSION.csv at its end;
 * both are followed (the newer one), so a running shaker is followed live.
 * A line is used only once its newline has arrived; a file that shrinks or
 * is replaced is read again from its start; every line that cannot be used
 * is a logged skip naming the file, the line and the reason.
 *
 * Only rows of a shaker that drives (running, ramping-up) are applied: its
 * ramp down, stop, fault and idle rows are not (the model keeps the last
 * driven state instead of following the bath to rest), and a log that has
 * ended (the file under its final name, read to its end: the shaker
 * renames it when it stops) is said so, once.  The rows read in one poll
 * give one change, the last. */

#include <stddef.h>
#include <sys/types.h>

#define LIVE_FOLLOW_LINE_MAX 2048
/* Bytes read at most per poll (a huge file is caught up over several). */
#define LIVE_FOLLOW_READ_MAX 65536

typedef struct live_follow {
    char path[1024];
    char current[1100];    /* the file followed now ("" none) */
    dev_t dev;
    ino_t ino;
    off_t off;
    char line[LIVE_FOLLOW_LINE_MAX];
    size_t line_len;
    int overlong;          /* the line in progress exceeded LIVE_FOLLOW_LINE_MAX */
    long lineno;
    int header_seen;
    int hold_log;          /* the header is shaker --hold's (measurement columns) */
    int held;              /* the last row's drive was held (1), not held (0), unknown (-1) */
    /* the running rows' measured gamma/gamma_F with the sensor ok: a
     * running mean and sum of squared deviations (the cue of live_band.h) */
    long meas_n;
    double meas_mean, meas_m2;
    int missing_said;
    double gamma, f_hz;    /* the last values reported (NaN: none yet) */
    double pend_gamma, pend_f; /* read in this poll, not reported yet (NaN: none) */
    long rows, skipped;
    double last_t;         /* the last row's t_s and state */
    char last_state[24];
    int stopping_said;     /* the shaker's stop said (until it drives again) */
    int ended_said;        /* this file's end said */
} live_follow;

typedef struct live_follow_cb {
    void *user;
    /* a new gamma/gamma_F (NaN: unchanged) and f, Hz (NaN: unchanged) */
    void (*set)(void *user, double gamma, double f_hz);
    /* a line skipped, a file replaced: for the terminal and the page */
    void (*log)(void *user, const char *msg);
} live_follow_cb;

void live_follow_init(live_follow *fw, const char *path);

/* Reads what is new, calling cb for every change and every skip. */
void live_follow_poll(live_follow *fw, const live_follow_cb *cb);

typedef enum live_row {
    LIVE_ROW_DATA,     /* *gamma (NaN: the shaker is not calibrated) and *f_hz set */
    LIVE_ROW_COMMENT,  /* a '#' line */
    LIVE_ROW_HEADER,   /* the column names */
    LIVE_ROW_BAD       /* why says what is wrong */
} live_row;

/* One line of the log without its newline.  gamma and f are checked
 * against the parameter registry's ranges of bath.gamma_ratio and
 * bath.frequency_hz. */
live_row live_follow_parse_row(const char *line, double *gamma, double *f_hz, char *why,
                               size_t why_size);

#endif
