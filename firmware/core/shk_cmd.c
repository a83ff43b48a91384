/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "shk_cmd.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dl_params.h"

#define MAX_TOKENS 4
#define WAIT_MAX_S 86400.0

const char shk_cmd_help[] =
    "commands (one per line; '#' starts a comment):\n"
    "  gamma R        drive at gamma/gamma_F = R (needs the lab file's calibration)\n"
    "  level L        drive level L, fraction of full scale (0 to the max level)\n"
    "  frequency HZ   drive frequency, Hz (phase-continuous change)\n"
    "  ramp S         duration of every level change, s\n"
    "  strobe MODE    channel 2: off, half (f/2) or a detuning DELTA in Hz (f - DELTA)\n"
    "  start          ramp up to the level\n"
    "  stop           ramp down to silence\n"
    "  estop          emergency stop: fast ramp down, then refuse to start until reset\n"
    "  reset          clear the fault state\n"
    "  wait S         let S seconds of signal play (scripts)\n"
    "  mark           threshold finding: Faraday waves appear now (also Enter)\n"
    "  status         print state, level, gamma/gamma_F, frequency, time\n"
    "  help           this list\n"
    "  quit           ramp down and end (also 'exit', end of input)\n";

int shk_calibration_warning(const dl_params *p, char *buf, size_t n)
{
    double f0 = p->threshold_frequency_hz, f = p->frequency_hz;
    /* 1e-9: the 9 digits the threshold finder stores */
    if (!(p->level_at_threshold > 0.0) || !(f0 > 0.0) || fabs(f - f0) <= 1e-9 * f0)
        return 0;
    snprintf(buf, n,
             "[shaker] level_at_threshold was measured at %.9g Hz, the drive is at %.9g Hz: "
             "gamma/gamma_F from it is not valid here (the threshold depends on f; run "
             "--find-threshold at %.9g Hz)",
             f0, f, f);
    return 1;
}

void shk_console_init(shk_console *con, shk_ctl *ctl, const dl_params *params)
{
    con->ctl = ctl;
    con->params = *params;
    con->gamma_ratio = NAN;
    con->enter_marks = 0;
    con->channels = 2;
}

typedef struct cmd_ctx {
    shk_console *con;
    shk_reply *r;
    int argc;
    char *argv[MAX_TOKENS];
} cmd_ctx;

typedef struct cmd_def {
    const char *name;
    int nargs;          /* values after the name */
    const char *usage;  /* for messages */
    dl_status (*run)(cmd_ctx *x, dl_err *err);
} cmd_def;

static dl_status number(const cmd_ctx *x, const char *what, double *v, dl_err *err)
{
    if (dl_parse_double(x->argv[1], v) != DL_OK)
        return dl_fail(err, DL_EINVAL, "%s: '%s' %s (use a '.' decimal point, e.g. %s)",
                       x->argv[0], x->argv[1], dl_number_problem(x->argv[1]), what);
    return DL_OK;
}

static dl_status c_gamma(cmd_ctx *x, dl_err *err)
{
    double g, level;
    dl_status s = number(x, "1.03", &g, err);
    if (s != DL_OK)
        return s;
    s = dl_drive_level(&x->con->params, g, &level, err);
    if (s != DL_OK) {
        dl_err_prefix(err, "gamma: ");
        return s;
    }
    s = shk_ctl_set_level(x->con->ctl, level, err);
    if (s != DL_OK) {
        dl_err_prefix(err, "gamma: ");
        return s;
    }
    x->con->gamma_ratio = g;
    char warn[320];
    if (shk_calibration_warning(&x->con->params, warn, sizeof warn))
        snprintf(x->r->text, sizeof x->r->text, "gamma/gamma_F = %.6g: drive level %.6g (warning: %s)",
                 g, level, warn);
    else
        snprintf(x->r->text, sizeof x->r->text, "gamma/gamma_F = %.6g: drive level %.6g", g,
                 level);
    return DL_OK;
}

static dl_status c_level(cmd_ctx *x, dl_err *err)
{
    double level;
    dl_status s = number(x, "0.2", &level, err);
    if (s != DL_OK)
        return s;
    s = shk_ctl_set_level(x->con->ctl, level, err);
    if (s != DL_OK) {
        dl_err_prefix(err, "level: ");
        return s;
    }
    x->con->gamma_ratio = dl_drive_gamma_ratio(&x->con->params, level);
    if (isnan(x->con->gamma_ratio))
        snprintf(x->r->text, sizeof x->r->text, "drive level %.6g (no calibration: gamma unknown)",
                 level);
    else
        snprintf(x->r->text, sizeof x->r->text, "drive level %.6g (gamma/gamma_F = %.6g)", level,
                 x->con->gamma_ratio);
    return DL_OK;
}

static dl_status c_frequency(cmd_ctx *x, dl_err *err)
{
    double f;
    dl_status s = number(x, "80", &f, err);
    if (s != DL_OK)
        return s;
    s = shk_ctl_set_frequency(x->con->ctl, f, err);
    if (s != DL_OK) {
        dl_err_prefix(err, "frequency: ");
        return s;
    }
    x->con->params.frequency_hz = f;
    char warn[320];
    if (shk_calibration_warning(&x->con->params, warn, sizeof warn))
        snprintf(x->r->text, sizeof x->r->text, "frequency %.9g Hz (warning: %s)", f, warn);
    else
        snprintf(x->r->text, sizeof x->r->text, "frequency %.9g Hz", f);
    return DL_OK;
}

static dl_status c_ramp(cmd_ctx *x, dl_err *err)
{
    double v;
    dl_status s = number(x, "5", &v, err);
    if (s != DL_OK)
        return s;
    s = shk_ctl_set_ramp(x->con->ctl, v, err);
    if (s != DL_OK) {
        dl_err_prefix(err, "ramp: ");
        return s;
    }
    snprintf(x->r->text, sizeof x->r->text, "ramp %.6g s", v);
    return DL_OK;
}

static dl_status c_strobe(cmd_ctx *x, dl_err *err)
{
    shk_ctl *c = x->con->ctl;
    double level = atomic_load(&c->strobe_level);
    const char *a = x->argv[1];
    dl_status s;
    if (x->con->channels < 2 && strcmp(a, "off") != 0)
        return dl_fail(err, DL_EINVAL,
                       "strobe: there is no second channel (start the shaker with --strobe "
                       "or --strobe-detune D)");
    if (strcmp(a, "off") == 0) {
        s = shk_ctl_set_strobe(c, SHK_STROBE_OFF, 0.0, level, err);
    } else if (strcmp(a, "half") == 0) {
        s = shk_ctl_set_strobe(c, SHK_STROBE_HALF, 0.0, level, err);
    } else {
        double d;
        if (dl_parse_double(a, &d) != DL_OK)
            return dl_fail(err, DL_EINVAL,
                           "strobe: '%s' is neither off, half nor a detuning in Hz (e.g. 0.5)", a);
        s = shk_ctl_set_strobe(c, SHK_STROBE_DETUNE, d, level, err);
    }
    if (s != DL_OK) {
        dl_err_prefix(err, "strobe: ");
        return s;
    }
    snprintf(x->r->text, sizeof x->r->text, "strobe %s", a);
    return DL_OK;
}

static dl_status c_start(cmd_ctx *x, dl_err *err)
{
    dl_status s = shk_ctl_start(x->con->ctl, err);
    if (s == DL_OK)
        snprintf(x->r->text, sizeof x->r->text, "starting");
    return s;
}

static dl_status c_stop(cmd_ctx *x, dl_err *err)
{
    (void)err;
    shk_ctl_stop(x->con->ctl);
    snprintf(x->r->text, sizeof x->r->text, "stopping");
    return DL_OK;
}

static dl_status c_estop(cmd_ctx *x, dl_err *err)
{
    (void)err;
    shk_ctl_fault(x->con->ctl);
    snprintf(x->r->text, sizeof x->r->text, "emergency stop: 'reset' to clear");
    return DL_OK;
}

static dl_status c_reset(cmd_ctx *x, dl_err *err)
{
    (void)err;
    shk_ctl_reset(x->con->ctl);
    snprintf(x->r->text, sizeof x->r->text, "reset: stopped");
    return DL_OK;
}

static dl_status c_wait(cmd_ctx *x, dl_err *err)
{
    double v;
    dl_status s = number(x, "2", &v, err);
    if (s != DL_OK)
        return s;
    if (v < 0.0 || v > WAIT_MAX_S)
        return dl_fail(err, DL_EINVAL, "wait: %g s is out of range: allowed 0 to %g s", v,
                       WAIT_MAX_S);
    x->r->action = SHK_ACT_WAIT;
    x->r->wait_s = v;
    snprintf(x->r->text, sizeof x->r->text, "waiting %g s", v);
    return DL_OK;
}

static dl_status c_mark(cmd_ctx *x, dl_err *err)
{
    (void)err;
    x->r->action = SHK_ACT_MARK;
    return DL_OK;
}

static dl_status c_status(cmd_ctx *x, dl_err *err)
{
    (void)err;
    shk_cmd_status_line(x->con, x->r->text, sizeof x->r->text);
    return DL_OK;
}

static dl_status c_help(cmd_ctx *x, dl_err *err)
{
    (void)err;
    x->r->help = shk_cmd_help;
    return DL_OK;
}

static dl_status c_quit(cmd_ctx *x, dl_err *err)
{
    (void)err;
    x->r->action = SHK_ACT_QUIT;
    return DL_OK;
}

static const cmd_def commands[] = {
    {"gamma", 1, "gamma R", c_gamma},
    {"level", 1, "level L", c_level},
    {"frequency", 1, "frequency HZ", c_frequency},
    {"ramp", 1, "ramp S", c_ramp},
    {"strobe", 1, "strobe off|half|DELTA", c_strobe},
    {"start", 0, "start", c_start},
    {"stop", 0, "stop", c_stop},
    {"estop", 0, "estop", c_estop},
    {"reset", 0, "reset", c_reset},
    {"wait", 1, "wait S", c_wait},
    {"mark", 0, "mark", c_mark},
    {"status", 0, "status", c_status},
    {"help", 0, "help", c_help},
    {"quit", 0, "quit", c_quit},
    {"exit", 0, "exit", c_quit},
};

dl_status shk_cmd_exec(shk_console *con, const char *line, shk_reply *r, dl_err *err)
{
    r->action = SHK_ACT_NONE;
    r->wait_s = 0.0;
    r->text[0] = '\0';
    r->help = NULL;
    char buf[SHK_LINE_MAX + 1];
    size_t len = strlen(line);
    while (len > 0 && (line[len - 1] == '\n' || line[len - 1] == '\r'))
        len--;
    if (len > SHK_LINE_MAX)
        return dl_fail(err, DL_EINVAL, "line too long: at most %d characters", SHK_LINE_MAX);
    memcpy(buf, line, len);
    buf[len] = '\0';
    char *hash = strchr(buf, '#');
    if (hash)
        *hash = '\0';

    cmd_ctx x = {con, r, 0, {NULL}};
    char *p = buf;
    for (;;) {
        while (*p == ' ' || *p == '\t')
            p++;
        if (*p == '\0')
            break;
        if (x.argc == MAX_TOKENS)
            return dl_fail(err, DL_EINVAL, "too many values in '%s'", line);
        x.argv[x.argc++] = p;
        while (*p && *p != ' ' && *p != '\t')
            p++;
        if (*p)
            *p++ = '\0';
    }
    if (x.argc == 0) {
        if (con->enter_marks && !hash)
            r->action = SHK_ACT_MARK;
        return DL_OK;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++) {
        const cmd_def *d = &commands[i];
        if (strcmp(d->name, x.argv[0]) != 0)
            continue;
        if (x.argc - 1 != d->nargs)
            return dl_fail(err, DL_EINVAL, "%s: expected %d value%s, got %d (usage: %s)",
                           d->name, d->nargs, d->nargs == 1 ? "" : "s", x.argc - 1, d->usage);
        return d->run(&x, err);
    }
    return dl_fail(err, DL_EINVAL, "unknown command '%s' ('help' lists the commands)",
                   x.argv[0]);
}

void shk_cmd_status_line(shk_console *con, char *buf, size_t n)
{
    shk_status s;
    shk_ctl_status(con->ctl, &s);
    double g_now = dl_drive_gamma_ratio(&con->params, s.level);
    snprintf(buf, n,
             "state %s, level %.6g (target %.6g, max %.6g), gamma/gamma_F %.6g "
             "(requested %.6g), f %.9g Hz, ramp %.6g s, t %.3f s, limiter %llu, underflows %llu%s",
             shk_state_name(s.state), s.level, s.target_level, s.max_level, g_now,
             con->gamma_ratio, s.frequency_hz, s.ramp_s, s.time_s,
             (unsigned long long)s.limit_hits, (unsigned long long)s.underflows,
             s.fault ? ", FAULT latched" : "");
}
