/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Netduino Plus 2 (STM32F405RG, 25 MHz crystal): QEMU's netduinoplus2. */
#include "board.h"

const board_config board_cfg = {
    .name = "netduinoplus2",
    .hse_hz = 25000000u,
    /* 25 MHz / 25 * 336 / 2 = 168 MHz; AHB /1, APB1 /4 = 42 MHz, APB2 /2 = 84 MHz */
    .pll_m = 25u, .pll_n = 336u, .pll_p = 2u, .pll_q = 7u,
    .ahb_div_bits = (5u << 10) | (4u << 13),
    .sysclk_hz = 168000000u, .apb1_hz = 42000000u, .apb2_hz = 84000000u,
    .flash_ws = 5u,
    /* 1 MHz * 384 / 5 = 76.8 MHz; / (64 * 25) = 48000 Hz exactly */
    .plli2s_m = 0u, .plli2s_n = 384u, .plli2s_r = 5u, .i2s_div = 12u, .i2s_odd = 1u,
};
