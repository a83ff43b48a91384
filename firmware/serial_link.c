/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "serial_link.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "link.h"

/* A reply's time limit beyond the board's own waits: a board answers a
 * line within milliseconds.  SHAKER_SERIAL_TIMEOUT (seconds) sets it for
 * a slow link or an emulated board. */
static double reply_s = 3.0;
#define POLL_MS 100

static volatile sig_atomic_t got_signal;

static void on_signal(int sig)
{
    (void)sig;
    if (got_signal < 2)
        got_signal++;
}

typedef struct slink {
    int fd;
    const char *port;
    char buf[4096];
    size_t len;
    int breaks_sent;
    int tty_in; /* the console is a terminal: bad lines do not end the session */
} slink;

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int port_open(slink *l, const char *port)
{
    l->port = port;
    l->fd = open(port, O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (l->fd < 0) {
        fprintf(stderr, "shaker: --serial %s: %s\n", port, strerror(errno));
        return -1;
    }
    struct termios t;
    if (tcgetattr(l->fd, &t) != 0) {
        fprintf(stderr, "shaker: --serial %s: not a serial port (%s)\n", port, strerror(errno));
        close(l->fd);
        return -1;
    }
    /* 115200 8N1, raw: no echo, no line editing, no flow control */
    cfmakeraw(&t);
    cfsetispeed(&t, B115200);
    cfsetospeed(&t, B115200);
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    if (tcsetattr(l->fd, TCSANOW, &t) != 0) {
        fprintf(stderr, "shaker: --serial %s: %s\n", port, strerror(errno));
        close(l->fd);
        return -1;
    }
    tcflush(l->fd, TCIFLUSH);
    return 0;
}

static int send_bytes(slink *l, const char *s, size_t n)
{
    while (n > 0) {
        ssize_t k = write(l->fd, s, n);
        if (k < 0 && (errno == EAGAIN || errno == EINTR)) {
            struct pollfd p = {l->fd, POLLOUT, 0};
            poll(&p, 1, POLL_MS);
            continue;
        }
        if (k <= 0) {
            fprintf(stderr, "shaker: --serial %s: write: %s\n", l->port, strerror(errno));
            return -1;
        }
        s += k;
        n -= (size_t)k;
    }
    return 0;
}

/* A signal: a break byte to the board (it ramps down at once; a second
 * one: in 50 ms), sent once per signal. */
static void see_signal(slink *l)
{
    while (l->breaks_sent < got_signal) {
        char b = SHK_LINK_BREAK;
        (void)send_bytes(l, &b, 1);
        l->breaks_sent++;
        fprintf(stderr, "shaker: signal: the board ramps down%s\n",
                l->breaks_sent > 1 ? " (fast)" : "");
    }
}

/* One line from the board into out (CR/LF stripped): 1; 0 on timeout;
 * -1 on a port error or hang-up. */
static int read_line(slink *l, char *out, size_t n, double deadline)
{
    for (;;) {
        char *nl = memchr(l->buf, '\n', l->len);
        if (nl) {
            size_t k = (size_t)(nl - l->buf);
            size_t c = k < n - 1 ? k : n - 1;
            memcpy(out, l->buf, c);
            out[c] = '\0';
            while (c > 0 && out[c - 1] == '\r')
                out[--c] = '\0';
            memmove(l->buf, nl + 1, l->len - k - 1);
            l->len -= k + 1;
            return 1;
        }
        if (l->len == sizeof l->buf)
            l->len = 0; /* a board never sends such a line: drop it */
        see_signal(l);
        if (got_signal && deadline > now_s() + reply_s)
            deadline = now_s() + reply_s; /* after a break: the reply or nothing */
        double left = deadline - now_s();
        if (left <= 0.0)
            return 0;
        struct pollfd p = {l->fd, POLLIN, 0};
        int ms = left * 1000.0 < POLL_MS ? (int)(left * 1000.0) + 1 : POLL_MS;
        int pr = poll(&p, 1, ms);
        if (pr < 0 && errno != EINTR)
            return -1;
        if (pr <= 0)
            continue;
        if (p.revents & (POLLHUP | POLLERR) && !(p.revents & POLLIN)) {
            fprintf(stderr, "shaker: --serial %s: the port hung up\n", l->port);
            return -1;
        }
        ssize_t k = read(l->fd, l->buf + l->len, sizeof l->buf - l->len);
        if (k < 0 && (errno == EAGAIN || errno == EINTR))
            continue;
        if (k <= 0) {
            fprintf(stderr, "shaker: --serial %s: read: %s\n", l->port,
                    k == 0 ? "end of file" : strerror(errno));
            return -1;
        }
        l->len += (size_t)k;
    }
}

/* Sends a line and reads up to its final reply ("ok ..." or "error: ...",
 * into reply); help lines go to stdout, events to stderr.  0 ok, 1 an
 * error reply, -1 no reply in time or a port error. */
static int request(slink *l, const char *line, double timeout_s, char *reply, size_t n)
{
    char buf[SHK_LINK_LINE_MAX + 2];
    snprintf(buf, sizeof buf, "%s\n", line);
    if (send_bytes(l, buf, strlen(buf)) != 0)
        return -1;
    double deadline = now_s() + timeout_s;
    for (;;) {
        char in[1024];
        int k = read_line(l, in, sizeof in, deadline);
        if (k < 0)
            return -1;
        if (k == 0) {
            fprintf(stderr, "shaker: --serial %s: no reply to '%s' in %g s (is a shaker board "
                            "on this port?)\n",
                    l->port, line, timeout_s);
            return -1;
        }
        if (strncmp(in, "ok", 2) == 0 && (in[2] == '\0' || in[2] == ' ')) {
            snprintf(reply, n, "%s", in[2] ? in + 3 : "");
            return 0;
        }
        if (strncmp(in, "error: ", 7) == 0) {
            snprintf(reply, n, "%s", in + 7);
            return 1;
        }
        if (strncmp(in, "# ", 2) == 0)
            printf("%s\n", in + 2);
        else if (strncmp(in, "event ", 6) == 0)
            fprintf(stderr, "shaker: board: %s\n", in + 6);
        /* anything else (boot noise, a partial line): ignored */
    }
}

static int status_field(const char *st, const char *key, char *val, size_t n)
{
    char k[40];
    snprintf(k, sizeof k, " %s=", key);
    const char *p = strstr(st, k);
    if (!p)
        return 0;
    p += strlen(k);
    size_t m = strcspn(p, " ");
    snprintf(val, n, "%.*s", (int)(m < n - 1 ? m : n - 1), p);
    return 1;
}

/* Stops and waits until the board reports silence. */
static int wind_down(slink *l, double ramp_s)
{
    char rep[1024], v[32];
    if (!got_signal && request(l, "stop", reply_s, rep, sizeof rep) < 0)
        return 1;
    double deadline = now_s() + ramp_s + reply_s;
    while (now_s() < deadline) {
        if (request(l, "status", reply_s, rep, sizeof rep) != 0)
            return 1;
        if (status_field(rep, "silent", v, sizeof v) && strcmp(v, "1") == 0) {
            printf("%s\n", rep);
            return 0;
        }
        usleep(100000);
    }
    fprintf(stderr, "shaker: the board did not report silence in %g s\n", ramp_s + reply_s);
    return 1;
}

static int say_line(slink *l, const char *where, int lineno, const char *line, double timeout_s,
                    double *wait_s)
{
    char rep[1024];
    int k = request(l, line, timeout_s, rep, sizeof rep);
    if (k < 0)
        return -1;
    if (k > 0) {
        if (where)
            fprintf(stderr, "shaker: %s:%d: %s (refused by the board, nothing changed)\n", where,
                    lineno, rep);
        else
            fprintf(stderr, "shaker: %s (refused by the board)\n", rep);
        return 1;
    }
    if (rep[0])
        printf("%s\n", rep);
    fflush(stdout);
    double w;
    *wait_s = sscanf(rep, "waiting %lf", &w) == 1 ? w : 0.0;
    return 0;
}

/* Console lines from a script or standard input, one at a time. */
static int console(slink *l, const shk_serial_opts *o)
{
    FILE *in = o->script ? fopen(o->script, "r") : stdin;
    if (!in) {
        fprintf(stderr, "shaker: --script %s: %s\n", o->script, strerror(errno));
        return 2;
    }
    const char *where = o->script ? o->script : "stdin";
    l->tty_in = isatty(fileno(in));
    char line[SHK_LINK_LINE_MAX + 8];
    int lineno = 0, rc = 0;
    double waited = 0.0; /* the board holds the next line this long */
    while (!got_signal && fgets(line, sizeof line, in)) {
        lineno++;
        line[strcspn(line, "\r\n")] = '\0';
        const char *p = line + strspn(line, " \t");
        if (strncmp(p, "quit", 4) == 0 || strncmp(p, "exit", 4) == 0)
            break;
        if (strncmp(p, "lab ", 4) == 0) {
            fprintf(stderr, "shaker: %s:%d: 'lab' is sent from --lab, not typed\n", where, lineno);
            rc = 1;
            if (!l->tty_in)
                break;
            continue;
        }
        double w = 0.0;
        int k = say_line(l, where, lineno, line, reply_s + waited, &w);
        waited = w;
        if (k < 0)
            return 1;
        if (k > 0 && got_signal)
            break; /* the line a break cancelled */
        if (k > 0) {
            rc = 1;
            if (!l->tty_in)
                break; /* a script goes no further than its first bad line */
        }
    }
    if (in != stdin)
        fclose(in);
    return rc;
}

int shk_serial_run(const char *port, const dl_params *p, const shk_serial_opts *o)
{
    slink l;
    memset(&l, 0, sizeof l);
    double ramp = 2.0, dur = 0.0;
    if (o->ramp && sscanf(o->ramp, "%lf", &ramp) != 1)
        return 2;
    if (o->duration && (sscanf(o->duration, "%lf", &dur) != 1 || !(dur >= 2.0 * ramp))) {
        fprintf(stderr, "shaker: --duration %s: at least twice the ramp (%g s)\n", o->duration,
                ramp);
        return 2;
    }
    const char *t = getenv("SHAKER_SERIAL_TIMEOUT");
    if (t && atof(t) > 0.0)
        reply_s = atof(t);
    if (port_open(&l, port) != 0)
        return 1;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    char rep[1024], lab[SHK_LINK_LINE_MAX + 1];
    int rc = 0;
    double w;
    /* the board answers a status at any time: the link is there */
    if (request(&l, "status", reply_s, rep, sizeof rep) != 0) {
        close(l.fd);
        return 1;
    }
    if (!shk_link_lab_line(p, lab, sizeof lab) ||
        request(&l, lab, reply_s, rep, sizeof rep) != 0) {
        fprintf(stderr, "shaker: the board refused the lab file's calibration: %s\n", rep);
        close(l.fd);
        return 1;
    }
    printf("board: %s\n", rep);
    char line[128];
    if (o->ramp) {
        snprintf(line, sizeof line, "ramp %s", o->ramp);
        rc = say_line(&l, NULL, 0, line, reply_s, &w) ? 1 : 0;
    }
    if (!rc && (o->gamma || o->level)) {
        snprintf(line, sizeof line, "%s %s", o->gamma ? "gamma" : "level",
                 o->gamma ? o->gamma : o->level);
        rc = say_line(&l, NULL, 0, line, reply_s, &w) ? 1 : 0;
    }
    if (!rc && o->duration) {
        /* the board times the run by its own sample clock */
        snprintf(line, sizeof line, "wait %.9g", dur - ramp);
        if (say_line(&l, NULL, 0, "start", reply_s, &w) || say_line(&l, NULL, 0, line, reply_s, &w))
            rc = 1;
        else if (request(&l, "status", reply_s + dur, rep, sizeof rep) < 0 ||
                 (!got_signal && strncmp(rep, "status", 6) != 0))
            rc = 1; /* after a break the held status is refused: that is the stop */
    } else if (!rc) {
        rc = console(&l, o);
    }
    if (wind_down(&l, ramp + 1.0) && !rc)
        rc = 1;
    close(l.fd);
    return rc;
}
