/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The phyphox phone emulator (phyphox_emu.h).  The app's behaviour copied
 * here, from its documented interface and its Android server: a threshold
 * T of `BUF=T|REF` is nudged up by 10^floor(log10(|T| / 1e7)) before the
 * strict comparison REF > T, since the numbers it printed carry only 8
 * digits; BUF's values are taken at the indices of REF's, over the shorter
 * of the two; an unknown buffer is left out of the answer, an unknown
 * reference or a malformed threshold is a 400 with {"error": ...}. */
#include "phyphox_emu.h"

#include <math.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define NBUF 4
static const char *const buf_names[NBUF] = {"accX", "accY", "accZ", "acc_time"};
#define TIME_BUF 3
#define MAX_REQ_BUFS 16
#define HUGE_BYTES (64u << 20)

struct phyphox_emu {
    emu_config cfg;
    pthread_mutex_t mu;
    struct MHD_Daemon *d;
    unsigned port;
    atomic_int fault;
    atomic_int stopping;
    /* the phone's buffers (under mu) */
    double *v[NBUF];
    size_t n, cap;
    int measuring;
    double phone_t;   /* the experiment's time now, s */
    uint64_t grid_k;  /* the next sample is the grid_k-th after the start */
    double grid_t0;   /* phone time of the grid's start, s */
    double last_host; /* the previous push (host s) and its values */
    double last_a[3];
    int have_last;
    unsigned long requests;
};

void emu_config_default(emu_config *c)
{
    memset(c, 0, sizeof *c);
    c->rate_hz = 100.0;
    c->delay_s = 0.02;
}

void emu_format(double v, char *out, size_t n)
{
    if (!isfinite(v)) {
        snprintf(out, n, "null");
        return;
    }
    if (v == 0.0) {
        snprintf(out, n, "0E0");
        return;
    }
    char tmp[40];
    snprintf(tmp, sizeof tmp, "%.7e", fabs(v)); /* d.ddddddde[+-]XX */
    char *e = strchr(tmp, 'e');
    int ex = atoi(e + 1);
    *e = '\0';
    size_t len = strlen(tmp);
    while (len > 1 && tmp[len - 1] == '0')
        tmp[--len] = '\0';
    if (tmp[len - 1] == '.')
        tmp[--len] = '\0';
    snprintf(out, n, "%s%sE%d", v < 0 ? "-" : "", tmp, ex);
}

/* ---- a growing text ------------------------------------------------------ */

typedef struct sbuf {
    char *s;
    size_t len, cap;
    int oom;
} sbuf;

static void sb_add(sbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void sb_add(sbuf *b, const char *fmt, ...)
{
    if (b->oom)
        return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int k = vsnprintf(b->s ? b->s + b->len : NULL, b->s ? b->cap - b->len : 0, fmt, ap);
        va_end(ap);
        if (k < 0) {
            b->oom = 1;
            return;
        }
        if (b->s && b->len + (size_t)k < b->cap) {
            b->len += (size_t)k;
            return;
        }
        size_t nc = (b->cap ? 2 * b->cap : 4096) + (size_t)k;
        char *ns = realloc(b->s, nc);
        if (!ns) {
            b->oom = 1;
            return;
        }
        b->s = ns;
        b->cap = nc;
    }
}

/* ---- the sensor ------------------------------------------------------------ */

static int append(phyphox_emu *e, double t, const double a[3])
{
    if (e->n == e->cap) {
        size_t nc = e->cap ? 2 * e->cap : 4096;
        for (int b = 0; b < NBUF; b++) {
            double *nv = realloc(e->v[b], nc * sizeof *nv);
            if (!nv)
                return -1;
            e->v[b] = nv;
        }
        e->cap = nc;
    }
    for (int k = 0; k < 3; k++)
        e->v[k][e->n] = a[k];
    e->v[TIME_BUF][e->n] = t;
    e->n++;
    return 0;
}

static double period(const phyphox_emu *e)
{
    return 1.0 / (e->cfg.rate_hz * (1.0 + e->cfg.rate_error));
}

/* the experiment's time restarts from the offset (a start after a clear) */
static void restart_clock(phyphox_emu *e)
{
    e->phone_t = e->cfg.clock_offset_s;
    e->grid_t0 = e->phone_t;
    e->grid_k = 1;
}

void emu_push(phyphox_emu *e, double host_t, double ax, double ay, double az)
{
    double a[3] = {ax, ay, az};
    pthread_mutex_lock(&e->mu);
    if (e->have_last && host_t > e->last_host) {
        int f = atomic_load(&e->fault);
        if (e->measuring) {
            /* the experiment's time runs only while it measures */
            double t1 = e->phone_t + (1.0 + e->cfg.clock_error) * (host_t - e->last_host);
            double tk;
            while ((tk = e->grid_t0 + (double)e->grid_k * period(e)) <= t1) {
                double w = (tk - e->phone_t) / (t1 - e->phone_t), s[3];
                for (int k = 0; k < 3; k++)
                    s[k] = e->last_a[k] + w * (a[k] - e->last_a[k]);
                /* a stalled sensor delivers nothing: its samples are lost */
                if (f != EMU_FAULT_STALL && append(e, tk, s) != 0)
                    break;
                e->grid_k++;
            }
            e->phone_t = t1;
        }
    }
    if (!e->have_last || host_t > e->last_host) {
        e->last_host = host_t;
        memcpy(e->last_a, a, sizeof a);
        e->have_last = 1;
    }
    pthread_mutex_unlock(&e->mu);
}

/* ---- answers ----------------------------------------------------------------- */

static enum MHD_Result send_body(struct MHD_Connection *c, unsigned status, const char *ctype,
                                 const char *body, size_t len)
{
    struct MHD_Response *r =
        MHD_create_response_from_buffer(len, (void *)(uintptr_t)body, MHD_RESPMEM_MUST_COPY);
    if (!r)
        return MHD_NO;
    MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, ctype);
    MHD_add_response_header(r, "Access-Control-Allow-Origin", "*");
    enum MHD_Result ret = MHD_queue_response(c, status, r);
    MHD_destroy_response(r);
    return ret;
}

static enum MHD_Result send_json(struct MHD_Connection *c, unsigned status, const char *body)
{
    return send_body(c, status, "application/json", body, strlen(body));
}

typedef struct breq {
    int buf, ref;      /* indices into buf_names; ref -1: the buffer itself */
    double threshold;  /* NaN: the last value; -inf: the whole buffer */
    const char *name;
} breq;

typedef struct get_args {
    breq r[MAX_REQ_BUFS];
    int n;
    int bad; /* 1 invalid threshold, 2 unknown reference */
} get_args;

static int buf_index(const char *name)
{
    for (int b = 0; b < NBUF; b++)
        if (strcmp(name, buf_names[b]) == 0)
            return b;
    return -1;
}

static enum MHD_Result get_arg(void *cls, enum MHD_ValueKind kind, const char *key,
                               const char *value)
{
    (void)kind;
    get_args *g = cls;
    int b = buf_index(key);
    for (int i = 0; i < g->n; i++)
        if (g->r[i].buf == b && b >= 0)
            return MHD_YES; /* the first of a repeated name counts */
    if (g->n == MAX_REQ_BUFS)
        return MHD_YES;
    breq *r = &g->r[g->n];
    r->buf = b;
    r->ref = -1;
    r->name = key;
    if (!value || !*value) {
        r->threshold = NAN;
    } else if (strcmp(value, "full") == 0) {
        r->threshold = -INFINITY;
    } else {
        char num[64];
        const char *bar = strchr(value, '|');
        size_t l = bar ? (size_t)(bar - value) : strlen(value);
        char *end;
        if (l == 0 || l >= sizeof num) {
            g->bad = g->bad ? g->bad : 1;
            return MHD_YES;
        }
        memcpy(num, value, l);
        num[l] = '\0';
        r->threshold = strtod(num, &end);
        if (*end) {
            g->bad = g->bad ? g->bad : 1;
            return MHD_YES;
        }
        if (bar) {
            r->ref = buf_index(bar + 1);
            if (r->ref < 0 && b >= 0)
                g->bad = g->bad ? g->bad : 2;
        }
        /* the app's nudge past a number it printed with 8 digits */
        r->threshold += pow(10.0, floor(log10(fabs(r->threshold) / 1e7)));
    }
    if (b >= 0)
        g->n++;
    return MHD_YES;
}

/* the value printed at index i of buffer b under the present fault */
static void value_text(phyphox_emu *e, int f, int b, size_t i, char *out, size_t n)
{
    double v = e->v[b][i];
    if ((f == EMU_FAULT_NULLS && b == 1 && i % 5 == 2) ||
        (f == EMU_FAULT_NULL_TIME && b == TIME_BUF && i % 5 == 2))
        v = NAN;
    emu_format(v, out, n);
}

static void build_get(phyphox_emu *e, const get_args *g, int f, sbuf *sb)
{
    char num[40];
    sb_add(sb, "{\"buffer\":{\n");
    for (int i = 0; i < g->n; i++) {
        const breq *r = &g->r[i];
        int b = r->buf, ref = r->ref < 0 ? b : r->ref;
        sb_add(sb, "%s\"%s\":{\"size\":0,\"updateMode\":\"%s\", \"buffer\":[", i ? ",\n" : "",
               buf_names[b],
               isnan(r->threshold) ? "single" : isinf(r->threshold) ? "full" : "partial");
        if (isnan(r->threshold)) {
            if (e->n)
                value_text(e, f, b, e->n - 1, num, sizeof num);
            sb_add(sb, "%s", e->n ? num : "null"); /* an empty buffer's value is NaN */
        } else {
            size_t n = e->n;
            if (f == EMU_FAULT_RAGGED && b == 2 && n > 0)
                n--; /* accZ lags by one sample */
            int first = 1;
            for (size_t k = 0; k < n; k++) {
                if (e->v[ref][k] <= r->threshold)
                    continue;
                value_text(e, f, b, k, num, sizeof num);
                sb_add(sb, "%s%s", first ? "" : ",", num);
                first = 0;
            }
        }
        sb_add(sb, "]}");
    }
    sb_add(sb, "\n},\n\"status\":{\n\"session\":\"d1ab23\", \"measuring\":%s, \"timedRun\":false, "
               "\"countDown\":0\n}\n}\n",
           e->measuring ? "true" : "false");
}

/* A buffer of HUGE_BYTES, streamed: the app would build it in memory. */
typedef struct huge_state {
    size_t sent;
} huge_state;

static ssize_t huge_read(void *cls, uint64_t pos, char *buf, size_t max)
{
    huge_state *h = cls;
    (void)pos;
    static const char head[] = "{\"buffer\":{\n\"acc_time\":{\"size\":0,\"updateMode\":\"partial\", "
                               "\"buffer\":[";
    static const char tail[] = "1E0]}\n},\n\"status\":{\n\"session\":\"d1ab23\", "
                               "\"measuring\":true, \"timedRun\":false, \"countDown\":0\n}\n}\n";
    if (h->sent >= HUGE_BYTES)
        return MHD_CONTENT_READER_END_OF_STREAM;
    size_t k = 0;
    if (h->sent == 0) {
        memcpy(buf, head, sizeof head - 1);
        k = sizeof head - 1;
    }
    while (k + 12 <= max && h->sent + k + 12 < HUGE_BYTES) {
        memcpy(buf + k, "1.2345678E0,", 12);
        k += 12;
    }
    if (h->sent + k + 12 >= HUGE_BYTES && k + sizeof tail <= max) {
        memcpy(buf + k, tail, sizeof tail - 1);
        k += sizeof tail - 1;
        h->sent = HUGE_BYTES;
        return (ssize_t)k;
    }
    h->sent += k;
    return (ssize_t)k;
}

/* An answer of its full length announced, cut after half (the connection
 * then closes). */
typedef struct drop_state {
    char *s;
    size_t len;
} drop_state;

static ssize_t drop_read(void *cls, uint64_t pos, char *buf, size_t max)
{
    drop_state *d = cls;
    size_t half = d->len / 2;
    if (pos >= half)
        return MHD_CONTENT_READER_END_WITH_ERROR;
    size_t k = half - (size_t)pos < max ? half - (size_t)pos : max;
    memcpy(buf, d->s + pos, k);
    return (ssize_t)k;
}

static void drop_free(void *cls)
{
    drop_state *d = cls;
    free(d->s);
    free(d);
}

static enum MHD_Result send_callback(struct MHD_Connection *c, uint64_t size,
                                     MHD_ContentReaderCallback cb, void *cls,
                                     MHD_ContentReaderFreeCallback fr)
{
    struct MHD_Response *r = MHD_create_response_from_callback(size, 16384, cb, cls, fr);
    if (!r) {
        fr(cls);
        return MHD_NO;
    }
    MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, "application/json");
    enum MHD_Result ret = MHD_queue_response(c, MHD_HTTP_OK, r);
    MHD_destroy_response(r);
    return ret;
}

static enum MHD_Result handle_get(phyphox_emu *e, struct MHD_Connection *c, int f)
{
    if (f == EMU_FAULT_CTYPE) {
        static const char page[] = "<!DOCTYPE html><html><head><title>Wi-Fi login</title></head>"
                                   "<body><p>Please accept the terms to use this network.</p>"
                                   "</body></html>\n";
        return send_body(c, MHD_HTTP_OK, "text/html", page, sizeof page - 1);
    }
    if (f == EMU_FAULT_ERROR)
        return send_json(c, MHD_HTTP_INTERNAL_SERVER_ERROR,
                         "{\"error\": \"Internal error while serving /get.\"}");
    if (f == EMU_FAULT_HUGE) {
        huge_state *h = calloc(1, sizeof *h);
        if (!h)
            return MHD_NO;
        return send_callback(c, MHD_SIZE_UNKNOWN, huge_read, h, free);
    }
    get_args g;
    memset(&g, 0, sizeof g);
    MHD_get_connection_values(c, MHD_GET_ARGUMENT_KIND, get_arg, &g);
    if (g.bad == 1)
        return send_json(c, MHD_HTTP_BAD_REQUEST, "{\"error\": \"Invalid threshold.\"}");
    if (g.bad == 2)
        return send_json(c, MHD_HTTP_BAD_REQUEST, "{\"error\": \"Unknown reference buffer.\"}");
    sbuf sb = {0};
    pthread_mutex_lock(&e->mu);
    build_get(e, &g, f, &sb);
    pthread_mutex_unlock(&e->mu);
    if (sb.oom) {
        free(sb.s);
        return MHD_NO;
    }
    if (f == EMU_FAULT_DROP) {
        drop_state *d = malloc(sizeof *d);
        if (!d) {
            free(sb.s);
            return MHD_NO;
        }
        d->s = sb.s;
        d->len = sb.len;
        return send_callback(c, sb.len, drop_read, d, drop_free);
    }
    size_t len = f == EMU_FAULT_CUT ? sb.len / 2 : sb.len;
    enum MHD_Result ret = send_body(c, MHD_HTTP_OK, "application/json", sb.s, len);
    free(sb.s);
    return ret;
}

static enum MHD_Result handle_control(phyphox_emu *e, struct MHD_Connection *c)
{
    const char *cmd = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "cmd");
    int ok = 1;
    pthread_mutex_lock(&e->mu);
    if (cmd && strcmp(cmd, "start") == 0) {
        if (!e->measuring && e->n == 0)
            restart_clock(e);
        e->measuring = 1;
    } else if (cmd && strcmp(cmd, "stop") == 0) {
        e->measuring = 0;
    } else if (cmd && strcmp(cmd, "clear") == 0) {
        e->n = 0;
        restart_clock(e);
    } else {
        ok = 0;
    }
    pthread_mutex_unlock(&e->mu);
    return send_json(c, MHD_HTTP_OK, ok ? "{\"result\": true}" : "{\"result\": false}");
}

static enum MHD_Result handle_config(struct MHD_Connection *c)
{
    return send_json(c, MHD_HTTP_OK,
                     "{\"crc32\":\"5a1e0c3d\",\"title\":\"Acceleration with g\","
                     "\"localTitle\":\"Acceleration with g\",\"category\":\"Raw Sensors\","
                     "\"localCategory\":\"Raw Sensors\",\"buffers\":[{\"name\":\"accX\",\"size\":0},"
                     "{\"name\":\"accY\",\"size\":0},{\"name\":\"accZ\",\"size\":0},"
                     "{\"name\":\"acc\",\"size\":0},{\"name\":\"acc_time\",\"size\":0}],"
                     "\"inputs\":[{\"source\":\"accelerometer\",\"outputs\":[{\"x\":\"accX\"},"
                     "{\"y\":\"accY\"},{\"z\":\"accZ\"},{\"abs\":\"acc\"},{\"t\":\"acc_time\"}]}],"
                     "\"export\":[{\"set\":\"Acceleration\",\"sources\":[{\"label\":\"Time (s)\","
                     "\"buffer\":\"acc_time\"}]}]}");
}

static enum MHD_Result handle_meta(phyphox_emu *e, struct MHD_Connection *c)
{
    char body[1024];
    double min_delay_us = 1e6 / e->cfg.rate_hz;
    if (e->cfg.ios)
        snprintf(body, sizeof body,
                 "{\"version\":\"1.1.15\",\"build\":\"15001\",\"fileFormat\":\"1.16\","
                 "\"deviceModel\":\"iPhone (emulated)\",\"deviceBrand\":\"Apple\","
                 "\"sensors\":{\"accelerometer\":{\"name\":\"emulated\",\"minDelay\":%.0f}}}",
                 min_delay_us);
    else
        snprintf(body, sizeof body,
                 "{\"version\":\"1.1.16\",\"build\":\"1011601\",\"fileFormat\":\"1.16\","
                 "\"deviceModel\":\"Emulated phone\",\"deviceBrand\":\"droplab\","
                 "\"deviceBoard\":\"emu\",\"deviceManufacturer\":\"droplab\","
                 "\"deviceBaseOS\":\"\",\"deviceCodename\":\"REL\",\"deviceRelease\":\"14\","
                 "\"sensors\":{\"accelerometer\":{\"Name\":\"emulated accelerometer\","
                 "\"Vendor\":\"droplab\",\"Range\":\"78.4532\",\"Resolution\":\"0.0023956299\","
                 "\"MinDelay\":\"%.0f\",\"MaxDelay\":\"1000000\",\"Power\":\"0.15\","
                 "\"Version\":\"1\"}}}",
                 min_delay_us);
    return send_json(c, MHD_HTTP_OK, body);
}

static void nap(double s)
{
    struct timespec ts = {(time_t)s, (long)((s - floor(s)) * 1e9)};
    nanosleep(&ts, NULL);
}

static enum MHD_Result handler(void *cls, struct MHD_Connection *c, const char *url,
                               const char *method, const char *version, const char *upload,
                               size_t *upload_size, void **con_cls)
{
    static int seen;
    phyphox_emu *e = cls;
    (void)version;
    (void)upload;
    if (!*con_cls) {
        *con_cls = &seen;
        return MHD_YES;
    }
    if (*upload_size) {
        *upload_size = 0; /* a POST body is not read */
        return MHD_YES;
    }
    /* the app's own slowness, on its one thread: requests queue behind it */
    nap(e->cfg.delay_s);
    if (atomic_load(&e->fault) == EMU_FAULT_HANG) {
        for (int i = 0; i < 6000 && atomic_load(&e->fault) == EMU_FAULT_HANG &&
                        !atomic_load(&e->stopping);
             i++)
            nap(0.01);
        return MHD_NO; /* whatever came after, this request is lost */
    }
    int f = atomic_load(&e->fault);
    pthread_mutex_lock(&e->mu);
    e->requests++;
    pthread_mutex_unlock(&e->mu);
    if (strcmp(method, "GET") != 0 && strcmp(method, "POST") != 0)
        return send_json(c, MHD_HTTP_METHOD_NOT_ALLOWED, "{\"error\": \"Method not allowed.\"}");
    if (strcmp(url, "/get") == 0)
        return handle_get(e, c, f);
    if (strcmp(url, "/control") == 0)
        return handle_control(e, c);
    if (strcmp(url, "/config") == 0)
        return handle_config(c);
    if (strcmp(url, "/meta") == 0)
        return handle_meta(e, c);
    static const char nf[] = "<html><body>404 Not Found</body></html>";
    return send_body(c, MHD_HTTP_NOT_FOUND, "text/html", nf, sizeof nf - 1);
}

static struct MHD_Daemon *listen_on(phyphox_emu *e, unsigned port)
{
    struct sockaddr_in sa;
    memset(&sa, 0, sizeof sa);
    sa.sin_family = AF_INET;
    sa.sin_port = htons((uint16_t)port);
    sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    return MHD_start_daemon(MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_AUTO, 0, NULL, NULL,
                            handler, e, MHD_OPTION_SOCK_ADDR, (struct sockaddr *)&sa,
                            MHD_OPTION_CONNECTION_LIMIT, (unsigned)4,
                            MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)10,
                            MHD_OPTION_LISTENING_ADDRESS_REUSE, (unsigned)1, MHD_OPTION_END);
}

phyphox_emu *emu_start(const emu_config *c, char *err, size_t n)
{
    if (!(c->rate_hz > 0.0) || !(fabs(c->rate_error) < 0.5) || !(fabs(c->clock_error) < 0.5) ||
        !(c->delay_s >= 0.0 && c->delay_s < 10.0)) {
        snprintf(err, n, "emu_start: bad configuration");
        return NULL;
    }
    phyphox_emu *e = calloc(1, sizeof *e);
    if (!e) {
        snprintf(err, n, "emu_start: out of memory");
        return NULL;
    }
    e->cfg = *c;
    pthread_mutex_init(&e->mu, NULL);
    restart_clock(e);
    e->measuring = c->measuring;
    e->d = listen_on(e, 0);
    if (!e->d) {
        snprintf(err, n, "emu_start: libmicrohttpd could not listen on 127.0.0.1");
        pthread_mutex_destroy(&e->mu);
        free(e);
        return NULL;
    }
    const union MHD_DaemonInfo *di = MHD_get_daemon_info(e->d, MHD_DAEMON_INFO_BIND_PORT);
    e->port = di ? di->port : 0;
    return e;
}

void emu_stop(phyphox_emu *e)
{
    if (!e)
        return;
    atomic_store(&e->stopping, 1);
    if (e->d)
        MHD_stop_daemon(e->d);
    for (int b = 0; b < NBUF; b++)
        free(e->v[b]);
    pthread_mutex_destroy(&e->mu);
    free(e);
}

unsigned emu_port(const phyphox_emu *e)
{
    return e->port;
}

int emu_set_fault(phyphox_emu *e, emu_fault f)
{
    int old = atomic_exchange(&e->fault, (int)f);
    if (f == EMU_FAULT_STOPPED) {
        pthread_mutex_lock(&e->mu);
        e->measuring = 0;
        pthread_mutex_unlock(&e->mu);
    }
    if (f == EMU_FAULT_GONE && old != EMU_FAULT_GONE && e->d) {
        MHD_stop_daemon(e->d); /* not under mu: a request may be waiting on it */
        e->d = NULL;
    }
    if (f != EMU_FAULT_GONE && !e->d) {
        e->d = listen_on(e, e->port);
        if (!e->d)
            return -1;
    }
    return 0;
}

size_t emu_samples(phyphox_emu *e)
{
    pthread_mutex_lock(&e->mu);
    size_t n = e->n;
    pthread_mutex_unlock(&e->mu);
    return n;
}

int emu_sample(phyphox_emu *e, size_t i, double *t, double a[3])
{
    pthread_mutex_lock(&e->mu);
    int ok = i < e->n;
    if (ok) {
        *t = e->v[TIME_BUF][i];
        for (int k = 0; k < 3; k++)
            a[k] = e->v[k][i];
    }
    pthread_mutex_unlock(&e->mu);
    return ok ? 0 : -1;
}

unsigned long emu_requests(phyphox_emu *e)
{
    pthread_mutex_lock(&e->mu);
    unsigned long r = e->requests;
    pthread_mutex_unlock(&e->mu);
    return r;
}

int emu_measuring(phyphox_emu *e)
{
    pthread_mutex_lock(&e->mu);
    int m = e->measuring;
    pthread_mutex_unlock(&e->mu);
    return m;
}
