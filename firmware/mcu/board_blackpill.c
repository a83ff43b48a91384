/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* WeAct "black pill" STM32F411CEU6 (25 MHz crystal): the same pins as the
 * Netduino build (USART1 PA9/PA10, I2S2 PB12/13/15, I2C1 PB6/PB7). */
#include "board.h"

const board_config board_cfg = {
    .name = "blackpill-f411",
    .hse_hz = 25000000u,
    /* 25 MHz / 25 * 200 / 2 = 100 MHz; AHB /1, APB1 /2 = 50 MHz, APB2 /1 */
    .pll_m = 25u, .pll_n = 200u, .pll_p = 2u, .pll_q = 4u,
    .ahb_div_bits = (4u << 10),
    .sysclk_hz = 100000000u, .apb1_hz = 50000000u, .apb2_hz = 100000000u,
    .flash_ws = 3u,
    /* its own I2S PLL: 25 MHz / 25 * 384 / 5 = 76.8 MHz; / (64 * 25) = 48000 Hz */
    .plli2s_m = 25u, .plli2s_n = 384u, .plli2s_r = 5u, .i2s_div = 12u, .i2s_odd = 1u,
};
