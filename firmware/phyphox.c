/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The phyphox client (phyphox.h): libcurl for HTTP, json-c for the answers. */
#include "phyphox.h"

#include <ctype.h>
#include <curl/curl.h>
#include <json.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <time.h>

/* json-c's nesting limit: the app's answers are 4 deep */
#define JSON_DEPTH 16
#define URL_MAX 1024

const char *ppx_status_name(ppx_status s)
{
    static const char *const names[PPX_STATUS_COUNT] = {"ok", "stalled", "stopped", "gone",
                                                        "bad answer"};
    return (unsigned)s < PPX_STATUS_COUNT ? names[s] : "?";
}

void ppx_config_default(ppx_config *c)
{
    c->connect_timeout_s = 0.3;
    c->timeout_s = 0.5;
    c->stall_s = 1.0;
    c->max_answer_bytes = 1u << 20;
    c->start = 1;
}

/* ---- the URL ------------------------------------------------------------ */

dl_status ppx_parse_url(const char *spec, char *base, size_t n, dl_err *err)
{
    static const char pre[] = "phyphox:";
    if (!spec || strncmp(spec, pre, sizeof pre - 1) != 0)
        return dl_fail(err, DL_EINVAL, "'%s': a phone is given as phyphox:http://ADDR:PORT",
                       spec ? spec : "");
    const char *u = spec + sizeof pre - 1;
    for (const char *p = u; *p; p++)
        if (!isgraph((unsigned char)*p))
            return dl_fail(err, DL_EINVAL, "'%s': a space or control character in the address",
                           spec);
    const char *colon = strstr(u, "://");
    if (!colon || strncasecmp(u, "http://", 7) != 0)
        return dl_fail(err, DL_EINVAL,
                       "'%s': only http:// (phyphox serves plain HTTP on the local network): "
                       "give phyphox:http://ADDR:PORT as the phone shows it",
                       spec);
    const char *h = u + 7, *end = h + strcspn(h, "/?#");
    if (memchr(h, '@', (size_t)(end - h)) || strchr(h, '@'))
        return dl_fail(err, DL_EINVAL,
                       "'%s': no user or password in the address (phyphox asks for none; "
                       "give phyphox:http://ADDR:PORT)",
                       spec);
    if (*end && !(end[0] == '/' && end[1] == '\0'))
        return dl_fail(err, DL_EINVAL,
                       "'%s': no path, query or fragment after the port (the client asks "
                       "/config, /meta and /get itself): give phyphox:http://ADDR:PORT",
                       spec);
    /* host: a name or IPv4 address, or [IPv6] */
    const char *hend, *port = NULL;
    if (*h == '[') {
        hend = memchr(h, ']', (size_t)(end - h));
        if (!hend || hend == h + 1)
            return dl_fail(err, DL_EINVAL, "'%s': an IPv6 address needs its closing ']'", spec);
        for (const char *p = h + 1; p < hend; p++)
            if (!isxdigit((unsigned char)*p) && *p != ':' && *p != '.')
                return dl_fail(err, DL_EINVAL, "'%s': '%c' in an IPv6 address", spec, *p);
        hend++;
        if (hend < end && *hend != ':')
            return dl_fail(err, DL_EINVAL, "'%s': after ']' only :PORT", spec);
    } else {
        hend = h;
        while (hend < end && *hend != ':')
            hend++;
        if (hend == h)
            return dl_fail(err, DL_EINVAL, "'%s': no address after http://", spec);
        for (const char *p = h; p < hend; p++)
            if (!isalnum((unsigned char)*p) && *p != '.' && *p != '-')
                return dl_fail(err, DL_EINVAL, "'%s': '%c' is not allowed in an address", spec,
                               *p);
    }
    long pnum = 80;
    if (hend < end && *hend == ':') {
        port = hend + 1;
        size_t pl = (size_t)(end - port);
        if (pl == 0 || pl > 5 || strspn(port, "0123456789") < pl)
            return dl_fail(err, DL_EINVAL, "'%s': the port is a number from 1 to 65535", spec);
        pnum = strtol(port, NULL, 10);
        if (pnum < 1 || pnum > 65535)
            return dl_fail(err, DL_EINVAL, "'%s': port %ld is outside 1 to 65535", spec, pnum);
    }
    int k = snprintf(base, n, "http://%.*s:%ld", (int)(hend - h), h, pnum);
    if (k < 0 || (size_t)k >= n || k > 200)
        return dl_fail(err, DL_EINVAL, "'%s': the address is too long", spec);
    return DL_OK;
}

/* ---- JSON helpers --------------------------------------------------------- */

/* Parses one JSON value from body[len]: NULL with the reason (cut, not
 * JSON, trailing bytes) in err. */
static json_object *parse_json(const char *body, size_t len, const char *what, dl_err *err)
{
    if (len == 0) {
        dl_fail(err, DL_EINVAL, "%s: an empty answer", what);
        return NULL;
    }
    if (len > (size_t)INT32_MAX) {
        dl_fail(err, DL_EINVAL, "%s: an answer of %zu bytes", what, len);
        return NULL;
    }
    json_tokener *tok = json_tokener_new_ex(JSON_DEPTH);
    if (!tok) {
        dl_fail(err, DL_ENOMEM, "%s: out of memory", what);
        return NULL;
    }
    json_tokener_set_flags(tok, JSON_TOKENER_STRICT);
    json_object *o = json_tokener_parse_ex(tok, body, (int)len);
    enum json_tokener_error je = json_tokener_get_error(tok);
    size_t end = json_tokener_get_parse_end(tok);
    json_tokener_free(tok);
    if (je == json_tokener_continue) {
        json_object_put(o);
        dl_fail(err, DL_EINVAL, "%s: the answer ends after %zu bytes in the middle of its JSON "
                                "(cut short)", what, len);
        return NULL;
    }
    if (!o) {
        dl_fail(err, DL_EINVAL, "%s: not JSON at byte %zu of %zu: %s", what, end, len,
                json_tokener_error_desc(je));
        return NULL;
    }
    for (size_t i = end; i < len; i++)
        if (!isspace((unsigned char)body[i])) {
            json_object_put(o);
            dl_fail(err, DL_EINVAL, "%s: bytes after the JSON value at byte %zu of %zu", what, i,
                    len);
            return NULL;
        }
    return o;
}

static json_object *member(json_object *o, const char *key, json_type type)
{
    json_object *v;
    if (!o || !json_object_is_type(o, json_type_object) ||
        !json_object_object_get_ex(o, key, &v) || !json_object_is_type(v, type))
        return NULL;
    return v;
}

static int valid_name(const char *s)
{
    size_t l = strlen(s);
    if (l == 0 || l >= PPX_NAME_MAX)
        return 0;
    for (size_t i = 0; i < l; i++)
        if (!isalnum((unsigned char)s[i]) && s[i] != '_')
            return 0;
    return 1;
}

/* ---- the parsers ------------------------------------------------------------ */

static const char *const axis_name[4] = {"x", "y", "z", "time"};

dl_status ppx_parse_get(const char *body, size_t len, const ppx_names *nm, double after,
                        ppx_answer *a, dl_err *err)
{
    a->n = a->rows = a->longest = a->nulls = 0;
    a->last_t = NAN;
    a->measuring = 0;
    err->msg[0] = '\0';
    json_object *root = parse_json(body, len, "/get", err);
    if (!root)
        return DL_EINVAL;
    dl_status st = DL_OK;
    json_object *bufs = member(root, "buffer", json_type_object), *arr[4];
    json_object *status = member(root, "status", json_type_object);
    json_object *meas = member(status, "measuring", json_type_boolean);
    if (!bufs || !meas) {
        st = dl_fail(err, DL_EINVAL, "/get: the answer has no %s (not phyphox's answer)",
                     !bufs ? "\"buffer\" object" : "\"status\": {\"measuring\": ...}");
        goto done;
    }
    a->measuring = json_object_get_boolean(meas);
    size_t rows = SIZE_MAX, longest = 0;
    for (int b = 0; b < 4; b++) {
        arr[b] = member(member(bufs, nm->buf[b], json_type_object), "buffer", json_type_array);
        if (!arr[b]) {
            st = dl_fail(err, DL_EINVAL,
                         "/get: no buffer \"%s\" (the %s axis) in the answer: has the "
                         "experiment on the phone changed?",
                         nm->buf[b], axis_name[b]);
            goto done;
        }
        size_t l = json_object_array_length(arr[b]);
        rows = l < rows ? l : rows;
        longest = l > longest ? l : longest;
    }
    /* buffers of unequal length (the app appends them one by one): the
     * common prefix is aligned, the rest comes with the next poll */
    a->rows = rows;
    a->longest = longest;
    double prev = after;
    size_t first_bad = SIZE_MAX, nonincr = 0;
    for (size_t i = 0; i < rows && a->n < a->cap; i++) {
        double v[4];
        int null = 0;
        for (int b = 0; b < 4; b++) {
            json_object *e = json_object_array_get_idx(arr[b], i);
            v[b] = NAN;
            if (!e) {
                null = 1;
                continue;
            }
            json_type t = json_object_get_type(e);
            if (t != json_type_double && t != json_type_int) {
                st = dl_fail(err, DL_EINVAL, "/get: %s[%zu] is a %s, not a number", nm->buf[b],
                             i, json_type_to_name(t));
                goto done;
            }
            v[b] = json_object_get_double(e);
            if (!isfinite(v[b]))
                null = 1; /* json-c reads 1e999 as inf */
        }
        /* a sample with a time is passed, whether it is kept or not */
        if (isfinite(v[3]))
            a->last_t = v[3];
        if (null) {
            a->nulls++;
            if (first_bad == SIZE_MAX)
                first_bad = i;
            continue;
        }
        if (!(v[3] > prev)) {
            /* the last sample of the previous poll again (8 digits), or a
             * time going back: not a new sample */
            if (!(v[3] == after))
                nonincr++;
            continue;
        }
        prev = v[3];
        ppx_sample *s = &a->s[a->n++];
        s->t = v[3];
        memcpy(s->a, v, sizeof s->a);
    }
    if (a->nulls)
        dl_fail(err, DL_OK,
                "/get: %zu of %zu samples dropped for a null value (non-finite on the phone), "
                "the first at index %zu",
                a->nulls, rows, first_bad);
    else if (nonincr)
        dl_fail(err, DL_OK, "/get: %zu samples dropped: their time does not increase", nonincr);
done:
    json_object_put(root);
    return st;
}

dl_status ppx_parse_config(const char *body, size_t len, ppx_names *nm, char *sensor,
                           size_t sensor_n, dl_err *err)
{
    static const char *const keys[4] = {"x", "y", "z", "t"};
    static const char *const wanted[] = {"accelerometer", "linear_acceleration"};
    json_object *root = parse_json(body, len, "/config", err);
    if (!root)
        return DL_EINVAL;
    json_object *inputs = member(root, "inputs", json_type_array);
    dl_status st = DL_EINVAL;
    for (size_t w = 0; w < sizeof wanted / sizeof *wanted && st != DL_OK; w++) {
        size_t ni = inputs ? json_object_array_length(inputs) : 0;
        for (size_t i = 0; i < ni && st != DL_OK; i++) {
            json_object *in = json_object_array_get_idx(inputs, i);
            json_object *src = member(in, "source", json_type_string);
            json_object *outs = member(in, "outputs", json_type_array);
            if (!src || !outs || strcmp(json_object_get_string(src), wanted[w]) != 0)
                continue;
            int found = 0;
            memset(nm, 0, sizeof *nm);
            for (size_t k = 0; k < json_object_array_length(outs); k++) {
                json_object *o = json_object_array_get_idx(outs, k);
                for (int b = 0; b < 4; b++) {
                    json_object *name = member(o, keys[b], json_type_string);
                    if (!name || nm->buf[b][0])
                        continue;
                    const char *s = json_object_get_string(name);
                    if (!valid_name(s)) {
                        st = dl_fail(err, DL_EINVAL,
                                     "/config: the %s input's %s buffer has a name that is "
                                     "not a plain name (letters, digits, _; under %d)",
                                     wanted[w], keys[b], PPX_NAME_MAX);
                        goto done;
                    }
                    snprintf(nm->buf[b], PPX_NAME_MAX, "%s", s);
                    found |= 1 << b;
                }
            }
            if (found == 15) {
                snprintf(sensor, sensor_n, "%s", wanted[w]);
                st = DL_OK;
            }
        }
    }
    if (st != DL_OK)
        dl_fail(err, DL_EINVAL,
                "/config: the experiment on the phone has no accelerometer input with x, y, z "
                "and t buffers: open \"Acceleration with g\" in phyphox");
done:
    json_object_put(root);
    return st;
}

/* a number or a number in a string (Android writes its metadata as text) */
static double number_of(json_object *d)
{
    if (d && json_object_is_type(d, json_type_string)) {
        char *end;
        const char *s = json_object_get_string(d);
        double v = strtod(s, &end);
        return end == s || *end ? (double)NAN : v;
    }
    if (d && (json_object_is_type(d, json_type_int) || json_object_is_type(d, json_type_double)))
        return json_object_get_double(d);
    return NAN;
}

/* key as Android ("MinDelay") or iOS ("minDelay") writes it */
static json_object *meta_key(json_object *acc, const char *android, const char *ios)
{
    json_object *d = NULL;
    if (acc && !json_object_object_get_ex(acc, android, &d))
        json_object_object_get_ex(acc, ios, &d);
    return d;
}

dl_status ppx_parse_meta(const char *body, size_t len, double *rate_hz, double *range_m_s2,
                         dl_err *err)
{
    *rate_hz = 0.0;
    *range_m_s2 = 0.0;
    json_object *root = parse_json(body, len, "/meta", err);
    if (!root)
        return DL_EINVAL;
    dl_status st = DL_OK;
    if (!json_object_is_type(root, json_type_object)) {
        st = dl_fail(err, DL_EINVAL, "/meta: the answer is not a JSON object");
        goto done;
    }
    json_object *acc = member(member(root, "sensors", json_type_object), "accelerometer",
                              json_type_object);
    double us = number_of(meta_key(acc, "MinDelay", "minDelay"));
    /* 0 (a sensor that reports on change) or nonsense: the rate stays unknown */
    if (us >= 100.0 && us <= 1e7)
        *rate_hz = 1e6 / us;
    double range = number_of(meta_key(acc, "Range", "range"));
    if (range >= 1.0 && range <= 1e4)
        *range_m_s2 = range;
done:
    json_object_put(root);
    return st;
}

dl_status ppx_parse_control(const char *body, size_t len, int *result, dl_err *err)
{
    json_object *root = parse_json(body, len, "/control", err);
    if (!root)
        return DL_EINVAL;
    json_object *r = member(root, "result", json_type_boolean);
    dl_status st = DL_OK;
    if (!r)
        st = dl_fail(err, DL_EINVAL, "/control: no \"result\": true|false in the answer");
    else
        *result = json_object_get_boolean(r);
    json_object_put(root);
    return st;
}

/* ---- HTTP ------------------------------------------------------------------- */

struct ppx_client {
    CURL *curl;
    ppx_config cfg;
    ppx_info info;
    char *body;
    size_t len, cap;
    int too_big;
    double last_t;     /* the newest sample read, phone s (NaN before the first) */
    int have_last;
    int resync;        /* start again from the newest sample (after a huge answer) */
    int started;       /* ppx_open started the measurement */
    unsigned long answered; /* requests answered (for info.request_s) */
    double last_new_s; /* host monotonic time of the last new sample */
    /* a measurement cleared on the phone restarts its time: the delivered
     * times go on from the last one delivered, shifted by t_offset */
    double t_offset, out_last, probe_s;
    int cleared;
    char errbuf[CURL_ERROR_SIZE];
};

static double mono_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static size_t on_body(char *p, size_t size, size_t nmemb, void *cls)
{
    ppx_client *c = cls;
    size_t k = size * nmemb;
    if (c->len + k > c->cfg.max_answer_bytes) {
        c->too_big = 1;
        return 0; /* ends the transfer: CURLE_WRITE_ERROR */
    }
    if (c->len + k + 1 > c->cap) {
        size_t nc = c->cap ? c->cap : 65536;
        while (nc < c->len + k + 1)
            nc *= 2;
        char *nb = realloc(c->body, nc);
        if (!nb)
            return 0;
        c->body = nb;
        c->cap = nc;
    }
    memcpy(c->body + c->len, p, k);
    c->len += k;
    c->body[c->len] = '\0';
    return k;
}

/* One GET of base + path: PPX_OK with the body in c->body, or the fault. */
static ppx_status request(ppx_client *c, const char *path, dl_err *err)
{
    char url[URL_MAX];
    if ((size_t)snprintf(url, sizeof url, "%s%s", c->info.base, path) >= sizeof url) {
        dl_fail(err, DL_EINVAL, "request too long");
        return PPX_BAD_ANSWER;
    }
    c->len = 0;
    c->too_big = 0;
    c->errbuf[0] = '\0';
    curl_easy_setopt(c->curl, CURLOPT_URL, url);
    CURLcode rc = curl_easy_perform(c->curl);
    char shown[96];
    snprintf(shown, sizeof shown, "%.*s", (int)strcspn(path, "?"), path);
    if (c->too_big) {
        dl_fail(err, DL_EINVAL, "%s %s: the answer is over %zu bytes: refused", c->info.base,
                shown, c->cfg.max_answer_bytes);
        return PPX_BAD_ANSWER;
    }
    if (rc == CURLE_PARTIAL_FILE) {
        dl_fail(err, DL_EINVAL, "%s %s: the connection closed in the middle of the answer "
                                "(%zu bytes came)", c->info.base, shown, c->len);
        return PPX_BAD_ANSWER;
    }
    if (rc != CURLE_OK) {
        const char *why = c->errbuf[0] ? c->errbuf : curl_easy_strerror(rc);
        if (rc == CURLE_OPERATION_TIMEDOUT)
            dl_fail(err, DL_EIO, "%s %s: no answer within %g s (%s): is the phone on the "
                                 "network, its screen on and phyphox in front?",
                    c->info.base, shown, c->cfg.timeout_s, why);
        else
            dl_fail(err, DL_EIO, "%s %s: %s: is phyphox's remote access on at that address?",
                    c->info.base, shown, why);
        return PPX_GONE;
    }
    double took = 0.0;
    if (curl_easy_getinfo(c->curl, CURLINFO_TOTAL_TIME, &took) == CURLE_OK && took >= 0.0) {
        c->answered++;
        c->info.request_s += (took - c->info.request_s) / (double)c->answered;
    }
    long code = 0;
    char *ctype = NULL;
    curl_easy_getinfo(c->curl, CURLINFO_RESPONSE_CODE, &code);
    curl_easy_getinfo(c->curl, CURLINFO_CONTENT_TYPE, &ctype);
    if (code != 200) {
        /* the start of the body (the app's {"error": ...}), printable only:
         * it goes to a terminal and a log */
        char text[160];
        size_t k = 0;
        for (size_t i = 0; i < c->len && k + 1 < sizeof text; i++)
            text[k++] = isprint((unsigned char)c->body[i]) ? c->body[i] : ' ';
        text[k] = '\0';
        dl_fail(err, DL_EINVAL, "%s %s: HTTP %ld%s%s", c->info.base, shown, code, k ? ": " : "",
                text);
        return PPX_BAD_ANSWER;
    }
    if (!ctype || strncasecmp(ctype, "application/json", 16) != 0 ||
        (ctype[16] && ctype[16] != ';' && ctype[16] != ' ')) {
        dl_fail(err, DL_EINVAL, "%s %s: the answer is %.60s, not JSON: is that address the "
                                "phone's phyphox, or a Wi-Fi login page?",
                c->info.base, shown, ctype ? ctype : "of no stated type");
        return PPX_BAD_ANSWER;
    }
    if (!c->body) {
        dl_fail(err, DL_EINVAL, "%s %s: an empty answer", c->info.base, shown);
        return PPX_BAD_ANSWER;
    }
    return PPX_OK;
}

static long ms(double s)
{
    return s > 0.0 ? (long)ceil(s * 1000.0) : 1;
}

dl_status ppx_control(ppx_client *c, const char *cmd, dl_err *err)
{
    char path[64];
    snprintf(path, sizeof path, "/control?cmd=%s", cmd);
    if (request(c, path, err) != PPX_OK)
        return DL_EIO;
    int ok = 0;
    if (ppx_parse_control(c->body, c->len, &ok, err) != DL_OK)
        return DL_EINVAL;
    if (!ok)
        return dl_fail(err, DL_EIO, "%s /control?cmd=%s: the phone refused", c->info.base, cmd);
    return DL_OK;
}

void ppx_close(ppx_client *c)
{
    if (!c)
        return;
    if (c->curl)
        curl_easy_cleanup(c->curl);
    free(c->body);
    free(c);
}

ppx_client *ppx_open(const char *spec, const ppx_config *cfg, dl_err *err)
{
    ppx_client *c = calloc(1, sizeof *c);
    if (!c) {
        dl_fail(err, DL_ENOMEM, "out of memory");
        return NULL;
    }
    if (cfg)
        c->cfg = *cfg;
    else
        ppx_config_default(&c->cfg);
    if (!(c->cfg.timeout_s > 0.0 && c->cfg.timeout_s <= 10.0) ||
        !(c->cfg.connect_timeout_s > 0.0 && c->cfg.connect_timeout_s <= c->cfg.timeout_s) ||
        !(c->cfg.stall_s > 0.0) || c->cfg.max_answer_bytes < 4096) {
        dl_fail(err, DL_EINVAL, "phyphox: timeouts of 0 to 10 s (connect <= request), a "
                                "stall time > 0 and an answer limit of 4 kB at least");
        goto fail;
    }
    if (ppx_parse_url(spec, c->info.base, sizeof c->info.base, err) != DL_OK)
        goto fail;
    c->last_t = NAN;
    c->curl = curl_easy_init();
    if (!c->curl) {
        dl_fail(err, DL_ENOMEM, "libcurl could not start");
        goto fail;
    }
    CURL *h = c->curl;
    curl_easy_setopt(h, CURLOPT_WRITEFUNCTION, on_body);
    curl_easy_setopt(h, CURLOPT_WRITEDATA, c);
    curl_easy_setopt(h, CURLOPT_ERRORBUFFER, c->errbuf);
    curl_easy_setopt(h, CURLOPT_CONNECTTIMEOUT_MS, ms(c->cfg.connect_timeout_s));
    curl_easy_setopt(h, CURLOPT_TIMEOUT_MS, ms(c->cfg.timeout_s));
    /* no signals (timeouts in a threaded program), no redirects (a Wi-Fi
     * login page redirects), no proxy (the phone is on the local network) */
    curl_easy_setopt(h, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(h, CURLOPT_FOLLOWLOCATION, 0L);
    curl_easy_setopt(h, CURLOPT_PROTOCOLS_STR, "http");
    curl_easy_setopt(h, CURLOPT_NOPROXY, "*");
    curl_easy_setopt(h, CURLOPT_TCP_NODELAY, 1L);
    curl_easy_setopt(h, CURLOPT_USERAGENT, "droplab-shaker");
    if (request(c, "/config", err) != PPX_OK ||
        ppx_parse_config(c->body, c->len, &c->info.names, c->info.sensor, sizeof c->info.sensor,
                         err) != DL_OK)
        goto fail;
    /* the rate is informative (the fit uses the timestamps): a phone without
     * /meta (older apps) is no error */
    dl_err merr;
    if (request(c, "/meta", &merr) == PPX_OK)
        ppx_parse_meta(c->body, c->len, &c->info.rate_hz, &c->info.range_m_s2, &merr);
    /* the newest sample the phone holds: reading starts after it */
    char path[URL_MAX];
    snprintf(path, sizeof path, "/get?%s", c->info.names.buf[3]);
    if (request(c, path, err) != PPX_OK)
        goto fail;
    ppx_sample one;
    ppx_answer a = {.s = &one, .cap = 1};
    ppx_names tn;
    for (int b = 0; b < 4; b++)
        snprintf(tn.buf[b], PPX_NAME_MAX, "%s", c->info.names.buf[3]);
    /* only the time was asked: parse it as all four axes */
    if (ppx_parse_get(c->body, c->len, &tn, -INFINITY, &a, err) != DL_OK)
        goto fail;
    if (a.n) {
        c->last_t = one.t;
        c->have_last = 1;
    }
    if (!a.measuring && c->cfg.start) {
        if (ppx_control(c, "start", err) != DL_OK)
            goto fail;
        c->started = 1;
    }
    c->last_new_s = mono_s();
    c->out_last = -(double)INFINITY;
    return c;
fail:
    ppx_close(c);
    return NULL;
}

void ppx_get_info(const ppx_client *c, ppx_info *out)
{
    *out = c->info;
}

/* Nothing new for a while: has the phone's measurement been cleared (its
 * newest time before the last one read, or no sample at all)?  Then the
 * next poll reads it all from its new start. */
static int probe_cleared(ppx_client *c)
{
    char path[URL_MAX];
    dl_err err;
    c->probe_s = mono_s();
    snprintf(path, sizeof path, "/get?%s", c->info.names.buf[3]);
    if (request(c, path, &err) != PPX_OK)
        return 0;
    ppx_sample one;
    ppx_answer a = {.s = &one, .cap = 1};
    ppx_names tn;
    for (int b = 0; b < 4; b++)
        snprintf(tn.buf[b], PPX_NAME_MAX, "%s", c->info.names.buf[3]);
    if (ppx_parse_get(c->body, c->len, &tn, -(double)INFINITY, &a, &err) != DL_OK)
        return 0;
    if ((a.n == 1 && one.t < c->last_t) || (a.n == 0 && a.nulls == 1)) {
        c->cleared = 1;
        c->have_last = 0;
        c->info.clears++;
        return 1;
    }
    return 0;
}

ppx_status ppx_poll(ppx_client *c, ppx_sample *out, size_t cap, size_t *n, dl_err *msg)
{
    *n = 0;
    msg->msg[0] = '\0';
    c->info.polls++;
    char path[URL_MAX], thr[40];
    const ppx_names *nm = &c->info.names;
    if (c->resync) {
        snprintf(path, sizeof path, "/get?%s", nm->buf[3]);
    } else if (!c->have_last) {
        /* nothing read yet (the phone held no sample): everything; "full"
         * takes no reference buffer (the app refuses "full|REF") */
        snprintf(path, sizeof path, "/get?%s=full&%s=full&%s=full&%s=full", nm->buf[3],
                 nm->buf[0], nm->buf[1], nm->buf[2]);
    } else {
        /* the threshold as the phone printed it (8 digits), read back exactly */
        for (int prec = 8; prec <= 17; prec++) {
            snprintf(thr, sizeof thr, "%.*g", prec, c->last_t);
            if (strtod(thr, NULL) == c->last_t)
                break;
        }
        snprintf(path, sizeof path, "/get?%s=%s&%s=%s%%7C%s&%s=%s%%7C%s&%s=%s%%7C%s", nm->buf[3],
                 thr, nm->buf[0], thr, nm->buf[3], nm->buf[1], thr, nm->buf[3], nm->buf[2], thr,
                 nm->buf[3]);
    }
    ppx_status st = request(c, path, msg);
    if (st != PPX_OK) {
        c->info.faults++;
        if (c->too_big && !c->resync) {
            c->resync = 1;
            c->info.skipped_answers++;
            snprintf(msg->msg + strlen(msg->msg), sizeof msg->msg - strlen(msg->msg),
                     " (the next poll starts from the newest sample)");
        }
        return st;
    }
    ppx_answer a = {.s = out, .cap = cap};
    ppx_names tn;
    if (c->resync)
        for (int b = 0; b < 4; b++)
            snprintf(tn.buf[b], PPX_NAME_MAX, "%s", nm->buf[3]);
    double after = c->have_last ? c->last_t : -(double)INFINITY;
    if (ppx_parse_get(c->body, c->len, c->resync ? &tn : nm, after, &a, msg) != DL_OK) {
        c->info.faults++;
        return PPX_BAD_ANSWER;
    }
    if (c->resync) {
        /* the samples between are skipped: only the newest time counts */
        c->resync = 0;
        if (a.n) {
            c->last_t = out[0].t;
            c->have_last = 1;
        }
        a.n = 0;
    }
    if (a.n) {
        c->last_t = out[a.n - 1].t;
        c->have_last = 1;
        c->last_new_s = mono_s();
    }
    if (c->cleared && a.n) {
        /* the first samples after a clear continue the delivered times at
         * the phone's own spacing (the gap's length is unknown) */
        double dt = a.n > 1 ? out[1].t - out[0].t : 1e-3;
        c->t_offset = c->out_last + dt - out[0].t;
        c->cleared = 0;
    }
    size_t k = 0;
    for (size_t i = 0; i < a.n; i++) {
        double t = out[i].t + c->t_offset;
        if (t > c->out_last) {
            out[k] = out[i];
            out[k++].t = t;
            c->out_last = t;
        }
    }
    a.n = k;
    *n = a.n;
    c->info.samples += a.n;
    /* past the nulls too (the cap not reached): they are not asked again */
    if (a.nulls && a.n < cap && isfinite(a.last_t) && (!c->have_last || a.last_t > c->last_t)) {
        c->last_t = a.last_t;
        c->have_last = 1;
    }
    c->info.nulls += a.nulls;
    if (a.nulls) {
        c->info.faults++;
        return PPX_BAD_ANSWER;
    }
    if (!a.measuring) {
        c->last_new_s = mono_s();
        dl_fail(msg, DL_EIO, "%s: the phone is not measuring (stopped in phyphox: press its "
                             "play button)", c->info.base);
        return PPX_STOPPED;
    }
    double now = mono_s(), quiet = now - c->last_new_s;
    if (a.n == 0 && c->have_last && quiet >= 0.5 * c->cfg.stall_s &&
        now - c->probe_s >= 0.5 * c->cfg.stall_s && probe_cleared(c)) {
        c->last_new_s = now;
        dl_fail(msg, DL_OK, "%s: the phone's measurement was cleared (its time restarted): "
                            "reading on from its new start", c->info.base);
        return PPX_OK;
    }
    if (a.n == 0 && quiet >= c->cfg.stall_s) {
        dl_fail(msg, DL_EIO, "%s: no new sample for %.1f s although the phone says it is "
                             "measuring (sensor stalled: is phyphox in front, the screen on?)",
                c->info.base, quiet);
        return PPX_STALLED;
    }
    return PPX_OK;
}

/* ---- as the shaker's sensor ----------------------------------------------- */

#define SENSOR_CAP 8192

typedef struct ppx_sensor {
    ppx_client *c;
    double g_m_s2;
    char name[160];
    int started; /* the shaker started the measurement: it stops it */
    ppx_sample s[SENSOR_CAP];
} ppx_sensor;

static size_t sensor_poll(void *self, sensor_sample *buf, size_t max, shk_sense *status,
                          char *why, size_t why_cap)
{
    ppx_sensor *p = self;
    size_t n = 0;
    dl_err msg;
    ppx_status st = ppx_poll(p->c, p->s, max < SENSOR_CAP ? max : SENSOR_CAP, &n, &msg);
    for (size_t i = 0; i < n; i++) {
        buf[i].t_s = p->s[i].t;
        for (int k = 0; k < 3; k++)
            buf[i].a_g[k] = p->s[i].a[k] / p->g_m_s2;
    }
    static const shk_sense map[PPX_STATUS_COUNT] = {SHK_SENSE_OK, SHK_SENSE_STALLED,
                                                    SHK_SENSE_STOPPED, SHK_SENSE_GONE,
                                                    SHK_SENSE_BAD_DATA};
    *status = map[st];
    snprintf(why, why_cap, "%s", st == PPX_OK ? "" : msg.msg);
    return n;
}

static void sensor_info_of(void *self, sensor_info *info)
{
    ppx_sensor *p = self;
    ppx_info pi;
    ppx_get_info(p->c, &pi);
    memset(info, 0, sizeof *info);
    info->name = p->name;
    info->axes = 3;
    info->vertical = 2;
    /* the phone does not always say; iOS's 100 Hz is the rate that aliases */
    info->rate_hz = pi.rate_hz > 0.0 ? pi.rate_hz : 100.0;
    info->uniform = 0;
    info->clip_g = pi.range_m_s2 / p->g_m_s2;
    /* a sample is read an answer's time after the phone took it (its own
     * buffering unknown): the opening's requests measured that */
    info->latency_s = pi.request_s;
}

static void sensor_close(void *self)
{
    ppx_sensor *p = self;
    dl_err err;
    if (p->started)
        ppx_control(p->c, "stop", &err);
    ppx_close(p->c);
    free(p);
}

static const sensor_ops ppx_sensor_ops = {sensor_poll, sensor_info_of, sensor_close};

dl_status ppx_sensor_open(const char *spec, double g_m_s2, shaker_sensor *out, dl_err *err)
{
    if (!(g_m_s2 > 0.0 && isfinite(g_m_s2)))
        return dl_fail(err, DL_EINVAL, "phyphox: gravity %g m/s^2 is not positive", g_m_s2);
    ppx_sensor *p = calloc(1, sizeof *p);
    if (!p)
        return dl_fail(err, DL_ENOMEM, "phyphox: out of memory");
    p->c = ppx_open(spec, NULL, err);
    if (!p->c) {
        free(p);
        return DL_EIO;
    }
    ppx_info pi;
    ppx_get_info(p->c, &pi);
    p->g_m_s2 = g_m_s2;
    p->started = p->c->started;
    snprintf(p->name, sizeof p->name, "phyphox %s", pi.base);
    out->ops = &ppx_sensor_ops;
    out->self = p;
    return DL_OK;
}
