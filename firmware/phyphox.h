/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_PHYPHOX_H
#define DROPLAB_PHYPHOX_H

/* A phone running phyphox with "Allow remote access" as the shaker's
 * acceleration sensor (host only: libcurl, json-c).
 *
 * The phone serves HTTP on the room's network.  ppx_open reads /config (the
 * experiment's accelerometer buffers), /meta (the sensor's rate) and starts
 * the measurement; ppx_poll then asks /get for the samples past the last one
 * read (`acc_time=T&accX=T%7Cacc_time...`), one request at a time, each
 * bounded in time (ppx_config) and size, so a phone that hangs costs the
 * caller at most timeout_s per poll and never the audio.  Every fault is a
 * status the loop acts on, with a message.
 *
 * Times are the phone's own (s since its measurement started, on its clock,
 * which is not the host's): a drive at f host Hz shows at f / (1 + e) phone
 * Hz for a clock running (1 + e) fast, so the drive's frequency is fitted in
 * the phone's timestamps (shk_lockin_frequency).  Below 2f the drive shows
 * at its alias; the lock-in's fit at f over the actual timestamps is the fit
 * at the alias.
 *
 * Not thread-safe: one client per thread. */

#include <stddef.h>

#include "dl_error.h"
#include "sensor.h"

typedef enum ppx_status {
    PPX_OK = 0,     /* the answer was good (it may hold no new sample yet) */
    PPX_STALLED,    /* the phone measures but sent no new sample for stall_s */
    PPX_STOPPED,    /* the phone is not measuring (stopped on the phone) */
    PPX_GONE,       /* no answer: refused, timed out, not reachable */
    PPX_BAD_ANSWER, /* an answer that is not the app's: HTTP error, not JSON, cut,
                     * null values, too large, buffers missing */
    PPX_STATUS_COUNT
} ppx_status;

const char *ppx_status_name(ppx_status s);

typedef struct ppx_config {
    double connect_timeout_s; /* to open a connection, s; 0.3 */
    double timeout_s;         /* a whole request, s; 0.5 (the app answers in tens of ms) */
    double stall_s;           /* no new sample for this long while measuring: stalled, s; 1 */
    size_t max_answer_bytes;  /* a longer answer is refused (and the client skips ahead); 1 MiB */
    int start;                /* start the measurement if the phone is not measuring; 1 */
} ppx_config;

void ppx_config_default(ppx_config *c);

/* One sample: the phone's time (s) and acceleration along its x, y, z
 * (m/s^2, "Acceleration with g"). */
typedef struct ppx_sample {
    double t;
    double a[3];
} ppx_sample;

/* The experiment's buffer names (from /config): x, y, z and time. */
#define PPX_NAME_MAX 64
typedef struct ppx_names {
    char buf[4][PPX_NAME_MAX];
} ppx_names;

/* ---- the connection ---------------------------------------------------- */

typedef struct ppx_client ppx_client;

/* "phyphox:http://ADDR[:PORT][/]" -> "http://ADDR:PORT" in base[n] (port 80
 * if none, as iOS serves).  Refused with a message: another scheme, user or
 * password, a path, query or fragment, a bad port, an empty or odd host. */
dl_status ppx_parse_url(const char *spec, char *base, size_t n, dl_err *err);

/* Connects (spec as for ppx_parse_url): /config, /meta, and /control start
 * if the phone is not measuring (cfg->start).  NULL on failure with the
 * reason in err; cfg NULL for the defaults. */
ppx_client *ppx_open(const char *spec, const ppx_config *cfg, dl_err *err);
void ppx_close(ppx_client *c);

/* One /get: writes at most cap new samples (each strictly later than every
 * one before) to out, their count to *n; more come at the next poll.  A
 * fault's reason goes in msg (also with PPX_OK when samples were dropped:
 * msg->msg is "" otherwise).  Samples with a null value are dropped and
 * counted, the others kept (PPX_BAD_ANSWER); after an answer over the size
 * limit the next poll starts from the phone's newest sample.  A measurement
 * cleared on the phone (its time restarts) is noticed after stall_s / 2 of
 * quiet (its new times are under the last read for as long as it had run:
 * a clear within stall_s / 2 of its start goes unseen, the samples until
 * its time passes the last read lost); the times delivered then go on from
 * the last one (PPX_OK with the message), so they always increase. */
ppx_status ppx_poll(ppx_client *c, ppx_sample *out, size_t cap, size_t *n, dl_err *msg);

/* /control?cmd=start or stop. */
dl_status ppx_control(ppx_client *c, const char *cmd, dl_err *err);

typedef struct ppx_info {
    char base[128];      /* http://ADDR:PORT */
    ppx_names names;     /* the buffers read */
    char sensor[32];     /* the /config input used ("accelerometer") */
    double rate_hz;      /* the sensor's rate from /meta (1e6 / MinDelay), 0 unknown */
    double range_m_s2;   /* its full scale from /meta ("Range"), m/s^2; 0 unknown */
    double request_s;    /* the mean time of the answered requests so far, s */
    unsigned long polls, samples, nulls, skipped_answers, faults;
    unsigned long clears;  /* the phone's measurement cleared under the client */
} ppx_info;

void ppx_get_info(const ppx_client *c, ppx_info *out);

/* ---- the answers' parsers (pure; also the fuzz target's) --------------- */

typedef struct ppx_answer {
    ppx_sample *s; /* room for cap samples, filled with n */
    size_t cap, n;
    size_t rows;   /* samples in the answer (the shortest buffer's length) */
    size_t longest; /* the longest buffer's length (> rows: buffers ragged) */
    size_t nulls;  /* samples dropped for a null value */
    double last_t; /* the answer's last non-null time (NaN if none) */
    int measuring; /* status.measuring */
} ppx_answer;

/* A /get answer (len bytes, not NUL-terminated).  Only samples whose time
 * is later than `after` are kept (the app may repeat the last one read),
 * at most cap.  DL_OK with a message in err when samples were dropped;
 * DL_EINVAL for an answer that is not the app's. */
dl_status ppx_parse_get(const char *body, size_t len, const ppx_names *nm, double after,
                        ppx_answer *a, dl_err *err);
/* /config: the first accelerometer input's x, y, z, t buffers. */
dl_status ppx_parse_config(const char *body, size_t len, ppx_names *nm, char *sensor,
                           size_t sensor_n, dl_err *err);
/* /meta: the accelerometer's rate, Hz, and range, m/s^2 (0 when the phone
 * does not say). */
dl_status ppx_parse_meta(const char *body, size_t len, double *rate_hz, double *range_m_s2,
                         dl_err *err);
/* /control: {"result": true|false}. */
dl_status ppx_parse_control(const char *body, size_t len, int *result, dl_err *err);

/* ---- as the shaker's sensor (sensor.h) ----------------------------------- */

/* Opens the phone (ppx_open with the defaults) as a source for `shaker
 * --hold`: samples in g (m/s^2 / g_m_s2, the lab's gravity), three axes, z
 * vertical (the phone lying on the dish), the phone's own clock, the rate
 * from /meta (100 Hz, iOS's, when it does not say), the latency its
 * answers took while opening (ppx_info.request_s).  A poll costs at most
 * the client's timeout (0.5 s); every fault a shk_sense with the client's
 * message: stalled, stopped, gone, bad data (an answer with null values
 * also delivers its good samples).  Closing stops the measurement if the
 * shaker started it. */
dl_status ppx_sensor_open(const char *spec, double g_m_s2, shaker_sensor *out, dl_err *err);

#endif
