/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_TIME_H
#define DROPLAB_DL_TIME_H

/* Time in Faraday periods as a whole count plus a fraction in [0, 1).  The
 * bath is periodic in T with period 1, so trigonometric arguments use only
 * the fraction and keep their digits at T = 1e7 as at T = 0. */

#include <math.h>
#include <stdint.h>

typedef struct dl_time {
    int64_t whole;
    double frac; /* in [0, 1) */
} dl_time;

/* T must be finite and below 2^53 periods; otherwise the fraction is NaN
 * (reported downstream) rather than an undefined cast. */
static inline dl_time dl_time_make(double T)
{
    dl_time t;
    if (!(fabs(T) < 9007199254740992.0)) {
        t.whole = 0;
        t.frac = NAN;
        return t;
    }
    double w = floor(T);
    t.whole = (int64_t)w;
    t.frac = T - w;
    return t;
}

/* t + dt for |dt| of order one (a flight); keeps frac in [0, 1). */
static inline dl_time dl_time_add(dl_time t, double dt)
{
    double f = t.frac + dt;
    if (!(fabs(f) < 9007199254740992.0)) {
        t.frac = NAN;
        return t;
    }
    double k = floor(f);
    t.whole += (int64_t)k;
    t.frac = f - k;
    if (t.frac >= 1.0) { /* f - k rounds to 1 when f is just below an integer */
        t.frac = 0.0;
        t.whole += 1;
    }
    return t;
}

static inline double dl_time_to_double(dl_time t) { return (double)t.whole + t.frac; }

/* b - a as a double: exact in the whole part, so differences of nearby times
 * at T = 1e7 keep full precision. */
static inline double dl_time_diff(dl_time b, dl_time a)
{
    return (double)(b.whole - a.whole) + (b.frac - a.frac);
}

static inline int dl_time_cmp(dl_time a, dl_time b)
{
    if (a.whole != b.whole)
        return a.whole < b.whole ? -1 : 1;
    return (a.frac > b.frac) - (a.frac < b.frac);
}

/* Where a frequency f shows when sampled at fs (both Hz): folded into
 * [0, fs/2].  An 80 Hz shake sampled at 100 Hz shows at 20 Hz, and the sine
 * and cosine at f evaluated at the sample times are exactly the alias's, so
 * a fit at f on the real timestamps works below 2f as long as no two fitted
 * terms share an alias and none folds onto 0 Hz or fs/2.  NaN for fs <= 0. */
static inline double dl_alias_hz(double f, double fs)
{
    if (!(fs > 0) || !isfinite(f))
        return NAN;
    double r = fmod(fabs(f), fs);
    return r > fs / 2 ? fs - r : r;
}

/* Seconds on the monotonic clock (cpu = 0) or of the process's CPU time,
 * all threads (cpu = 1): costs of runs, never a test's verdict. */
double dl_clock_s(int cpu);

#endif
