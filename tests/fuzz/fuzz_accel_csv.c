/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Accelerometer CSV text (dl_accel_parse_csv), then the analysis of what
 * loads at the bath's 80 Hz.  Oracle: times strictly increasing. */
#include <math.h>
#include <string.h>

#include "dl_accel.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dl_accel_read_opts o = {1.0, 9.81};
    dl_accel_series s;
    dl_err err;
    memset(&s, 0, sizeof s);
    if (dl_accel_parse_csv((const char *)data, size, "accel.csv", &o, &s, &err) == DL_OK) {
        for (size_t i = 1; i < s.n; i++)
            FUZZ_CHECK(s.t[i] > s.t[i - 1], "time not increasing at %zu", i);
        dl_accel_report r;
        (void)dl_accel_analyse(&s, 80.0, -1, 9.81, &r, &err);
        dl_accel_free(&s);
    }
    return 0;
}
