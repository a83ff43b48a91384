/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The core's cost per sample on the Cortex-M4F, by instruction count:
 * run under QEMU with -icount shift=0 (one instruction = 1 ns of virtual
 * time), TIM2 (counting at QEMU's 1 GHz) reads instructions.  A loop of a
 * known length calibrates that reading first, so a QEMU that counts
 * otherwise is caught, not believed.  Instructions are not cycles: on a
 * real M4 soft-float calls, loads and branches take 1-3 cycles each, and
 * flash wait states add more (docs/benchmarks.md gives the margin with
 * that factor). */
#include <math.h>
#include <stdint.h>

#include "harness.h"
#include "shk_cmd.h"
#include "shk_core.h"
#include "stm32f4.h"

#define FS 48000.0
#define FRAMES 48000u
#define BLOCK 128u

static shk_ctl ctl;
static shk_dsp dsp;
static float buf[BLOCK * 2u];

static uint32_t now(void) { return TIM_CNT(TIM2_BASE); }

static uint32_t measure(int channels, int ramping)
{
    dl_err err;
    (void)shk_ctl_init(&ctl, FS, 80.0, 0.5, ramping ? 3600.0 : 0.05, &err);
    shk_dsp_init(&dsp);
    (void)shk_ctl_set_level(&ctl, 0.4, &err);
    if (channels == 2)
        (void)shk_ctl_set_strobe(&ctl, SHK_STROBE_HALF, 0.0, 0.5, &err);
    (void)shk_ctl_start(&ctl, &err);
    /* past the 50 ms ramp unless the ramp is what is measured */
    for (unsigned i = 0; i < 4800u / BLOCK; i++)
        shk_ctl_render(&ctl, &dsp, buf, BLOCK, channels, NULL);
    uint32_t t0 = now();
    for (unsigned i = 0; i < FRAMES / BLOCK; i++)
        shk_ctl_render(&ctl, &dsp, buf, BLOCK, channels, NULL);
    return now() - t0;
}

int main(void)
{
    TIM_PSC(TIM2_BASE) = 0;
    TIM_ARR(TIM2_BASE) = 0xFFFFFFFFu;
    TIM_EGR(TIM2_BASE) = 1u;
    TIM_CR1(TIM2_BASE) = 1u;
    /* calibration: 2 instructions an iteration, 10^6 iterations */
    uint32_t t0 = now();
    uint32_t n = 1000000u;
    __asm__ volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n));
    uint32_t cal = now() - t0;
    mt_print("bench: calibration loop 2000000 instructions read as %lu\n", (unsigned long)cal);
    if (cal < 1900000u || cal > 2100000u) {
        mt_print("bench: the timer does not count instructions (run with -icount shift=0)\n");
        return mt_main(NULL, 0) + 1;
    }
    const double scale = 2000000.0 / (double)cal;
    static const struct { int ch, ramp; const char *what; } cases[] = {
        {1, 0, "drive, steady"}, {2, 0, "drive + strobe f/2, steady"}, {1, 1, "drive, ramping"}};
    for (int k = 0; k < 3; k++) {
        double per = (double)measure(cases[k].ch, cases[k].ramp) * scale / FRAMES;
        mt_print("bench: %s: %.0f instructions/frame (block %u, 48 kHz)\n", cases[k].what, per,
                 BLOCK);
    }
    /* what one double sin() costs on its own (soft double, picolibc) */
    volatile double acc = 0.0;
    t0 = now();
    for (unsigned i = 0; i < 10000u; i++)
        acc += sin(6.283185307179586 * (double)i / 10000.0);
    mt_print("bench: sin() in double alone: %.0f instructions/call (with the loop's own work)\n",
             (double)(now() - t0) * scale / 10000.0);
    return mt_main(NULL, 0);
}
