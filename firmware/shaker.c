/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* shaker: drives a loudspeaker (through a sound card, or into a WAV file)
 * at the bath frequency with the level that gamma/gamma_F and the lab
 * file's calibration give.  Three ways to run:
 *   timed      --duration S with --gamma or --level: ramp up, hold, ramp down;
 *   console    commands from standard input or --script FILE (help lists them);
 *   threshold  --find-threshold: sweep the level up slowly, mark the onset of
 *              Faraday waves (Enter or 'mark'), store it in the lab file. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dl_out.h"
#include "dl_text.h"
#include "dl_lab.h"
#include "dl_params.h"
#include "hold.h"
#include "phyphox.h"
#include "sensor.h"
#include "shk_cmd.h"
#include "shk_core.h"
#include "serial_link.h"
#include "sink.h"

/* Seconds of signal between two rows of the session log, and the step of
 * the main loop (signals and logging are looked at this often). */
#define LOG_EVERY_S 0.1
#define STEP_S 0.05
#define DEFAULT_RATE_HZ 48000.0
#define DEFAULT_RAMP_S 2.0
#define DEFAULT_SWEEP_S 120.0
/* channel-2 amplitude, at most the max level (the core clamps it too) */
#define STROBE_LEVEL 0.5
#define SWEEP_REPORT_S 5.0

static volatile sig_atomic_t got_signal; /* the handler's only business */

static void on_signal(int sig)
{
    (void)sig;
    if (got_signal < 2)
        got_signal++;
}

static void msg(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void msg(const char *fmt, ...)
{
    va_list ap;
    fputs("shaker: ", stderr);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static void usage(FILE *fp)
{
    fprintf(fp,
            "usage: shaker --device NAME | --wav FILE  [options]\n"
            "       shaker --serial PORT  [--lab, --gamma, --level, --ramp, --duration, --script]\n"
            "       shaker --list-devices\n\n"
            "Drives the bath's loudspeaker at f with the level gamma/gamma_F asks for, from\n"
            "the lab file's calibration ([shaker] level_at_threshold or gain_g_per_level).\n"
            "Every start, stop and change is ramped; the level never exceeds [shaker] max_level.\n\n"
            "  --device NAME      sound card output by exact name (see --list-devices); a\n"
            "                     missing device is an error, never the default speakers\n"
            "  --wav FILE         write the drive (ramps included) to a WAV file instead\n"
            "  --serial PORT      drive a shaker board (firmware/mcu) through its serial\n"
            "                     console: the board renders, refuses levels above its own\n"
            "                     limit; the lab file's calibration is sent with a checksum\n"
            "  --lab FILE         lab file: calibration, max_level, frequency\n"
            "  --gamma R          drive at gamma/gamma_F = R (0 to 2)\n"
            "  --level L          drive level L directly, fraction of full scale\n"
            "  --frequency HZ     drive frequency (default: [bath] frequency_hz, 80)\n"
            "  --duration S       timed run of S seconds, ramps included; without it the\n"
            "                     console reads commands from standard input\n"
            "  --ramp S           duration of every ramp (default %g s; %g to %g)\n"
            "  --max-level L      lower the limit below the lab file's max_level\n"
            "  --rate HZ          sample rate, a whole number of Hz (default %g)\n"
            "  --strobe           channel 2: sync/strobe sine at f/2\n"
            "  --strobe-detune D  channel 2: strobe at f - D Hz (slow motion)\n"
            "  --session FILE     log time, state, gamma/gamma_F and level as CSV (with\n"
            "                     --hold also the measurement, the loop's mode, the\n"
            "                     sensor's state and, last, h/v in %%: - for one axis)\n"
            "  --hold SOURCE      hold gamma/gamma_F with an accelerometer: input[:CH] (the\n"
            "                     --device's own input channel CH, default 1; scale from\n"
            "                     [sensor] g_per_full_scale) or phyphox:http://ADDR:PORT\n"
            "                     (a phone on the dish, phyphox's remote access on); the\n"
            "                     level follows the measurement, never above max_level; a\n"
            "                     lost sensor freezes the level, then ramps down\n"
            "  --script FILE      read console commands from FILE instead of stdin (not\n"
            "                     with --duration)\n"
            "  --find-threshold   sweep the level from 0 (or from --gamma/--level, reached\n"
            "                     first) to max_level over --ramp (default %g s); press\n"
            "                     Enter (or 'mark') when Faraday waves appear: stores\n"
            "                     [shaker] level_at_threshold and threshold_frequency_hz\n"
            "                     in the --lab file; 'quit' ramps down in %g s; with\n"
            "                     --hold also the sensor's reading there ([sensor]\n"
            "                     threshold_measured_g)\n"
            "  --list-devices     list the output devices and exit\n\n"
            "Ctrl-C, SIGTERM or SIGHUP ramps down (at most %g s) and exits, even during a\n"
            "'wait'; a second one ramps down in %g s.  An estop ramps down in %g s too.\n"
            "Exit status: 0 done (also after a signal or an estop, once silent), 1 device or\n"
            "file error, underflow or bad script line (a script stops at its first bad\n"
            "line, ramping down; the console goes on), a hold that ramped down on a sensor\n"
            "fault, 2 usage.\n\n%s",
            DEFAULT_RAMP_S, SHK_RAMP_MIN_S, SHK_RAMP_MAX_S, DEFAULT_RATE_HZ, DEFAULT_SWEEP_S,
            DEFAULT_RAMP_S, SHK_SIGNAL_RAMP_S, SHK_RAMP_MIN_S, SHK_RAMP_MIN_S, shk_cmd_help);
}

typedef struct opts {
    const char *device, *wav, *lab, *gamma, *level, *frequency, *duration, *ramp;
    const char *max_level, *rate, *strobe_detune, *session, *script, *hold, *serial;
    int strobe, find_threshold, list;
} opts;

static int number(const char *opt, const char *arg, double lo, double hi, double *out)
{
    dl_err err;
    if (dl_parse_double_range(opt, arg, lo, hi, out, &err) != DL_OK) {
        msg("%s", err.msg);
        return 1;
    }
    return 0;
}

/* ---- the run ------------------------------------------------------------- */

typedef struct run {
    shk_ctl ctl;
    shk_console con;
    shaker_sink sink;
    dl_params p;
    double rate;
    int channels;
    /* session log */
    dl_out log;
    int logging;
    double next_log_t;
    int last_state;
    /* reports */
    int sweep;            /* threshold finding: report the level now and then */
    int sweep_pending;    /* the sweep starts once the start level is reached */
    double sweep_ramp_s;  /* its duration, s */
    double next_report_t; /* s */
    uint64_t underflows_seen;
    int faulted;
    int signals_seen;     /* signals acted on (1: ramp down, 2: fast ramp down) */
    double peak_level;
    hold hold;            /* --hold: the closed loop */
} run;

/* Acts on the signal flag: the first signal ramps down (at most
 * SHK_SIGNAL_RAMP_S), a second one faults (fast ramp).  Reported once each
 * on stderr (tests wait for that line before sending the next). */
static void see_signal(run *r)
{
    int g = got_signal;
    if (g <= r->signals_seen)
        return;
    r->signals_seen = g;
    /* the run ends after a signal: the stream may complete once silent */
    r->sink.ops->finish_on_stop(r->sink.self);
    if (g > 1) {
        shk_ctl_fault(&r->ctl);
        msg("second signal: ramping down in %g s", SHK_RAMP_MIN_S);
    } else {
        shk_ctl_signal(&r->ctl);
        msg("signal: ramping down (at most %g s; a second signal: %g s)", SHK_SIGNAL_RAMP_S,
            SHK_RAMP_MIN_S);
    }
}

static void log_row(run *r, const char *event)
{
    if (!r->logging)
        return;
    shk_status s;
    shk_ctl_status(&r->ctl, &s);
    /* the event (a console line of SHK_LINE_MAX at most, or a hold message
     * with its source's reason) quoted, its own quotes made single */
    char ev[512];
    size_t k = 0;
    for (; event[k] && k < sizeof ev - 1; k++)
        ev[k] = event[k] == '"' ? '\'' : (event[k] == '\r' || event[k] == '\n') ? ' ' : event[k];
    ev[k] = '\0';
    char hf[256] = "", tail[40] = "";
    if (r->hold.on) {
        hf[0] = ',';
        hold_log_fields(&r->hold, hf + 1, sizeof hf - 1);
        tail[0] = ',';
        hold_log_tail(&r->hold, tail + 1, sizeof tail - 1);
    }
    /* holding, gamma/gamma_F is the target the loop holds (what it
     * measures is in the hold columns); the level's open-loop conversion
     * would carry the speaker's gain error */
    double g = dl_drive_gamma_ratio(&r->p, s.level);
    if (r->hold.on && !r->hold.measure_only && !r->hold.paused && s.state == SHK_RUNNING &&
        r->hold.loop.mode == SHK_LOOP_HOLD)
        g = r->hold.loop.cfg.target;
    fprintf(r->log.fp, "%.6f,%s,%.6g,%.6g,%.6g,%.9g%s,\"%s\"%s\n", s.time_s,
            shk_state_name(s.state), g, s.level, s.target_level, s.frequency_hz, hf, ev, tail);
    /* each row reaches the file in progress at once: droplab live --follow
     * reads it while the shaker runs */
    fflush(r->log.fp);
}

/* The hold's messages (a fault and its reason, a ramp down, holding
 * again): on the console, and in the session log as the event of a row of
 * their own, so the log says why as well as the state. */
static run *say_run;

static void say_line(const char *line)
{
    msg("%s", line);
    if (say_run)
        log_row(say_run, line);
}

/* After every step: the hold's update, the log, the underflow and fault
 * reports. */
static void tick(run *r)
{
    int hold_row = r->hold.on && hold_step(&r->hold, &r->ctl, say_line);
    shk_status s;
    shk_ctl_status(&r->ctl, &s);
    if (s.level > r->peak_level)
        r->peak_level = s.level;
    if (s.underflows != r->underflows_seen) {
        msg("audio underflow (%llu so far) at t = %.3f s: ramping down to silence in %g s "
            "(fault; 'reset' to continue)",
            (unsigned long long)s.underflows, s.time_s, SHK_RAMP_MIN_S);
        r->underflows_seen = s.underflows;
        r->faulted = 1;
    }
    if (r->sweep_pending && s.state == SHK_RUNNING && s.level == s.target_level) {
        dl_err err;
        r->sweep_pending = 0;
        if (shk_ctl_set_ramp(&r->ctl, r->sweep_ramp_s, &err) == DL_OK &&
            shk_ctl_set_level(&r->ctl, s.max_level, &err) == DL_OK)
            printf("t %6.1f s: sweeping from level %.4f\n", s.time_s, s.level);
        else
            msg("%s", err.msg);
    }
    if (r->sweep && s.time_s >= r->next_report_t && s.state != SHK_IDLE) {
        double g = dl_drive_gamma_ratio(&r->p, s.level);
        if (isnan(g))
            printf("t %6.1f s: level %.4f of full scale\n", s.time_s, s.level);
        else
            printf("t %6.1f s: level %.4f of full scale (gamma/gamma_F %.4g by the lab "
                   "file's present calibration)\n",
                   s.time_s, s.level, g);
        fflush(stdout);
        r->next_report_t = s.time_s + SWEEP_REPORT_S;
    }
    /* with --hold a row at every update (HOLD_UPDATE_S), else every LOG_EVERY_S */
    if (r->logging && ((int)s.state != r->last_state || hold_row ||
                       (!r->hold.on && s.time_s >= r->next_log_t))) {
        log_row(r, "");
        r->next_log_t = s.time_s + LOG_EVERY_S;
        r->last_state = (int)s.state;
    }
}

/* Plays `seconds` more (a device plays on its own; a file is rendered),
 * in steps so that a signal is seen within STEP_S; after a signal it
 * returns as soon as the output is silent (a 'wait 3000' does not play 50
 * minutes of silence).  Returns nonzero on a sink error (printed). */
static int advance(run *r, double seconds)
{
    dl_err err;
    uint64_t end = atomic_load(&r->ctl.frames) + (uint64_t)llround(seconds * r->rate);
    uint64_t step = (uint64_t)llround(STEP_S * r->rate);
    for (;;) {
        uint64_t now = atomic_load(&r->ctl.frames);
        if (now >= end)
            return 0;
        see_signal(r);
        if (got_signal) {
            shk_status s;
            shk_ctl_status(&r->ctl, &s);
            if (s.silent)
                return 0;
        }
        uint64_t to = now + step < end ? now + step : end;
        if (r->sink.ops->play_until(r->sink.self, to, &err) != DL_OK) {
            msg("%s", err.msg);
            return 1;
        }
        tick(r);
        if (!r->sink.ops->active(r->sink.self)) {
            shk_status s;
            shk_ctl_status(&r->ctl, &s);
            if (s.silent)
                return 0;
            msg("the %s output ended unexpectedly at t = %.3f s (state %s)", r->sink.ops->name,
                s.time_s, shk_state_name(s.state));
            return 1;
        }
    }
}

/* Stops (ramped) and plays until silent and safe; then the sink may end. */
static int drain(run *r)
{
    see_signal(r);
    if (!got_signal)
        shk_ctl_stop(&r->ctl);
    /* the end of a sweep ramps down at the normal ramp, not the sweep's */
    if (r->sweep && atomic_load(&r->ctl.ramp_s) > DEFAULT_RAMP_S) {
        dl_err err;
        shk_ctl_set_ramp(&r->ctl, DEFAULT_RAMP_S, &err);
    }
    r->sink.ops->finish_on_stop(r->sink.self);
    double limit = atomic_load(&r->ctl.ramp_s) + 2.0;
    for (double t = 0.0; t < limit; t += STEP_S) {
        shk_status s;
        shk_ctl_status(&r->ctl, &s);
        if (s.silent || !r->sink.ops->active(r->sink.self))
            return 0;
        if (advance(r, STEP_S))
            return 1;
    }
    msg("the signal did not reach silence in %g s", limit);
    return 1;
}

static void meta(run *r, const opts *o)
{
    char comment[1024], title[160];
    shk_status s;
    shk_ctl_status(&r->ctl, &s);
    snprintf(title, sizeof title, "droplab shaker drive, f = %.6g Hz, gamma/gamma_F = %.6g",
             s.frequency_hz, r->con.gamma_ratio);
    /* key=value pairs, machine-readable by a later comparison */
    snprintf(comment, sizeof comment,
             "frequency_hz=%.9g gamma_ratio=%.6g level=%.6g peak_level=%.6g "
             "threshold_g=%.6g level_at_threshold=%.6g gain_g_per_level=%.6g max_level=%.6g "
             "ramp_s=%.6g duration_s=%.6f rate_hz=%.0f channels=%d strobe=%s "
             "strobe_delta_hz=%.6g strobe_level=%.6g threshold_frequency_hz=%.9g lab=%s",
             s.frequency_hz, r->con.gamma_ratio, s.target_level, r->peak_level, r->p.threshold_g,
             r->p.level_at_threshold, r->p.gain_g_per_level, s.max_level, s.ramp_s, s.time_s,
             r->rate, r->channels,
             s.strobe == SHK_STROBE_HALF ? "half" : s.strobe == SHK_STROBE_DETUNE ? "detune" : "off",
             s.strobe_delta_hz, r->channels == 2 ? fmin(s.strobe_level, s.max_level) : 0.0,
             r->p.threshold_frequency_hz, o->lab ? o->lab : "(defaults)");
    r->sink.ops->set_meta(r->sink.self, title, comment);
}

/* ---- console ------------------------------------------------------------- */

/* Line reader over a file descriptor, so that a device keeps logging while
 * no line arrives (poll with a timeout) and a signal interrupts the wait. */
typedef struct reader {
    int fd;
    char buf[4096];
    size_t len;
    int eof;
} reader;

/* 1: a line in out; 0: none yet (timeout or signal); -1: end of input;
 * -2: a read error (errno), never taken for the end of input. */
static int read_line(reader *rd, char *out, size_t n, int timeout_ms)
{
    for (;;) {
        char *nl = memchr(rd->buf, '\n', rd->len);
        if (nl || (rd->eof && rd->len)) {
            size_t l = nl ? (size_t)(nl - rd->buf) : rd->len;
            size_t c = l < n - 1 ? l : n - 1;
            memcpy(out, rd->buf, c);
            out[c] = '\0';
            /* a NUL inside the line would hide its rest from the parser
             * ("level 0.1\0garbage" read as "level 0.1"): made visible, so
             * the line is refused */
            for (size_t i = 0; i < c; i++)
                if (out[i] == '\0')
                    out[i] = '?';
            /* a longer line arrives truncated, still too long for the parser */
            size_t used = nl ? l + 1 : l;
            memmove(rd->buf, rd->buf + used, rd->len - used);
            rd->len -= used;
            return 1;
        }
        if (rd->eof)
            return -1;
        if (rd->len == sizeof rd->buf) {
            rd->len = 0; /* an absurd line: dropped, reported as too long */
            memset(out, 'x', n - 1);
            out[n - 1] = '\0';
            return 1;
        }
        struct pollfd pfd = {rd->fd, POLLIN, 0};
        int pr = poll(&pfd, 1, timeout_ms);
        if (pr == 0 || (pr < 0 && errno == EINTR))
            return 0;
        ssize_t k = read(rd->fd, rd->buf + rd->len, sizeof rd->buf - rd->len);
        if (k < 0 && errno == EINTR)
            return 0;
        if (k < 0)
            return -2;
        if (k == 0)
            rd->eof = 1;
        else
            rd->len += (size_t)k;
    }
}

/* 0 stored, 1 an error, 2 refused with nothing stored (a mark at level 0). */
static int store_threshold(run *r, const char *lab)
{
    shk_status s;
    shk_ctl_status(&r->ctl, &s);
    if (!(s.level > 0.0)) {
        /* level_at_threshold = 0 means "not calibrated": storing it would
         * erase a good calibration */
        msg("mark at level 0 (t = %.3f s, the sweep has not risen yet): nothing stored, %s "
            "unchanged",
            s.time_s, lab);
        return 2;
    }
    char val[64];
    snprintf(val, sizeof val, "%.6g", s.level);
    dl_err err;
    /* the sweep holds here while the file is written; the ramp down after
     * it need not be as slow as the sweep */
    shk_ctl_set_level(&r->ctl, s.level, &err);
    if (s.ramp_s > DEFAULT_RAMP_S)
        shk_ctl_set_ramp(&r->ctl, DEFAULT_RAMP_S, &err);
    char fval[64];
    snprintf(fval, sizeof fval, "%.9g", s.frequency_hz);
    /* the level first: a level with a stale frequency is reported below,
     * never a new frequency with a stale level */
    if (dl_lab_update(lab, "shaker", "level_at_threshold", val, &err) != DL_OK) {
        msg("%s", err.msg);
        return 1;
    }
    if (dl_lab_update(lab, "shaker", "threshold_frequency_hz", fval, &err) != DL_OK) {
        msg("%s (level_at_threshold = %s was stored; set [shaker] threshold_frequency_hz = %s "
            "by hand)",
            err.msg, val, fval);
        return 1;
    }
    log_row(r, "mark");
    printf("marked at t = %.3f s: stored [shaker] level_at_threshold = %s "
           "(threshold_frequency_hz = %s) in %s\n",
           s.time_s, val, fval, lab);
    if (r->hold.on) {
        /* gamma/gamma_F then becomes a ratio of two readings of one sensor */
        /* the window lags the sweep: its reading scaled to the level marked */
        double g = hold_measured_g_at(&r->hold, s.level);
        char gv[64];
        snprintf(gv, sizeof gv, "%.6g", g);
        if (!(g > 0) || !isfinite(g)) {
            msg("mark: the sensor had no measurement (%s): [sensor] threshold_measured_g "
                "not stored",
                shk_sense_text(r->hold.sensor_status != SHK_SENSE_OK ? r->hold.sensor_status
                                                                     : SHK_SENSE_WAIT));
        } else if (dl_lab_update(lab, "sensor", "threshold_measured_g", gv, &err) != DL_OK) {
            msg("%s", err.msg);
            return 1;
        } else {
            char hv[40];
            hold_log_tail(&r->hold, hv, sizeof hv);
            printf("measured at the mark: %s g +/- %.2g (h/v %s %%): stored [sensor] "
                   "threshold_measured_g in %s\n",
                   gv, r->hold.res.amp_se, hv, lab);
        }
    }
    return 0;
}

static int console(run *r, const opts *o)
{
    reader rd = {0};
    rd.fd = STDIN_FILENO;
    const char *where = "stdin";
    if (o->script) {
        FILE *fp = fopen(o->script, "r");
        if (!fp) {
            msg("--script %s: %s", o->script, strerror(errno));
            return 2;
        }
        rd.fd = dup(fileno(fp));
        fclose(fp);
        where = o->script;
    }
    int tty = isatty(rd.fd);
    int bad = 0, rc = 0, lineno = 0, marked = 0;
    char line[SHK_LINE_MAX + 8];
    if (tty)
        printf("shaker console: 'help' lists the commands\nshaker> "), fflush(stdout);
    for (;;) {
        if (got_signal)
            break;
        int k = read_line(&rd, line, sizeof line, r->sink.ops->realtime ? 50 : -1);
        if (k == 0) {
            tick(r);
            if (!r->sink.ops->active(r->sink.self)) {
                msg("the device stopped");
                rc = 1;
                break;
            }
            continue;
        }
        if (k == -2) {
            msg("%s: read error after line %d: %s (the rest is not run; ramping down)", where,
                lineno, strerror(errno));
            rc = 1;
            break;
        }
        if (k < 0)
            break;
        lineno++;
        shk_reply rep;
        dl_err err;
        if (shk_cmd_exec(&r->con, line, &rep, &err) != DL_OK) {
            bad++;
            if (!tty) {
                /* a script goes no further than its first bad line: what
                 * follows was written for a state that did not happen (a
                 * refused level, then a long wait at the old one) */
                msg("%s:%d: %s (nothing changed; the script stops here, ramping down)", where,
                    lineno, err.msg);
                break;
            }
            msg("%s:%d: %s (nothing changed)", where, lineno, err.msg);
        } else {
            if (r->hold.on && !r->hold.measure_only) {
                const char *w = line + strspn(line, " \t");
                if (strncmp(w, "gamma", 5) == 0 && isfinite(r->con.gamma_ratio))
                    hold_set_target(&r->hold, &r->ctl, r->con.gamma_ratio);
                else if (strncmp(w, "level", 5) == 0 && !r->hold.paused) {
                    r->hold.paused = 1;
                    msg("hold: paused, the level was set by hand ('gamma R' holds again)");
                }
            }
            if (rep.text[0])
                printf("%s\n", rep.text);
            if (r->hold.on && strncmp(line + strspn(line, " \t"), "status", 6) == 0) {
                char hf[256], hv[40];
                hold_log_fields(&r->hold, hf, sizeof hf);
                hold_log_tail(&r->hold, hv, sizeof hv);
                printf("hold: target %.6g; measured gamma/gamma_F,se,g,h2 %%,h3 %%,mode,sensor = "
                       "%s; h/v %s %%\n",
                       r->hold.loop.cfg.target, hf, hv);
            }
            if (rep.help)
                fputs(rep.help, stdout);
            fflush(stdout); /* before a wait: a watcher sees where the script is */
            log_row(r, line);
            if (rep.action == SHK_ACT_QUIT)
                break;
            if (rep.action == SHK_ACT_WAIT && advance(r, rep.wait_s)) {
                rc = 1;
                break;
            }
            if (rep.action == SHK_ACT_MARK) {
                if (!o->find_threshold) {
                    printf("mark: only in --find-threshold mode\n");
                } else {
                    rc = store_threshold(r, o->lab);
                    if (rc == 2 && tty) {
                        rc = 0; /* at the console: mark again once the level rises */
                    } else {
                        rc = rc ? 1 : 0;
                        marked = 1;
                        break;
                    }
                }
            }
        }
        tick(r);
        if (tty)
            printf("shaker> ");
        fflush(stdout);
    }
    if (rd.fd != STDIN_FILENO)
        close(rd.fd);
    if (o->find_threshold && !marked && rc == 0)
        printf("no mark: %s unchanged\n", o->lab);
    if (bad && rc == 0)
        rc = 1;
    return rc;
}

/* ---- main ---------------------------------------------------------------- */

static int parse(int argc, char **argv, opts *o)
{
    static const struct option lo[] = {
        {"device", required_argument, 0, 'd'},   {"wav", required_argument, 0, 'w'},
        {"lab", required_argument, 0, 'l'},      {"gamma", required_argument, 0, 'g'},
        {"level", required_argument, 0, 'L'},    {"frequency", required_argument, 0, 'f'},
        {"duration", required_argument, 0, 't'}, {"ramp", required_argument, 0, 'r'},
        {"max-level", required_argument, 0, 'm'}, {"rate", required_argument, 0, 'R'},
        {"strobe", no_argument, 0, 's'},         {"strobe-detune", required_argument, 0, 'D'},
        {"session", required_argument, 0, 'S'},  {"script", required_argument, 0, 'c'},
        {"find-threshold", no_argument, 0, 'T'}, {"list-devices", no_argument, 0, 'i'},
        {"hold", required_argument, 0, 'H'},    {"serial", required_argument, 0, 'P'},
        {"help", no_argument, 0, 'h'},           {"version", no_argument, 0, 'V'},
        {0, 0, 0, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
        switch (c) {
        case 'd': o->device = optarg; break;
        case 'w': o->wav = optarg; break;
        case 'l': o->lab = optarg; break;
        case 'g': o->gamma = optarg; break;
        case 'L': o->level = optarg; break;
        case 'f': o->frequency = optarg; break;
        case 't': o->duration = optarg; break;
        case 'r': o->ramp = optarg; break;
        case 'm': o->max_level = optarg; break;
        case 'R': o->rate = optarg; break;
        case 's': o->strobe = 1; break;
        case 'D': o->strobe_detune = optarg; break;
        case 'S': o->session = optarg; break;
        case 'c': o->script = optarg; break;
        case 'T': o->find_threshold = 1; break;
        case 'H': o->hold = optarg; break;
        case 'P': o->serial = optarg; break;
        case 'i': o->list = 1; break;
        case 'h': usage(stdout); return 0;
        case 'V': printf("shaker %s (%s)\n", DROPLAB_VERSION, DROPLAB_GIT); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind < argc) {
        msg("unexpected argument '%s' (shaker --help)", argv[optind]);
        return 2;
    }
    return -1;
}

/* --hold SOURCE: 1 for input[:CH] (*channel, 1-based), 2 for phyphox:URL
 * (*url the address after the colon); -1 with the reason printed. */
static int hold_source(const char *spec, int *channel, const char **url)
{
    if (strcmp(spec, "input") == 0) {
        *channel = 1;
        return 1;
    }
    if (strncmp(spec, "input:", 6) == 0) {
        double ch;
        if (dl_parse_double(spec + 6, &ch) != DL_OK || ch != floor(ch) || ch < 1 || ch > 64) {
            msg("--hold %s: the input channel must be a whole number from 1 to 64", spec);
            return -1;
        }
        *channel = (int)ch;
        return 1;
    }
    if (strncmp(spec, "phyphox:", 8) == 0) {
        char base[128];
        dl_err err;
        if (ppx_parse_url(spec, base, sizeof base, &err) != DL_OK) {
            msg("--hold %s", err.msg);
            return -1;
        }
        if (url)
            *url = spec + 8;
        return 2;
    }
    msg("--hold %s: the source must be input[:CHANNEL] (the sound card's input) or "
        "phyphox:http://ADDRESS:PORT (a phone running phyphox with remote access)",
        spec);
    return -1;
}

/* Opens the drive's output, and with --hold its sensor and the loop. */
static dl_status open_output(run *r, const opts *o, dl_err *err)
{
    if (o->wav)
        return sink_wav_open(&r->sink, o->wav, &r->ctl, r->channels, err);
    if (!o->hold)
        return sink_pa_open(&r->sink, o->device, &r->ctl, r->channels, err);
    int ch = 0;
    const char *url = NULL;
    int kind = hold_source(o->hold, &ch, &url);
    shaker_sensor sensor = {0};
    dl_status st;
    if (kind == 1) {
        st = sink_pa_open_duplex(&r->sink, o->device, &r->ctl, r->channels, ch,
                                 r->p.g_per_full_scale, &sensor, err);
    } else {
        /* the phone first: one that does not answer costs no stream */
        st = ppx_sensor_open(o->hold, r->p.gravity_mm_s2 / 1000.0, &sensor, err);
        if (st == DL_OK) {
            st = sink_pa_open(&r->sink, o->device, &r->ctl, r->channels, err);
            if (st != DL_OK)
                sensor.ops->close(sensor.self);
        }
    }
    if (st != DL_OK)
        return st;
    double target = isfinite(r->con.gamma_ratio) ? r->con.gamma_ratio : r->p.gamma_ratio;
    st = hold_init(&r->hold, &r->p, target, o->find_threshold, sensor, r->rate, err);
    if (st == DL_OK)
        st = shk_ctl_set_trim_ramp(&r->ctl, HOLD_UPDATE_S, err);
    if (st != DL_OK) {
        hold_close(&r->hold);
        r->sink.ops->abort(r->sink.self);
        return st;
    }
    /* a far target (a new 'gamma') is approached at the ramp's own rate */
    r->hold.loop.cfg.slew_per_s = r->p.max_level / atomic_load(&r->ctl.ramp_s);
    return DL_OK;
}

/* The parameters the run drives with: the lab file's (the defaults
 * without one, or for a threshold finding that will write it), the limit
 * lowered by --max-level, --frequency.  0, else the exit status. */
static int load_params(run *r, const opts *o)
{
    dl_err err;
    dl_params_default(&r->p);
    if (o->lab && !(o->find_threshold && access(o->lab, F_OK) != 0) &&
        dl_lab_load(o->lab, &r->p, &err) != DL_OK) {
        msg("%s", err.msg);
        return 2;
    }
    if (o->max_level) {
        /* the lab file's limit is the bench's own: the command line may only
         * lower it */
        double lab_max = r->p.max_level, m;
        if (dl_params_set(&r->p, "shaker", "max_level", o->max_level, "--max-level: ", &err)) {
            msg("%s", err.msg);
            return 2;
        }
        m = r->p.max_level;
        if (m > lab_max) {
            msg("--max-level: %g is above the lab file's [shaker] max_level = %g: it may only "
                "be lowered here (allowed 0 to %g)",
                m, lab_max, lab_max);
            return 2;
        }
    }
    if (o->frequency && dl_params_set(&r->p, "bath", "frequency_hz", o->frequency,
                                      "--frequency: ", &err) != DL_OK) {
        msg("%s", err.msg);
        return 2;
    }
    return 0;
}

/* The options' combination (one output, one way to give the level, what
 * --hold needs), then --gamma and --level into the parameters (the session
 * log's header describes the drive), then what each mode needs.  0, else
 * the exit status. */
static int check_options(run *r, const opts *o)
{
    dl_err err;
    if (!o->device == !o->wav) {
        msg(o->device ? "give either --device or --wav, not both"
                      : "give --device NAME (shaker --list-devices) or --wav FILE: "
                        "the shaker never plays on a default device");
        return 2;
    }
    if (o->gamma && o->level) {
        msg("give either --gamma or --level, not both");
        return 2;
    }
    if (o->hold) {
        int ch;
        if (hold_source(o->hold, &ch, NULL) < 0)
            return 2;
        if (!o->device) {
            msg("--hold needs --device: the sensor is read while the drive plays (a WAV "
                "file has no bath to measure)");
            return 2;
        }
        if (o->level && !o->find_threshold) {
            msg("--hold holds gamma/gamma_F: give --gamma R, not --level");
            return 2;
        }
    }
    if (!o->find_threshold) {
        char warn[256];
        if (shk_calibration_warning(&r->p, warn, sizeof warn))
            msg("warning: %s", warn);
    }
    /* as droplab simulate --gamma does: the parameters (and so the headers
     * of the session log) describe the experiment driven */
    if (o->gamma && dl_params_set(&r->p, "bath", "gamma_ratio", o->gamma, "--gamma: ", &err)) {
        msg("%s", err.msg);
        return 2;
    }
    if (o->level) {
        const dl_field *gf = dl_field_find("bath", "gamma_ratio");
        double l, g = NAN; /* a malformed --level is refused below */
        if (dl_parse_double(o->level, &l) == DL_OK)
            g = dl_drive_gamma_ratio(&r->p, l);
        if (g >= gf->min && g <= gf->max)
            r->p.gamma_ratio = g;
        else if (o->session && dl_parse_double(o->level, &l) == DL_OK)
            /* the log's header would otherwise claim the lab's gamma for a
             * level that is not it */
            msg("warning: --level %s: %s; the session log's # bath.gamma_ratio = %g is the lab "
                "file's, not this level's",
                o->level,
                isnan(g) ? "gamma/gamma_F unknown without a calibration"
                        : "gamma/gamma_F outside the parameters' range",
                r->p.gamma_ratio);
    }
    if (o->find_threshold && (o->duration || !o->lab)) {
        msg("--find-threshold needs --lab FILE (where the threshold is stored) and takes "
            "no --duration");
        return 2;
    }
    if (o->duration && o->script) {
        msg("give either --duration (a timed run) or --script FILE (console commands), not "
            "both");
        return 2;
    }
    if (o->script) {
        /* before any output is opened: a folder or an unreadable file is
         * refused, not played as an empty script */
        FILE *fp = fopen(o->script, "r");
        struct stat sb;
        if (!fp || fstat(fileno(fp), &sb) != 0 || S_ISDIR(sb.st_mode)) {
            msg("--script %s: %s", o->script,
                fp ? (S_ISDIR(sb.st_mode) ? "is a folder, not a script" : strerror(errno))
                   : strerror(errno));
            if (fp)
                fclose(fp);
            return 2;
        }
        fclose(fp);
    }
    if (o->duration && !o->gamma && !o->level) {
        msg("--duration needs --gamma R or --level L");
        return 2;
    }
    if (o->strobe && o->strobe_detune) {
        msg("give either --strobe (f/2) or --strobe-detune D, not both");
        return 2;
    }
    return 0;
}

/* The control block and the console from the checked options: rate, ramp,
 * limit, strobe, the first level, and the mode (a timed run's end, a
 * threshold finding's sweep).  0, else the exit status. */
static int setup_control(run *r, const opts *o, double *duration)
{
    dl_err err;
    r->rate = DEFAULT_RATE_HZ;
    if (o->rate && number("--rate", o->rate, SHK_RATE_MIN_HZ, SHK_RATE_MAX_HZ, &r->rate))
        return 2;
    if (r->rate != floor(r->rate)) {
        /* a WAV header and a sound card take whole rates: 8000.5 would be
         * rendered at one rate and labelled with another */
        msg("--rate: %s is not a whole number of Hz", o->rate);
        return 2;
    }
    double ramp = o->find_threshold ? DEFAULT_SWEEP_S : DEFAULT_RAMP_S;
    if (o->ramp && number("--ramp", o->ramp, SHK_RAMP_MIN_S, SHK_RAMP_MAX_S, &ramp))
        return 2;
    double max_level = r->p.max_level;
    if (!(max_level > 0.0)) {
        msg("[shaker] max_level = 0: the shaker may not drive at all");
        return 2;
    }
    if (shk_ctl_init(&r->ctl, r->rate, r->p.frequency_hz, max_level, ramp, &err) != DL_OK) {
        msg("%s", err.msg);
        return 2;
    }
    shk_console_init(&r->con, &r->ctl, &r->p);
    r->con.enter_marks = o->find_threshold;
    r->sweep = o->find_threshold;
    r->channels = (o->strobe || o->strobe_detune) ? 2 : 1;
    r->con.channels = r->channels;
    const double strobe_level = fmin(STROBE_LEVEL, max_level);
    if (o->strobe && shk_ctl_set_strobe(&r->ctl, SHK_STROBE_HALF, 0.0, strobe_level, &err)) {
        msg("--strobe: %s", err.msg);
        return 2;
    }
    if (o->strobe_detune) {
        double d;
        if (number("--strobe-detune", o->strobe_detune, 1e-6, 1000.0, &d))
            return 2;
        if (shk_ctl_set_strobe(&r->ctl, SHK_STROBE_DETUNE, d, strobe_level, &err)) {
            msg("--strobe-detune: %s", err.msg);
            return 2;
        }
    }
    char line[128];
    shk_reply rep;
    if (o->gamma || o->level) {
        snprintf(line, sizeof line, "%s %s", o->gamma ? "gamma" : "level",
                 o->gamma ? o->gamma : o->level);
        if (shk_cmd_exec(&r->con, line, &rep, &err) != DL_OK) {
            msg("--%s", err.msg);
            return 2;
        }
    }
    *duration = 0.0;
    if (o->duration) {
        if (number("--duration", o->duration, 2.0 * ramp, 86400.0, duration)) {
            msg("(the duration includes the ramp up and the ramp down of %g s each)", ramp);
            return 2;
        }
        /* the ramp down starts a ramp before the end: the tone lasts the
         * duration, ramps included, to the frame */
        shk_ctl_stop_after(&r->ctl, (uint64_t)llround((*duration - ramp) * r->rate));
    }
    if (o->find_threshold) {
        /* the sweep: one ramp to max_level lasting --ramp, from 0 or from
         * the --gamma/--level given (reached first in DEFAULT_RAMP_S) */
        double from = atomic_load(&r->ctl.target_level);
        if (from >= max_level) {
            msg("--find-threshold: the start level %g is not below the max level %g", from,
                max_level);
            return 2;
        }
        if (from > 0.0) {
            r->sweep_pending = 1;
            r->sweep_ramp_s = ramp;
            shk_ctl_set_ramp(&r->ctl, ramp < DEFAULT_RAMP_S ? ramp : DEFAULT_RAMP_S, &err);
        } else if (shk_ctl_set_level(&r->ctl, max_level, &err) != DL_OK) {
            msg("%s", err.msg);
            return 2;
        }
        printf("threshold finding: level %g -> %g over %g s; press Enter (or type 'mark') "
               "when Faraday waves appear, 'quit' to give up\n",
               from, max_level, ramp);
    }
    return 0;
}

/* Checks the options' combination and fills the run; 0 on success, else
 * the exit status. */
static int configure(run *r, const opts *o, double *duration)
{
    int rc = load_params(r, o);
    if (!rc)
        rc = check_options(r, o);
    if (!rc)
        rc = setup_control(r, o, duration);
    return rc;
}

/* --serial PORT: the board renders the drive; the host sends the lab
 * file's calibration and limit, then the commands (serial_link.c). */
static int serial_main(const opts *o)
{
    if (o->device || o->wav || o->rate || o->strobe || o->strobe_detune || o->session ||
        o->find_threshold || o->hold) {
        msg("--serial drives a shaker board: --device, --wav, --rate, --strobe, "
            "--strobe-detune, --session, --find-threshold and --hold are not for it");
        return 2;
    }
    if ((o->gamma && o->level) || (o->duration && o->script) ||
        (o->duration && !o->gamma && !o->level)) {
        msg("--serial: give --gamma or --level (not both); --duration needs one of them and "
            "takes no --script");
        return 2;
    }
    dl_params p;
    dl_err err;
    double v;
    dl_params_default(&p);
    if (o->lab && dl_lab_load(o->lab, &p, &err) != DL_OK) {
        msg("%s", err.msg);
        return 2;
    }
    if (o->max_level) {
        double lab_max = p.max_level;
        if (dl_params_set(&p, "shaker", "max_level", o->max_level, "--max-level: ", &err)) {
            msg("%s", err.msg);
            return 2;
        }
        if (p.max_level > lab_max) {
            msg("--max-level: %g is above the lab file's [shaker] max_level = %g: it may only "
                "be lowered here",
                p.max_level, lab_max);
            return 2;
        }
    }
    if (o->frequency &&
        dl_params_set(&p, "bath", "frequency_hz", o->frequency, "--frequency: ", &err)) {
        msg("%s", err.msg);
        return 2;
    }
    if ((o->ramp && number("--ramp", o->ramp, SHK_RAMP_MIN_S, SHK_RAMP_MAX_S, &v)) ||
        (o->duration && number("--duration", o->duration, 0.1, 86400.0, &v)))
        return 2;
    shk_serial_opts so = {o->gamma, o->level, o->ramp, o->duration, o->script};
    return shk_serial_run(o->serial, &p, &so);
}

int main(int argc, char **argv)
{
    /* No setlocale(): '.' decimal points in every number read or written. */
    opts o = {0};
    int rc = parse(argc, argv, &o);
    if (rc >= 0)
        return rc;
    dl_err err;
    if (o.list) {
        if (sink_pa_list(stdout, &err) != DL_OK) {
            msg("%s", err.msg);
            return 1;
        }
        return 0;
    }
    if (o.serial)
        return serial_main(&o);
    static run r; /* large (the console's parameter copy): not on the stack */
    double duration;
    rc = configure(&r, &o, &duration);
    if (rc)
        return rc;
    r.last_state = -1;
    say_run = &r;

    /* the project's one cleanup handler for every terminating signal (its
     * temporaries removed), then the shaker's own on the three it answers
     * with a ramp down: the outputs are then committed at the ramped end */
    dl_out_cleanup_on_signals();
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    /* one handler at a time: the counter's ++ is not interrupted by another */
    sigemptyset(&sa.sa_mask);
    sigaddset(&sa.sa_mask, SIGINT);
    sigaddset(&sa.sa_mask, SIGTERM);
    sigaddset(&sa.sa_mask, SIGHUP);
    sa.sa_flags = 0; /* no SA_RESTART: a signal interrupts a waiting poll() */
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    /* a closed terminal or ssh session: ramp down like SIGTERM */
    sigaction(SIGHUP, &sa, NULL);
    /* a closed stdout pipe must not kill the process mid-tone: the write
     * fails (EPIPE) and the run goes on to its ramped end */
    signal(SIGPIPE, SIG_IGN);

    if (o.session) {
        if (dl_out_open(&r.log, o.session, &err) != DL_OK) {
            msg("--session: %s", err.msg);
            return 2;
        }
        r.logging = 1;
        dl_write_header(r.log.fp, "shaker session log", &r.p);
        fprintf(r.log.fp, "# rate_hz = %.0f, ramp_s = %g, max_level = %g full scale, device = %s\n",
                r.rate, atomic_load(&r.ctl.ramp_s), atomic_load(&r.ctl.max_level),
                o.device ? o.device : o.wav);
        if (o.hold)
            fprintf(r.log.fp,
                    "# hold = %s: measured_* from the sensor's lock-in, gamma_F = %g g (%s); "
                    "hold = open|hold|frozen|down|measure|paused, sensor = its state; "
                    "h_over_v_pct = the horizontal fundamental over the vertical, %% (- for a "
                    "one-axis sensor)\n",
                    o.hold, r.p.threshold_measured_g > 0 ? r.p.threshold_measured_g : r.p.threshold_g,
                    r.p.threshold_measured_g > 0 ? "[sensor] threshold_measured_g"
                                                 : "[bath] threshold_g");
        fprintf(r.log.fp,
                "t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,%s"
                "event%s\n",
                o.hold ? HOLD_LOG_COLUMNS "," : "", o.hold ? "," HOLD_LOG_TAIL_COLUMNS : "");
    }
    /* a timed run or a sweep starts before the stream opens: no lead-in */
    if (o.duration || o.find_threshold) {
        if (shk_ctl_start(&r.ctl, &err) != DL_OK) {
            msg("%s", err.msg);
            if (r.logging)
                dl_out_abort(&r.log);
            return 2;
        }
    }
    dl_status st = open_output(&r, &o, &err);
    if (st != DL_OK) {
        msg("%s", err.msg);
        if (r.logging)
            dl_out_abort(&r.log);
        return st == DL_EINVAL ? 2 : 1;
    }
    if (o.duration) {
        /* ends by frame count: stop_after, then the ramp down, then the
         * sink completes (paComplete on a device) */
        r.sink.ops->finish_on_stop(r.sink.self);
        rc = advance(&r, duration + 1.0);
        if (!rc && got_signal)
            rc = drain(&r);
    } else {
        rc = console(&r, &o);
        if (drain(&r) && !rc)
            rc = 1;
    }
    shk_status s;
    shk_ctl_status(&r.ctl, &s);
    if (!s.silent && s.state != SHK_IDLE) {
        msg("the signal is not silent at the end (state %s, level %g): aborting",
            shk_state_name(s.state), s.level);
        rc = 1;
    }
    /* an underflow is a device error; an estop or a second signal was
     * asked for (and ramped down): reported, not an error */
    if (r.faulted) {
        msg("ended in the fault state (audio underflow)");
        if (!rc)
            rc = 1;
    } else if (s.state == SHK_FAULT) {
        msg("ended in the fault state (%s), ramped down to silence",
            r.signals_seen > 1 ? "second signal" : "estop");
    }
    if (got_signal && (s.silent || s.state == SHK_IDLE))
        msg("stopped by a signal after %.3f s: ramped down to silence", s.time_s);
    log_row(&r, "end");
    if (r.hold.on && r.hold.loop.mode == SHK_LOOP_DOWN) {
        msg("ended: the hold ramped down the drive (sensor %s: %s)",
            shk_sense_name(r.hold.loop.reason), shk_sense_text(r.hold.loop.reason));
        if (!rc)
            rc = 1;
    }
    if (r.hold.on) {
        char sum[256];
        hold_summary(&r.hold, sum, sizeof sum);
        msg("%s", sum);
        if (r.logging)
            fprintf(r.log.fp, "# %s\n", sum);
        hold_close(&r.hold);
    }
    meta(&r, &o);
    /* an unsafe end: abort (a device may not answer a stop; a file would
     * hold a signal that does not end in silence) */
    if (rc == 1 && !s.silent && s.state != SHK_IDLE) {
        r.sink.ops->abort(r.sink.self);
    } else if (r.sink.ops->close(r.sink.self, &err) != DL_OK) {
        msg("%s", err.msg);
        rc = 1;
    }
    if (r.logging && dl_out_commit(&r.log, &err) != DL_OK) {
        msg("--session: %s", err.msg);
        rc = 1;
    }
    if (s.limit_hits)
        msg("note: the limiter clipped %llu samples (the max level was lowered mid-ramp)",
            (unsigned long long)s.limit_hits);
    return rc;
}
