/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_LIVE_HTTP_H
#define DROPLAB_HOST_LIVE_HTTP_H

/* The HTTP side of `droplab live` on libmicrohttpd: the page's assets, the
 * Server-Sent Events stream, the state and the token-guarded control.
 *
 * The simulation thread publishes into a live_hub (a copy under a mutex,
 * never a wait on a client); each viewer's connection thread sends the
 * newest frame when its socket takes it, so a slow viewer misses frames
 * (counted, and told to it in each frame as "missed") and the simulation
 * never waits.  A viewer that takes nothing for the timeout is closed by
 * the library (MHD_OPTION_CONNECTION_TIMEOUT) and counted as dropped. */

#include <pthread.h>
#include <stddef.h>

#include "dl_error.h"
#include "live_req.h"

#define LIVE_FRAME_MAX 4096
#define LIVE_STATS_MAX 24576
#define LIVE_CONFIG_MAX 8192
#define LIVE_QUEUE_MAX 16

typedef struct live_counters {
    long viewers;          /* streams open now */
    long viewers_peak;
    long viewers_total;
    long dropped_slow;     /* closed for taking nothing for the timeout */
    long frames_missed;    /* frames viewers skipped (newer ones were ready) */
    long refused;          /* requests answered 4xx/5xx */
    long rate_limited;     /* requests answered 429 */
    long controls;         /* control requests accepted */
} live_counters;

typedef struct live_hub {
    pthread_mutex_t mu;
    pthread_cond_t cv;
    char frame[LIVE_FRAME_MAX];
    size_t frame_len;
    long frame_seq;
    char stats[LIVE_STATS_MAX];
    size_t stats_len;
    long stats_seq;
    char config[LIVE_CONFIG_MAX];
    size_t config_len;
    long config_seq;
    /* the simulation's own clock, for /api/state */
    double sim_s, wall_s;
    long late_ticks;
    live_control queue[LIVE_QUEUE_MAX];
    int queued;
    int stopping;
    live_counters n;
} live_hub;

void live_hub_init(live_hub *h);
void live_hub_destroy(live_hub *h);
/* Copies a text into the hub (which: 'f' frame, 's' stats, 'c' config) and
 * wakes the viewers. */
void live_hub_publish(live_hub *h, char which, const char *text, size_t len);
/* Takes the queued control requests (at most max) into out; returns how many. */
int live_hub_take(live_hub *h, live_control *out, int max);

typedef struct live_server_opts {
    const char *addr;        /* numeric IPv4 or IPv6 address to listen on */
    int port;                /* 0: any free port */
    unsigned max_clients;    /* connections at most */
    unsigned max_per_ip;     /* connections from one address at most */
    unsigned timeout_s;      /* a connection idle this long is closed */
    double rate_per_s;       /* requests a second from one address, sustained */
    double burst;            /* and in a burst */
    const char *token;       /* needed by POST /api/control */
    int quiet;               /* no per-request log lines */
} live_server_opts;

struct live_server;
typedef struct live_server live_server;

dl_status live_server_start(live_server **out, live_hub *hub, const live_server_opts *o,
                            dl_err *err);
int live_server_port(const live_server *s);
void live_server_stop(live_server *s);

#endif
