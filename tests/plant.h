/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_TESTS_PLANT_H
#define DROPLAB_TESTS_PLANT_H

/* The test bench's loudspeaker and accelerometer: what the dish does with
 * the shaker's drive.  Sample by sample:
 *
 *   drive x  ->  coil: x + cubic x^3 (a speaker's distortion)
 *            ->  the cone's acceleration: a second-order resonance at f0
 *                with quality q (force to acceleration: s^2 / (s^2 +
 *                (w0/q) s + w0^2), bilinear), scaled so that a unit sine
 *                at f_ref gives gain_g peak
 *            ->  gain drift: (1 + drift t / drift_s), a coil warming
 *            ->  latency (whole samples), sensor noise (white, Gaussian)
 *            ->  the sensor's sample: a / g_per_fs, clipped to +/- 1
 *
 * and the faults a real bench shows, from fault_at_s on (drive time: the
 * plant's clock counts from the first non-zero drive sample): the sensor
 * silent (zeros: a cable off), stalled (its last value held: a hung ADC),
 * noisy (noise x 50: 1 g rms, a loose sensor rattling), a gain far from the
 * calibration (x 1.8: the sensor moved onto the speaker's frame), clipping
 * (the sensor's range exceeded).
 *
 * Plain C, no allocation beyond the struct, deterministic for a seed: a
 * JACK client (tests/jack_plant.c), a phone emulator or a unit test feed
 * it the same way. */

#include <stddef.h>
#include <stdint.h>

typedef enum plant_fault {
    PLANT_OK = 0,
    PLANT_SILENT,  /* the sensor reads 0 */
    PLANT_STALL,   /* the sensor repeats its last sample */
    PLANT_NOISE,   /* noise x 50 */
    PLANT_GAIN,    /* gain x 1.8 */
    PLANT_CLIP     /* the sensor's scale divided by 4: samples pinned at +/- 1 */
} plant_fault;

/* "silent", ... ; NULL when unknown.  plant_fault_parse: -1 when unknown. */
const char *plant_fault_name(plant_fault f);
int plant_fault_parse(const char *name);

#ifndef PLANT_MAX_DELAY /* the emulated board sets a small one (firmware/mcu) */
#define PLANT_MAX_DELAY 4096
#endif

typedef struct plant_cfg {
    double rate_hz;    /* sample rate, Hz; 48000 */
    double f0_hz;      /* resonance, Hz; 110 */
    double q;          /* quality factor; 3 */
    double f_ref_hz;   /* where gain_g is specified, Hz; 80 */
    double gain_g;     /* peak g per unit drive amplitude at f_ref at t = 0; 20.8 */
    double drift;      /* relative gain change over drift_s; -0.05 */
    double drift_s;    /* s; 60 */
    double cubic;      /* coil distortion x + cubic x^3; 0.05 */
    double noise_g;    /* sensor noise rms per sample, g; 0.02 */
    double latency_s;  /* extra delay, s; 0.002 */
    double g_per_fs;   /* the sensor's scale: g at a full-scale sample; 10 */
    plant_fault fault; /* PLANT_OK */
    double fault_at_s; /* drive time the fault begins, s; 0 */
    uint64_t seed;     /* noise seed; 1 */
} plant_cfg;

void plant_default(plant_cfg *c);

typedef struct plant {
    plant_cfg cfg;
    double b0, b1, b2, a1, a2;   /* the resonance's biquad */
    double x1, x2, y1, y2;       /* its state */
    double scale;                /* gain_g over the biquad's gain at f_ref */
    double delay[PLANT_MAX_DELAY];
    int nd, kd;                  /* delay length, index */
    uint64_t rng;
    int started;                 /* a non-zero drive sample seen */
    uint64_t n;                  /* samples since started */
    double accel_g;              /* the dish's acceleration, last sample, g (before the sensor) */
    float last_out;              /* the sensor's last sample */
} plant;

/* 0 on success, -1 for a configuration out of range (f0 or f_ref at or
 * above rate/2, q <= 0, latency beyond PLANT_MAX_DELAY samples). */
int plant_init(plant *p, const plant_cfg *c);

/* The sensor's samples for n drive samples (in and out may alias). */
void plant_process(plant *p, const float *drive, float *sensor, size_t n);

/* The plant's clock, s since the first non-zero drive sample. */
double plant_time_s(const plant *p);

#endif
