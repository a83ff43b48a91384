/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* What the shaker takes from a phone running phyphox (firmware/phyphox.h):
 * the first byte picks the parser of the rest: a /get answer (the byte's
 * high bits pick the room for samples and the time already read), /config,
 * /meta, /control, or a phyphox:http:// address.  Oracles: accepted samples
 * are finite, strictly later than the time already read and than each
 * other, never more than the room; buffer names are plain names; a rate is
 * 0 or a positive sensor's; an accepted address is http://HOST:PORT with
 * no user, path, query or fragment. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz.h"
#include "phyphox.h"

static void check_name(const char *s)
{
    size_t l = strlen(s);
    FUZZ_CHECK(l > 0 && l < PPX_NAME_MAX && strspn(s, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLM"
                                                      "NOPQRSTUVWXYZ0123456789_") == l,
               "buffer name '%s' is not a plain name", s);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    const char *body = (const char *)data + 1;
    size_t len = size - 1;
    dl_err err;
    switch (data[0] % 5) {
    case 0: { /* /get */
        static const double afters[4] = {-INFINITY, 0.0, 1.0, 1000.0};
        ppx_names nm = {{"accX", "accY", "accZ", "acc_time"}};
        ppx_sample s[64];
        size_t cap = 1 + (data[0] >> 5) * 9; /* 1 to 64 */
        double after = afters[(data[0] >> 3) & 3];
        ppx_answer a = {.s = s, .cap = cap};
        if (ppx_parse_get(body, len, &nm, after, &a, &err) == DL_OK) {
            FUZZ_CHECK(a.n <= cap && a.n <= a.rows && a.rows <= a.longest, "n %zu rows %zu",
                       a.n, a.rows);
            for (size_t i = 0; i < a.n; i++) {
                FUZZ_CHECK(isfinite(s[i].t) && s[i].t > (i ? s[i - 1].t : after),
                           "sample %zu at t = %g not after the one before", i, s[i].t);
                for (int k = 0; k < 3; k++)
                    FUZZ_CHECK(isfinite(s[i].a[k]), "sample %zu axis %d not finite", i, k);
            }
        } else {
            FUZZ_CHECK(err.msg[0], "a refusal without a reason");
        }
        break;
    }
    case 1: { /* /config */
        ppx_names nm;
        char sensor[32];
        if (ppx_parse_config(body, len, &nm, sensor, sizeof sensor, &err) == DL_OK) {
            for (int b = 0; b < 4; b++)
                check_name(nm.buf[b]);
            FUZZ_CHECK(!strcmp(sensor, "accelerometer") || !strcmp(sensor, "linear_acceleration"),
                       "sensor '%s'", sensor);
        }
        break;
    }
    case 2: { /* /meta */
        double rate = -1.0, range = -1.0;
        if (ppx_parse_meta(body, len, &rate, &range, &err) == DL_OK)
            FUZZ_CHECK((rate == 0.0 || (rate >= 0.1 && rate <= 1e4)) &&
                           (range == 0.0 || (range >= 1.0 && range <= 1e4)),
                       "rate %g, range %g", rate, range);
        break;
    }
    case 3: { /* /control */
        int r = -1;
        if (ppx_parse_control(body, len, &r, &err) == DL_OK)
            FUZZ_CHECK(r == 0 || r == 1, "result %d", r);
        break;
    }
    default: { /* the address */
        char *text = fuzz_text(data + 1, size - 1);
        if (!text)
            return 0;
        char base[128];
        if (ppx_parse_url(text, base, sizeof base, &err) == DL_OK) {
            FUZZ_CHECK(strncmp(base, "http://", 7) == 0, "base '%s'", base);
            FUZZ_CHECK(!strpbrk(base + 7, "@/?# "), "base '%s' has more than host:port", base);
            const char *colon = strrchr(base, ':');
            FUZZ_CHECK(colon && colon > base + 7 && atol(colon + 1) >= 1 &&
                           atol(colon + 1) <= 65535,
                       "base '%s' without its port", base);
        } else {
            FUZZ_CHECK(err.msg[0], "a refusal without a reason");
        }
        free(text);
        break;
    }
    }
    return 0;
}
