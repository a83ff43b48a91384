/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_SHAKER_RANDOM_H
#define DROPLAB_SHAKER_RANDOM_H

/* Random console scripts for the safety test (shaker_script.h checks what
 * they render): random rates, limits and calibrations, extreme values and
 * bad lines.  The generator is the caller's (GSL on the host, a small one
 * on the microcontroller), so the same scripts' kind runs on both. */

#include <stdio.h>
#include <string.h>

#include "shaker_script.h"

#define SHK_RANDOM_LINES 24

typedef struct shk_rng {
    double (*uniform)(void *state);                            /* [0, 1) */
    unsigned long (*uniform_int)(void *state, unsigned long n); /* 0 .. n - 1 */
    void *state;
} shk_rng;

static const char *const shk_random_verbs[] = {
    "gamma", "level", "frequency", "ramp", "strobe", "start", "stop", "estop",
    "reset", "wait", "status", "mark", "help", "level", "start", "wait",
    "gamma", "bogus", "level", "start", "wait", "strobe"};
/* values a user (or a cat on the keyboard) could type */
static const char *const shk_random_extreme[] = {
    "nan",  "inf",   "-inf", "1e308", "-1e308", "1e-320", "-0",   "0",      "-0.1",
    "0,2",  "0x10",  "",     "half",  "off",    "2",      "0.9",  "0.899999", "1e3",
    "3600", "86401", "5",    "x",     "0.05",   "1e-300", "0.049", "1 2",  "+0.3"};

static inline const char *shk_random_pick(shk_rng *g, const char *const *a, size_t n)
{
    return a[g->uniform_int(g->state, n)];
}

/* A value for the verb, as a user would type it: mostly sensible, some
 * out of range. */
static inline double shk_random_plausible(shk_rng *g, const char *verb)
{
    const double u = g->uniform(g->state);
    switch (verb[0]) {
    case 'l': return u * 1.0;         /* level: above the max now and then */
    case 'g': return u * 2.2;         /* gamma/gamma_F */
    case 'f': return 2.0 + u * 300.0; /* frequency, Hz */
    case 'r': return u * 3.0;         /* ramp, s (below 0.05 refused) */
    case 's': return u * 90.0;        /* strobe detuning, Hz */
    case 'w': return u * 0.3;         /* wait, s */
    default: return u * 2.4 - 0.2;
    }
}

static inline int shk_random_takes_value(const char *verb)
{
    static const char *const with[] = {"gamma", "level", "frequency", "ramp", "strobe", "wait"};
    for (size_t i = 0; i < sizeof with / sizeof with[0]; i++)
        if (strcmp(verb, with[i]) == 0)
            return 1;
    return 0;
}

static inline void shk_random_line(shk_rng *g, char *line, size_t n)
{
    const size_t nv = sizeof shk_random_verbs / sizeof shk_random_verbs[0];
    const size_t ne = sizeof shk_random_extreme / sizeof shk_random_extreme[0];
    const char *verb = shk_random_pick(g, shk_random_verbs, nv);
    double u = g->uniform(g->state);
    if (u < 0.05) {
        /* a bad line: junk bytes, now and then longer than a line may be */
        size_t len = g->uniform(g->state) < 0.5 ? 8 : n - 1;
        for (size_t i = 0; i < len; i++) {
            line[i] = (char)(1 + g->uniform_int(g->state, 126));
            if (line[i] == '\n')
                line[i] = ' ';
        }
        line[len] = '\0';
    } else if (u < 0.1) {
        snprintf(line, n, "  %s   %s  # note", verb, shk_random_pick(g, shk_random_extreme, ne));
    } else if (!shk_random_takes_value(verb)) {
        if (g->uniform(g->state) < 0.85)
            snprintf(line, n, "%s", verb);
        else
            snprintf(line, n, "%s %s", verb, shk_random_pick(g, shk_random_extreme, ne));
    } else if (u < 0.7) {
        snprintf(line, n, "%s %.6g", verb, shk_random_plausible(g, verb));
    } else if (u < 0.93) {
        snprintf(line, n, "%s %s", verb, shk_random_pick(g, shk_random_extreme, ne));
    } else {
        snprintf(line, n, "%s", verb);
    }
}

/* One random setup and script (SHK_RANDOM_LINES lines, most of them after
 * a start, so that they act on a sounding shaker: ramps, changes, estops
 * mid-tone).  script holds at least SHK_RANDOM_LINES * (SHK_LINE_MAX + 2)
 * + 64 bytes. */
static inline void shk_random_script(shk_rng *g, const double *rates, size_t nrates,
                                     shk_script_setup *su, char *script, size_t n)
{
    su->rate_hz = rates[g->uniform_int(g->state, nrates)];
    su->max_level = 0.01 + (DL_LEVEL_CEILING - 0.01) * g->uniform(g->state);
    su->level_at_threshold = g->uniform(g->state) < 0.3 ? 0.0 : 0.3 * g->uniform(g->state);
    su->ramp_s = SHK_RAMP_MIN_S + g->uniform(g->state) * 2.0;
    su->channels = 1 + (int)g->uniform_int(g->state, 2);
    su->max_wait_s = 0.3;
    su->end_ramp_s = 2.0;
    size_t at = 0;
    script[0] = '\0';
    if (g->uniform(g->state) < 0.7)
        at += (size_t)snprintf(script, n, "level %.6g\nstart\nwait 0.1\n",
                               su->max_level * g->uniform(g->state));
    for (int i = 0; i < SHK_RANDOM_LINES; i++) {
        char line[SHK_LINE_MAX + 1];
        shk_random_line(g, line, sizeof line);
        at += (size_t)snprintf(script + at, n - at, "%s\n", line);
    }
}

#endif
