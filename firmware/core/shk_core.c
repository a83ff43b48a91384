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
    case SHK_FAULT_RAMP: return "fault-ramping";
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
    d->s2_mode = SHK_STROBE_OFF;
    d->silent = 1;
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

/* The block's inputs made safe: whatever shk_input holds, these are in
 * range (NaN included). */
typedef struct blk {
    double rate;      /* Hz, SHK_RATE_MIN_HZ..SHK_RATE_MAX_HZ */
    double max;       /* limit, 0..DL_LEVEL_CEILING */
    float max_f;      /* largest float <= max: the limiter's bound */
    double target;    /* 0..max */
    double ramp_s;    /* SHK_RAMP_MIN_S..SHK_RAMP_MAX_S */
    double trim_s;    /* ramp of a change while running: SHK_RAMP_MIN_S..SHK_RAMP_MAX_S */
    int quick;
} blk;

static int is_on(int state)
{
    return state == SHK_RAMP_UP || state == SHK_RUNNING;
}

static int is_fault(int state)
{
    return state == SHK_FAULT_RAMP || state == SHK_FAULT;
}

/* Frames of a ramp over `delta` lasting ramp_s but never faster than the
 * step bound.  ramp_s and rate are in range (blk), so n < 2^41; the
 * !(n >= ...) forms also send a NaN to the bound, never to the cast. */
static uint64_t ramp_frames(double delta, double ramp_s, double rate)
{
    double n = floor(ramp_s * rate + 0.5);
    double n_min = ceil(delta / shk_max_step(rate));
    if (!(n >= n_min))
        n = n_min;
    if (!(n >= 1.0))
        n = 1.0;
    if (!(n <= SHK_RAMP_MAX_S * SHK_RATE_MAX_HZ))
        n = SHK_RAMP_MAX_S * SHK_RATE_MAX_HZ;
    return (uint64_t)n;
}

/* Starts a linear ramp from the present envelope to `to`. */
static void begin_ramp(shk_dsp *d, double to, double ramp_s, double rate)
{
    double delta = fabs(to - d->level);
    if (delta == 0.0) {
        d->seg_n = 0;
        d->seg_to = to;
        return;
    }
    d->seg_from = d->level;
    d->seg_to = to;
    d->seg_n = ramp_frames(delta, ramp_s, rate);
    d->seg_k = 0;
}

/* The ramp reached its goal: the transitions that a ramp's end triggers. */
static void settle(shk_dsp *d)
{
    if (d->seg_n != 0)
        return;
    if (d->state == SHK_RAMP_UP && d->level == d->seg_to)
        d->state = SHK_RUNNING;
    else if (d->state == SHK_RAMP_DOWN && d->level == 0.0)
        d->state = SHK_STOPPED;
    else if (d->state == SHK_FAULT_RAMP && d->level == 0.0)
        d->state = d->fault_req ? SHK_FAULT : SHK_STOPPED;
    else if (d->state == SHK_FAULT && !d->fault_req)
        d->state = SHK_STOPPED;
}

static double down_ramp_s(const shk_dsp *d, const blk *b)
{
    if (is_fault(d->state))
        return SHK_RAMP_MIN_S;
    if (b->quick && b->ramp_s > SHK_SIGNAL_RAMP_S)
        return SHK_SIGNAL_RAMP_S;
    return b->ramp_s;
}

/* Follows the goal the state implies: a new ramp when the goal moved, or
 * when the ramp in progress would outlast the one now allowed (a signal or
 * a fault during a slow ramp down).  An envelope above the limit (the max
 * level was lowered under it) first goes back to the limit at the fastest
 * ramp: the limiter clips for at most SHK_RAMP_MIN_S, not a whole ramp. */
static void track_goal(shk_dsp *d, const blk *b)
{
    double goal = is_on(d->state) ? b->target : 0.0;
    double ramp_s = d->state == SHK_RUNNING ? b->trim_s
                    : is_on(d->state)       ? b->ramp_s
                                            : down_ramp_s(d, b);
    if (d->level > b->max) {
        goal = b->max;
        ramp_s = SHK_RAMP_MIN_S;
    }
    double heading = d->seg_n ? d->seg_to : d->level;
    if (goal != heading) {
        begin_ramp(d, goal, ramp_s, b->rate);
    } else if (d->seg_n) {
        uint64_t left = d->seg_n - d->seg_k;
        if (left > ramp_frames(fabs(goal - d->level), ramp_s, b->rate))
            begin_ramp(d, goal, ramp_s, b->rate);
    }
    settle(d);
}

/* Clamps in float: (float)x may round above max (0.3 -> 0.3000000119). */
static float limit(double x, const blk *b, uint64_t *hits)
{
    if (x > b->max || x < -b->max)
        (*hits)++;
    float y = (float)x;
    if (y > b->max_f)
        y = b->max_f;
    else if (y < -b->max_f)
        y = -b->max_f;
    return y;
}

/* ---- channel 2: the strobe --------------------------------------------- */

typedef struct strobe_req {
    int mode;        /* requested shk_strobe */
    double delta;    /* requested delta, Hz (0 unless detuned) */
    int valid;       /* the requested mode gives a frequency >= SHK_STROBE_MIN_HZ */
    double level;    /* requested amplitude, 0..max */
    double step;     /* envelope slew per frame, <= shk_max_step(rate) */
} strobe_req;

static void strobe_request(const shk_input *in, const blk *b, const shk_dsp *d, strobe_req *q)
{
    q->mode = (in->strobe == SHK_STROBE_HALF || in->strobe == SHK_STROBE_DETUNE) ? in->strobe
                                                                                 : SHK_STROBE_OFF;
    q->delta = 0.0;
    if (q->mode == SHK_STROBE_DETUNE) {
        q->delta = in->strobe_delta_hz;
        if (!(q->delta > 0.0 && q->delta < 1e9)) {
            q->mode = SHK_STROBE_OFF;
            q->delta = 0.0;
        }
    }
    double f = in->frequency_hz;
    if (q->mode == SHK_STROBE_HALF)
        q->valid = phase_inc(f, b->rate) > 1; /* f/2 > 0: any drive frequency */
    else if (q->mode == SHK_STROBE_DETUNE)
        q->valid = f - q->delta >= SHK_STROBE_MIN_HZ;
    else
        q->valid = 0;
    q->level = in->strobe_level > 0.0 ? fmin(in->strobe_level, b->max) : 0.0;
    /* a full-ceiling swing in the (signal-capped) ramp time, in a fault the
     * fastest ramp; never steeper than the drive's bound */
    double ramp = is_fault(d->state) ? SHK_RAMP_MIN_S : fmin(b->ramp_s, SHK_SIGNAL_RAMP_S);
    q->step = DL_LEVEL_CEILING / (ramp * b->rate);
}

/* Plays the requested mode: only from silence (a new frequency never
 * starts under a sounding envelope).  The f/2 strobe is phase-locked to the
 * drive: half its phase (mod half a cycle) and half its increment. */
static void strobe_adopt(shk_dsp *d, const strobe_req *q)
{
    d->s2_mode = q->mode;
    d->s2_delta = q->delta;
    if (q->mode == SHK_STROBE_HALF)
        d->phase2 = d->phase >> 1;
}

static void strobe_tune(shk_dsp *d, const strobe_req *q, uint64_t inc, double f, double rate)
{
    if (!q->valid || d->s2_mode != q->mode || d->s2_delta != q->delta)
        return; /* fading out: keep the frequency being played */
    d->inc2 = q->mode == SHK_STROBE_HALF ? inc >> 1 : phase_inc(f - q->delta, rate);
}

void shk_render(shk_dsp *d, const shk_input *in, float *out, size_t frames, int channels,
                float *env)
{
    blk b;
    b.rate = in->rate_hz;
    if (!(b.rate >= SHK_RATE_MIN_HZ && b.rate <= SHK_RATE_MAX_HZ))
        b.rate = b.rate < SHK_RATE_MIN_HZ ? SHK_RATE_MIN_HZ : SHK_RATE_MAX_HZ;
    b.max = in->max_level > 0.0 ? fmin(in->max_level, DL_LEVEL_CEILING) : 0.0;
    b.max_f = (float)b.max;
    if ((double)b.max_f > b.max)
        b.max_f = nextafterf(b.max_f, 0.0f);
    b.target = in->target_level > 0.0 ? fmin(in->target_level, b.max) : 0.0;
    b.ramp_s = in->ramp_s;
    if (!(b.ramp_s >= SHK_RAMP_MIN_S))
        b.ramp_s = SHK_RAMP_MIN_S;
    if (!(b.ramp_s <= SHK_RAMP_MAX_S))
        b.ramp_s = SHK_RAMP_MAX_S;
    b.trim_s = in->trim_ramp_s >= SHK_RAMP_MIN_S && in->trim_ramp_s <= SHK_RAMP_MAX_S
                   ? in->trim_ramp_s
                   : b.ramp_s;
    b.quick = in->quick;
    d->autostopped = 0;

    /* Block-rate transitions from the requests. */
    if (!in->run)
        d->latched = 0;
    d->fault_req = in->fault;
    if (in->fault && !is_fault(d->state))
        d->state = SHK_FAULT_RAMP; /* settle() makes it FAULT once silent */
    if (!is_fault(d->state)) {
        if (in->run && !d->latched &&
            (d->state == SHK_IDLE || d->state == SHK_STOPPED || d->state == SHK_RAMP_DOWN)) {
            d->state = SHK_RAMP_UP;
            d->run_frames = 0;
        } else if (!in->run && is_on(d->state)) {
            d->state = SHK_RAMP_DOWN;
        }
    }
    track_goal(d, &b);

    const uint64_t inc = phase_inc(in->frequency_hz, b.rate);
    strobe_req q;
    strobe_request(in, &b, d, &q);
    strobe_tune(d, &q, inc, in->frequency_hz, b.rate);

    for (size_t i = 0; i < frames; i++) {
        if (in->stop_after && is_on(d->state) && d->run_frames >= in->stop_after) {
            d->state = SHK_RAMP_DOWN;
            d->latched = 1;
            d->autostopped = 1;
            track_goal(d, &b);
        }
        if (d->seg_n) {
            d->seg_k++;
            if (d->seg_k >= d->seg_n) {
                d->level = d->seg_to;
                d->seg_n = 0;
                track_goal(d, &b); /* the next segment (after a limit descent) or a transition */
            } else {
                d->level = d->seg_from +
                           (d->seg_to - d->seg_from) * ((double)d->seg_k / (double)d->seg_n);
            }
        }
        float x = limit(d->level * phase_sin(d->phase), &b, &d->limit_hits);
        if (env)
            env[i] = (float)d->level;
        if (channels == 2) {
            int pending = d->s2_mode != q.mode || d->s2_delta != q.delta;
            if (pending && d->s2_level == 0.0) {
                strobe_adopt(d, &q);
                pending = 0;
                strobe_tune(d, &q, inc, in->frequency_hz, b.rate);
            }
            double g = (!pending && q.valid && is_on(d->state)) ? q.level : 0.0;
            double step = d->s2_level > b.max ? shk_max_step(b.rate) : q.step;
            if (d->s2_level < g)
                d->s2_level = fmin(d->s2_level + step, g);
            else if (d->s2_level > g)
                d->s2_level = fmax(d->s2_level - step, g);
            float y = limit(d->s2_level * phase_sin(d->phase2), &b, &d->limit_hits);
            d->phase2 += d->inc2;
            out[i * 2] = x;
            out[i * 2 + 1] = y;
        } else {
            out[i] = x;
        }
        d->phase += inc;
        if (d->state == SHK_RAMP_UP || d->state == SHK_RUNNING || d->state == SHK_RAMP_DOWN)
            d->run_frames++;
        d->frames++;
    }
    d->silent = shk_state_is_safe((shk_state)d->state) && d->level == 0.0 && d->seg_n == 0 &&
                (channels != 2 || d->s2_level == 0.0);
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

/* The ranges every setter and shk_ctl_init() share. */
static dl_status check_ramp(double ramp_s, dl_err *err)
{
    if (!isfinite(ramp_s) || ramp_s < SHK_RAMP_MIN_S || ramp_s > SHK_RAMP_MAX_S)
        return dl_fail(err, DL_EINVAL, "ramp %g s is out of range: allowed %g to %g s", ramp_s,
                       SHK_RAMP_MIN_S, SHK_RAMP_MAX_S);
    return DL_OK;
}

static dl_status check_max_level(double max_level, dl_err *err)
{
    if (!isfinite(max_level) || max_level <= 0.0 || max_level > DL_LEVEL_CEILING)
        return dl_fail(err, DL_EINVAL,
                       "max level %g is out of range: allowed above 0 up to the ceiling %g",
                       max_level, DL_LEVEL_CEILING);
    return DL_OK;
}

dl_status shk_ctl_init(shk_ctl *c, double rate_hz, double frequency_hz, double max_level,
                       double ramp_s, dl_err *err)
{
    if (!isfinite(rate_hz) || rate_hz < SHK_RATE_MIN_HZ || rate_hz > SHK_RATE_MAX_HZ)
        return dl_fail(err, DL_EINVAL, "sample rate %g Hz is out of range: allowed %g to %g Hz",
                       rate_hz, SHK_RATE_MIN_HZ, SHK_RATE_MAX_HZ);
    dl_status s = check_frequency(frequency_hz, rate_hz, err);
    if (s == DL_OK)
        s = check_max_level(max_level, err);
    if (s == DL_OK)
        s = check_ramp(ramp_s, err);
    if (s != DL_OK)
        return s;
    atomic_init(&c->rate_hz, rate_hz);
    atomic_init(&c->frequency_hz, frequency_hz);
    atomic_init(&c->target_level, 0.0);
    atomic_init(&c->max_level, max_level);
    atomic_init(&c->ramp_s, ramp_s);
    atomic_init(&c->trim_ramp_s, 0.0);
    atomic_init(&c->strobe_level, 0.5);
    atomic_init(&c->strobe_delta_hz, 0.0);
    atomic_init(&c->strobe, SHK_STROBE_OFF);
    atomic_init(&c->run, 0);
    atomic_init(&c->fault, 0);
    atomic_init(&c->quick, 0);
    atomic_init(&c->stop_after, 0);
    atomic_init(&c->state, SHK_IDLE);
    atomic_init(&c->silent, 1);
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
    if (s != DL_OK)
        return s;
    double delta = atomic_load(&c->strobe_delta_hz);
    if (atomic_load(&c->strobe) == SHK_STROBE_DETUNE && !(frequency_hz - delta >= SHK_STROBE_MIN_HZ))
        return dl_fail(err, DL_EINVAL,
                       "frequency %g Hz is out of range with the strobe at f - %g Hz: allowed "
                       "%g Hz and above (the strobe frequency must stay >= %g Hz; 'strobe off' "
                       "first)",
                       frequency_hz, delta, delta + SHK_STROBE_MIN_HZ, SHK_STROBE_MIN_HZ);
    atomic_store(&c->frequency_hz, frequency_hz);
    return DL_OK;
}

dl_status shk_ctl_set_ramp(shk_ctl *c, double ramp_s, dl_err *err)
{
    dl_status s = check_ramp(ramp_s, err);
    if (s == DL_OK)
        atomic_store(&c->ramp_s, ramp_s);
    return s;
}

dl_status shk_ctl_set_trim_ramp(shk_ctl *c, double ramp_s, dl_err *err)
{
    dl_status s = ramp_s == 0.0 ? DL_OK : check_ramp(ramp_s, err);
    if (s == DL_OK)
        atomic_store(&c->trim_ramp_s, ramp_s);
    return s;
}

dl_status shk_ctl_set_max_level(shk_ctl *c, double max_level, dl_err *err)
{
    dl_status s = check_max_level(max_level, err);
    if (s != DL_OK)
        return s;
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
    if (mode == SHK_STROBE_DETUNE &&
        (!isfinite(delta_hz) || delta_hz <= 0.0 || !(f - delta_hz >= SHK_STROBE_MIN_HZ)))
        return dl_fail(err, DL_EINVAL,
                       "strobe detuning %g Hz is out of range: allowed above 0 up to f - %g = "
                       "%g Hz (f = %g Hz)",
                       delta_hz, SHK_STROBE_MIN_HZ, f - SHK_STROBE_MIN_HZ, f);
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
    atomic_store_explicit(&c->quick, 0, memory_order_relaxed);
    atomic_store_explicit(&c->run, 1, memory_order_release);
    return DL_OK;
}

void shk_ctl_stop(shk_ctl *c) { atomic_store_explicit(&c->run, 0, memory_order_release); }

void shk_ctl_signal(shk_ctl *c)
{
    atomic_store_explicit(&c->quick, 1, memory_order_relaxed);
    atomic_store_explicit(&c->run, 0, memory_order_release);
}

void shk_ctl_fault(shk_ctl *c) { atomic_store_explicit(&c->fault, 1, memory_order_release); }

void shk_ctl_reset(shk_ctl *c)
{
    atomic_store_explicit(&c->run, 0, memory_order_release);
    atomic_store_explicit(&c->fault, 0, memory_order_release);
}

void shk_ctl_stop_after(shk_ctl *c, uint64_t frames) { atomic_store(&c->stop_after, frames); }

void shk_ctl_status(shk_ctl *c, shk_status *s)
{
    /* state and silent are published last (release): read them first */
    s->state = (shk_state)atomic_load(&c->state);
    s->silent = atomic_load(&c->silent);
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
    s->strobe_level = atomic_load(&c->strobe_level);
    s->run = atomic_load(&c->run);
    s->fault = atomic_load(&c->fault);
}

void shk_ctl_render(shk_ctl *c, shk_dsp *d, float *out, size_t frames, int channels,
                    float *env)
{
    shk_input in;
    /* the flags first, with acquire: every parameter stored before a
     * start/stop/fault is then visible to the loads below */
    in.fault = atomic_load_explicit(&c->fault, memory_order_acquire);
    in.run = atomic_load_explicit(&c->run, memory_order_acquire);
    in.rate_hz = atomic_load_explicit(&c->rate_hz, memory_order_relaxed);
    in.frequency_hz = atomic_load_explicit(&c->frequency_hz, memory_order_relaxed);
    in.target_level = atomic_load_explicit(&c->target_level, memory_order_relaxed);
    in.max_level = atomic_load_explicit(&c->max_level, memory_order_relaxed);
    in.ramp_s = atomic_load_explicit(&c->ramp_s, memory_order_relaxed);
    in.trim_ramp_s = atomic_load_explicit(&c->trim_ramp_s, memory_order_relaxed);
    in.strobe_level = atomic_load_explicit(&c->strobe_level, memory_order_relaxed);
    in.strobe_delta_hz = atomic_load_explicit(&c->strobe_delta_hz, memory_order_relaxed);
    in.strobe = atomic_load_explicit(&c->strobe, memory_order_relaxed);
    in.quick = atomic_load_explicit(&c->quick, memory_order_relaxed);
    in.stop_after = atomic_load_explicit(&c->stop_after, memory_order_relaxed);
    shk_render(d, &in, out, frames, channels, env);
    if (d->autostopped) {
        int one = 1;
        atomic_compare_exchange_strong(&c->run, &one, 0);
    }
    atomic_store_explicit(&c->level, d->level, memory_order_relaxed);
    atomic_store_explicit(&c->limit_hits, d->limit_hits, memory_order_relaxed);
    atomic_store_explicit(&c->frames, d->frames, memory_order_relaxed);
    atomic_store_explicit(&c->silent, d->silent, memory_order_release);
    atomic_store_explicit(&c->state, d->state, memory_order_release);
}

int shk_device_block(shk_ctl *c, shk_dsp *d, float *out, size_t frames, int channels,
                     int underflow, int finish)
{
    if (underflow) {
        atomic_fetch_add_explicit(&c->underflows, 1, memory_order_relaxed);
        shk_ctl_fault(c);
    }
    shk_ctl_render(c, d, out, frames, channels, NULL);
    /* never mid-ramp: a fault is complete only once silent */
    return finish && d->silent && d->state != SHK_IDLE;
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
