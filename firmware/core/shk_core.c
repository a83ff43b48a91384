/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "shk_core.h"

#include <math.h>

/* 2^64 and 2^-53 as doubles: the phase is a 64-bit fraction of a cycle; its
 * top 53 bits are converted exactly to a double in [0, 1). */
#define TWO_POW_64 18446744073709551616.0
#define TWO_POW_M53 (1.0 / 9007199254740992.0)
#define TWO_PI 6.283185307179586476925286766559

const char *shk_state_name(shk_state s)
{
    switch (s) {
    case SHK_IDLE: return "idle";
    case SHK_RAMP_UP: return "ramping-up";
    case SHK_RUNNING: return "running";
    case SHK_RAMP_DOWN: return "ramping-down";
    case SHK_STOPPED: return "stopped";
    case SHK_FAULT: return "fault";
    }
    return "unknown";
}

int shk_state_is_safe(shk_state s)
{
    return s == SHK_IDLE || s == SHK_STOPPED || s == SHK_FAULT;
}

double shk_max_step(double rate_hz)
{
    return DL_LEVEL_CEILING / (SHK_RAMP_MIN_S * rate_hz);
}

void shk_dsp_init(shk_dsp *d)
{
    *d = (shk_dsp){0};
    d->state = SHK_IDLE;
}

/* Phase increment per frame for frequency f: the effective frequency is
 * inc * rate / 2^64, within rate / 2^65 (~1e-15 Hz at 48 kHz) of f. */
static uint64_t phase_inc(double f, double rate)
{
    double x = f / rate * TWO_POW_64;
    if (!(x > 0.0))
        return 0;
    if (x >= TWO_POW_64 / 2.0)
        x = TWO_POW_64 / 2.0 - 4096.0;
    return (uint64_t)(x + 0.5);
}

static double phase_sin(uint64_t ph)
{
    return sin(TWO_PI * ((double)(ph >> 11) * TWO_POW_M53));
}

/* Starts a linear ramp from the present envelope to `to`, lasting ramp_s
 * but never faster than the step bound. */
static void begin_ramp(shk_dsp *d, double to, double ramp_s, double rate)
{
    double delta = fabs(to - d->level);
    if (delta == 0.0) {
        d->seg_n = 0;
        d->seg_to = to;
        return;
    }
    double n = floor(ramp_s * rate + 0.5);
    double n_min = ceil(delta / shk_max_step(rate));
    if (n < n_min)
        n = n_min;
    if (n < 1.0)
        n = 1.0;
    d->seg_from = d->level;
    d->seg_to = to;
    d->seg_n = (uint64_t)n;
    d->seg_k = 0;
}

static int is_on(int state)
{
    return state == SHK_RAMP_UP || state == SHK_RUNNING;
}

/* The ramp reached its goal: the transitions that a ramp's end triggers. */
static void settle(shk_dsp *d)
{
    if (d->seg_n != 0)
        return;
    if (d->state == SHK_RAMP_UP && d->level == d->seg_to)
        d->state = SHK_RUNNING;
    else if ((d->state == SHK_RAMP_DOWN || (d->state == SHK_FAULT && !d->fault_req)) &&
             d->level == 0.0)
        d->state = SHK_STOPPED;
}

static double down_ramp_s(const shk_dsp *d, const shk_input *in)
{
    if (d->state == SHK_FAULT)
        return SHK_RAMP_MIN_S;
    if (in->quick && in->ramp_s > SHK_SIGNAL_RAMP_S)
        return SHK_SIGNAL_RAMP_S;
    return in->ramp_s;
}

/* Follows the goal the state implies: a new ramp when the goal moved, or
 * when the ramp in progress would outlast the one now allowed (a signal or
 * a fault during a slow ramp down). */
static void track_goal(shk_dsp *d, const shk_input *in, double target)
{
    double goal = is_on(d->state) ? target : 0.0;
    double heading = d->seg_n ? d->seg_to : d->level;
    double ramp_s = is_on(d->state) ? in->ramp_s : down_ramp_s(d, in);
    if (goal != heading) {
        begin_ramp(d, goal, ramp_s, in->rate_hz);
    } else if (d->seg_n) {
        double left = (double)(d->seg_n - d->seg_k);
        double allowed = fmax(floor(ramp_s * in->rate_hz + 0.5),
                              ceil(fabs(goal - d->level) / shk_max_step(in->rate_hz)));
        if (left > allowed)
            begin_ramp(d, goal, ramp_s, in->rate_hz);
    }
    settle(d);
}

void shk_render(shk_dsp *d, const shk_input *in, float *out, size_t frames, int channels,
                float *env)
{
    const double rate = in->rate_hz;
    double max = in->max_level < DL_LEVEL_CEILING ? in->max_level : DL_LEVEL_CEILING;
    if (!(max > 0.0))
        max = 0.0;
    double target = in->target_level;
    if (!(target > 0.0))
        target = 0.0;
    if (target > max)
        target = max;
    d->autostopped = 0;

    /* Block-rate transitions from the requests. */
    if (!in->run)
        d->latched = 0;
    d->fault_req = in->fault;
    if (in->fault && d->state != SHK_FAULT)
        d->state = SHK_FAULT;
    if (d->state != SHK_FAULT) {
        if (in->run && !d->latched &&
            (d->state == SHK_IDLE || d->state == SHK_STOPPED || d->state == SHK_RAMP_DOWN)) {
            d->state = SHK_RAMP_UP;
            d->run_frames = 0;
        } else if (!in->run && is_on(d->state)) {
            d->state = SHK_RAMP_DOWN;
        }
    }
    track_goal(d, in, target);

    const uint64_t inc = phase_inc(in->frequency_hz, rate);
    double f2 = 0.0;
    if (in->strobe == SHK_STROBE_HALF)
        f2 = 0.5 * in->frequency_hz;
    else if (in->strobe == SHK_STROBE_DETUNE)
        f2 = in->frequency_hz - in->strobe_delta_hz;
    const uint64_t inc2 = phase_inc(f2, rate);
    double strobe_ramp = in->ramp_s < SHK_SIGNAL_RAMP_S ? in->ramp_s : SHK_SIGNAL_RAMP_S;
    const double gain_step = 1.0 / (strobe_ramp * rate);
    double strobe_level = in->strobe_level;
    if (!(strobe_level > 0.0) || in->strobe == SHK_STROBE_OFF)
        strobe_level = 0.0;
    if (strobe_level > DL_LEVEL_CEILING)
        strobe_level = DL_LEVEL_CEILING;

    for (size_t i = 0; i < frames; i++) {
        if (in->stop_after && is_on(d->state) && d->run_frames >= in->stop_after) {
            d->state = SHK_RAMP_DOWN;
            d->latched = 1;
            d->autostopped = 1;
            track_goal(d, in, target);
        }
        if (d->seg_n) {
            d->seg_k++;
            if (d->seg_k >= d->seg_n) {
                d->level = d->seg_to;
                d->seg_n = 0;
                settle(d);
            } else {
                d->level = d->seg_from +
                           (d->seg_to - d->seg_from) * ((double)d->seg_k / (double)d->seg_n);
            }
        }
        double x = d->level * phase_sin(d->phase);
        /* The hard limiter: only a lowered max level during a ramp can reach
         * it; it clips rather than let one sample through. */
        if (x > max) {
            x = max;
            d->limit_hits++;
        } else if (x < -max) {
            x = -max;
            d->limit_hits++;
        }
        d->phase += inc;
        if (env)
            env[i] = (float)d->level;
        if (channels >= 2) {
            double g_goal = is_on(d->state) && d->state != SHK_FAULT ? 1.0 : 0.0;
            if (d->strobe_gain < g_goal) {
                d->strobe_gain += gain_step;
                if (d->strobe_gain > 1.0)
                    d->strobe_gain = 1.0;
            } else if (d->strobe_gain > g_goal) {
                d->strobe_gain -= gain_step;
                if (d->strobe_gain < 0.0)
                    d->strobe_gain = 0.0;
            }
            double y = strobe_level * d->strobe_gain * phase_sin(d->phase2);
            d->phase2 += inc2;
            out[i * (size_t)channels] = (float)x;
            out[i * (size_t)channels + 1] = (float)y;
            for (int c = 2; c < channels; c++)
                out[i * (size_t)channels + (size_t)c] = 0.0f;
        } else {
            out[i] = (float)x;
        }
        if (d->state == SHK_RAMP_UP || d->state == SHK_RUNNING || d->state == SHK_RAMP_DOWN)
            d->run_frames++;
        d->frames++;
    }
}

/* ---- control block ------------------------------------------------------- */

static double lo_of(const char *sec, const char *key, double fallback)
{
    const dl_field *f = dl_field_find(sec, key);
    return f ? f->min : fallback;
}

static double hi_of(const char *sec, const char *key, double fallback)
{
    const dl_field *f = dl_field_find(sec, key);
    return f ? f->max : fallback;
}

static dl_status check_frequency(double f, double rate, dl_err *err)
{
    double lo = lo_of("bath", "frequency_hz", 1.0), hi = hi_of("bath", "frequency_hz", 1000.0);
    if (!isfinite(f) || f < lo || f > hi)
        return dl_fail(err, DL_EINVAL, "frequency %g Hz is out of range: allowed %g to %g Hz",
                       f, lo, hi);
    if (f >= 0.5 * rate)
        return dl_fail(err, DL_EINVAL,
                       "frequency %g Hz is not below half the sample rate %g Hz", f, rate);
    return DL_OK;
}

dl_status shk_ctl_init(shk_ctl *c, double rate_hz, double frequency_hz, double max_level,
                       double ramp_s, dl_err *err)
{
    if (!isfinite(rate_hz) || rate_hz < SHK_RATE_MIN_HZ || rate_hz > SHK_RATE_MAX_HZ)
        return dl_fail(err, DL_EINVAL, "sample rate %g Hz is out of range: allowed %g to %g Hz",
                       rate_hz, SHK_RATE_MIN_HZ, SHK_RATE_MAX_HZ);
    dl_status s = check_frequency(frequency_hz, rate_hz, err);
    if (s != DL_OK)
        return s;
    if (!isfinite(max_level) || max_level <= 0.0 || max_level > DL_LEVEL_CEILING)
        return dl_fail(err, DL_EINVAL,
                       "max level %g is out of range: allowed above 0 up to the ceiling %g",
                       max_level, DL_LEVEL_CEILING);
    if (!isfinite(ramp_s) || ramp_s < SHK_RAMP_MIN_S || ramp_s > SHK_RAMP_MAX_S)
        return dl_fail(err, DL_EINVAL, "ramp %g s is out of range: allowed %g to %g s", ramp_s,
                       SHK_RAMP_MIN_S, SHK_RAMP_MAX_S);
    atomic_init(&c->rate_hz, rate_hz);
    atomic_init(&c->frequency_hz, frequency_hz);
    atomic_init(&c->target_level, 0.0);
    atomic_init(&c->max_level, max_level);
    atomic_init(&c->ramp_s, ramp_s);
    atomic_init(&c->strobe_level, 0.5);
    atomic_init(&c->strobe_delta_hz, 0.0);
    atomic_init(&c->strobe, SHK_STROBE_OFF);
    atomic_init(&c->run, 0);
    atomic_init(&c->fault, 0);
    atomic_init(&c->quick, 0);
    atomic_init(&c->stop_after, 0);
    atomic_init(&c->state, SHK_IDLE);
    atomic_init(&c->level, 0.0);
    atomic_init(&c->frames, 0);
    atomic_init(&c->limit_hits, 0);
    atomic_init(&c->underflows, 0);
    return DL_OK;
}

dl_status shk_ctl_set_level(shk_ctl *c, double level, dl_err *err)
{
    double max = atomic_load(&c->max_level);
    if (!isfinite(level) || level < 0.0 || level > max)
        return dl_fail(err, DL_EINVAL,
                       "level %g is out of range: allowed 0 to %g (the max level; ceiling %g)",
                       level, max, DL_LEVEL_CEILING);
    atomic_store(&c->target_level, level);
    return DL_OK;
}

dl_status shk_ctl_set_frequency(shk_ctl *c, double frequency_hz, dl_err *err)
{
    dl_status s = check_frequency(frequency_hz, atomic_load(&c->rate_hz), err);
    if (s == DL_OK)
        atomic_store(&c->frequency_hz, frequency_hz);
    return s;
}

dl_status shk_ctl_set_ramp(shk_ctl *c, double ramp_s, dl_err *err)
{
    if (!isfinite(ramp_s) || ramp_s < SHK_RAMP_MIN_S || ramp_s > SHK_RAMP_MAX_S)
        return dl_fail(err, DL_EINVAL, "ramp %g s is out of range: allowed %g to %g s", ramp_s,
                       SHK_RAMP_MIN_S, SHK_RAMP_MAX_S);
    atomic_store(&c->ramp_s, ramp_s);
    return DL_OK;
}

dl_status shk_ctl_set_max_level(shk_ctl *c, double max_level, dl_err *err)
{
    if (!isfinite(max_level) || max_level <= 0.0 || max_level > DL_LEVEL_CEILING)
        return dl_fail(err, DL_EINVAL,
                       "max level %g is out of range: allowed above 0 up to the ceiling %g",
                       max_level, DL_LEVEL_CEILING);
    atomic_store(&c->max_level, max_level);
    if (atomic_load(&c->target_level) > max_level)
        atomic_store(&c->target_level, max_level);
    return DL_OK;
}

dl_status shk_ctl_set_strobe(shk_ctl *c, shk_strobe mode, double delta_hz, double level,
                             dl_err *err)
{
    if (mode != SHK_STROBE_OFF && mode != SHK_STROBE_HALF && mode != SHK_STROBE_DETUNE)
        return dl_fail(err, DL_EINVAL, "unknown strobe mode %d", (int)mode);
    if (!isfinite(level) || level < 0.0 || level > DL_LEVEL_CEILING)
        return dl_fail(err, DL_EINVAL, "strobe level %g is out of range: allowed 0 to %g",
                       level, DL_LEVEL_CEILING);
    double f = atomic_load(&c->frequency_hz);
    if (mode == SHK_STROBE_DETUNE && (!isfinite(delta_hz) || delta_hz <= 0.0 || delta_hz >= f))
        return dl_fail(err, DL_EINVAL,
                       "strobe detuning %g Hz is out of range: allowed above 0, below f = %g Hz",
                       delta_hz, f);
    atomic_store(&c->strobe_delta_hz, mode == SHK_STROBE_DETUNE ? delta_hz : 0.0);
    atomic_store(&c->strobe_level, level);
    atomic_store(&c->strobe, (int)mode);
    return DL_OK;
}

dl_status shk_ctl_start(shk_ctl *c, dl_err *err)
{
    if (atomic_load(&c->fault))
        return dl_fail(err, DL_EINVAL,
                       "cannot start: the shaker is in the fault state ('reset' clears it)");
    if (!(atomic_load(&c->target_level) > 0.0))
        return dl_fail(err, DL_EINVAL,
                       "cannot start: no drive level set (give 'gamma R' or 'level L' first)");
    atomic_store(&c->quick, 0);
    atomic_store(&c->run, 1);
    return DL_OK;
}

void shk_ctl_stop(shk_ctl *c) { atomic_store(&c->run, 0); }

void shk_ctl_signal(shk_ctl *c)
{
    atomic_store(&c->quick, 1);
    atomic_store(&c->run, 0);
}

void shk_ctl_fault(shk_ctl *c) { atomic_store(&c->fault, 1); }

void shk_ctl_reset(shk_ctl *c)
{
    atomic_store(&c->run, 0);
    atomic_store(&c->fault, 0);
}

void shk_ctl_stop_after(shk_ctl *c, uint64_t frames) { atomic_store(&c->stop_after, frames); }

void shk_ctl_status(shk_ctl *c, shk_status *s)
{
    s->state = (shk_state)atomic_load(&c->state);
    s->level = atomic_load(&c->level);
    s->target_level = atomic_load(&c->target_level);
    s->max_level = atomic_load(&c->max_level);
    s->frequency_hz = atomic_load(&c->frequency_hz);
    s->ramp_s = atomic_load(&c->ramp_s);
    s->rate_hz = atomic_load(&c->rate_hz);
    s->frames = atomic_load(&c->frames);
    s->time_s = (double)s->frames / s->rate_hz;
    s->limit_hits = atomic_load(&c->limit_hits);
    s->underflows = atomic_load(&c->underflows);
    s->strobe = atomic_load(&c->strobe);
    s->strobe_delta_hz = atomic_load(&c->strobe_delta_hz);
    s->run = atomic_load(&c->run);
    s->fault = atomic_load(&c->fault);
}

void shk_ctl_render(shk_ctl *c, shk_dsp *d, float *out, size_t frames, int channels,
                    float *env)
{
    shk_input in = {
        .rate_hz = atomic_load_explicit(&c->rate_hz, memory_order_relaxed),
        .frequency_hz = atomic_load_explicit(&c->frequency_hz, memory_order_relaxed),
        .target_level = atomic_load_explicit(&c->target_level, memory_order_relaxed),
        .max_level = atomic_load_explicit(&c->max_level, memory_order_relaxed),
        .ramp_s = atomic_load_explicit(&c->ramp_s, memory_order_relaxed),
        .strobe_level = atomic_load_explicit(&c->strobe_level, memory_order_relaxed),
        .strobe_delta_hz = atomic_load_explicit(&c->strobe_delta_hz, memory_order_relaxed),
        .strobe = atomic_load_explicit(&c->strobe, memory_order_relaxed),
        .quick = atomic_load_explicit(&c->quick, memory_order_relaxed),
        .stop_after = atomic_load_explicit(&c->stop_after, memory_order_relaxed),
        /* run and fault last, acquire: the values set before them are seen */
        .fault = atomic_load_explicit(&c->fault, memory_order_acquire),
        .run = atomic_load_explicit(&c->run, memory_order_acquire),
    };
    shk_render(d, &in, out, frames, channels, env);
    if (d->autostopped) {
        int one = 1;
        atomic_compare_exchange_strong(&c->run, &one, 0);
    }
    atomic_store_explicit(&c->level, d->level, memory_order_relaxed);
    atomic_store_explicit(&c->limit_hits, d->limit_hits, memory_order_relaxed);
    atomic_store_explicit(&c->frames, d->frames, memory_order_relaxed);
    atomic_store_explicit(&c->state, d->state, memory_order_release);
}

size_t shk_mem_render(shk_mem_sink *m, shk_ctl *c, shk_dsp *d, size_t frames)
{
    size_t room = m->cap_frames - m->frames;
    if (frames > room)
        frames = room;
    shk_ctl_render(c, d, m->buf + m->frames * (size_t)m->channels, frames, m->channels, NULL);
    m->frames += frames;
    return frames;
}
