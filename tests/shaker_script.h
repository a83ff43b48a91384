/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_SHAKER_SCRIPT_H
#define DROPLAB_SHAKER_SCRIPT_H

/* Runs a shaker console script through firmware/core (libshaker.a) into
 * memory, as the shaker does with --script (the lines, `wait` rendering
 * its seconds, `quit`, a ramped stop at the end), and checks the safety
 * promise (shk_core.h, ../shared/spec/audio-testing.md) on every rendered
 * sample:
 *  - no sample of either channel above the max level in force for that
 *    block (the limiter clamps in float: no tolerance), never above
 *    DL_LEVEL_CEILING;
 *  - the drive envelope never moves by more than shk_max_step(rate) from
 *    one sample to the next (1e-6 relative, 1e-7 absolute: float rounding
 *    of the envelope buffer);
 *  - channel 2 moves by at most its sine's slope at the highest frequency
 *    and limit seen plus that step (plus the drop of a lowered limit at a
 *    block's start, which the limiter clips at once);
 *  - after the final stop the output reaches silence within the ramp
 *    time plus a second, and stays at 0.
 * Unlike the shaker, a bad line does not end the script (the console on a
 * terminal goes on): more states are reached.  Used by the random-script
 * test (test_shaker_scripts.c) and the console fuzz target
 * (fuzz/fuzz_shaker.c). */

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "shk_cmd.h"
#include "shk_core.h"

#define SHK_SCRIPT_BLOCK 512

typedef struct shk_script_setup {
    double rate_hz;
    double max_level;          /* [shaker] max_level */
    double level_at_threshold; /* calibration, 0 = none */
    double ramp_s;
    int channels;              /* 1 or 2 */
    double max_wait_s;         /* a `wait` renders at most this long (the promise holds
                                  whatever the length; the time does not) */
    double end_ramp_s;         /* > 0: a longer ramp is shortened to this before the final
                                  stop (a legal console change, as the shaker does at the
                                  end of a sweep), so that an hour's ramp is not rendered */
} shk_script_setup;

typedef struct shk_script_result {
    long lines, refused;
    unsigned long long frames;
    double peak; /* largest drive sample, full scale */
    char why[1024]; /* the broken promise, "" if none */
} shk_script_result;

typedef struct shk_safety {
    double rate, lim_prev, lim_hi, f_hi;
    float pe, p2;
    int channels;
} shk_safety;

/* Records the broken promise in r->why; evaluates to 1. */
#define shk_script_fail(r, ...) (snprintf((r)->why, sizeof (r)->why, __VA_ARGS__), 1)

/* Checks m rendered frames (x interleaved, env the drive envelope) made
 * under the limit lim; 1 on a broken promise (r->why). */
static inline int shk_script_check(shk_safety *s, const float *x, const float *env, size_t m,
                                   double lim, shk_script_result *r)
{
    if (!(lim <= DL_LEVEL_CEILING))
        return shk_script_fail(r, "max level %g above the ceiling %g", lim, DL_LEVEL_CEILING);
    s->lim_hi = fmax(s->lim_hi, lim);
    const double step = shk_max_step(s->rate) * (1.0 + 1e-6) + 1e-7;
    const double slope2 = 2.0 * M_PI * s->f_hi / s->rate * s->lim_hi + step;
    for (size_t i = 0; i < m; i++) {
        const double a = fabs((double)x[i * (size_t)s->channels]);
        const double a2 = s->channels == 2 ? fabs((double)x[i * 2 + 1]) : 0.0;
        r->peak = fmax(r->peak, a);
        if (!(a <= lim) || !(a2 <= lim))
            return shk_script_fail(r, "sample %.9g above the limit %.9g", fmax(a, a2), lim);
        if (!((double)env[i] <= DL_LEVEL_CEILING))
            return shk_script_fail(r, "envelope %.9g above the ceiling %g", (double)env[i],
                                   DL_LEVEL_CEILING);
        const double de = fabs((double)env[i] - (double)s->pe);
        if (!(de <= step))
            return shk_script_fail(r, "envelope step %.3g above %.3g", de, step);
        s->pe = env[i];
        if (s->channels == 2) {
            const double d2 = fabs((double)x[i * 2 + 1] - (double)s->p2);
            const double b2 = slope2 + (i == 0 ? fmax(0.0, s->lim_prev - lim) : 0.0);
            if (!(d2 <= b2))
                return shk_script_fail(r, "channel-2 step %.3g above %.3g", d2, b2);
            s->p2 = x[i * 2 + 1];
        }
    }
    s->lim_prev = lim;
    r->frames += m;
    return 0;
}

/* Renders n frames through the control block and checks them. */
static inline int shk_script_block(shk_ctl *c, shk_dsp *d, shk_safety *s, size_t n,
                                   shk_script_result *r)
{
    float x[SHK_SCRIPT_BLOCK * 2], env[SHK_SCRIPT_BLOCK];
    while (n > 0) {
        size_t m = n < SHK_SCRIPT_BLOCK ? n : SHK_SCRIPT_BLOCK;
        const double lim = atomic_load(&c->max_level);
        s->f_hi = fmax(s->f_hi, atomic_load(&c->frequency_hz));
        shk_ctl_render(c, d, x, m, s->channels, env);
        if (shk_script_check(s, x, env, m, lim, r))
            return 1;
        n -= m;
    }
    return 0;
}

/* Runs `script` (lines separated by '\n'); 0 when every promise held. */
static inline int shk_script_run(const shk_script_setup *su, const char *script,
                                 shk_script_result *r)
{
    memset(r, 0, sizeof *r);
    static shk_ctl c; /* large console state: not on a fuzzer's small stack */
    static shk_dsp d;
    static shk_console con;
    dl_params p;
    dl_params_default(&p);
    p.max_level = su->max_level;
    p.level_at_threshold = su->level_at_threshold;
    dl_err err;
    if (shk_ctl_init(&c, su->rate_hz, p.frequency_hz, su->max_level, su->ramp_s, &err) != DL_OK) {
        snprintf(r->why, sizeof r->why, "setup refused: %s", err.msg);
        return 1;
    }
    shk_dsp_init(&d);
    shk_console_init(&con, &c, &p);
    con.channels = su->channels;
    shk_safety s = {su->rate_hz, su->max_level, su->max_level, p.frequency_hz, 0.0f, 0.0f,
                    su->channels};
    const char *l = script;
    int quit = 0;
    while (*l && !quit) {
        const char *nl = strchr(l, '\n');
        size_t len = nl ? (size_t)(nl - l) : strlen(l);
        char line[SHK_LINE_MAX + 8];
        size_t k = len < sizeof line - 1 ? len : sizeof line - 1;
        memcpy(line, l, k);
        line[k] = '\0';
        l = nl ? nl + 1 : l + len;
        r->lines++;
        shk_reply rep;
        if (shk_cmd_exec(&con, line, &rep, &err) != DL_OK) {
            r->refused++;
        } else if (rep.action == SHK_ACT_QUIT) {
            quit = 1;
        } else if (rep.action == SHK_ACT_WAIT) {
            double w = fmin(rep.wait_s, su->max_wait_s);
            if (shk_script_block(&c, &d, &s, (size_t)(w * su->rate_hz), r))
                return 1;
        }
        /* as the shaker's main loop: some signal between two lines */
        if (shk_script_block(&c, &d, &s, 64, r))
            return 1;
    }
    /* the end: a ramped stop, then silence within the ramp and a second */
    if (su->end_ramp_s > 0.0 && atomic_load(&c.ramp_s) > su->end_ramp_s &&
        shk_ctl_set_ramp(&c, su->end_ramp_s, &err) != DL_OK) {
        snprintf(r->why, sizeof r->why, "ramp %g refused: %s", su->end_ramp_s, err.msg);
        return 1;
    }
    shk_ctl_stop(&c);
    const double ramp = atomic_load(&c.ramp_s);
    const size_t limit = (size_t)((fmin(ramp, 3600.0) + 1.0) * su->rate_hz);
    size_t done = 0;
    while (!d.silent && done < limit) {
        if (shk_script_block(&c, &d, &s, SHK_SCRIPT_BLOCK, r))
            return 1;
        done += SHK_SCRIPT_BLOCK;
    }
    if (!d.silent)
        return shk_script_fail(r, "not silent %.3g s after the stop (ramp %g s)",
                               (double)done / su->rate_hz, ramp);
    float x[SHK_SCRIPT_BLOCK * 2];
    shk_ctl_render(&c, &d, x, SHK_SCRIPT_BLOCK, su->channels, NULL);
    for (size_t i = 0; i < (size_t)SHK_SCRIPT_BLOCK * (size_t)su->channels; i++)
        if (x[i] != 0.0f)
            return shk_script_fail(r, "sample %.3g after silence (index %g)", (double)x[i], (double)i);
    return 0;
}

#endif
