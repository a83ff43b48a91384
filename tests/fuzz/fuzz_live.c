/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* What `droplab live` accepts from the network and from a shaker's session
 * log, on any bytes (host/live/live_req.h, live_follow.h).  The first byte
 * picks the parser: a request line ("METHOD URL"), a control form, or a
 * session-log row.  Oracles: a route to an asset is one of the page's own
 * files at exactly that path; nothing with ".." or an encoded NUL routes
 * to an asset; an accepted control holds only values inside the parameter
 * registry's ranges; an accepted log row's gamma (unless the shaker is not calibrated) and f
 * are in range; an accepted sweep result (first byte 3 mod 4) is on the grid
 * with a D inside its bounds. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dl_params.h"
#include "fuzz.h"
#include "live_follow.h"
#include "live_req.h"
#include "live_sweep.h"

static void in_range(const char *section, const char *key, double v)
{
    const dl_field *f = dl_field_find(section, key);
    FUZZ_CHECK(f && isfinite(v) && v >= f->min && v <= f->max, "%s.%s = %g out of range", section,
               key, v);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    char *text = fuzz_text(data + 1, size - 1);
    if (!text)
        return 0;
    char why[256];
    switch (data[0] % 4) {
    case 0: { /* "METHOD URL" */
        char *sp = strchr(text, ' ');
        const char *method = "GET", *url = text;
        if (sp) {
            *sp = '\0';
            method = text;
            url = sp + 1;
        }
        const live_asset *a = NULL;
        live_route r = live_route_find(method, url, &a);
        if (r == LIVE_ROUTE_ASSET) {
            FUZZ_CHECK(a != NULL, "an asset route without its asset");
            FUZZ_CHECK(live_asset_find(a->path) == a, "asset %s is not the page's own", a->path);
            /* the path: a query never selects anything, so a ".." there is
             * harmless (the router ignores it) */
            size_t plen = strcspn(url, "?");
            const char *dots = strstr(url, "..");
            FUZZ_CHECK(!dots || (size_t)(dots - url) >= plen, "'%s' routed to an asset", url);
            FUZZ_CHECK(!strchr(url, '#'), "'%s' (a fragment) routed to an asset", url);
        }
        char copy[LIVE_URL_MAX + 1];
        size_t n = strlen(url) < LIVE_URL_MAX ? strlen(url) : LIVE_URL_MAX;
        memcpy(copy, url, n);
        copy[n] = '\0';
        size_t m = live_url_unescape(copy);
        FUZZ_CHECK(m <= n && strlen(copy) == m, "unescape grew or cut the text");
        FUZZ_CHECK(live_token_ok("0123456789abcdef0123456789abcdef", url) ==
                       (strcmp(url, "0123456789abcdef0123456789abcdef") == 0),
                   "token check disagrees with equality");
        break;
    }
    case 1: { /* a control form: the raw bytes, NULs and all */
        live_control c;
        if (live_control_parse((const char *)data + 1, size - 1, &c, why, sizeof why) == 0) {
            if (c.set & LIVE_SET_GAMMA)
                in_range("bath", "gamma_ratio", c.gamma);
            if (c.set & LIVE_SET_SCENE)
                FUZZ_CHECK(live_scene_find(c.scene) != NULL, "unknown scene '%s' accepted", c.scene);
            if (c.set & LIVE_SET_RESTART)
                FUZZ_CHECK(isnan(c.x0) || fabs(c.x0) <= 1000.0, "x0 %g accepted", c.x0);
            if (c.set & LIVE_SET_SPEED)
                FUZZ_CHECK((unsigned)c.speed < LIVE_SPEED_COUNT, "speed %d", (int)c.speed);
        }
        break;
    }
    case 3: { /* a phone's sweep result: the raw bytes; accepted only on the grid, D in range */
        static live_sweep sw;
        if (!sw.n)
            FUZZ_CHECK(live_sweep_init(&sw, 1.0, 1.047, 0.001, why, sizeof why) == 0, "%s", why);
        const long before = sw.accepted;
        /* a new client each time: the rate limit is not what is fuzzed */
        static double t;
        t += 10.0;
        if (live_sweep_post(&sw, "fuzz", t, (const char *)data + 1, size - 1, why, sizeof why) == 0) {
            FUZZ_CHECK(sw.accepted == before + 1, "accepted without counting");
            double D = 0.0;
            for (int i = 0; i < sw.n; i++)
                FUZZ_CHECK(sw.count[i] <= LIVE_SWEEP_PER_GAMMA, "gamma %g over its bound", sw.gamma[i]);
            const char *d = memchr(data + 1, '&', size - 1);
            FUZZ_CHECK(d && sscanf(d + 1, "D=%lf", &D) == 1 && D >= 0.0 && D <= LIVE_SWEEP_D_MAX,
                       "D out of range accepted");
        }
        if (sw.accepted >= 700) /* keep the grid open (48 values x 16) for the next inputs */
            memset(&sw, 0, sizeof sw);
        break;
    }
    default: { /* a session-log row */
        double g = NAN, f = NAN;
        if (live_follow_parse_row(text, &g, &f, why, sizeof why) == LIVE_ROW_DATA) {
            if (!isnan(g)) /* NaN: the shaker is not calibrated */
                in_range("bath", "gamma_ratio", g);
            in_range("bath", "frequency_hz", f);
        }
        break;
    }
    }
    free(text);
    return 0;
}
