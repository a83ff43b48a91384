/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_PHYPHOX_EMU_H
#define DROPLAB_PHYPHOX_EMU_H

/* A phone running phyphox's "Acceleration with g" experiment with remote
 * access on, for tests: the app's own endpoints and JSON (/get with
 * `BUF=T|REF` incremental buffers and the app's threshold nudge, /control,
 * /config, /meta), numbers printed as the Android app prints them (Java's
 * DecimalFormat "0.#######E0": 8 significant digits, `null` for a
 * non-finite value), one request at a time on one thread, each answered
 * after `delay_s` like the app.  Listens on 127.0.0.1 only, on a port of
 * its own (emu_port), at most 4 connections.
 *
 * The phone samples a signal pushed from any source (emu_push, in host
 * seconds) on its own clock: phone time = clock_offset_s + (1 + clock_error)
 * x host seconds measured since the measurement started, the sensor at
 * rate_hz x (1 + rate_error) in phone time, each sample linearly
 * interpolated between the pushes around it.  Thread-safe: push, faults and
 * the accessors may be called from any thread while the server answers. */

#include <stddef.h>

typedef enum emu_fault {
    EMU_FAULT_NONE = 0,
    EMU_FAULT_STALL,   /* the buffers stop growing; the app still says "measuring" */
    EMU_FAULT_STOPPED, /* the measurement stopped on the phone (measuring false) */
    EMU_FAULT_GONE,    /* listener and connections closed: connections refused */
    EMU_FAULT_HANG,    /* requests accepted, never answered (Wi-Fi gone quiet) */
    EMU_FAULT_CUT,     /* /get answers a complete HTTP body cut mid-JSON */
    EMU_FAULT_DROP,    /* /get drops the connection in the middle of its answer */
    EMU_FAULT_NULLS,   /* every 5th value of accY is null (non-finite on the phone) */
    EMU_FAULT_NULL_TIME, /* every 5th acc_time value is null */
    EMU_FAULT_HUGE,    /* /get streams a buffer of 64 MiB */
    EMU_FAULT_CTYPE,   /* /get answers text/html (a captive portal's login page) */
    EMU_FAULT_RAGGED,  /* accZ one value shorter than the others (iOS does this) */
    EMU_FAULT_ERROR,   /* /get answers 500 with the app's JSON error object */
    EMU_FAULT_COUNT
} emu_fault;

typedef struct emu_config {
    double rate_hz;        /* nominal sensor rate, Hz (/meta MinDelay = 1e6 / rate); 100 */
    double rate_error;     /* the sensor's true rate is rate_hz x (1 + this) in phone time; 0 */
    double clock_offset_s; /* phone time at the measurement's start, s; 0 */
    double clock_error;    /* the phone's clock runs (1 + this) x the host's; 0 */
    double delay_s;        /* every answer is this late (the app is slow), s; 0.02 */
    int measuring;         /* the measurement runs from the start (else /control start); 0 */
    int ios;               /* /meta as iOS writes it: "minDelay" keys, numbers; 0 */
} emu_config;

typedef struct phyphox_emu phyphox_emu;

void emu_config_default(emu_config *c);

/* Starts the server; NULL with a message in err[n] on failure. */
phyphox_emu *emu_start(const emu_config *c, char *err, size_t n);
/* Stops the server and frees everything. */
void emu_stop(phyphox_emu *e);

unsigned emu_port(const phyphox_emu *e);

/* The signal at host time t (s, increasing), acceleration in m/s^2. */
void emu_push(phyphox_emu *e, double host_t, double ax, double ay, double az);

/* Sets the present fault (EMU_FAULT_NONE ends it; ending GONE listens on the
 * same port again).  Returns 0, or -1 if the listener could not reopen. */
int emu_set_fault(phyphox_emu *e, emu_fault f);

/* What the phone holds: its count of samples and one of them (phone time,
 * s, and the three axes); and how many requests it answered (or cut). */
size_t emu_samples(phyphox_emu *e);
int emu_sample(phyphox_emu *e, size_t i, double *t, double a[3]);
unsigned long emu_requests(phyphox_emu *e);
int emu_measuring(phyphox_emu *e);

/* Java's DecimalFormat("0.#######E0") of v as the app writes a number
 * ("null" for a non-finite one); out holds at least 32 bytes. */
void emu_format(double v, char *out, size_t n);

#endif
