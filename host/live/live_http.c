/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "live_http.h"
#include "dl_params.h"

#include <arpa/inet.h>
#include <errno.h>
#include <math.h>
#include <netdb.h>
#include <netinet/in.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#include <microhttpd.h>

#include "live_json.h"
#include "live_sweep.h"

/* Each viewer's pending bytes: a config, the stats and a frame at most. */
#define CLIENT_BUF (LIVE_FRAME_MAX + LIVE_STATS_MAX + LIVE_CONFIG_MAX + 256)
/* A viewer with nothing new gets a comment line this often (keeps proxies
 * and the idle timeout from closing a paused stream). */
#define HEARTBEAT_S 1.0
/* A socket's send buffer: small, so that a viewer that stops reading fills
 * it within seconds and the timeout sees it (the kernel doubles it). */
#define SNDBUF_BYTES 32768
#define RATE_SLOTS 256
/* Request log lines at most a second (junk floods are counted, not printed). */
#define LOG_PER_S 20

struct live_server {
    struct MHD_Daemon *d;
    live_hub *hub;
    live_server_opts o;
    int port;
    pthread_mutex_t rate_mu;
    struct {
        char addr[INET6_ADDRSTRLEN];
        double tokens, last;
    } rate[RATE_SLOTS];
    double log_window;
    int log_count;
    pthread_mutex_t sweep_mu;
    live_sweep sweep; /* the class sweep (live_sweep.h) */
};

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- the hub -------------------------------------------------------------- */

void live_hub_init(live_hub *h)
{
    memset(h, 0, sizeof *h);
    pthread_mutex_init(&h->mu, NULL);
    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&h->cv, &ca);
    pthread_condattr_destroy(&ca);
}

void live_hub_destroy(live_hub *h)
{
    pthread_cond_destroy(&h->cv);
    pthread_mutex_destroy(&h->mu);
}

void live_hub_publish(live_hub *h, char which, const char *text, size_t len)
{
    pthread_mutex_lock(&h->mu);
    char *dst = which == 'f' ? h->frame : which == 's' ? h->stats : h->config;
    size_t cap = which == 'f' ? sizeof h->frame : which == 's' ? sizeof h->stats : sizeof h->config;
    if (len < cap) {
        memcpy(dst, text, len);
        dst[len] = '\0';
        if (which == 'f') {
            h->frame_len = len;
            h->frame_seq++;
        } else if (which == 's') {
            h->stats_len = len;
            h->stats_seq++;
        } else {
            h->config_len = len;
            h->config_seq++;
        }
    }
    pthread_cond_broadcast(&h->cv);
    pthread_mutex_unlock(&h->mu);
}

int live_hub_take(live_hub *h, live_control *out, int max)
{
    pthread_mutex_lock(&h->mu);
    int n = h->queued < max ? h->queued : max;
    memcpy(out, h->queue, (size_t)n * sizeof *out);
    memmove(h->queue, h->queue + n, (size_t)(h->queued - n) * sizeof *out);
    h->queued -= n;
    pthread_mutex_unlock(&h->mu);
    return n;
}

/* ---- logging and refusals -------------------------------------------------- */

static void client_addr(struct MHD_Connection *c, char *out, size_t size)
{
    const union MHD_ConnectionInfo *ci =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
    out[0] = '\0';
    if (!ci || !ci->client_addr)
        return;
    const struct sockaddr *sa = ci->client_addr;
    if (sa->sa_family == AF_INET)
        inet_ntop(AF_INET, &((const struct sockaddr_in *)(const void *)sa)->sin_addr, out,
                  (socklen_t)size);
    else if (sa->sa_family == AF_INET6)
        inet_ntop(AF_INET6, &((const struct sockaddr_in6 *)(const void *)sa)->sin6_addr, out,
                  (socklen_t)size);
}

static void log_line(live_server *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void log_line(live_server *s, const char *fmt, ...)
{
    if (s->o.quiet)
        return;
    pthread_mutex_lock(&s->rate_mu);
    double t = now_s();
    if (t - s->log_window >= 1.0) {
        if (s->log_count > LOG_PER_S)
            fprintf(stderr, "droplab live: (%d more refusals in the last second not shown)\n",
                    s->log_count - LOG_PER_S);
        s->log_window = t;
        s->log_count = 0;
    }
    int show = s->log_count++ < LOG_PER_S;
    pthread_mutex_unlock(&s->rate_mu);
    if (!show)
        return;
    va_list ap;
    fputs("droplab live: ", stderr);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static enum MHD_Result send_text(struct MHD_Connection *c, unsigned status, const char *mime,
                                 const char *text)
{
    struct MHD_Response *r =
        MHD_create_response_from_buffer(strlen(text), (void *)(uintptr_t)text, MHD_RESPMEM_MUST_COPY);
    if (!r)
        return MHD_NO;
    MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, mime);
    MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    MHD_add_response_header(r, "X-Content-Type-Options", "nosniff");
    enum MHD_Result ret = MHD_queue_response(c, status, r);
    MHD_destroy_response(r);
    return ret;
}

static enum MHD_Result refuse(live_server *s, struct MHD_Connection *c, unsigned status,
                              const char *method, const char *url, const char *why)
{
    char addr[INET6_ADDRSTRLEN];
    client_addr(c, addr, sizeof addr);
    pthread_mutex_lock(&s->hub->mu);
    s->hub->n.refused++;
    if (status == MHD_HTTP_TOO_MANY_REQUESTS)
        s->hub->n.rate_limited++;
    pthread_mutex_unlock(&s->hub->mu);
    log_line(s, "%s: %.16s %.80s: %u %s", addr, method ? method : "?", url ? url : "?", status,
             why);
    char body[512];
    live_json lj;
    if (live_json_open(&lj, body, sizeof body) == 0) {
        dl_json_str(&lj.j, "error", why);
        if (live_json_close(&lj) == 0)
            snprintf(body, sizeof body, "{\"error\": \"refused\"}");
    } else {
        snprintf(body, sizeof body, "{\"error\": \"refused\"}");
    }
    return send_text(c, status, "application/json", body);
}

/* A token bucket per client address: rate_per_s sustained, burst at once. */
static int rate_ok(live_server *s, struct MHD_Connection *c)
{
    char addr[INET6_ADDRSTRLEN];
    client_addr(c, addr, sizeof addr);
    double t = now_s();
    pthread_mutex_lock(&s->rate_mu);
    int slot = -1, oldest = 0;
    for (int i = 0; i < RATE_SLOTS; i++) {
        if (s->rate[i].addr[0] && strcmp(s->rate[i].addr, addr) == 0) {
            slot = i;
            break;
        }
        if (s->rate[i].last < s->rate[oldest].last)
            oldest = i;
    }
    if (slot < 0) {
        slot = oldest;
        snprintf(s->rate[slot].addr, sizeof s->rate[slot].addr, "%s", addr);
        s->rate[slot].tokens = s->o.burst;
        s->rate[slot].last = t;
    }
    double tok = s->rate[slot].tokens + (t - s->rate[slot].last) * s->o.rate_per_s;
    if (tok > s->o.burst)
        tok = s->o.burst;
    s->rate[slot].last = t;
    int ok = tok >= 1.0;
    s->rate[slot].tokens = ok ? tok - 1.0 : tok;
    pthread_mutex_unlock(&s->rate_mu);
    return ok;
}

/* ---- the stream ------------------------------------------------------------ */

typedef struct viewer {
    live_server *s;
    long frame_seq, stats_seq, config_seq;
    char buf[CLIENT_BUF];
    size_t len, off;
} viewer;

static size_t append(viewer *v, const char *event, const char *data, size_t n)
{
    int k = snprintf(v->buf + v->len, sizeof v->buf - v->len, "event: %s\ndata: ", event);
    if (k < 0 || (size_t)k + n + 3 > sizeof v->buf - v->len)
        return 0;
    v->len += (size_t)k;
    memcpy(v->buf + v->len, data, n);
    v->len += n;
    memcpy(v->buf + v->len, "\n\n", 2);
    v->len += 2;
    return n;
}

/* Called in the viewer's own connection thread whenever its socket can take
 * more (MHD_USE_THREAD_PER_CONNECTION: blocking here blocks this viewer
 * alone). */
static ssize_t stream_read(void *cls, uint64_t pos, char *out, size_t max)
{
    (void)pos;
    viewer *v = cls;
    live_hub *h = v->s->hub;
    if (v->off >= v->len) {
        v->len = v->off = 0;
        pthread_mutex_lock(&h->mu);
        struct timespec until;
        clock_gettime(CLOCK_MONOTONIC, &until);
        until.tv_sec += (time_t)HEARTBEAT_S;
        while (!h->stopping && h->frame_seq == v->frame_seq && h->stats_seq == v->stats_seq &&
               h->config_seq == v->config_seq) {
            if (pthread_cond_timedwait(&h->cv, &h->mu, &until) == ETIMEDOUT)
                break;
        }
        if (h->stopping) {
            pthread_mutex_unlock(&h->mu);
            return MHD_CONTENT_READER_END_OF_STREAM;
        }
        if (h->config_seq != v->config_seq) {
            append(v, "config", h->config, h->config_len);
            v->config_seq = h->config_seq;
        }
        if (h->stats_seq != v->stats_seq) {
            append(v, "stats", h->stats, h->stats_len);
            v->stats_seq = h->stats_seq;
        }
        if (h->frame_seq != v->frame_seq && h->frame_len > 1) {
            /* the newest frame only: those in between are this viewer's misses */
            long missed = v->frame_seq ? h->frame_seq - v->frame_seq - 1 : 0;
            h->n.frames_missed += missed;
            char tail[64];
            int k = snprintf(tail, sizeof tail, ", \"missed\": %ld}", missed);
            /* the frame is a JSON object: its closing brace becomes the tail */
            if (append(v, "frame", h->frame, h->frame_len - 1) && k > 0 &&
                v->len + (size_t)k <= sizeof v->buf) {
                v->len -= 2; /* before the blank line */
                memcpy(v->buf + v->len, tail, (size_t)k);
                v->len += (size_t)k;
                memcpy(v->buf + v->len, "\n\n", 2);
                v->len += 2;
            }
            v->frame_seq = h->frame_seq;
        }
        pthread_mutex_unlock(&h->mu);
        if (v->len == 0) {
            memcpy(v->buf, ": idle\n\n", 8);
            v->len = 8;
        }
    }
    size_t n = v->len - v->off < max ? v->len - v->off : max;
    memcpy(out, v->buf + v->off, n);
    v->off += n;
    return (ssize_t)n;
}

static void stream_free(void *cls)
{
    viewer *v = cls;
    live_hub *h = v->s->hub;
    pthread_mutex_lock(&h->mu);
    h->n.viewers--;
    pthread_mutex_unlock(&h->mu);
    free(v);
}

static enum MHD_Result start_stream(live_server *s, struct MHD_Connection *c)
{
    viewer *v = calloc(1, sizeof *v);
    if (!v)
        return refuse(s, c, MHD_HTTP_SERVICE_UNAVAILABLE, "GET", "/stream", "out of memory");
    v->s = s;
    struct MHD_Response *r =
        MHD_create_response_from_callback(MHD_SIZE_UNKNOWN, 16384, stream_read, v, stream_free);
    if (!r) {
        free(v);
        return MHD_NO;
    }
    live_hub *h = s->hub;
    pthread_mutex_lock(&h->mu);
    h->n.viewers++;
    h->n.viewers_total++;
    if (h->n.viewers > h->n.viewers_peak)
        h->n.viewers_peak = h->n.viewers;
    pthread_mutex_unlock(&h->mu);
    MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, "text/event-stream");
    MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    enum MHD_Result ret = MHD_queue_response(c, MHD_HTTP_OK, r);
    MHD_destroy_response(r);
    return ret;
}

/* ---- the other routes ---------------------------------------------------- */

static enum MHD_Result send_state(live_server *s, struct MHD_Connection *c)
{
    live_hub *h = s->hub;
    static const size_t cap = LIVE_FRAME_MAX + 1024;
    char *body = malloc(cap);
    if (!body)
        return MHD_NO;
    live_json lj;
    size_t len = 0;
    if (live_json_open(&lj, body, cap) == 0) {
        dl_json *j = &lj.j;
        pthread_mutex_lock(&h->mu);
        dl_json_raw(j, "frame", h->frame_len ? h->frame : "null");
        dl_json_object_begin(j, "server");
        dl_json_int(j, "frames", h->frame_seq);
        dl_json_num(j, "sim_s", h->sim_s);
        dl_json_num(j, "wall_s", h->wall_s);
        dl_json_int(j, "late_ticks", h->late_ticks);
        dl_json_int(j, "viewers", h->n.viewers);
        dl_json_int(j, "viewers_peak", h->n.viewers_peak);
        dl_json_int(j, "viewers_total", h->n.viewers_total);
        dl_json_int(j, "dropped_slow", h->n.dropped_slow);
        dl_json_int(j, "frames_missed", h->n.frames_missed);
        dl_json_int(j, "refused", h->n.refused);
        dl_json_int(j, "rate_limited", h->n.rate_limited);
        dl_json_int(j, "controls", h->n.controls);
        pthread_mutex_unlock(&h->mu);
        dl_json_object_end(j);
        len = live_json_close(&lj);
    }
    enum MHD_Result ret = len ? send_text(c, MHD_HTTP_OK, "application/json", body)
                              : refuse(s, c, MHD_HTTP_INTERNAL_SERVER_ERROR, "GET", "/api/state",
                                       "state too large");
    free(body);
    return ret;
}

static enum MHD_Result send_asset(struct MHD_Connection *c, const live_asset *a)
{
    struct MHD_Response *r = MHD_create_response_from_buffer(
        a->size, (void *)(uintptr_t)a->data, MHD_RESPMEM_PERSISTENT);
    if (!r)
        return MHD_NO;
    MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, a->mime);
    MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
    MHD_add_response_header(r, "X-Content-Type-Options", "nosniff");
    /* the page loads only its own files and its own stream; it may compile
     * its own WebAssembly model ("run here"), nothing else is evaluated */
    MHD_add_response_header(r, "Content-Security-Policy",
                            "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'; "
                            "img-src 'self' data:; object-src 'none'; "
                            "base-uri 'none'; frame-ancestors 'none'");
    enum MHD_Result ret = MHD_queue_response(c, MHD_HTTP_OK, r);
    MHD_destroy_response(r);
    return ret;
}

/* A control request's body as it arrives, bounded. */
typedef struct upload {
    char body[LIVE_BODY_MAX];
    size_t len;
    int too_large;
    int refused; /* a response is queued already */
} upload;

static enum MHD_Result control(live_server *s, struct MHD_Connection *c, upload *u)
{
    if (u->too_large)
        return refuse(s, c, MHD_HTTP_CONTENT_TOO_LARGE, "POST", "/api/control",
                      "control request larger than 1024 bytes");
    const char *tok = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "X-Droplab-Token");
    if (!live_token_ok(s->o.token, tok))
        return refuse(s, c, MHD_HTTP_FORBIDDEN, "POST", "/api/control",
                      tok ? "wrong token: changing the run needs the presenter's token"
                          : "no token: changing the run needs the presenter's token");
    live_control ctl;
    char why[512];
    if (live_control_parse(u->body, u->len, &ctl, why, sizeof why))
        return refuse(s, c, MHD_HTTP_BAD_REQUEST, "POST", "/api/control", why);
    live_hub *h = s->hub;
    pthread_mutex_lock(&h->mu);
    int full = h->queued >= LIVE_QUEUE_MAX;
    if (!full) {
        h->queue[h->queued++] = ctl;
        h->n.controls++;
    }
    pthread_mutex_unlock(&h->mu);
    if (full)
        return refuse(s, c, MHD_HTTP_SERVICE_UNAVAILABLE, "POST", "/api/control",
                      "too many control requests waiting");
    return send_text(c, MHD_HTTP_ACCEPTED, "application/json", "{\"accepted\": true}");
}

/* ---- the class sweep (no token: every post checked, live_sweep.c) -------- */

static enum MHD_Result sweep_get(live_server *s, struct MHD_Connection *c, int task)
{
    char body[8192];
    size_t len;
    pthread_mutex_lock(&s->sweep_mu);
    if (task)
        len = (size_t)snprintf(body, sizeof body, "{\"gamma\": %.17g, \"starts\": %d, \"T_max\": %g}",
                               live_sweep_task(&s->sweep), LIVE_SWEEP_STARTS, LIVE_SWEEP_T_MAX);
    else
        len = live_sweep_json(&s->sweep, body, sizeof body);
    pthread_mutex_unlock(&s->sweep_mu);
    if (!len || len >= sizeof body)
        return refuse(s, c, MHD_HTTP_INTERNAL_SERVER_ERROR, "GET", "/api/sweep", "sweep too large");
    return send_text(c, MHD_HTTP_OK, "application/json", body);
}

static enum MHD_Result sweep_post(live_server *s, struct MHD_Connection *c, const upload *u)
{
    if (u->too_large || u->len > LIVE_SWEEP_BODY_MAX)
        return refuse(s, c, MHD_HTTP_CONTENT_TOO_LARGE, "POST", "/api/sweep",
                      "a sweep result is gamma=G&D=V, at most 128 bytes");
    char addr[INET6_ADDRSTRLEN], why[256];
    client_addr(c, addr, sizeof addr);
    pthread_mutex_lock(&s->sweep_mu);
    const int rc = live_sweep_post(&s->sweep, addr, now_s(), u->body, u->len, why, sizeof why);
    pthread_mutex_unlock(&s->sweep_mu);
    if (rc < 0)
        return refuse(s, c, MHD_HTTP_BAD_REQUEST, "POST", "/api/sweep", why);
    if (rc > 0)
        return refuse(s, c, MHD_HTTP_TOO_MANY_REQUESTS, "POST", "/api/sweep", why);
    return send_text(c, MHD_HTTP_ACCEPTED, "application/json", "{\"accepted\": true}");
}

static enum MHD_Result handle(void *cls, struct MHD_Connection *c, const char *url,
                              const char *method, const char *version, const char *data,
                              size_t *data_size, void **req)
{
    (void)version;
    live_server *s = cls;
    const live_asset *asset;
    live_route route = live_route_find(method, url, &asset);
    if (!*req) {
        /* the first call: the headers only */
        if (!rate_ok(s, c)) {
            *req = (void *)1;
            return refuse(s, c, MHD_HTTP_TOO_MANY_REQUESTS, method, url,
                          "too many requests from this address: slow down");
        }
        const int posted = route == LIVE_ROUTE_CONTROL ||
                           (route == LIVE_ROUTE_SWEEP && strcmp(method, "POST") == 0);
        if (posted) {
            upload *u = calloc(1, sizeof *u);
            if (!u)
                return MHD_NO;
            *req = u;
            const char *cl = MHD_lookup_connection_value(c, MHD_HEADER_KIND,
                                                         MHD_HTTP_HEADER_CONTENT_LENGTH);
            if (cl && strtoull(cl, NULL, 10) > LIVE_BODY_MAX) {
                u->refused = 1;
                return refuse(s, c, MHD_HTTP_CONTENT_TOO_LARGE, method, url,
                              "control request larger than 1024 bytes");
            }
            return MHD_YES;
        }
        *req = (void *)1;
    }
    const int posted = route == LIVE_ROUTE_CONTROL ||
                       (route == LIVE_ROUTE_SWEEP && strcmp(method, "POST") == 0);
    if (posted && *req == (void *)1) {
        *data_size = 0; /* refused on its headers already */
        return MHD_YES;
    }
    if (posted) {
        upload *u = *req;
        if (*data_size) {
            if (!u->refused && !u->too_large) {
                if (u->len + *data_size > sizeof u->body)
                    u->too_large = 1;
                else {
                    memcpy(u->body + u->len, data, *data_size);
                    u->len += *data_size;
                }
            }
            *data_size = 0;
            return MHD_YES;
        }
        if (u->refused)
            return MHD_YES;
        return route == LIVE_ROUTE_SWEEP ? sweep_post(s, c, u) : control(s, c, u);
    }
    if (*data_size) {
        /* a body where none belongs: discarded (bounded by the library's
         * memory limit per connection) */
        *data_size = 0;
        return MHD_YES;
    }
    switch (route) {
    case LIVE_ROUTE_ASSET: return send_asset(c, asset);
    case LIVE_ROUTE_STREAM: return start_stream(s, c);
    case LIVE_ROUTE_STATE: return send_state(s, c);
    case LIVE_ROUTE_SWEEP: return sweep_get(s, c, 0);
    case LIVE_ROUTE_SWEEP_TASK: return sweep_get(s, c, 1);
    case LIVE_ROUTE_BAD_METHOD:
        return refuse(s, c, MHD_HTTP_METHOD_NOT_ALLOWED, method, url, "method not allowed here");
    case LIVE_ROUTE_BAD_REQUEST:
        return refuse(s, c, MHD_HTTP_BAD_REQUEST, method, url,
                      "not a request-target HTTP allows (RFC 9112: \"/\" path [\"?\" query])");
    case LIVE_ROUTE_CONTROL:
    case LIVE_ROUTE_NOT_FOUND: break;
    }
    return refuse(s, c, MHD_HTTP_NOT_FOUND, method, url,
                  "not found: only the page's own files are served");
}

static void completed(void *cls, struct MHD_Connection *c, void **req,
                      enum MHD_RequestTerminationCode toe)
{
    live_server *s = cls;
    (void)c;
    if (*req && *req != (void *)1)
        free(*req);
    *req = NULL;
    if (toe == MHD_REQUEST_TERMINATED_TIMEOUT_REACHED) {
        pthread_mutex_lock(&s->hub->mu);
        s->hub->n.dropped_slow++;
        pthread_mutex_unlock(&s->hub->mu);
        log_line(s, "closed a connection that took nothing for %u s (a viewer that stopped "
                    "reading, or an idle socket)",
                 s->o.timeout_s);
    }
}

static void on_connection(void *cls, struct MHD_Connection *c, void **sock,
                          enum MHD_ConnectionNotificationCode toe)
{
    (void)cls;
    (void)sock;
    if (toe != MHD_CONNECTION_NOTIFY_STARTED)
        return;
    const union MHD_ConnectionInfo *ci =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
    if (ci) {
        int sz = SNDBUF_BYTES;
        setsockopt(ci->connect_fd, SOL_SOCKET, SO_SNDBUF, &sz, sizeof sz);
    }
}

static size_t unescape(void *cls, struct MHD_Connection *c, char *s)
{
    (void)cls;
    (void)c;
    return live_url_unescape(s);
}

static void mhd_log(void *cls, const char *fmt, va_list ap)
{
    live_server *s = cls;
    if (s->o.quiet)
        return;
    char msg[512];
    vsnprintf(msg, sizeof msg, fmt, ap);
    size_t n = strlen(msg);
    while (n && (msg[n - 1] == '\n' || msg[n - 1] == '\r'))
        msg[--n] = '\0';
    log_line(s, "http: %s", msg);
}

dl_status live_server_start(live_server **out, live_hub *hub, const live_server_opts *o,
                            dl_err *err)
{
    *out = NULL;
    struct sockaddr_storage ss;
    memset(&ss, 0, sizeof ss);
    unsigned flags = MHD_USE_THREAD_PER_CONNECTION | MHD_USE_INTERNAL_POLLING_THREAD |
                     MHD_USE_POLL | MHD_USE_ERROR_LOG;
    struct sockaddr_in *v4 = (struct sockaddr_in *)&ss;
    struct sockaddr_in6 *v6 = (struct sockaddr_in6 *)&ss;
    if (inet_pton(AF_INET, o->addr, &v4->sin_addr) == 1) {
        v4->sin_family = AF_INET;
        v4->sin_port = htons((uint16_t)o->port);
    } else if (inet_pton(AF_INET6, o->addr, &v6->sin6_addr) == 1) {
        v6->sin6_family = AF_INET6;
        v6->sin6_port = htons((uint16_t)o->port);
        flags |= MHD_USE_IPv6;
    } else {
        return dl_fail(err, DL_EINVAL,
                       "--listen %s: not a numeric IPv4 or IPv6 address (e.g. 0.0.0.0 for every "
                       "network of this machine, or its address on the room's network)",
                       o->addr);
    }
    live_server *s = calloc(1, sizeof *s);
    if (!s)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    s->hub = hub;
    s->o = *o;
    pthread_mutex_init(&s->rate_mu, NULL);
    pthread_mutex_init(&s->sweep_mu, NULL);
    char why[160];
    /* the class sweep: the paper's grid, gamma/gamma_F = 1.000 ... 1.047 */
    if (live_sweep_init(&s->sweep, 1.0, DL_PAPER_GAMMA_RATIO, 0.001, why, sizeof why) != 0) {
        pthread_mutex_destroy(&s->rate_mu);
        pthread_mutex_destroy(&s->sweep_mu);
        free(s);
        return dl_fail(err, DL_EINVAL, "%s", why);
    }
    s->d = MHD_start_daemon(
        flags, (uint16_t)o->port, NULL, NULL, handle, s, MHD_OPTION_EXTERNAL_LOGGER, mhd_log, s,
        MHD_OPTION_SOCK_ADDR, (struct sockaddr *)&ss, MHD_OPTION_CONNECTION_LIMIT, o->max_clients,
        MHD_OPTION_PER_IP_CONNECTION_LIMIT, o->max_per_ip, MHD_OPTION_CONNECTION_TIMEOUT,
        o->timeout_s, MHD_OPTION_CONNECTION_MEMORY_LIMIT, (size_t)65536,
        MHD_OPTION_THREAD_STACK_SIZE, (size_t)262144, MHD_OPTION_NOTIFY_COMPLETED, completed, s,
        MHD_OPTION_NOTIFY_CONNECTION, on_connection, s, MHD_OPTION_UNESCAPE_CALLBACK, unescape,
        s, MHD_OPTION_END);
    if (!s->d) {
        int e = errno;
        pthread_mutex_destroy(&s->rate_mu);
        pthread_mutex_destroy(&s->sweep_mu);
        free(s);
        return dl_fail(err, DL_EIO, "cannot listen on %s port %d: %s", o->addr, o->port,
                       e ? strerror(e) : "the HTTP library refused");
    }
    const union MHD_DaemonInfo *di = MHD_get_daemon_info(s->d, MHD_DAEMON_INFO_BIND_PORT);
    s->port = di ? di->port : o->port;
    *out = s;
    return DL_OK;
}

int live_server_port(const live_server *s) { return s->port; }

void live_server_stop(live_server *s)
{
    if (!s)
        return;
    pthread_mutex_lock(&s->hub->mu);
    s->hub->stopping = 1;
    pthread_cond_broadcast(&s->hub->cv);
    pthread_mutex_unlock(&s->hub->mu);
    MHD_stop_daemon(s->d);
    pthread_mutex_destroy(&s->rate_mu);
    pthread_mutex_destroy(&s->sweep_mu);
    free(s);
}
