/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The shaker firmware: firmware/core's signal path and console on a
 * microcontroller.  One loop, no RTOS:
 *  - when the DAC has finished half of the audio ring, that half is
 *    rendered (shk_device_block, 128 frames) and converted to 24 bits;
 *  - console lines (USART1, or under QEMU a script read through
 *    semihosting) are executed between renders.  A `wait S` holds the
 *    lines after it until S seconds of frames have been rendered, and a
 *    held line runs at exactly its frame (the render is split there), so
 *    a script gives the host generator's samples, frame for frame;
 *  - the board refuses any level above its compiled limit
 *    (SHK_MCU_MAX_LEVEL), whatever the lab line says.
 * Replies: link.h. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "board.h"
#include "dl_params.h"
#include "hold.h"
#include "hold_board.h"
#include "link.h"
#include "semihost.h"
#include "shk_cmd.h"
#include "shk_core.h"

/* The largest level this board ever sends to its amplifier, fraction of
 * the DAC's full scale; a build for another amplifier sets its own. */
#ifndef SHK_MCU_MAX_LEVEL
#define SHK_MCU_MAX_LEVEL 0.5
#endif
#define DEFAULT_RAMP_S 2.0
#define RATE ((double)AUDIO_RATE_HZ)
/* A reply never needs more than this: a line is taken only when the
 * console's transmit ring has this much room (the flood's back-pressure). */
#define REPLY_MAX 600u

static board_info info;
static shk_ctl ctl;
static shk_dsp dsp;
static shk_console con;
static float fbuf[AUDIO_HALF * 2u];

/* console input */
static char line[SHK_LINK_LINE_MAX + 2];
static size_t line_len;
static int line_long, line_lost;
static uint64_t due;          /* frame before which no further line runs (a wait) */
static unsigned breaks_seen;
static uint64_t underflows_seen;
static int last_state = SHK_IDLE;
/* under emulation: a script from the host (semihosting) */
static int script_fd = -1;
static char sbuf[128];
static size_t s_len, s_pos;
static int s_eof;
static int quitting, exit_code;
static unsigned long lines_done, lines_refused;
/* the closed loop (firmware/hold.c on the board's accelerometer) */
static hold hb;
static int hold_on;
static uint64_t hold_tick;
#define HOLD_EVERY 2400u /* frames between two hold steps: 20 Hz */

extern volatile unsigned board_breaks; /* stm32f4.c: 0x03 bytes received */

static void say(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void say(const char *fmt, ...)
{
    char buf[REPLY_MAX];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(buf, sizeof buf - 2, fmt, ap);
    va_end(ap);
    if (n < 0)
        return;
    if ((size_t)n > sizeof buf - 3)
        n = (int)sizeof buf - 3;
    buf[n++] = '\r';
    buf[n++] = '\n';
    (void)board_tx(buf, (unsigned)n);
}

static void new_session(const dl_params *p, double ramp_s)
{
    dl_err err;
    /* shk_ctl_init validates; the values come from the registry's ranges */
    (void)shk_ctl_init(&ctl, RATE, p->frequency_hz, p->max_level, ramp_s, &err);
    shk_dsp_init(&dsp);
    shk_console_init(&con, &ctl, p);
    con.channels = 2;
    due = 0;
    last_state = SHK_IDLE;
    underflows_seen = 0;
}

/* ---- the machine-readable status line -------------------------------------- */

static void status_line(char *buf, size_t n)
{
    shk_status s;
    shk_ctl_status(&ctl, &s);
    snprintf(buf, n,
             "status state=%s level=%.9g target=%.9g max=%.9g board_max=%.9g gamma=%.6g "
             "requested=%.6g f=%.9g ramp=%.6g t=%.6f frames=%llu limiter=%llu underflows=%llu "
             "fault=%d silent=%d strobe=%s accel=%s emulated=%d hold=%s measured=%.6g",
             shk_state_name(s.state), s.level, s.target_level, s.max_level,
             SHK_MCU_MAX_LEVEL, dl_drive_gamma_ratio(&con.params, s.level), con.gamma_ratio,
             s.frequency_hz, s.ramp_s, s.time_s, (unsigned long long)s.frames,
             (unsigned long long)s.limit_hits, (unsigned long long)s.underflows, s.fault,
             s.silent,
             s.strobe == SHK_STROBE_HALF ? "half" : s.strobe == SHK_STROBE_DETUNE ? "detune" : "off",
             info.accel ? "adxl345" : "none", info.emulated,
             !hold_on ? "off" : hb.paused ? "paused" : shk_loop_mode_name(hb.loop.mode),
             hold_on && hb.res_ok ? hb.res.amp / hb.gamma_F_g : (double)NAN);
}

/* ---- commands ---------------------------------------------------------------- */

static void lab_line(const char *l)
{
    dl_params p;
    dl_err err;
    uint32_t crc;
    if (shk_link_lab_parse(l, &p, &crc, &err) != DL_OK) {
        say("error: %s", err.msg);
        lines_refused++;
        return;
    }
    if (p.max_level > SHK_MCU_MAX_LEVEL) {
        say("error: lab: max_level %.9g is above this board's limit %.9g (compiled in): "
            "refused, nothing changed",
            p.max_level, SHK_MCU_MAX_LEVEL);
        lines_refused++;
        return;
    }
    if (!(p.max_level > 0.0)) {
        say("error: lab: max_level 0: the shaker may not drive at all");
        lines_refused++;
        return;
    }
    if (!dsp.silent) {
        say("error: lab: not while the drive sounds ('stop' first): nothing changed");
        lines_refused++;
        return;
    }
    new_session(&p, atomic_load(&ctl.ramp_s));
    say("ok lab crc=%08lx max_level=%.9g level_at_threshold=%.9g frequency_hz=%.9g: new "
        "session, t = 0",
        (unsigned long)crc, p.max_level, p.level_at_threshold, p.frequency_hz);
}

/* The board's clock is its sample clock (firmware/hold.c asks for it). */
double dl_clock_s(int cpu);
double dl_clock_s(int cpu)
{
    (void)cpu;
    return (double)dsp.frames / RATE;
}

static void say_event(const char *l) { say("event %s", l); }

static void hold_line(const char *arg)
{
    dl_err err;
    if (strcmp(arg, "off") == 0) {
        if (hold_on)
            hold_close(&hb);
        hold_on = 0;
        say("ok hold off: open loop");
        return;
    }
    if (strcmp(arg, "on") != 0) {
        say("error: hold: '%s' is neither on nor off", arg);
        lines_refused++;
        return;
    }
    shaker_sensor s;
    if (hold_board_sensor(info.emulated, info.accel, &s) != 0) {
        say("error: hold: no accelerometer answered on I2C1 (an ADXL345 at 0x53)");
        lines_refused++;
        return;
    }
    double target = isnan(con.gamma_ratio) ? 1.0 : con.gamma_ratio;
    if (hold_init(&hb, &con.params, target, 0, s, RATE, &err) != DL_OK) {
        say("error: hold: %s", err.msg);
        lines_refused++;
        return;
    }
    hold_on = 1;
    hold_tick = dsp.frames;
    sensor_info si;
    s.ops->info(s.self, &si);
    say("ok hold on: %s at %g Hz, holding gamma/gamma_F %.6g", si.name, si.rate_hz, target);
}

static void exec_line(void)
{
    line[line_len] = '\0';
    lines_done++;
    if (line_lost) {
        say("error: input overrun: bytes of this line were lost (send one line at a time, "
            "waiting for each reply); nothing changed");
        lines_refused++;
        return;
    }
    if (line_long || line_len > SHK_LINK_LINE_MAX) {
        say("error: line too long: at most %d characters; nothing changed", SHK_LINE_MAX);
        lines_refused++;
        return;
    }
    if (strncmp(line, "lab ", 4) == 0) {
        if (hold_on)
            hold_close(&hb);
        hold_on = 0; /* a new session: the loop is set up again */
        lab_line(line);
        return;
    }
    if (strncmp(line, "hold ", 5) == 0) {
        hold_line(line + 5);
        return;
    }
    shk_reply rep;
    dl_err err;
    if (shk_cmd_exec(&con, line, &rep, &err) != DL_OK) {
        say("error: %s", err.msg);
        lines_refused++;
        if (script_fd >= 0) {
            /* as the host's --script: no further than the first bad line */
            quitting = 1;
            exit_code = 1;
            shk_ctl_stop(&ctl);
        }
        return;
    }
    const char *p = line;
    while (*p == ' ' || *p == '\t')
        p++;
    if (hold_on && strncmp(p, "gamma", 5) == 0)
        hold_set_target(&hb, &ctl, con.gamma_ratio);
    else if (hold_on && strncmp(p, "level", 5) == 0)
        hb.paused = 1; /* a level by hand: open loop until the next gamma */
    if (strncmp(p, "status", 6) == 0) {
        char st[REPLY_MAX - 8];
        status_line(st, sizeof st);
        say("ok %s", st);
        return;
    }
    if (rep.help) {
        /* one line: the host's 1.2 kB help would overrun the transmit
         * ring at 115200 baud (firmware/README.md has the long form) */
        say("ok commands: gamma R, level L, frequency HZ, ramp S, strobe off|half|D, start, "
            "stop, estop, reset, wait S, mark, status, help, quit; board: lab ... crc=X, "
            "hold on|off; a 0x03 byte is a break");
        return;
    }
    switch (rep.action) {
    case SHK_ACT_WAIT:
        due = dsp.frames + (uint64_t)llround(rep.wait_s * RATE);
        break;
    case SHK_ACT_QUIT:
        shk_ctl_stop(&ctl);
        /* a board has no program to end: quit is a stop; under QEMU it
         * ends the emulation once silent */
        quitting = info.emulated;
        say("ok quit: ramping down");
        return;
    case SHK_ACT_MARK:
        say("ok mark t=%.6f level=%.9g", (double)dsp.frames / RATE, dsp.level);
        return;
    default:
        break;
    }
    if (rep.text[0])
        say("ok %s", rep.text);
    else
        say("ok");
}

/* ---- console input ----------------------------------------------------------- */

static int script_byte(uint8_t *c)
{
    if (s_pos == s_len) {
        if (s_eof)
            return 0;
        size_t left = sh_read(script_fd, sbuf, sizeof sbuf);
        s_len = sizeof sbuf - left;
        s_pos = 0;
        if (s_len == 0) {
            s_eof = 1;
            return 0;
        }
    }
    *c = (uint8_t)sbuf[s_pos++];
    return 1;
}

/* Assembles one line; 1 when complete (also an over-long one, flagged). */
static int take_line(void)
{
    uint8_t c;
    for (;;) {
        int got = script_fd >= 0 ? script_byte(&c) : board_rx(&c);
        if (!got) {
            if (script_fd >= 0 && s_eof && line_len > 0)
                return 1; /* a last line without a newline */
            return 0;
        }
        if (board_rx_overrun())
            line_lost = 1;
        if (c == SHK_LINK_BREAK)
            continue; /* counted by the receive interrupt */
        if (c == '\n' || c == '\r') {
            if (line_len == 0 && !line_long && !line_lost)
                continue; /* "\r\n", empty lines: nothing to do */
            return 1;
        }
        if (c == '\0')
            c = '?'; /* a NUL would hide the rest of the line from the parser */
        if (line_len < SHK_LINK_LINE_MAX)
            line[line_len++] = (char)c;
        else
            line_long = 1;
    }
}

/* Runs up to `max` of the lines that may run now: none while a wait holds
 * them or the transmit ring could not take the reply.  The main loop runs
 * one at a time, looking at the audio between two: a flood of lines (a
 * status costs ~0.1 ms of soft-float formatting) must never starve the
 * render (it did: an underflow, then the fault ramp). */
static void console_pump(int max)
{
    while (max-- > 0 && !quitting && dsp.frames >= due && board_tx_room() >= REPLY_MAX) {
        if (!take_line())
            break;
        exec_line();
        line_len = 0;
        line_long = line_lost = 0;
    }
    if (script_fd >= 0 && s_eof && line_len == 0 && !quitting && dsp.frames >= due) {
        quitting = 1; /* the end of the script: ramp down, as the host does */
        shk_ctl_stop(&ctl);
    }
}

/* A break (0x03 from the host's Ctrl-C): ramp down now, drop what is
 * held; a second one: the 50 ms fault ramp. */
static void see_breaks(void)
{
    unsigned b = board_breaks;
    if (b == breaks_seen)
        return;
    int second = breaks_seen > 0 || b - breaks_seen > 1;
    breaks_seen = b;
    /* the input not yet run is dropped: whoever sent it gets an answer */
    unsigned dropped = 0;
    uint8_t c;
    while (board_rx(&c))
        dropped++;
    if (line_len > 0 || dsp.frames < due || dropped > 0)
        say("error: break: the input not yet run (a line held by a wait, %u bytes) was dropped",
            dropped);
    due = dsp.frames;
    line_len = 0;
    line_long = line_lost = 0;
    if (second) {
        shk_ctl_fault(&ctl);
        say("event break: fault, ramping down in %g s ('reset' to clear)", SHK_RAMP_MIN_S);
    } else {
        shk_ctl_signal(&ctl);
        say("event break: ramping down (at most %g s)", SHK_SIGNAL_RAMP_S);
    }
}

/* ---- audio ------------------------------------------------------------------- */

/* float to the DAC's 24 bits as libsndfile writes the host's 24-bit WAV
 * (shaker --wav, clipping on): x * 2^31 (exact in float) rounded, then
 * the top 24 bits, i.e. floor(x * 2^23).  |x| <= DL_LEVEL_CEILING < 1:
 * no overflow, no clipping needed. */
static int32_t to_24(float x) { return (int32_t)lrintf(x * 2147483648.0f) >> 8; }

static void fill(int half, int late)
{
    size_t done = 0;
    while (done < AUDIO_HALF) {
        size_t n = AUDIO_HALF - done;
        if (dsp.frames < due && due - dsp.frames < n)
            n = (size_t)(due - dsp.frames);
        const uint64_t first = dsp.frames;
        (void)shk_device_block(&ctl, &dsp, fbuf + 2u * done, n, 2, late, 0);
        late = 0;
        if (hold_on)
            hold_board_drive(fbuf + 2u * done, n, 2, first);
        done += n;
        /* the lines due at this very frame (a script's, all of them; from
         * the USART a few: a flood waits for the main loop) */
        if (dsp.frames >= due)
            console_pump(script_fd >= 0 ? 1 << 30 : 4);
    }
    uint16_t *w = board_audio + (size_t)half * AUDIO_HALF * 4u;
    for (size_t i = 0; i < AUDIO_HALF * 2u; i++) {
        uint32_t v = (uint32_t)to_24(fbuf[i]) << 8;
        w[2 * i] = (uint16_t)(v >> 16);
        w[2 * i + 1] = (uint16_t)v;
    }
}

static void report(void)
{
    shk_status s;
    shk_ctl_status(&ctl, &s);
    if (s.underflows != underflows_seen) {
        underflows_seen = s.underflows;
        say("event underflow: the render was late (%llu so far): fault, ramping down in %g s",
            (unsigned long long)s.underflows, SHK_RAMP_MIN_S);
    }
    if ((int)s.state != last_state) {
        last_state = (int)s.state;
        say("event state %s t=%.6f", shk_state_name(s.state), s.time_s);
    }
}

/* ---- under QEMU: the semihosting command line -------------------------------- */

static void emulated_setup(void)
{
    static char cmd[256];
    uintptr_t a[2] = {(uintptr_t)cmd, sizeof cmd - 1};
    if (sh_call(0x15u /* SYS_GET_CMDLINE */, a) != 0)
        return;
    cmd[sizeof cmd - 1] = '\0';
    for (char *t = strtok(cmd, " "); t; t = strtok(NULL, " ")) {
        if (strncmp(t, "script=", 7) == 0) {
            script_fd = sh_open(t + 7, strlen(t + 7), SH_MODE_RB);
            if (script_fd < 0) {
                sh_puts("shaker-mcu: cannot open the script\n");
                board_exit(2);
            }
        } else if (strncmp(t, "tick=", 5) == 0) {
            if (board_audio_tick((unsigned)strtoul(t + 5, NULL, 10)) != 0) {
                sh_puts("shaker-mcu: tick=N: N must divide 128\n");
                board_exit(2);
            }
        } else if (strncmp(t, "capture=", 8) == 0) {
            if (board_audio_capture(t + 8) != 0) {
                sh_puts("shaker-mcu: cannot open the capture file\n");
                board_exit(2);
            }
        }
    }
}

static void finish(void)
{
    /* one more ring of silence reaches the DAC (and the capture) */
    for (int k = 0; k < 2;) {
        int late, h = board_audio_free_half(&late);
        if (h >= 0) {
            fill(h, late);
            k++;
        } else {
            board_idle();
        }
    }
    board_audio_capture_close();
    say("event end lines=%lu refused=%lu frames=%llu", lines_done, lines_refused,
        (unsigned long long)dsp.frames);
    while (board_tx_room() < 1024u)
        board_tx_poll();
    board_exit(exit_code);
}

int main(void)
{
    board_init(&info);
    dl_params p;
    dl_params_default(&p);
    p.max_level = fmin(p.max_level, SHK_MCU_MAX_LEVEL);
    new_session(&p, DEFAULT_RAMP_S);
    if (info.emulated)
        emulated_setup();
    say("event boot shaker-mcu %s board=%s rate=%u board_max=%.9g clock=%luHz%s emulated=%d "
        "accel=%s",
        DROPLAB_VERSION, board_cfg.name, AUDIO_RATE_HZ, SHK_MCU_MAX_LEVEL,
        (unsigned long)info.sysclk_hz, info.clock_ok ? "" : "(HSI: no crystal or PLL)",
        info.emulated, info.accel ? "adxl345" : "none");
    /* the lines of frame 0, then both halves rendered before the DAC starts */
    console_pump(1 << 30);
    fill(0, 0);
    fill(1, 0);
    board_audio_start();
    for (;;) {
        int late, h = board_audio_free_half(&late);
        if (h >= 0) {
            fill(h, late);
            continue;
        }
        board_tx_poll();
        see_breaks();
        console_pump(1);
        if (hold_on && dsp.frames - hold_tick >= HOLD_EVERY) {
            hold_tick = dsp.frames;
            (void)hold_step(&hb, &ctl, say_event);
        }
        report();
        if (quitting && dsp.silent && info.emulated)
            finish();
        board_idle();
    }
}
