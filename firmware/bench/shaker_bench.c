/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <stdio.h>
#include <string.h>

#include "dl_json.h"
#include "dl_params.h"
#include "dl_time.h"
#include "shk_core.h"

/* `shaker-bench [--quick] [--json]` (run by `make bench`): the shaker's render cost: a running 80 Hz drive (with the strobe channel
 * for 2 channels) rendered in buffers of typical callback sizes, as a
 * fraction of the buffer's real time.  The callback must stay far below 1
 * on the slowest machine that drives a bath. */

#define RATE 48000.0

static int run(int quick, int json)
{
    static float buf[4096 * SHK_MAX_CHANNELS];
    static const size_t sizes[] = {64, 256, 1024, 4096};
    const double seconds = quick ? 2.0 : 60.0;
    dl_params p; /* the drive frequency from the shared defaults */
    dl_params_default(&p);
    if (!json)
        printf("shaker: render cost per buffer at %g Hz, %g s of signal each\n", RATE, seconds);
    for (int ch = 1; ch <= 2; ch++) {
        for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
            shk_ctl c;
            shk_dsp d;
            dl_err err;
            if (shk_ctl_init(&c, RATE, p.frequency_hz, p.max_level, 0.5, &err) != DL_OK ||
                shk_ctl_set_level(&c, 0.3, &err) != DL_OK ||
                shk_ctl_set_strobe(&c, SHK_STROBE_HALF, 0.0, 0.5, &err) != DL_OK ||
                shk_ctl_start(&c, &err) != DL_OK) {
                fprintf(stderr, "shaker-bench: %s\n", err.msg);
                return 1;
            }
            shk_dsp_init(&d);
            size_t n = sizes[k];
            long buffers = (long)(seconds * RATE / (double)n);
            double t0 = dl_clock_s(0);
            for (long b = 0; b < buffers; b++)
                shk_ctl_render(&c, &d, buf, n, ch, NULL);
            double wall = dl_clock_s(0) - t0;
            double per_buf_us = 1e6 * wall / (double)buffers;
            double fraction = wall / ((double)buffers * (double)n / RATE);
            if (json) {
                dl_json j;
                dl_json_begin(&j, stdout);
                dl_json_str(&j, "suite", "shaker");
                dl_json_num(&j, "rate_hz", RATE);
                dl_json_int(&j, "channels", ch);
                dl_json_int(&j, "frames_per_buffer", (long)n);
                dl_json_int(&j, "buffers", buffers);
                dl_json_num(&j, "us_per_buffer", per_buf_us);
                dl_json_num(&j, "fraction_of_real_time", fraction);
                dl_json_end(&j);
            }
            else
                printf("  %d ch, %5zu frames/buffer: %9.3f us per buffer, %.3g of real time\n",
                       ch, n, per_buf_us, fraction);
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    int quick = 0, json = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--quick") == 0)
            quick = 1;
        else if (strcmp(argv[i], "--json") == 0)
            json = 1;
        else {
            fprintf(stderr, "shaker-bench: unknown option '%s' (usage: shaker-bench [--quick] [--json])\n",
                    argv[i]);
            return 2;
        }
    }
    return run(quick, json);
}
