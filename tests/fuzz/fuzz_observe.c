/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Observed tracks (dl_obs_parse) in each format: the last byte picks
 * the format (auto, Tracker, trackpy, CSV), the delimiter and the units,
 * the rest is the file (a real file as a seed: its final newline picks).  Oracle: a track that loads has strictly
 * increasing finite times and finite positions. */
#include <math.h>
#include <string.h>

#include "dl_observe.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    const unsigned sel = data[size - 1];
    dl_obs_opts o;
    dl_obs_opts_default(&o);
    o.format = (dl_obs_format)(sel & 3);
    static const char delims[] = {0, ',', '\t', ';'};
    o.delimiter = delims[(sel >> 2) & 3];
    if (sel & 16)
        o.px_per_mm = 3.7;
    if (sel & 32)
        o.fps = 30.0;
    if (sel & 64) {
        o.have_centre = 1;
        o.centre_x = 10.0;
        o.centre_y = -4.0;
    }
    dl_obs obs;
    dl_err err;
    memset(&obs, 0, sizeof obs);
    if (dl_obs_parse((const char *)data, size - 1, "track.txt", &o, &obs, &err) ==
        DL_OK) {
        for (size_t i = 0; i < obs.n; i++) {
            FUZZ_CHECK(isfinite(obs.t_s[i]) && isfinite(obs.x_mm[i]), "row %zu not finite", i);
            FUZZ_CHECK(i == 0 || obs.t_s[i] > obs.t_s[i - 1], "time not increasing at %zu", i);
        }
        dl_obs_free(&obs);
    }
    return 0;
}
