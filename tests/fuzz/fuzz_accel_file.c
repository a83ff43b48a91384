/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Accelerometer files by content (dl_accel_read): phyphox zip, WAV, CSV.
 * Oracle: times strictly increasing; a WAV's samples within its full
 * scale. */
#include <math.h>
#include <string.h>

#include "dl_accel.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_file(data, size, "");
    dl_accel_read_opts o = {2.0, 9.81};
    dl_accel_series s;
    dl_err err;
    memset(&s, 0, sizeof s);
    if (dl_accel_read(path, &o, &s, &err) == DL_OK) {
        for (size_t i = 1; i < s.n; i++)
            FUZZ_CHECK(s.t[i] > s.t[i - 1], "time not increasing at %zu", i);
        if (s.clip_m_s2 > 0.0)
            for (int a = 0; a < 3; a++)
                for (size_t i = 0; s.a[a] && i < s.n; i++)
                    FUZZ_CHECK(!(fabs(s.a[a][i]) > s.clip_m_s2 * (1.0 + 1e-9)),
                               "WAV sample %zu beyond full scale", i);
        dl_accel_free(&s);
    }
    return 0;
}
