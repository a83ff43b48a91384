/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_MCU_BOARD_H
#define DROPLAB_MCU_BOARD_H

/* The board layer: what the shaker firmware (app.c) needs of the hardware,
 * and nothing else.  stm32f4.c implements it for the STM32F4 family; a
 * board file (board_netduinoplus2.c, board_blackpill.c) only fills a
 * board_config (crystal, PLL, bus dividers, name).
 *
 * Audio: a ring of AUDIO_FRAMES stereo 24-bit frames in two halves,
 * played in a circle.  On hardware DMA streams it to I2S (a PCM5102A-class
 * DAC needs no master clock); under QEMU, whose STM32F405 has no I2S and
 * no DMA, TIM2 interrupts at the sample rate stand in for the DAC's clock
 * and each played half is written to a host file through semihosting. */

#include <stdint.h>

#define AUDIO_RATE_HZ 48000u
#define AUDIO_FRAMES 256u               /* whole ring, frames: 5.3 ms */
#define AUDIO_HALF (AUDIO_FRAMES / 2u)  /* one half, rendered at a time */
#define CONSOLE_BAUD 115200u

typedef struct board_config {
    const char *name;
    uint32_t hse_hz;        /* crystal */
    uint32_t pll_m, pll_n, pll_p, pll_q; /* SYSCLK = hse / m * n / p */
    uint32_t ahb_div_bits;  /* RCC_CFGR HPRE/PPRE1/PPRE2 bits */
    uint32_t sysclk_hz, apb1_hz, apb2_hz;
    uint32_t flash_ws;      /* wait states at sysclk_hz (3.3 V) */
    uint32_t plli2s_m;      /* F411's own I2S PLL divider (0: the F405's, shared pll_m) */
    uint32_t plli2s_n, plli2s_r; /* I2S clock = hse / m * n / r */
    uint32_t i2s_div, i2s_odd;   /* fs = i2sclk / (64 (2 div + odd)) */
} board_config;

extern const board_config board_cfg;

/* What start-up found. */
typedef struct board_info {
    int emulated;       /* 1: QEMU (RCC absent: its HSI never reads ready) */
    int clock_ok;       /* 1: HSE + PLL running at sysclk_hz; 0: on HSI 16 MHz */
    uint32_t sysclk_hz; /* the clock actually running */
    int accel;          /* 1: an ADXL345 answered on I2C1 */
} board_info;

void board_init(board_info *info);

/* Console (USART1, 115200 8N1), interrupt driven, never blocks.
 * board_rx: a byte into *c, 1; 0 if none.  board_tx_room: bytes that
 * board_tx can take now; board_tx queues what fits, returns the count. */
int board_rx(uint8_t *c);
unsigned board_tx_room(void);
unsigned board_tx(const char *s, unsigned n);
void board_tx_poll(void);
/* 1: bytes were lost (a full ring, a hardware overrun) just before the
 * byte board_rx returned last. */
int board_rx_overrun(void);

/* Audio ring: 2 channels, 24-bit samples as the I2S DMA sends them
 * (two 16-bit words per sample, most significant first). */
extern uint16_t board_audio[AUDIO_FRAMES * 4u];
/* Starts the stream (the ring as it is: render both halves first). */
void board_audio_start(void);
/* Under emulation: the frame clock interrupts every `frames` frames
 * (default 1, at the sample rate); a divisor of AUDIO_HALF.  0 on success. */
int board_audio_tick(unsigned frames);
/* The half the DAC finished (0 or 1) and may be refilled, or -1; sets
 * *late when that half was played again before being refilled (an
 * underflow: the previous refill came too late). */
int board_audio_free_half(int *late);
/* Under emulation: the file the played halves go to ("" = none), opened
 * on first use; closes it.  No-ops on hardware. */
int board_audio_capture(const char *host_path);
void board_audio_capture_close(void);

/* Accelerometer (ADXL345 on I2C1): one reading, g; 0 on success. */
int board_accel_read(float xyz[3]);

/* Cycle counter (DWT; 0 under QEMU, which does not model it). */
uint32_t board_cycles(void);

/* Idle until the next interrupt. */
void board_idle(void);

/* The end of a run: under emulation exits QEMU with status code
 * (semihosting SYS_EXIT_EXTENDED); on hardware resets the MCU. */
void board_exit(int code) __attribute__((noreturn));

#endif
