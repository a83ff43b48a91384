/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_TURNS_H
#define DROPLAB_DL_TURNS_H

/* Trigonometry in turns (u = 1 is a full turn), exact at quarter turns, and
 * the exact floor it rests on: inline, because the laws (model) and the
 * contact searches (sim) call it in their inner loops.  Public to the layers
 * above the model for that reason; the bit-level steps are explained where
 * they are taken. */

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "dl_model.h"

/* The integer nearest to x (ties to even), |x| < 2^51: adding 1.5 2^52
 * leaves no fraction bits, and the sum's low bits hold that integer (in
 * *low, may be NULL).  No conversion (they sit in the solvers' dependency
 * chains); relies on round-to-nearest, the default mode, and on (x + c) - c
 * not being folded to x, which holds without fast-math. */
static inline double dl_nearest_small(double x, uint64_t *low)
{
    const double shift = 0x1.8p52, big = x + shift;
    if (low)
        memcpy(low, &big, sizeof *low);
    return big - shift;
}

/* floor(u), exact: inline on every target, unlike floor() without SSE4.1
 * (a library call there, a third of the cost of setting up a path); beyond
 * 2^52 u is an integer already, and NaN and infinities pass through. */
static inline double dl_floor(double u)
{
    if (fabs(u) < 0x1p51) {
        /* floor(u) = nearest(u - 1/2) but where that rounds onto a tie: an
         * integer u (nearest-even may go down), or a tiny negative u whose
         * u - 1/2 rounds to -1/2 (it may go up).  Both are rare, so these
         * branches predict well, unlike one on a random fraction. */
        double n = dl_nearest_small(u - 0.5, NULL);
        if (n > u)
            n -= 1.0;
        else if (u - n >= 1.0)
            n += 1.0;
        return n + 0.0; /* + 0: not -0 */
    }
    if (!(fabs(u) < 0x1p52))
        return u;
    const double fl = (double)(long long)u;
    return fl > u ? fl - 1.0 : fl;
}

/* sin and cos of 2 pi u, u in turns: reduced to the nearest quarter turn
 * (exactly: the remainder is representable), so that the argument given to
 * sin/cos is at most pi/4 and multiples of a quarter turn give exact zeros
 * and ones (a node or antinode is exactly flat).  Inline: the solvers' inner
 * loops call it. */
static inline void dl_sincos_turns(double u, double *s, double *c)
{
    if (!isfinite(u)) { /* keeps the cast below defined; NaN is reported upstream */
        *s = *c = NAN;
        return;
    }
    /* the nearest quarter q/4 of r = frac(u): q = floor(x), x = 4 r + 1/2 in
     * [1/2, 9/2], as nearest(x - 1/2) (exact) with its low bits, corrected
     * at a tie (x an integer) */
    const double r = u - dl_floor(u), x = 4.0 * r + 0.5;
    uint64_t q;
    double qf = dl_nearest_small(x - 0.5, &q);
    if (x - qf >= 1.0) {
        qf += 1.0;
        q += 1;
    }
    const double a = DL_TWO_PI * (r - 0.25 * qf);
    const double sa = sin(a), ca = cos(a);
    /* the quadrant without branches (they mispredict: the quadrant is
     * random along a flight): swap on odd q by a bit mask, then exact sign
     * flips, (s, c) = (sa, ca), (ca, -sa), (-sa, -ca), (-ca, sa) */
    uint64_t bs, bc;
    memcpy(&bs, &sa, sizeof bs);
    memcpy(&bc, &ca, sizeof bc);
    const uint64_t odd = (uint64_t)0 - (uint64_t)(q & 1);
    const uint64_t rs = (bs & ~odd) | (bc & odd), rc = (bc & ~odd) | (bs & odd);
    /* the signs by their bits (no conversion) */
    const uint64_t ts = rs ^ ((q & 2) << 62), tc = rc ^ (((q + 1) & 2) << 62);
    double vs, vc;
    memcpy(&vs, &ts, sizeof vs);
    memcpy(&vc, &tc, sizeof vc);
    *s = vs;
    *c = vc;
}

#endif
