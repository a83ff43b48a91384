/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The closed loop on the board: firmware/hold.c (the host's hold: the
 * core's shk_lockin and shk_loop) with the board's accelerometer as its
 * sensor.  On hardware the ADXL345 is read every 60 frames (800 Hz, its
 * z axis vertical); under QEMU, which has no I2C, the accelerometer is the
 * test bench's loudspeaker model (tests/plant.c) fed with the board's own
 * drive, decimated to 8 kHz, read at 800 Hz: what a dish on a speaker
 * would give, gain error, resonance, distortion and noise included. */
#include "hold_board.h"

#include <math.h>
#include <string.h>

#include "board.h"
#include "plant.h"

#define SENSOR_EVERY 60u   /* frames between two readings: 800 Hz */
#define PLANT_DECIM 6u     /* the plant runs at 8 kHz */
#define RING 128u          /* readings waiting for the hold: 0.16 s */

static sensor_sample ring[RING];
static uint32_t r_head, r_tail;
static int emulated_sensor;
static plant pl;
static uint64_t last_frame;
static float pl_in[AUDIO_HALF / PLANT_DECIM + 1];

static void push(double t, const double a[3])
{
    if (r_head - r_tail >= RING)
        r_tail++; /* the oldest is dropped: the hold reads often */
    sensor_sample *s = &ring[r_head % RING];
    s->t_s = t;
    memcpy(s->a_g, a, sizeof s->a_g);
    r_head++;
}

static size_t poll_samples(void *self, sensor_sample *buf, size_t max, shk_sense *status,
                           char *why, size_t why_cap)
{
    (void)self, (void)why, (void)why_cap;
    size_t n = 0;
    while (n < max && r_tail != r_head)
        buf[n++] = ring[r_tail++ % RING];
    *status = SHK_SENSE_OK;
    return n;
}

static void info(void *self, sensor_info *i)
{
    (void)self;
    memset(i, 0, sizeof *i);
    i->name = emulated_sensor ? "emulated ADXL345 (bench plant model)" : "ADXL345 on I2C1";
    i->axes = 1;
    i->vertical = 0;
    i->rate_hz = (double)AUDIO_RATE_HZ / SENSOR_EVERY;
    /* readings at whole multiples of 60 frames of the drive's clock */
    i->uniform = emulated_sensor;
    i->clip_g = emulated_sensor ? 10.0 : 16.0;
    i->latency_s = 0.0;
}

static void close_sensor(void *self) { (void)self; }

static const sensor_ops ops = {poll_samples, info, close_sensor};

int hold_board_sensor(int emulated, int accel, shaker_sensor *s)
{
    if (!emulated && !accel)
        return -1;
    emulated_sensor = emulated;
    r_head = r_tail = 0;
    last_frame = 0;
    if (emulated) {
        plant_cfg c;
        plant_default(&c);
        c.rate_hz = (double)AUDIO_RATE_HZ / PLANT_DECIM;
        if (plant_init(&pl, &c) != 0)
            return -1;
    }
    s->ops = &ops;
    s->self = NULL;
    return 0;
}

void hold_board_drive(const float *x, size_t frames, int channels, uint64_t first_frame)
{
    if (emulated_sensor) {
        /* the plant at 8 kHz: the 80 Hz drive decimated (nothing above 4 kHz) */
        size_t n = 0;
        for (uint64_t f = first_frame; f < first_frame + frames; f++)
            if (f % PLANT_DECIM == 0)
                pl_in[n++] = x[(size_t)(f - first_frame) * (size_t)channels];
        plant_process(&pl, pl_in, pl_in, n);
        size_t k = 0;
        for (uint64_t f = first_frame; f < first_frame + frames; f++) {
            if (f % PLANT_DECIM != 0)
                continue;
            if (f % SENSOR_EVERY == 0) {
                /* the sensor's sample is a fraction of its +/- 10 g */
                double a[3] = {(double)pl_in[k] * pl.cfg.g_per_fs, 0.0, 0.0};
                push((double)f / (double)AUDIO_RATE_HZ, a);
            }
            k++;
        }
        return;
    }
    /* hardware: one reading per SENSOR_EVERY frames rendered */
    uint64_t now = first_frame + frames;
    if (now - last_frame < SENSOR_EVERY)
        return;
    last_frame = now;
    float g[3];
    if (board_accel_read(g) == 0) {
        double a[3] = {(double)g[2], 0.0, 0.0};
        push((double)now / (double)AUDIO_RATE_HZ, a);
    }
}
