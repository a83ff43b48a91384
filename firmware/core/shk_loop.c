/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "shk_loop.h"

#include <math.h>
#include <string.h>

#include "dl_params.h"

static const char *const sense_names[SHK_SENSE_COUNT] = {
    "ok", "wait", "stalled", "silent", "noisy", "clipping", "implausible", "stopped", "gone",
    "bad-data"};
static const char *const sense_texts[SHK_SENSE_COUNT] = {
    "measuring",
    "waiting for a measurement",
    "no new sample from the sensor",
    "the sensor's signal does not contain the drive",
    "the measurement is too noisy to hold to",
    "the sensor's input is clipping",
    "the measured gain is far from the calibration",
    "the sensor stopped measuring",
    "the sensor is unreachable",
    "the sensor sent unusable data"};

const char *shk_sense_name(shk_sense s)
{
    return (unsigned)s < SHK_SENSE_COUNT ? sense_names[s] : "unknown";
}

const char *shk_sense_text(shk_sense s)
{
    return (unsigned)s < SHK_SENSE_COUNT ? sense_texts[s] : "unknown sensor state";
}

int shk_sense_is_fault(shk_sense s) { return s != SHK_SENSE_OK && s != SHK_SENSE_WAIT; }

const char *shk_loop_mode_name(shk_loop_mode m)
{
    switch (m) {
    case SHK_LOOP_OPEN: return "open";
    case SHK_LOOP_HOLD: return "hold";
    case SHK_LOOP_FROZEN: return "frozen";
    case SHK_LOOP_DOWN: return "down";
    }
    return "unknown";
}

void shk_loop_default(shk_loop_cfg *c)
{
    c->target = 1.0;
    c->threshold_g = 4.29;
    c->gain_g_per_level = 0.0;
    c->max_level = 0.5;
    c->kp = 0.1;
    c->ki = 4.0;
    c->trim = 0.25;
    c->plausible = 1.5;
    c->max_rel_se = 0.001;
    c->min_snr = 10.0;
    c->stall_s = 1.0;
    c->freeze_s = 5.0;
    c->settle_s = 0.5;
    c->slew_per_s = 0.0;
}

static dl_status range(dl_err *err, const char *name, double v, double lo, double hi)
{
    if (v >= lo && v <= hi)
        return DL_OK;
    return dl_fail(err, DL_EINVAL, "hold: %s %g is outside [%g, %g]", name, v, lo, hi);
}

dl_status shk_loop_validate(const shk_loop_cfg *c, dl_err *err)
{
    dl_status st;
    if ((st = range(err, "target (gamma/gamma_F)", c->target, 1e-3, 100)) != DL_OK ||
        (st = range(err, "threshold_g", c->threshold_g, 1e-6, 1e6)) != DL_OK ||
        (st = range(err, "max_level", c->max_level, 0, DL_LEVEL_CEILING)) != DL_OK ||
        (st = range(err, "kp", c->kp, 0, 10)) != DL_OK ||
        (st = range(err, "ki (1/s)", c->ki, 0, 100)) != DL_OK ||
        (st = range(err, "trim", c->trim, 0, 1)) != DL_OK ||
        (st = range(err, "plausible", c->plausible, 1, 100)) != DL_OK ||
        (st = range(err, "max_rel_se", c->max_rel_se, 1e-9, 1)) != DL_OK ||
        (st = range(err, "min_snr", c->min_snr, 0, 1e6)) != DL_OK ||
        (st = range(err, "stall_s", c->stall_s, 1e-3, 3600)) != DL_OK ||
        (st = range(err, "freeze_s", c->freeze_s, 0, 3600)) != DL_OK ||
        (st = range(err, "settle_s", c->settle_s, 0, 3600)) != DL_OK ||
        (st = range(err, "slew_per_s (full scale/s)", c->slew_per_s, 0, 1e6)) != DL_OK)
        return st;
    if (!(c->gain_g_per_level > 0) || !isfinite(c->gain_g_per_level))
        return dl_fail(err, DL_EINVAL,
                       "hold: gain_g_per_level %g must be above 0: the loop needs the "
                       "open-loop calibration ([shaker] level_at_threshold or gain_g_per_level)",
                       c->gain_g_per_level);
    return DL_OK;
}

double shk_loop_ff(const shk_loop *l)
{
    double ff = l->cfg.target * l->cfg.threshold_g / l->cfg.gain_g_per_level;
    return ff < l->cfg.max_level ? ff : l->cfg.max_level;
}

void shk_loop_restart(shk_loop *l)
{
    l->mode = SHK_LOOP_OPEN;
    l->reason = SHK_SENSE_WAIT;
    l->level = l->good_level = shk_loop_ff(l);
    l->integ = 0;
    l->mult = 1;
    l->ratio = l->ratio_se = l->err = NAN;
    l->t_prev = l->t_steady = l->t_fault = NAN;
    l->limited = 0;
}

dl_status shk_loop_init(shk_loop *l, const shk_loop_cfg *c, dl_err *err)
{
    dl_status st = shk_loop_validate(c, err);
    if (st != DL_OK)
        return st;
    memset(l, 0, sizeof *l);
    l->cfg = *c;
    shk_loop_restart(l);
    return DL_OK;
}

/* A correction step is about this long when the caller did not say. */
#define HOLD_STEP_S 0.1

/* ff x within the trim band, under max_level, and within the slew limit of
 * the present level over dt. */
static double clamp_level(shk_loop *l, double ff, double x, double dt)
{
    double u = ff * x;
    double hi = ff * (1 + l->cfg.trim), lo = ff * (1 - l->cfg.trim);
    if (hi > l->cfg.max_level)
        hi = l->cfg.max_level;
    if (lo > hi)
        lo = hi;
    l->limited = 0;
    if (u > hi || u < lo) {
        u = u > hi ? hi : lo;
        l->limited = 1;
    }
    if (l->cfg.slew_per_s > 0 && l->level > 0) {
        double room = l->cfg.slew_per_s * (dt > 0.05 ? dt : 0.05);
        if (u > l->level + room || u < l->level - room) {
            u = u > l->level + room ? l->level + room : l->level - room;
            l->limited = 1;
        }
    }
    return u;
}

dl_status shk_loop_set_target(shk_loop *l, double target, dl_err *err)
{
    dl_status st = range(err, "target (gamma/gamma_F)", target, 1e-3, 100);
    if (st != DL_OK)
        return st;
    l->cfg.target = target;
    if (l->mode == SHK_LOOP_OPEN) {
        l->level = l->good_level = shk_loop_ff(l);
    } else if (l->mode == SHK_LOOP_HOLD) {
        double u = clamp_level(l, l->cfg.target * l->cfg.threshold_g / l->cfg.gain_g_per_level,
                               l->mult, HOLD_STEP_S);
        l->level = l->good_level = u;
    }
    return DL_OK;
}

/* The verdict on one fresh measurement. */
static shk_sense judge(const shk_loop *l, const shk_loop_in *in)
{
    double lv = in->level_window > 0 && isfinite(in->level_window) ? in->level_window
                                                                    : in->level_now;
    double expected = lv * l->cfg.gain_g_per_level;
    if (in->clipped > 0)
        return SHK_SENSE_CLIPPING;
    if (!isfinite(in->amp_g) || !isfinite(in->amp_se_g))
        return SHK_SENSE_BAD_DATA;
    if (!(in->amp_g > l->cfg.min_snr * in->amp_se_g) || !(in->amp_g > 1e-3 * expected))
        return SHK_SENSE_SILENT;
    if (in->amp_se_g > l->cfg.max_rel_se * in->amp_g)
        return SHK_SENSE_NOISY;
    if (!(in->amp_g < expected * l->cfg.plausible && in->amp_g * l->cfg.plausible > expected))
        return SHK_SENSE_IMPLAUSIBLE;
    return SHK_SENSE_OK;
}

static void fault(shk_loop *l, shk_sense why, double now)
{
    if (isnan(l->t_fault))
        l->t_fault = now;
    l->reason = why;
    l->level = l->good_level; /* frozen, never raised */
    l->mode = now - l->t_fault >= l->cfg.freeze_s ? SHK_LOOP_DOWN : SHK_LOOP_FROZEN;
}

static void control(shk_loop *l, const shk_loop_in *in)
{
    double ff = l->cfg.target * l->cfg.threshold_g / l->cfg.gain_g_per_level;
    double dt = isnan(l->t_prev) ? 0 : in->now_s - l->t_prev;
    if (!(dt >= 0))
        dt = 0;
    if (dt > 0.5) /* after a freeze or a slow sensor: one step's worth at most */
        dt = 0.5;
    l->t_prev = in->now_s;
    if (l->updates == 0) /* from open loop: the factor the level already has */
        l->mult = l->level / ff;
    l->ratio = in->amp_g / l->cfg.threshold_g;
    l->ratio_se = in->amp_se_g / l->cfg.threshold_g;
    /* the ratio the last correction factor gives at this target's
     * feed-forward, from the gain the window saw */
    double m = l->ratio;
    if (in->level_window > 0 && isfinite(in->level_window))
        m *= ff * l->mult / in->level_window;
    double e = (l->cfg.target - m) / l->cfg.target;
    l->err = e;
    double integ = l->integ + l->cfg.ki * e * dt;
    double x = 1 + l->cfg.kp * e + integ;
    double u = clamp_level(l, ff, x, dt);
    /* back-calculation: at a clamp the integral takes the value that puts
     * the level there, so nothing is stored beyond it */
    if (l->limited)
        integ = u / ff - 1 - l->cfg.kp * e;
    l->integ = integ;
    l->mult = u / ff;
    l->level = l->good_level = u;
    l->updates++;
}

double shk_loop_update(shk_loop *l, const shk_loop_in *in)
{
    double now = in->now_s;
    if (l->mode == SHK_LOOP_DOWN)
        return l->level;
    if (in->drive_steady) {
        if (isnan(l->t_steady))
            l->t_steady = now;
    } else {
        l->t_steady = NAN;
    }
    /* no sample yet counts from the moment the drive became steady */
    double last = !isnan(in->sample_s) ? in->sample_s : l->t_steady;
    if (shk_sense_is_fault(in->sensor)) {
        fault(l, in->sensor, now);
    } else if (!isnan(last) && now - last > l->cfg.stall_s) {
        fault(l, SHK_SENSE_STALLED, now);
    } else if (isnan(l->t_steady) || now - l->t_steady < l->cfg.settle_s) {
        if (l->mode == SHK_LOOP_OPEN) {
            l->reason = SHK_SENSE_WAIT;
            l->level = l->good_level = shk_loop_ff(l);
        }
    } else if (in->fresh) {
        shk_sense v = judge(l, in);
        if (v != SHK_SENSE_OK) {
            fault(l, v, now);
        } else {
            l->mode = SHK_LOOP_HOLD;
            l->reason = SHK_SENSE_OK;
            l->t_fault = NAN;
            control(l, in);
        }
    } else if (l->mode == SHK_LOOP_FROZEN) {
        fault(l, l->reason, now); /* still frozen: the clock runs on */
    }
    if (l->level > l->cfg.max_level)
        l->level = l->cfg.max_level;
    if (!(l->level >= 0))
        l->level = 0;
    return l->level;
}
