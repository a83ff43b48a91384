/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "live_req.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include <microhttpd.h>

#include "dl_params.h"

const live_asset *live_asset_find(const char *path)
{
    if (strcmp(path, "/") == 0)
        path = "/index.html";
    size_t n;
    const live_asset *a = live_assets(&n);
    for (size_t i = 0; i < n; i++)
        if (strcmp(a[i].path, path) == 0)
            return &a[i];
    return NULL;
}

/* RFC 3986: unreserved, sub-delims, ":", "@", "/", "?" and "%" (of
 * pct-encoded); "#" starts a fragment, which a client never sends. */
static int origin_form(const char *url)
{
    static const char other[] = "-._~!$&'()*+,;=:@/?%";
    if (url[0] != '/')
        return 0;
    for (const unsigned char *p = (const unsigned char *)url; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
              strchr(other, *p)))
            return 0;
    return 1;
}

live_route live_route_find(const char *method, const char *url, const live_asset **asset)
{
    *asset = NULL;
    if (!method || !url)
        return LIVE_ROUTE_NOT_FOUND;
    if (!origin_form(url))
        return LIVE_ROUTE_BAD_REQUEST;
    /* the path alone: a query string never selects anything */
    char path[LIVE_URL_MAX + 1];
    size_t n = strcspn(url, "?");
    if (n > LIVE_URL_MAX)
        return LIVE_ROUTE_NOT_FOUND;
    memcpy(path, url, n);
    path[n] = '\0';
    const int get = strcmp(method, "GET") == 0 || strcmp(method, "HEAD") == 0;
    const int post = strcmp(method, "POST") == 0;
    live_route r = LIVE_ROUTE_NOT_FOUND;
    int ok_method = 0;
    if (strcmp(path, "/stream") == 0) {
        r = LIVE_ROUTE_STREAM;
        ok_method = get;
    } else if (strcmp(path, "/api/state") == 0) {
        r = LIVE_ROUTE_STATE;
        ok_method = get;
    } else if (strcmp(path, "/api/control") == 0) {
        r = LIVE_ROUTE_CONTROL;
        ok_method = post;
    } else if (strcmp(path, "/api/sweep") == 0) {
        r = LIVE_ROUTE_SWEEP;
        ok_method = get || post;
    } else if (strcmp(path, "/api/sweep/task") == 0) {
        r = LIVE_ROUTE_SWEEP_TASK;
        ok_method = get;
    } else if ((*asset = live_asset_find(path)) != NULL) {
        r = LIVE_ROUTE_ASSET;
        ok_method = get;
    }
    if (r != LIVE_ROUTE_NOT_FOUND && !ok_method) {
        *asset = NULL;
        return LIVE_ROUTE_BAD_METHOD;
    }
    return r;
}

size_t live_url_unescape(char *s)
{
    for (const char *p = s; (p = strchr(p, '%')) != NULL; p++)
        if (p[1] == '0' && p[2] == '0')
            return strlen(s);
    return MHD_http_unescape(s);
}

int live_token_ok(const char *expected, const char *given)
{
    if (!given || !expected)
        return 0;
    size_t n = strlen(expected), m = strnlen(given, n + 1);
    unsigned char diff = (unsigned char)(n != m);
    for (size_t i = 0; i < n; i++)
        diff |= (unsigned char)(expected[i] ^ (i < m ? given[i] : 0));
    return n > 0 && diff == 0;
}

static const char *const speed_names[LIVE_SPEED_COUNT] = {"real", "slow10", "slow100", "strobe"};

const char *live_speed_name(live_speed s)
{
    return (unsigned)s < LIVE_SPEED_COUNT ? speed_names[s] : "?";
}

int live_speed_parse(const char *name, live_speed *out)
{
    for (int i = 0; i < LIVE_SPEED_COUNT; i++)
        if (strcmp(name, speed_names[i]) == 0) {
            *out = (live_speed)i;
            return 0;
        }
    return -1;
}

/* The built-in scenes 'erratic' (paper mode) and 'converged', and the
 * variants of the model (docs/model.md), each on paper mode (the variants
 * run on the paper solver only: dl_scene.c). */
static const live_scene_def scenes[] = {
    {"paper", "paper mode (as published, dt = 1e-3)", "erratic", ""},
    {"converged", "converged model (dt -> 0)", "converged", ""},
    {"moving", "moving while shadowing", "erratic", "shadowing = moving\n"},
    {"classic", "classic bouncing-ball law", "erratic", "law = classic\n"},
    {"drag", "Stokes drag in flight", "erratic", "drag = on\n"},
};

const live_scene_def *live_scenes(size_t *count)
{
    *count = sizeof scenes / sizeof scenes[0];
    return scenes;
}

const live_scene_def *live_scene_find(const char *name)
{
    for (size_t i = 0; i < sizeof scenes / sizeof scenes[0]; i++)
        if (strcmp(scenes[i].name, name) == 0)
            return &scenes[i];
    return NULL;
}

static int refuse(char *why, size_t n, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static int refuse(char *why, size_t n, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, n, fmt, ap);
    va_end(ap);
    return -1;
}

int live_control_parse(const char *body, size_t len, live_control *out, char *why,
                       size_t why_size)
{
    memset(out, 0, sizeof *out);
    out->x0 = NAN;
    if (len == 0)
        return refuse(why, why_size, "empty control request%s%s", "", "");
    if (len > LIVE_BODY_MAX)
        return refuse(why, why_size, "control request larger than %s bytes%s", "1024", "");
    char buf[LIVE_BODY_MAX + 1];
    memcpy(buf, body, len);
    buf[len] = '\0';
    if (strlen(buf) != len)
        return refuse(why, why_size, "control request holds a NUL byte%s%s", "", "");
    char *save = NULL;
    for (char *item = strtok_r(buf, "&", &save); item; item = strtok_r(NULL, "&", &save)) {
        char *eq = strchr(item, '=');
        if (!eq)
            return refuse(why, why_size, "control field '%.40s' has no value%s", item, "");
        *eq = '\0';
        char *key = item, *val = eq + 1;
        /* percent decoding by the HTTP library (an encoded NUL left as it is,
         * so that it cannot cut a value short) */
        live_url_unescape(key);
        live_url_unescape(val);
        if (!*val)
            return refuse(why, why_size, "control field '%.40s' is empty%s", key, "");
        unsigned bit;
        if (strcmp(key, "gamma") == 0)
            bit = LIVE_SET_GAMMA;
        else if (strcmp(key, "pause") == 0)
            bit = LIVE_SET_PAUSE;
        else if (strcmp(key, "speed") == 0)
            bit = LIVE_SET_SPEED;
        else if (strcmp(key, "scene") == 0)
            bit = LIVE_SET_SCENE;
        else if (strcmp(key, "restart") == 0)
            bit = LIVE_SET_RESTART;
        else if (strcmp(key, "step") == 0)
            bit = LIVE_SET_STEP;
        else if (strcmp(key, "reset") == 0)
            bit = LIVE_SET_RESET;
        else
            return refuse(why, why_size,
                          "unknown control field '%.40s' (known: gamma, pause, speed, scene, "
                          "restart, step, reset)%s",
                          key, "");
        if (out->set & bit)
            return refuse(why, why_size, "control field '%.40s' given twice%s", key, "");
        out->set |= bit;
        if (bit == LIVE_SET_GAMMA) {
            const dl_field *f = dl_field_find("bath", "gamma_ratio");
            dl_err err;
            if (dl_parse_double_range("gamma", val, f->min, f->max, &out->gamma, &err) != DL_OK)
                return refuse(why, why_size, "%s%s", err.msg, "");
        } else if (bit == LIVE_SET_PAUSE) {
            if (strcmp(val, "1") != 0 && strcmp(val, "0") != 0)
                return refuse(why, why_size, "pause = '%.40s': allowed 0 or 1%s", val, "");
            out->pause = val[0] == '1';
        } else if (bit == LIVE_SET_SPEED) {
            if (live_speed_parse(val, &out->speed))
                return refuse(why, why_size,
                              "speed = '%.40s': allowed real, slow10, slow100, strobe%s", val, "");
        } else if (bit == LIVE_SET_SCENE) {
            if (!live_scene_find(val))
                return refuse(why, why_size,
                              "scene = '%.40s': allowed paper, converged, moving, classic, "
                              "drag%s",
                              val, "");
            snprintf(out->scene, sizeof out->scene, "%s", val);
        } else if (bit == LIVE_SET_STEP || bit == LIVE_SET_RESET) {
            if (strcmp(val, "1") != 0)
                return refuse(why, why_size, "%s = '%.40s': allowed 1", key, val);
        } else {
            if (strcmp(val, "random") != 0) {
                dl_err err;
                if (dl_parse_double_range("restart", val, -1000.0, 1000.0, &out->x0, &err) != DL_OK)
                    return refuse(why, why_size, "%s (or 'random')%s", err.msg, "");
            }
        }
    }
    if (!out->set)
        return refuse(why, why_size, "control request holds no field%s%s", "", "");
    return 0;
}
