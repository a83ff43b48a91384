/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "live_web.h"

#include <stdlib.h>
#include <string.h>

#include "live_req.h"

static const char B64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/* RFC 4648 base64 of n bytes into out (4 * ceil(n / 3) characters, no NUL). */
static size_t base64(const unsigned char *in, size_t n, char *out)
{
    size_t o = 0;
    for (size_t i = 0; i < n; i += 3) {
        const unsigned long v = (unsigned long)in[i] << 16 |
                                (i + 1 < n ? (unsigned long)in[i + 1] << 8 : 0) |
                                (i + 2 < n ? in[i + 2] : 0);
        out[o++] = B64[v >> 18 & 63];
        out[o++] = B64[v >> 12 & 63];
        out[o++] = i + 1 < n ? B64[v >> 6 & 63] : '=';
        out[o++] = i + 2 < n ? B64[v & 63] : '=';
    }
    return o;
}

/* An asset's text may sit inside <script> only if it cannot end it. */
static int inert(const live_asset *a)
{
    static const char *const bad[] = {"</script", "</SCRIPT", "<!--"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        const size_t k = strlen(bad[i]);
        for (size_t j = 0; j + k <= a->size; j++)
            if (memcmp(a->data + j, bad[i], k) == 0)
                return 0;
    }
    return 1;
}

char *live_web_scripts(int *have_model)
{
    const live_asset *wasm = live_asset_find("/droplab-model.wasm"),
                     *glue = live_asset_find("/droplab-model.js"),
                     *wrap = live_asset_find("/droplab.js"), *here = live_asset_find("/run_here.js");
    *have_model = wasm && glue && wrap && here;
    if (!*have_model)
        return calloc(1, 1);
    if (!inert(glue) || !inert(wrap) || !inert(here))
        return NULL;
    static const char open_wasm[] = "\n<script id=\"wasm\" type=\"application/octet-stream\">",
                      open_js[] = "</script>\n<script>\n", close_js[] = "</script>";
    const size_t n = sizeof open_wasm + (wasm->size + 2) / 3 * 4 + 3 * sizeof open_js +
                     glue->size + wrap->size + here->size + sizeof close_js + 1;
    char *out = malloc(n), *p = out;
    if (!out)
        return NULL;
    memcpy(p, open_wasm, sizeof open_wasm - 1);
    p += sizeof open_wasm - 1;
    p += base64(wasm->data, wasm->size, p);
    const live_asset *js[3] = {glue, wrap, here};
    for (int i = 0; i < 3; i++) {
        memcpy(p, open_js, sizeof open_js - 1);
        p += sizeof open_js - 1;
        memcpy(p, js[i]->data, js[i]->size);
        p += js[i]->size;
    }
    memcpy(p, close_js, sizeof close_js);
    return out;
}
