/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_MCU_HOLD_BOARD_H
#define DROPLAB_MCU_HOLD_BOARD_H

/* The board's accelerometer as a sensor of firmware/hold.c (sensor.h). */

#include <stddef.h>
#include <stdint.h>

#include "sensor.h"

/* The sensor: the ADXL345 (accel = 1) or, under emulation, the bench
 * plant model; -1 when there is none. */
int hold_board_sensor(int emulated, int accel, shaker_sensor *s);
/* After every render: the frames just rendered (interleaved, channel 0 the
 * drive), the first one's number: the plant hears them, or the ADXL345 is
 * read when its turn has come. */
void hold_board_drive(const float *x, size_t frames, int channels, uint64_t first_frame);

#endif
