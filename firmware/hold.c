/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "hold.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dl_time.h"

/* A sensor on its own clock (a phone) has its drive frequency refitted
 * this often, s; its window is at least this long so that each chunk holds
 * enough samples for a phase (10 chunks of >= 6 samples at 100 Hz). */
#define FREQ_FIT_EVERY_S 2.0
#define MIN_WINDOW_CLOCKED_S 2.0
#define DNAN ((double)NAN)

static double wall_clock(void *ctx)
{
    (void)ctx;
    return dl_clock_s(0);
}

dl_status hold_init(hold *h, const dl_params *p, double target, int measure_only,
                    shaker_sensor sensor, double rate_hz, dl_err *err)
{
    memset(h, 0, sizeof *h);
    h->clock = wall_clock;
    h->sensor = sensor;
    sensor.ops->info(sensor.self, &h->info);
    h->on = 1;
    h->measure_only = measure_only;
    h->rate_hz = rate_hz;
    h->gamma_F_g = p->threshold_measured_g > 0 ? p->threshold_measured_g : p->threshold_g;
    shk_lockin_cfg lc;
    shk_lockin_cfg_default(&lc);
    lc.f_hz = p->frequency_hz;
    lc.rate_hz = h->info.rate_hz;
    lc.window_s = p->window_s;
    if (!h->info.uniform && lc.window_s < MIN_WINDOW_CLOCKED_S)
        lc.window_s = MIN_WINDOW_CLOCKED_S;
    lc.axes = h->info.axes;
    lc.vertical = h->info.vertical;
    lc.clip = h->info.clip_g;
    dl_status st = shk_lockin_init(&h->win, &lc, err);
    if (st != DL_OK)
        return st;
    shk_loop_cfg c;
    shk_loop_default(&c);
    c.target = target > 0 ? target : 1.0;
    c.threshold_g = h->gamma_F_g;
    /* the open-loop gain in the sensor's units: its reading at the
     * threshold over the threshold level, or the calibration's g/level */
    c.gain_g_per_level = p->level_at_threshold > 0 ? h->gamma_F_g / p->level_at_threshold
                                                   : p->gain_g_per_level;
    c.max_level = p->max_level;
    c.settle_s = lc.window_s;
    c.freeze_s = p->freeze_s;
    /* a phone's window holds a few hundred samples, not tens of
     * thousands: its standard error is 0.05-0.1 %, and a level ramp inside
     * the window doubles it; noisy is then 0.5 %, not the sound card's 0.1 % */
    if (!h->info.uniform)
        c.max_rel_se = 0.005;
    if ((st = shk_loop_init(&h->loop, &c, err)) != DL_OK)
        return st;
    h->last_sample = DNAN;
    h->level_window = DNAN;
    h->last_t_end = -(double)INFINITY;
    h->last_mode = h->loop.mode;
    h->last_reason = h->loop.reason;
    h->sensor_status = SHK_SENSE_OK;
    h->freq_locked = h->info.uniform;
    return DL_OK;
}

void hold_set_target(hold *h, shk_ctl *ctl, double target)
{
    dl_err err;
    if (shk_loop_set_target(&h->loop, target, &err) != DL_OK)
        return;
    h->paused = 0;
    shk_status s;
    shk_ctl_status(ctl, &s);
    if (h->loop.mode != SHK_LOOP_OPEN && h->loop.level <= s.max_level &&
        shk_ctl_set_level(ctl, h->loop.level, &err) == DL_OK)
        h->level_cmd = h->loop.level;
}

double hold_measured_g(const hold *h) { return h->res_ok ? h->res.amp : DNAN; }

double hold_measured_g_at(const hold *h, double level)
{
    double g = hold_measured_g(h);
    if (h->level_window > 0 && isfinite(h->level_window) && level > 0)
        g *= level / h->level_window;
    return g;
}

/* Mean drive level over output frames [fa, fb]: the tick history joined
 * by straight lines (the core's ramps are linear) and integrated exactly,
 * so that the mean moves smoothly with the window, not by one tick's
 * weight at a time.  NaN when the history does not cover [fa, fb]. */
static double level_between(const hold *h, double fa, double fb)
{
    if (h->lh_n < 2 || !(fb > fa))
        return DNAN;
    int first = (h->lh_k - h->lh_n + HOLD_LEVEL_HIST) % HOLD_LEVEL_HIST;
    double area = 0, covered = 0;
    for (int i = 0; i + 1 < h->lh_n; i++) {
        int a = (first + i) % HOLD_LEVEL_HIST, b = (a + 1) % HOLD_LEVEL_HIST;
        double x0 = (double)h->lh_frame[a], x1 = (double)h->lh_frame[b];
        if (!(x1 > x0))
            continue;
        double lo = x0 > fa ? x0 : fa, hi = x1 < fb ? x1 : fb;
        if (!(hi > lo))
            continue;
        double y0 = h->lh_level[a], slope = (h->lh_level[b] - y0) / (x1 - x0);
        /* the integral of the line over [lo, hi] */
        area += (hi - lo) * (y0 + slope * (0.5 * (lo + hi) - x0));
        covered += hi - lo;
    }
    return covered > 0.5 * (fb - fa) ? area / covered : DNAN;
}

static void read_sensor(hold *h, double now, uint64_t frame)
{
    for (int rounds = 0; rounds < 64; rounds++) {
        shk_sense st = SHK_SENSE_OK;
        char why[256] = "";
        size_t n = h->sensor.ops->poll(h->sensor.self, h->buf, HOLD_BUF, &st, why, sizeof why);
        h->sensor_status = st;
        if (st != SHK_SENSE_OK || why[0])
            snprintf(h->why, sizeof h->why, "%s", why);
        for (size_t i = 0; i < n; i++)
            shk_lockin_push(&h->win, h->buf[i].t_s, h->buf[i].a_g);
        if (n) {
            h->last_sample = now;
            h->newest_frame = frame;
        }
        if (n < HOLD_BUF)
            break;
    }
}

/* A clocked sensor: refit the drive frequency in its clock now and then
 * (a phone's clock runs a few % off the host's: at the nominal f its window
 * would average the drive away).  Until a fit agrees with the frequency
 * demodulated at, the loop is not given the measurement. */
static void track_frequency(hold *h)
{
    double f, se;
    dl_err err;
    if (h->info.uniform || shk_lockin_frequency(&h->win, &f, &se, &err) != DL_OK)
        return;
    double d = fabs(f - h->win.cfg.f_hz);
    if (d > 3 * se && d > 1e-5 * h->win.cfg.f_hz)
        shk_lockin_retune(&h->win, f);
    else
        h->freq_locked = 1;
}

static void report(hold *h, shk_ctl *ctl, void (*say)(const char *))
{
    shk_loop *l = &h->loop;
    char line[512];
    if (l->mode == h->last_mode && l->reason == h->last_reason)
        return;
    if (l->mode == SHK_LOOP_FROZEN && (h->last_mode != SHK_LOOP_FROZEN || l->reason != h->last_reason))
        snprintf(line, sizeof line,
                 "hold: %s (%s%s%s): level frozen at %.4f; ramping down in %g s unless it "
                 "recovers",
                 shk_sense_text(l->reason), shk_sense_name(l->reason), h->why[0] ? ": " : "",
                 h->why, l->level, l->cfg.freeze_s);
    else if (l->mode == SHK_LOOP_DOWN)
        snprintf(line, sizeof line,
                 "hold: %s (%s) for %g s: ramping down ('start' tries again)",
                 shk_sense_text(l->reason), shk_sense_name(l->reason), l->cfg.freeze_s);
    else if (l->mode == SHK_LOOP_HOLD)
        snprintf(line, sizeof line, "hold: holding gamma/gamma_F %.5g (measured %.5g +/- %.2g)",
                 l->cfg.target, l->ratio, l->ratio_se);
    else
        line[0] = '\0';
    if (line[0])
        say(line);
    if (l->mode == SHK_LOOP_DOWN)
        shk_ctl_stop(ctl);
    h->last_mode = l->mode;
    h->last_reason = l->reason;
}

int hold_step(hold *h, shk_ctl *ctl, void (*say)(const char *line))
{
    shk_status s;
    shk_ctl_status(ctl, &s);
    double now = h->clock(h->clock_ctx);
    h->lh_frame[h->lh_k] = s.frames;
    h->lh_level[h->lh_k] = s.level;
    h->lh_k = (h->lh_k + 1) % HOLD_LEVEL_HIST;
    if (h->lh_n < HOLD_LEVEL_HIST)
        h->lh_n++;
    /* the drive's own frequency changed (console): demodulate there */
    if (h->info.uniform && s.frequency_hz != h->win.cfg.f_hz)
        shk_lockin_retune(&h->win, s.frequency_hz);
    read_sensor(h, now, s.frames);
    if (now < h->next_update)
        return 0;
    h->next_update = (h->next_update == 0 || now - h->next_update > 1.0 ? now : h->next_update) +
                     HOLD_UPDATE_S;
    /* a fit that never agrees (no drive in the signal): after three windows
     * the measurement at the nominal f goes to the loop, which judges it */
    if (s.state == SHK_RUNNING)
        h->n_running++;
    if (!h->freq_locked && (double)h->n_running * HOLD_UPDATE_S > 3 * h->win.cfg.window_s + 2)
        h->freq_locked = 1;
    /* every update until locked, then every FREQ_FIT_EVERY_S */
    if (!h->info.uniform &&
        (!h->freq_locked || h->n_updates % (unsigned long)(FREQ_FIT_EVERY_S / HOLD_UPDATE_S) == 0))
        track_frequency(h);
    dl_err err;
    h->res_ok = shk_lockin_measure(&h->win, &h->res, &err) == DL_OK;
    /* judged only over a full window: after a retune (a clocked source's
     * frequency fit, a new drive frequency) the first chunks' few samples
     * would look noisy */
    int fresh = h->res_ok && h->freq_locked && h->res.t_end_s > h->last_t_end &&
                h->res.span_s >= 0.85 * h->win.cfg.window_s;
    if (fresh)
        h->last_t_end = h->res.t_end_s;
    h->n_updates++;
    /* the window as the sensor saw it, in output frames */
    double lat = h->info.latency_s * h->rate_hz;
    double fb = h->info.uniform ? h->res.t_end_s * h->rate_hz - lat
                                : (double)h->newest_frame - lat;
    double lw = h->res_ok ? level_between(h, fb - h->res.span_s * h->rate_hz, fb) : DNAN;
    h->level_window = lw;
    shk_loop_in in = {
        .now_s = now,
        .sample_s = h->last_sample,
        .fresh = fresh,
        .amp_g = h->res_ok ? h->res.amp : DNAN,
        .amp_se_g = h->res_ok ? h->res.amp_se : DNAN,
        .clipped = h->res_ok ? h->res.clipped : 0,
        .level_now = s.level,
        .level_window = lw,
        .drive_steady = s.state == SHK_RUNNING,
        .sensor = h->sensor_status,
    };
    shk_loop *l = &h->loop;
    if (h->measure_only || h->paused)
        return 1;
    /* off: the next start begins open loop at the feed-forward level; a
     * loop that ramped down stays down until the user starts again */
    if (s.state != SHK_RUNNING && s.state != SHK_RAMP_UP) {
        if (l->mode != SHK_LOOP_DOWN && l->mode != SHK_LOOP_OPEN)
            shk_loop_restart(l);
        report(h, ctl, say);
        return 1;
    }
    if (s.state == SHK_RAMP_UP && l->mode == SHK_LOOP_DOWN) {
        shk_loop_restart(l);
        h->down_reported = 0;
    }
    double level = shk_loop_update(l, &in);
    if (l->mode == SHK_LOOP_HOLD) {
        h->sum += l->ratio;
        h->sum2 += l->ratio * l->ratio;
        h->n_held++;
    } else if (shk_sense_is_fault(l->reason)) {
        h->n_faulted++;
    }
    if (l->mode != SHK_LOOP_DOWN && level != h->level_cmd && level <= s.max_level &&
        shk_ctl_set_level(ctl, level, &err) == DL_OK)
        h->level_cmd = level;
    report(h, ctl, say);
    return 1;
}

static void num(char *b, size_t n, double v, int digits)
{
    if (isfinite(v))
        snprintf(b, n, "%.*g", digits, v);
    else
        snprintf(b, n, "nan");
}

void hold_log_fields(const hold *h, char *buf, size_t n)
{
    char g[32], se[32], a[32], h2[32], h3[32];
    double amp = h->res_ok ? h->res.amp : DNAN;
    num(g, sizeof g, amp / h->gamma_F_g, 6);
    num(se, sizeof se, h->res_ok ? h->res.amp_se / h->gamma_F_g : DNAN, 3);
    num(a, sizeof a, amp, 6);
    num(h2, sizeof h2, h->res_ok ? h->res.harm_pct[0] : DNAN, 4);
    num(h3, sizeof h3, h->res_ok ? h->res.harm_pct[1] : DNAN, 4);
    const char *mode = h->measure_only ? "measure"
                       : h->paused     ? "paused"
                                       : shk_loop_mode_name(h->loop.mode);
    shk_sense sense = h->sensor_status != SHK_SENSE_OK ? h->sensor_status : h->loop.reason;
    if (h->measure_only || h->paused)
        sense = h->sensor_status != SHK_SENSE_OK ? h->sensor_status
                : h->res_ok                      ? SHK_SENSE_OK
                                                 : SHK_SENSE_WAIT;
    snprintf(buf, n, "%s,%s,%s,%s,%s,%s,%s", g, se, a, h2, h3, mode, shk_sense_name(sense));
}

void hold_log_tail(const hold *h, char *buf, size_t n)
{
    if (h->info.axes != 3)
        snprintf(buf, n, "-");
    else
        num(buf, n, h->res_ok ? 100 * h->res.h_to_v : DNAN, 4);
}

void hold_summary(const hold *h, char *buf, size_t n)
{
    if (h->n_held < 2) {
        snprintf(buf, n, "hold: the drive was never held (%lu updates, %lu in fault)",
                 h->n_updates, h->n_faulted);
        return;
    }
    double m = h->sum / (double)h->n_held;
    double var = (h->sum2 - h->sum * m) / (double)(h->n_held - 1);
    snprintf(buf, n,
             "hold: measured gamma/gamma_F %.5g, spread %.2g (sd over %lu updates held; %lu in "
             "fault)",
             m, sqrt(var > 0 ? var : 0), h->n_held, h->n_faulted);
}

void hold_close(hold *h)
{
    if (h->on && h->sensor.ops)
        h->sensor.ops->close(h->sensor.self);
    h->on = 0;
}
