/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_LIVE_REQ_H
#define DROPLAB_HOST_LIVE_REQ_H

/* What `droplab live` accepts from the network, as pure functions on
 * buffers (no connection, no server): the route of a method and URL, the
 * token check, and the control form.  The HTTP server (live_http.c) calls
 * them for every request; a fuzz target can call them on any bytes. */

#include <stddef.h>

/* Limits of a request, in one place (docs/live.md lists them). */
#define LIVE_BODY_MAX 1024      /* bytes of a control request's body */
#define LIVE_URL_MAX 256        /* bytes of a URL we route at all */
#define LIVE_TOKEN_HEX 32       /* the token: 128 random bits in hex */

typedef enum live_route {
    LIVE_ROUTE_ASSET,    /* one of the page's own compiled-in files */
    LIVE_ROUTE_STREAM,   /* GET /stream: Server-Sent Events */
    LIVE_ROUTE_STATE,    /* GET /api/state: the current state as JSON */
    LIVE_ROUTE_CONTROL,  /* POST /api/control: needs the token */
    LIVE_ROUTE_SWEEP,    /* GET /api/sweep: the class sweep's results; POST: a phone's D */
    LIVE_ROUTE_SWEEP_TASK, /* GET /api/sweep/task: the gamma for this phone */
    LIVE_ROUTE_NOT_FOUND,
    LIVE_ROUTE_BAD_METHOD,
    LIVE_ROUTE_BAD_REQUEST /* not an origin-form request-target (400) */
} live_route;

/* The page's files (generated at build time from host/live/page/). */
typedef struct live_asset {
    const char *path;   /* URL path, e.g. "/app.js" */
    const char *mime;
    const unsigned char *data;
    size_t size;
} live_asset;

const live_asset *live_assets(size_t *count);
/* The asset served at exactly this path ("/" is index.html), or NULL. */
const live_asset *live_asset_find(const char *path);

/* Routes a request.  A request-target that is not HTTP's origin-form
 * ("/" path ["?" query], RFC 9112 3.2.1, with RFC 3986's characters: no
 * "#", no space, no control or non-ASCII byte) is BAD_REQUEST.  Only exact
 * paths are known (a query string is ignored); anything else, ".."
 * included, is NOT_FOUND: no file-system path is ever looked at.  *asset is
 * set for LIVE_ROUTE_ASSET. */
live_route live_route_find(const char *method, const char *url, const live_asset **asset);

/* Decodes %HH in a URL path or argument in place and returns its length,
 * but leaves a text holding an encoded NUL (%00) as it is: decoded, it would
 * cut the path short ("/index.html%00.js" would name "/index.html"), so it
 * names nothing and is not found. */
size_t live_url_unescape(char *s);

/* 1 when `given` (may be NULL) equals `expected`, compared in constant time
 * over the expected length. */
int live_token_ok(const char *expected, const char *given);

/* Speeds of the simulation clock against the wall clock. */
typedef enum live_speed {
    LIVE_SPEED_REAL,   /* real time */
    LIVE_SPEED_SLOW10, /* slow motion 10x */
    LIVE_SPEED_SLOW100,
    LIVE_SPEED_STROBE, /* what a strobe at f/2 - D shows: f/(2 D) slower */
    LIVE_SPEED_COUNT
} live_speed;

const char *live_speed_name(live_speed s);
int live_speed_parse(const char *name, live_speed *out);

/* The scenes the page offers: built-in scenes and variants of them. */
typedef struct live_scene_def {
    const char *name;     /* as the page and the control form say it */
    const char *label;    /* for the page */
    const char *builtin;  /* the built-in scene it starts from */
    const char *physics;  /* INI lines appended under [physics], or "" */
} live_scene_def;

const live_scene_def *live_scenes(size_t *count);
const live_scene_def *live_scene_find(const char *name);

/* One control request: which fields were given, and their values. */
enum {
    LIVE_SET_GAMMA = 1u << 0,
    LIVE_SET_PAUSE = 1u << 1,
    LIVE_SET_SPEED = 1u << 2,
    LIVE_SET_SCENE = 1u << 3,
    LIVE_SET_RESTART = 1u << 4, /* restart at x0 (NaN: a random x0) */
    LIVE_SET_STEP = 1u << 5,    /* pause, then one frame further at the speed in force */
    LIVE_SET_RESET = 1u << 6    /* back to the settings the server started with */
};

typedef struct live_control {
    unsigned set;
    double gamma;   /* gamma/gamma_F */
    int pause;      /* 1 pause, 0 run */
    live_speed speed;
    char scene[32];
    double x0;      /* wavelengths; NaN for random */
} live_control;

/* Parses an application/x-www-form-urlencoded body of at most
 * LIVE_BODY_MAX bytes (need not be NUL-terminated): gamma=1.03, pause=1,
 * speed=slow10, scene=converged, restart=0.25 or restart=random, step=1,
 * reset=1.  gamma is
 * checked against the parameter registry's range for bath.gamma_ratio, x0
 * against [-1000, 1000] wavelengths.  Unknown keys, repeated keys, empty
 * or malformed values and an empty form are refused.  Returns 0, or -1
 * with the reason in why. */
int live_control_parse(const char *body, size_t len, live_control *out, char *why,
                       size_t why_size);

#endif
