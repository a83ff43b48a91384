/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "live_follow.h"

#include <errno.h>
#include <fcntl.h>
#include <glob.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dl_params.h"

static const char header[] =
    "t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,event";
/* shaker --hold adds its measurement's seven columns before the event */
static const char header_hold[] =
    "t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,"
    "measured_gamma_over_gammaF,measured_se,measured_g,harmonic2_pct,harmonic3_pct,hold,sensor,"
    "event";
/* and, since it logs the horizontal/vertical ratio, one column after it */
static const char header_hold_hv[] =
    "t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,"
    "measured_gamma_over_gammaF,measured_se,measured_g,harmonic2_pct,harmonic3_pct,hold,sensor,"
    "event,h_over_v_pct";
#define HOLD_FIELDS 7

void live_follow_init(live_follow *fw, const char *path)
{
    memset(fw, 0, sizeof *fw);
    snprintf(fw->path, sizeof fw->path, "%s", path);
    fw->gamma = fw->f_hz = NAN;
    fw->pend_gamma = fw->pend_f = NAN;
}

/* The states in which the shaker drives the bath (shk_state_name). */
static int driving(const char *state)
{
    return strcmp(state, "running") == 0 || strcmp(state, "ramping-up") == 0;
}

static int number(const char *s, double *out)
{
    if (strcmp(s, "nan") == 0 || strcmp(s, "-nan") == 0) {
        *out = NAN;
        return 0;
    }
    return dl_parse_double(s, out) == DL_OK ? 0 : -1;
}

live_row live_follow_parse_row(const char *line, double *gamma, double *f_hz, char *why,
                               size_t why_size)
{
    *gamma = *f_hz = NAN;
    if (line[0] == '#')
        return LIVE_ROW_COMMENT;
    if (strcmp(line, header) == 0 || strcmp(line, header_hold) == 0 ||
        strcmp(line, header_hold_hv) == 0)
        return LIVE_ROW_HEADER;
    /* the first six fields hold no comma or quote by the format; the
     * seventh, the event, is the quoted rest */
    char f[6][64];
    const char *p = line;
    for (int i = 0; i < 6; i++) {
        size_t n = strcspn(p, ",");
        if (p[n] != ',') {
            snprintf(why, why_size, "%d fields, expected 7 (%s)", i + 1, header);
            return LIVE_ROW_BAD;
        }
        if (n == 0 || n >= sizeof f[i]) {
            snprintf(why, why_size, "field %d is %s", i + 1, n ? "too long" : "empty");
            return LIVE_ROW_BAD;
        }
        memcpy(f[i], p, n);
        f[i][n] = '\0';
        p += n + 1;
    }
    /* a hold log's measurement columns (no comma or quote in them either):
     * all seven or none, so a shifted row (a decimal comma) is no row */
    const int hold_row = p[0] != '"';
    if (hold_row) {
        for (int i = 0; i < HOLD_FIELDS; i++) {
            size_t n = strcspn(p, ",\"");
            int last = i == HOLD_FIELDS - 1;
            if (p[n] != ',' || n == 0 || last != (p[n + 1] == '"')) {
                snprintf(why, why_size, "a hold row's measurement columns are not seven (%s)",
                         header_hold);
                return LIVE_ROW_BAD;
            }
            p += n + 1;
        }
    }
    /* the event: quoted text ("" a quote inside; commas allowed), then on
     * a hold row optionally the h/v column: a number, nan or '-' */
    size_t q = 1;
    while (p[0] == '"' && p[q] && !(p[q] == '"' && p[q + 1] != '"'))
        q += p[q] == '"' ? 2 : 1;
    if (p[0] != '"' || p[q] != '"') {
        snprintf(why, why_size, "the event field is not quoted text");
        return LIVE_ROW_BAD;
    }
    const char *tail = p + q + 1;
    double hv;
    if (tail[0] != '\0' &&
        !(hold_row && tail[0] == ',' && (strcmp(tail + 1, "-") == 0 || number(tail + 1, &hv) == 0))) {
        snprintf(why, why_size, "after the event: '%.40s' (%s)", tail, header_hold_hv);
        return LIVE_ROW_BAD;
    }
    double t, g, level, target, fr;
    if (number(f[0], &t) || !(t >= 0.0)) {
        snprintf(why, why_size, "t_s = '%s' is not a time >= 0", f[0]);
        return LIVE_ROW_BAD;
    }
    if (strspn(f[1], "abcdefghijklmnopqrstuvwxyz_-") != strlen(f[1])) {
        snprintf(why, why_size, "state = '%s' is not a state name", f[1]);
        return LIVE_ROW_BAD;
    }
    if (number(f[2], &g)) {
        snprintf(why, why_size, "gamma_over_gammaF = '%s' is not a number", f[2]);
        return LIVE_ROW_BAD;
    }
    if (number(f[3], &level) || number(f[4], &target) || isnan(level) || isnan(target)) {
        snprintf(why, why_size, "level_fullscale or target_fullscale is not a number");
        return LIVE_ROW_BAD;
    }
    if (number(f[5], &fr) || isnan(fr)) {
        snprintf(why, why_size, "frequency_hz = '%s' is not a number", f[5]);
        return LIVE_ROW_BAD;
    }
    const dl_field *gf = dl_field_find("bath", "gamma_ratio");
    const dl_field *ff = dl_field_find("bath", "frequency_hz");
    if (!isnan(g) && !(g >= gf->min && g <= gf->max)) {
        snprintf(why, why_size, "gamma_over_gammaF = %g outside bath.gamma_ratio's [%g, %g]", g,
                 gf->min, gf->max);
        return LIVE_ROW_BAD;
    }
    if (!(fr >= ff->min && fr <= ff->max)) {
        snprintf(why, why_size, "frequency_hz = %g outside bath.frequency_hz's [%g, %g]", fr,
                 ff->min, ff->max);
        return LIVE_ROW_BAD;
    }
    *gamma = g;
    *f_hz = fr;
    return LIVE_ROW_DATA;
}

static void say(const live_follow_cb *cb, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void say(const live_follow_cb *cb, const char *fmt, ...)
{
    char msg[1536];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (cb->log)
        cb->log(cb->user, msg);
}

/* A hold log: says when the drive stops being held (the loop frozen on a
 * sensor fault, down, paused) and when it is held again. */
static void say_hold(live_follow *fw, const live_follow_cb *cb, const char *name)
{
    char f[14][64];
    const char *p = fw->line;
    for (int i = 0; i < 13; i++) {
        size_t n = strcspn(p, ",");
        snprintf(f[i], sizeof f[i], "%.*s", (int)(n < 63 ? n : 63), p);
        if (!p[n])
            return;
        p += n + 1;
    }
    if (strcmp(f[1], "running") != 0)
        return;
    double m;
    if (strcmp(f[12], "ok") == 0 && number(f[6], &m) == 0 && isfinite(m) && m > 0) {
        /* Welford's update: no cancellation over an hour of 1.047s */
        double d = m - fw->meas_mean;
        fw->meas_n++;
        fw->meas_mean += d / (double)fw->meas_n;
        fw->meas_m2 += d * (m - fw->meas_mean);
    }
    int held = strcmp(f[11], "hold") == 0;
    if (held && fw->held == 0)
        say(cb, "%s:%ld: the drive is held again (measured gamma/gamma_F %s)", name,
            fw->lineno, f[6]);
    else if (!held && fw->held != 0)
        say(cb, "%s:%ld: the drive is NOT held: %s (sensor %s); measured gamma/gamma_F %s",
            name, fw->lineno, f[11], f[12], f[6]);
    fw->held = held;
}

static void use_line(live_follow *fw, const live_follow_cb *cb)
{
    fw->line[fw->line_len] = '\0';
    fw->lineno++;
    const char *name = fw->current;
    if (fw->overlong) {
        fw->skipped++;
        say(cb, "%s:%ld: skipped: longer than %d bytes", name, fw->lineno, LIVE_FOLLOW_LINE_MAX);
        return;
    }
    if (fw->line_len && fw->line[fw->line_len - 1] == '\r')
        fw->line[--fw->line_len] = '\0';
    double g, f;
    char why[256];
    live_row r = live_follow_parse_row(fw->line, &g, &f, why, sizeof why);
    if (r == LIVE_ROW_COMMENT)
        return;
    if (r == LIVE_ROW_HEADER) {
        fw->header_seen = 1;
        fw->hold_log = strcmp(fw->line, header_hold) == 0;
        fw->held = -1;
        return;
    }
    if (r == LIVE_ROW_DATA && !fw->header_seen) {
        r = LIVE_ROW_BAD;
        snprintf(why, sizeof why, "a row before the header line (%s)", header);
    }
    if (r == LIVE_ROW_BAD) {
        fw->skipped++;
        say(cb, "%s:%ld: skipped: %s", name, fw->lineno, why);
        return;
    }
    fw->rows++;
    if (fw->hold_log)
        say_hold(fw, cb, name);
    /* the state, the second field (checked by the parse) */
    const char *st = strchr(fw->line, ',') + 1;
    size_t sn = strcspn(st, ",");
    snprintf(fw->last_state, sizeof fw->last_state, "%.*s", (int)(sn < 23 ? sn : 23), st);
    fw->last_t = strtod(fw->line, NULL);
    if (isnan(g) && fw->rows == 1)
        say(cb, "%s:%ld: gamma_over_gammaF is nan (the shaker's lab file has no calibration): "
                "following f only", name, fw->lineno);
    if (!driving(fw->last_state)) {
        /* ramping down, stopped, faulted or idle: the bath is going to rest
         * or was never driven; the model keeps what the shaker last drove */
        if (!fw->stopping_said && !isnan(fw->gamma))
            say(cb, "%s:%ld: the shaker is %s (t = %.1f s): the model keeps the last driven "
                    "state, gamma/gamma_F = %.4g, f = %.6g Hz",
                name, fw->lineno, fw->last_state, fw->last_t, fw->gamma, fw->f_hz);
        fw->stopping_said = 1;
        return;
    }
    fw->stopping_said = 0;
    if (!isnan(g) && g != fw->gamma)
        fw->pend_gamma = fw->gamma = g;
    if (f != fw->f_hz)
        fw->pend_f = fw->f_hz = f;
}

/* Reports the change the rows of one poll made, once. */
static void report(live_follow *fw, const live_follow_cb *cb)
{
    if ((!isnan(fw->pend_gamma) || !isnan(fw->pend_f)) && cb->set)
        cb->set(cb->user, fw->pend_gamma, fw->pend_f);
    fw->pend_gamma = fw->pend_f = NAN;
}

/* The file to follow: the log, or the shaker's file in progress beside it
 * when that is newer (or the log does not exist yet). */
static int pick(const live_follow *fw, char *out, size_t size, struct stat *st)
{
    struct stat a, b;
    int have_a = stat(fw->path, &a) == 0 && S_ISREG(a.st_mode);
    int have_b = 0;
    char pattern[1100], best[1100] = "";
    snprintf(pattern, sizeof pattern, "%s.tmp.??????", fw->path);
    glob_t g;
    if (glob(pattern, GLOB_NOSORT, NULL, &g) == 0) {
        for (size_t i = 0; i < g.gl_pathc; i++) {
            struct stat s;
            if (stat(g.gl_pathv[i], &s) == 0 && S_ISREG(s.st_mode) &&
                (!have_b || s.st_mtime > b.st_mtime)) {
                b = s;
                have_b = 1;
                snprintf(best, sizeof best, "%s", g.gl_pathv[i]);
            }
        }
        globfree(&g);
    }
    if (have_b && (!have_a || b.st_mtime >= a.st_mtime)) {
        snprintf(out, size, "%s", best);
        *st = b;
        return 1;
    }
    if (have_a) {
        snprintf(out, size, "%s", fw->path);
        *st = a;
        return 1;
    }
    return 0;
}

static void read_new(live_follow *fw, const live_follow_cb *cb, const char *name);

static void restart_file(live_follow *fw, const live_follow_cb *cb, const char *why)
{
    if (fw->line_len || fw->overlong) {
        fw->skipped++;
        say(cb, "%s:%ld: skipped: cut mid-line (%zu bytes without a newline) %s", fw->current,
            fw->lineno + 1, fw->line_len, why);
    }
    fw->off = 0;
    fw->line_len = 0;
    fw->overlong = 0;
    fw->lineno = 0;
    fw->header_seen = 0;
    fw->meas_n = 0;
    fw->meas_mean = fw->meas_m2 = 0.0;
}

void live_follow_poll(live_follow *fw, const live_follow_cb *cb)
{
    char name[1100];
    struct stat st;
    if (!pick(fw, name, sizeof name, &st)) {
        if (!fw->missing_said)
            say(cb, "%s: not there (yet): waiting for the shaker's session log", fw->path);
        fw->missing_said = 1;
        return;
    }
    fw->missing_said = 0;
    if (!fw->current[0] || st.st_ino != fw->ino || st.st_dev != fw->dev) {
        if (fw->current[0])
            restart_file(fw, cb, "when the file was replaced");
        say(cb, "%s: following%s", name, fw->current[0] ? " (the log was replaced: from its start)" : "");
        snprintf(fw->current, sizeof fw->current, "%s", name);
        fw->ino = st.st_ino;
        fw->dev = st.st_dev;
        fw->off = 0;
        fw->ended_said = 0;
    } else if (strcmp(name, fw->current) != 0) {
        /* the file in progress renamed to the log: the same file goes on */
        snprintf(fw->current, sizeof fw->current, "%s", name);
    }
    if (st.st_size < fw->off) {
        restart_file(fw, cb, "when the file shrank");
        say(cb, "%s: shrank to %lld bytes: reading it again from its start", name,
            (long long)st.st_size);
    }
    if (st.st_size != fw->off)
        read_new(fw, cb, name);
    /* a log read over several polls (LIVE_FOLLOW_READ_MAX) is not replayed:
     * its change is reported once it is read to its end */
    if (fw->off >= st.st_size)
        report(fw, cb);
    /* under its final name and read to its end: the shaker has stopped */
    if (!fw->ended_said && fw->rows > 0 && fw->off == st.st_size && !fw->line_len &&
        strcmp(fw->current, fw->path) == 0) {
        fw->ended_said = 1;
        if (isnan(fw->gamma) && isnan(fw->f_hz))
            say(cb, "%s: the shaker's log ended (t = %.1f s, %s)", name, fw->last_t, fw->last_state);
        else
            say(cb, "%s: the shaker's log ended (t = %.1f s, %s): the model keeps the last "
                    "driven state, gamma/gamma_F = %.4g, f = %.6g Hz",
                name, fw->last_t, fw->last_state, fw->gamma, fw->f_hz);
    }
}

static void read_new(live_follow *fw, const live_follow_cb *cb, const char *name)
{
    int fd = open(name, O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        say(cb, "%s: cannot open: %s", name, strerror(errno));
        return;
    }
    char buf[8192];
    size_t total = 0;
    while (total < LIVE_FOLLOW_READ_MAX) {
        ssize_t n = pread(fd, buf, sizeof buf, fw->off);
        if (n <= 0)
            break;
        fw->off += n;
        total += (size_t)n;
        for (ssize_t i = 0; i < n; i++) {
            char c = buf[i];
            if (c == '\n') {
                use_line(fw, cb);
                fw->line_len = 0;
                fw->overlong = 0;
            } else if (c == '\0') {
                fw->overlong = 1; /* binary junk: the line is skipped whole */
            } else if (fw->line_len < LIVE_FOLLOW_LINE_MAX - 1) {
                fw->line[fw->line_len++] = c;
            } else {
                fw->overlong = 1;
            }
        }
    }
    close(fd);
}
