/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The shaker console: the input is a script (its first two bytes pick the
 * rate, the max level, the calibration and the channels); every line runs
 * through shk_cmd_exec and every rendered sample is checked against the
 * safety promise (tests/shaker_script.h): the limit, the envelope's slope,
 * silence after the stop. */
#include "fuzz.h"
#include "shaker_script.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 2)
        return 0;
    static const double rates[] = {SHK_RATE_MIN_HZ, 44100.0, 48000.0, 96000.0};
    shk_script_setup su;
    su.rate_hz = rates[data[0] & 3];
    su.max_level = 0.01 + (DL_LEVEL_CEILING - 0.01) * (double)(data[0] >> 2) / 63.0;
    su.level_at_threshold = (data[1] & 1) ? 0.0 : 0.3 * (double)(data[1] >> 1) / 127.0;
    su.ramp_s = SHK_RAMP_MIN_S;
    su.channels = 1 + ((data[1] >> 7) & 1);
    /* short enough for many executions a second; the promise is per sample */
    su.max_wait_s = 0.05;
    su.end_ramp_s = 0.2;
    char *script = fuzz_text(data + 2, size - 2);
    shk_script_result r;
    int bad = shk_script_run(&su, script, &r);
    free(script);
    FUZZ_CHECK(!bad, "safety promise broken after %ld lines, %llu frames: %s", r.lines, r.frames,
               r.why);
    return 0;
}
