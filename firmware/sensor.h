/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_FIRMWARE_SENSOR_H
#define DROPLAB_FIRMWARE_SENSOR_H

/* Where `shaker --hold SOURCE` gets the bath's acceleration: one small
 * interface for every source (the sound card's input, a phone running
 * phyphox, ...).  The shaker's control thread calls poll() about ten times
 * a second, feeds the samples to a shk_lockin window and the result to the
 * shk_loop controller; status() says whether the source itself is
 * measuring.
 *
 * A source:
 *  - gives samples in g (the sensor's scale applied), on its OWN clock
 *    (t_s increasing; a phone's clock is not the host's: the lock-in fits
 *    the drive frequency in it), one or three axes (vertical first when
 *    there is one only; x, y, z otherwise, with `vertical` naming the one);
 *  - never blocks long: poll() returns what arrived (0 samples is fine),
 *    within about 50 ms (a network source uses a timeout of its own);
 *  - reports trouble as a shk_sense (SHK_SENSE_STOPPED: the measurement
 *    was stopped; SHK_SENSE_GONE: device or network lost;
 *    SHK_SENSE_BAD_DATA: answers that could not be used;
 *    SHK_SENSE_CLIPPING: samples at its full scale) with a sentence in
 *    `why`; stalls are not its job (the loop sees no new samples).
 *
 * A new source: an opener filling a shaker_sensor (ops + self), called
 * from shaker.c's open_output() for its --hold prefix (input[:CH] opens the
 * sound card's duplex stream; phyphox:URL is the phone's place).
 *
 * All functions: control thread only. */

#include <stddef.h>

#include "dl_error.h"
#include "shk_loop.h"

typedef struct sensor_sample {
    double t_s;      /* sensor clock, s, increasing */
    double a_g[3];   /* acceleration, g; [0] only for a one-axis source */
} sensor_sample;

typedef struct sensor_info {
    const char *name;  /* "input:1", "phyphox http://10.0.0.5:8080" */
    int axes;          /* 1 or 3 */
    int vertical;      /* index of the vertical axis in a_g */
    double rate_hz;    /* nominal sampling rate, Hz (the lock-in's alias prediction) */
    int uniform;       /* 1: sample k is at exactly k / rate_hz (a sound card: the drive's
                          own clock, no frequency fit needed) */
    double clip_g;     /* |a| at which the sensor clips, g; 0 = unknown */
    double latency_s;  /* how long after the drive leaves the shaker a sample of its effect is
                          read, s (a sound card: output + input latency; a phone: the network's
                          delay); the loop's delay compensation uses it; 0 = unknown */
} sensor_info;

typedef struct sensor_ops {
    /* Copies up to `max` new samples into buf, oldest first; returns how
     * many.  On a fault returns 0 and *status says why (with `why`). */
    size_t (*poll)(void *self, sensor_sample *buf, size_t max, shk_sense *status, char *why,
                   size_t why_cap);
    /* Fills the description (valid until close). */
    void (*info)(void *self, sensor_info *info);
    /* Ends the measurement and frees the source. */
    void (*close)(void *self);
} sensor_ops;

typedef struct shaker_sensor {
    const sensor_ops *ops;
    void *self;
} shaker_sensor;

#endif
