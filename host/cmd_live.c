/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* droplab live: the model bouncing in a browser page, for a lecture room
 * (docs/live.md).  The simulation runs here, in this thread, against the
 * wall clock; live_http.c serves the page and streams what this loop
 * publishes; live_follow.c tails a shaker's session log; --export writes
 * one self-contained HTML file with a recorded run. */
#include <errno.h>
#include <getopt.h>
#include <ifaddrs.h>
#include <math.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>
#include <unistd.h>

#include <qrencode.h>

#include "commands.h"
#include "dl_out.h"
#include "dl_text.h"
#include "live_band.h"
#include "live_follow.h"
#include "live_http.h"
#include "live_req.h"
#include "live_sim.h"
#include "live_web.h"

extern char **environ;

static void help(void)
{
    printf("usage: droplab live [--port N] [--listen ADDR] [--open] [--follow SESSION.csv]\n"
           "                    [--scene NAME] [--gamma R] [--lab FILE] [--export lesson.html]\n\n"
           "Serves a page that shows the model running: the droplet riding the wave (side\n"
           "view), the annular channel (top view), x(t), the velocity histogram with its\n"
           "normal fit and d(t), and the viewers' URL with its QR code, on one projector\n"
           "screen, with controls for gamma/gamma_F, pause, step, reset, restart, speed and\n"
           "the scene.  The model runs here; the page only draws what it is sent.\n"
           "Project the presenter's page: it clears the token from its address at once\n"
           "and never shows it; viewers (the URL without the token) cannot change the run.\n\n%s"
           "  --scene NAME     paper, converged, moving, classic or drag (default paper)\n"
           "  --scene-file F   a scene file over the page's scene, under --lab and the\n"
           "                   options (docs/scenes.md)\n"
           "  --dt T, --solver NAME, --tol T  the model's numerics (scene keys)\n"
           "  --starts N, --T-max T  the ensemble the measured band's model is run with\n"
           "                   (--follow on a shaker --hold log; default the scene's)\n"
           "  --x0 X           start, wavelengths (default: random)\n"
           "  --seed N         of the random starts (default 1)\n"
           "  --speed S        real, slow10, slow100 or strobe (default slow10)\n"
           "  --strobe-detune D  Hz: strobe-matched speed shows what a strobe at f/2 - D\n"
           "                   shows: the bounce at D Hz (default 1)\n"
           "  --port N         TCP port (default 8080; 0: any free port)\n"
           "  --listen ADDR    listen on ADDR instead of 127.0.0.1 (0.0.0.0: every network,\n"
           "                   for students' phones); the QR code of the viewers' URL is\n"
           "                   printed and shown on the page\n"
           "  --open           open the presenter's URL in the browser (xdg-open); its\n"
           "                   token is then not printed\n"
           "  --follow FILE    follow a shaker's session log: its gamma/gamma_F and f drive\n"
           "                   the model (not its ramp down: the last driven state is kept);\n"
           "                   a --hold log's measured gamma does, with its band and the\n"
           "                   model's sd and D over it, or the page says it is not held\n"
           "  --fps N          frames a second (default 30; 1 to 60)\n"
           "  --max-clients N  connections at most (default 100)\n"
           "  --max-per-ip N   connections from one address at most (default 16)\n"
           "  --timeout S      close a connection that takes nothing for S s (default 10)\n"
           "  --rate N         requests a second from one address (default 20; bursts of 6 N)\n"
           "  --duration S     stop after S seconds (default: at Ctrl-C)\n"
           "  --export FILE    write one self-contained HTML file with a recorded run\n"
           "                   instead of serving (plays offline in any browser)\n"
           "  --seconds S      length of the recording, seconds of the model (default 60:\n"
           "                   the velocity histogram fills)\n"
           "  --slow-seconds S its first S seconds at --speed, the rest at real time\n"
           "                   (default 2)\n"
           "  --quiet          no log line per refused request\n"
           "  --help           this text\n",
           cli_help_params);
}

static volatile sig_atomic_t stop_flag;
static void on_stop(int sig)
{
    (void)sig;
    stop_flag = 1;
}

static double mono_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct opts {
    const char *lab, *gamma, *scene, *x0, *seed, *speed, *strobe, *port, *listen, *follow;
    const char *scene_file, *dt, *solver, *tol, *starts, *T_max;
    const char *fps, *max_clients, *max_per_ip, *timeout, *duration, *export_path, *seconds;
    const char *rate, *slow_seconds;
    int open, quiet;
} opts;

/* ---- the terminal: URLs and a QR code ------------------------------------- */

static void print_qr(const char *text)
{
    QRcode *q = QRcode_encodeString(text, 0, QR_ECLEVEL_M, QR_MODE_8, 1);
    if (!q) {
        fprintf(stderr, "droplab live: no QR code: %s\n", strerror(errno));
        return;
    }
    /* two module rows a text line with half blocks; light modules drawn
     * (a dark terminal shows dark modules on light, as scanners want),
     * a quiet zone of 2 modules */
    const int w = q->width, qz = 2;
    for (int y = -qz; y < w + qz; y += 2) {
        fputs("  ", stdout);
        for (int x = -qz; x < w + qz; x++) {
            int top = y >= 0 && y < w && x >= 0 && x < w && (q->data[y * w + x] & 1);
            int bot = y + 1 >= 0 && y + 1 < w && x >= 0 && x < w && (q->data[(y + 1) * w + x] & 1);
            fputs(!top && !bot ? "\u2588" : !top ? "\u2580" : !bot ? "\u2584" : " ", stdout);
        }
        fputc('\n', stdout);
    }
    QRcode_free(q);
}

/* The viewers' URL and its QR code for the page, as JSON members to splice
 * into the configuration: "viewer":{"url":...,"local":0|1,"qr":["0110..",...]}
 * (a row of modules a string, '1' dark; no quiet zone: the page draws it).
 * A loopback URL gets no code: a phone cannot reach it.  Returns the length,
 * 0 when it does not fit. */
static size_t viewer_json(const char *url, int local, char *out, size_t size)
{
    int n = snprintf(out, size, "\"viewer\":{\"url\":\"%s\",\"local\":%d,\"qr\":[", url, local);
    if (n < 0 || (size_t)n >= size)
        return 0;
    size_t len = (size_t)n;
    QRcode *q = local ? NULL : QRcode_encodeString(url, 0, QR_ECLEVEL_M, QR_MODE_8, 1);
    for (int y = 0; q && y < q->width; y++) {
        if (len + (size_t)q->width + 4 >= size) {
            QRcode_free(q);
            return 0;
        }
        out[len++] = y ? ',' : '"';
        if (y)
            out[len++] = '"';
        for (int x = 0; x < q->width; x++)
            out[len++] = (q->data[y * q->width + x] & 1) ? '1' : '0';
        out[len++] = '"';
    }
    if (q)
        QRcode_free(q);
    if (len + 3 >= size)
        return 0;
    memcpy(out + len, "]}", 3);
    return len + 2;
}

/* The configuration for the page: the simulation's, with the viewers' URL
 * (and its QR code) added before its closing brace. */
static size_t config_json(const live_sim *ls, const char *mode, const char *viewer, char *buf,
                          size_t size)
{
    size_t len = live_sim_config_json(ls, mode, buf, size);
    if (!len || !viewer || buf[len - 1] != '}')
        return len;
    const size_t vn = strlen(viewer);
    if (len + vn + 2 >= size)
        return len; /* the page goes without the code rather than without its configuration */
    buf[len - 1] = ',';
    memcpy(buf + len, viewer, vn);
    memcpy(buf + len + vn, "}", 2);
    return len + vn + 1;
}

/* The address students type: the one given, or this machine's first
 * non-loopback IPv4 address when listening on all of them. */
static void public_host(const char *listen, char *out, size_t size)
{
    snprintf(out, size, strchr(listen, ':') ? "[%s]" : "%s", listen);
    if (strcmp(listen, "0.0.0.0") != 0 && strcmp(listen, "::") != 0)
        return;
    struct ifaddrs *ifs;
    if (getifaddrs(&ifs) != 0)
        return;
    for (struct ifaddrs *i = ifs; i; i = i->ifa_next) {
        if (!i->ifa_addr || i->ifa_addr->sa_family != AF_INET)
            continue;
        const struct in_addr *a = &((const struct sockaddr_in *)(const void *)i->ifa_addr)->sin_addr;
        if ((ntohl(a->s_addr) >> 24) == 127)
            continue;
        inet_ntop(AF_INET, a, out, (socklen_t)size);
        break;
    }
    freeifaddrs(ifs);
}

static int make_token(char *out)
{
    unsigned char b[LIVE_TOKEN_HEX / 2];
    size_t got = 0;
    while (got < sizeof b) {
        ssize_t n = getrandom(b + got, sizeof b - got, 0);
        if (n < 0 && errno != EINTR)
            return -1;
        if (n > 0)
            got += (size_t)n;
    }
    for (size_t i = 0; i < sizeof b; i++)
        snprintf(out + 2 * i, 3, "%02x", b[i]);
    return 0;
}

static void open_browser(const char *url)
{
    char *const argv[] = {(char *)"xdg-open", (char *)(uintptr_t)url, NULL};
    pid_t pid;
    if (posix_spawnp(&pid, "xdg-open", NULL, NULL, argv, environ) != 0)
        fprintf(stderr, "droplab live: --open: cannot run xdg-open: open %s yourself\n", url);
}

/* ---- following the shaker ---------------------------------------------- */

typedef struct follow_ctx {
    live_sim *ls;
    int changed;
} follow_ctx;

static void follow_set(void *user, double gamma, double f_hz)
{
    follow_ctx *fc = user;
    dl_err err;
    if (!isnan(f_hz) && live_sim_set_frequency(fc->ls, f_hz, &err) != DL_OK)
        fprintf(stderr, "droplab live: follow: f = %g Hz not applied: %s\n", f_hz, err.msg);
    if (!isnan(gamma)) {
        if (live_sim_set_gamma(fc->ls, gamma, &err) != DL_OK)
            fprintf(stderr, "droplab live: follow: gamma/gamma_F = %g not applied: %s\n", gamma,
                    err.msg);
        else
            fc->ls->driven_gamma = gamma;
    }
    fprintf(stderr, "droplab live: follow: the shaker set gamma/gamma_F = %.4g, f = %.6g Hz\n",
            fc->ls->gamma, fc->ls->f_hz);
    fc->changed = 1;
}

static void follow_log(void *user, const char *msg)
{
    follow_ctx *fc = user;
    fprintf(stderr, "droplab live: follow: %s\n", msg);
    /* the page names the file without its directory: the line stays short */
    const char *end = strstr(msg, ": "), *base = msg;
    for (const char *q = msg; end && q < end; q++)
        if (*q == '/')
            base = q + 1;
    snprintf(fc->ls->notice, sizeof fc->ls->notice, "shaker log %.230s", base);
}

/* The measured band of a followed hold log: a finished computation shown,
 * a new one started when the readings have moved enough (live_band.h). */
static void follow_band(live_sim *ls, live_band *lb, const live_follow *fw, double now)
{
    static dl_gamma_band nb;
    dl_status st;
    dl_err err;
    if (live_band_take(lb, &nb, &st, &err)) {
        ls->band_busy = 0;
        if (st != DL_OK) {
            fprintf(stderr, "droplab live: follow: the measured band: %s\n", err.msg);
            if (ls->band_state == 1)
                ls->band_state = 0;
        } else {
            ls->band = nb;
            ls->band_state = 2;
            dl_gamma_band_text(&nb, ls->band_text, sizeof ls->band_text);
            fprintf(stderr, "droplab live: follow: %s\n", ls->band_text);
            /* the model at the gamma measured in the dish, not the one set */
            if (nb.used > 0 && nb.mean != ls->gamma) {
                if (live_sim_set_gamma(ls, nb.mean, &err) == DL_OK)
                    ls->driven_gamma = nb.mean;
                else
                    fprintf(stderr, "droplab live: follow: measured gamma/gamma_F %g not applied: "
                                    "%s\n", nb.mean, err.msg);
            }
        }
    }
    if (live_band_due(lb, fw, now) && live_band_start(lb, fw, &ls->sc, now) == 0) {
        ls->band_busy = 1;
        if (ls->band_state == 0)
            ls->band_state = 1;
    }
}

/* ---- controls --------------------------------------------------------------- */

/* What `reset` goes back to: the settings the server started with. */
typedef struct start_state {
    char scene[32];
    double gamma, x0;
    live_speed speed;
} start_state;

static void apply(live_sim *ls, const live_control *c, const start_state *st, double frame_s)
{
    dl_err err;
    if (c->set & LIVE_SET_RESET) {
        /* the start again, whatever else the request says */
        if (strcmp(ls->scene->name, st->scene) != 0 && live_sim_set_scene(ls, st->scene, &err) != DL_OK)
            snprintf(ls->notice, sizeof ls->notice, "reset: scene %s: %.200s", st->scene, err.msg);
        if (ls->gamma != st->gamma && live_sim_set_gamma(ls, st->gamma, &err) != DL_OK)
            snprintf(ls->notice, sizeof ls->notice, "reset: gamma %g: %.200s", st->gamma, err.msg);
        live_sim_restart(ls, st->x0, &err);
        ls->speed = st->speed;
        ls->paused = 0;
        ls->driven_gamma = NAN;
        ls->notice[0] = '\0';
        return;
    }
    if (c->set & LIVE_SET_SCENE && live_sim_set_scene(ls, c->scene, &err) != DL_OK)
        snprintf(ls->notice, sizeof ls->notice, "scene %s: %.200s", c->scene, err.msg);
    if (c->set & LIVE_SET_GAMMA) {
        if (live_sim_set_gamma(ls, c->gamma, &err) != DL_OK) {
            snprintf(ls->notice, sizeof ls->notice, "gamma %g: %.200s", c->gamma, err.msg);
        } else {
            /* the presenter took over from the shaker (until its next change) */
            ls->notice[0] = '\0';
            ls->driven_gamma = NAN;
        }
    }
    if (c->set & LIVE_SET_RESTART)
        live_sim_restart(ls, c->x0, &err);
    if (c->set & LIVE_SET_PAUSE)
        ls->paused = c->pause;
    if (c->set & LIVE_SET_SPEED)
        ls->speed = c->speed;
    if (c->set & LIVE_SET_STEP) {
        /* one frame of the speed in force, then paused: slow10 steps 1/300 s
         * of the model, 0.13 T_F at 80 Hz */
        ls->paused = 0;
        live_sim_advance(ls, frame_s);
        ls->paused = 1;
    }
}

/* ---- the export --------------------------------------------------------------- */

/* Appends to a growing buffer; returns nonzero when out of memory. */
typedef struct grow {
    char *p;
    size_t len, cap;
} grow;

static int put(grow *g, const char *s, size_t n)
{
    if (g->len + n + 1 > g->cap) {
        size_t cap = g->cap ? g->cap : 65536;
        while (cap < g->len + n + 1)
            cap *= 2;
        char *q = realloc(g->p, cap);
        if (!q)
            return -1;
        g->p = q;
        g->cap = cap;
    }
    memcpy(g->p + g->len, s, n);
    g->len += n;
    g->p[g->len] = '\0';
    return 0;
}

static int puts_g(grow *g, const char *s) { return put(g, s, strlen(s)); }

/* The page with its style and script inline, and the recording before the
 * script: one file that needs nothing else. */
static int write_export(const char *path, const grow *rec)
{
    const live_asset *html = live_asset_find("/index.html"), *css = live_asset_find("/app.css"),
                     *js = live_asset_find("/app.js");
    static const char link[] = "<link rel=\"stylesheet\" href=\"/app.css\">";
    static const char script[] = "<script src=\"/app.js\"></script>";
    char *page = strndup((const char *)html->data, html->size);
    char *jstext = strndup((const char *)js->data, js->size);
    if (!page || !jstext) {
        free(page);
        free(jstext);
        cli_error("live", "out of memory");
        return 1;
    }
    char *at_link = strstr(page, link), *at_script = strstr(page, script);
    if (!at_link || !at_script || at_script < at_link || strstr(jstext, "</script") ||
        strstr(rec->p, "</") || strstr(rec->p, "<!--")) {
        free(page);
        free(jstext);
        cli_error("live", "--export: the page's assets do not have the expected form");
        return 1;
    }
    int have_model; /* the WebAssembly model, where droplab was built with it */
    char *model = live_web_scripts(&have_model);
    grow g = {0};
    int bad = put(&g, page, (size_t)(at_link - page)) || puts_g(&g, "<style>\n") ||
              put(&g, (const char *)css->data, css->size) || puts_g(&g, "</style>") ||
              put(&g, at_link + sizeof link - 1, (size_t)(at_script - at_link - (ptrdiff_t)sizeof link + 1)) ||
              puts_g(&g, "<script id=\"recording\" type=\"application/json\">") ||
              put(&g, rec->p, rec->len) || puts_g(&g, "</script>\n<script>\n") ||
              put(&g, jstext, strlen(jstext)) || puts_g(&g, "</script>") || !model ||
              puts_g(&g, model) || puts_g(&g, at_script + sizeof script - 1);
    free(page);
    free(jstext);
    free(model);
    if (bad) {
        free(g.p);
        cli_error("live", "out of memory for the export");
        return 1;
    }
    dl_out out;
    dl_err err;
    if (dl_out_open(&out, path, &err) != DL_OK) {
        free(g.p);
        cli_error("live", "--export: %s", err.msg);
        return 1;
    }
    fwrite(g.p, 1, g.len, out.fp);
    free(g.p);
    if (dl_out_commit(&out, &err) != DL_OK) {
        cli_error("live", "--export: %s", err.msg);
        return 1;
    }
    return 0;
}

/* The recording's JSON made smaller, in place: no blanks outside strings,
 * and numbers of more than 4 decimals (not in exponent form) rounded to 4.
 * A frame's values are in wavelengths (x), Y (heights: 0.039 mm at the
 * defaults), T_F and seconds: 1e-4 of any of them is far under a pixel of
 * the page, and under the 1/300 s between frames at slow10.  The text
 * never grows.  Returns the new length. */
static size_t compact_json(char *s, size_t n)
{
    size_t o = 0;
    for (size_t i = 0; i < n;) {
        const char c = s[i];
        if (c == '"') {
            s[o++] = s[i++];
            while (i < n && s[i] != '"') {
                if (s[i] == '\\' && i + 1 < n)
                    s[o++] = s[i++];
                s[o++] = s[i++];
            }
            if (i < n)
                s[o++] = s[i++];
        } else if (c == ' ' || c == '\n') {
            i++;
        } else if (c == '-' || (c >= '0' && c <= '9')) {
            size_t k = i + 1;
            while (k < n && s[k] && strchr("0123456789.eE+-", s[k]))
                k++;
            const char *dot = memchr(s + i, '.', k - i);
            int expo = memchr(s + i, 'e', k - i) || memchr(s + i, 'E', k - i);
            if (dot && !expo && (size_t)(s + k - dot - 1) > 4) {
                char tok[64], out[64];
                snprintf(tok, sizeof tok, "%.*s", (int)(k - i < 63 ? k - i : 63), s + i);
                dl_locale old = dl_c_locale_push();
                snprintf(out, sizeof out, "%.4f", strtod(tok, NULL));
                dl_c_locale_pop(old);
                size_t m = strlen(out);
                while (m > 1 && out[m - 1] == '0')
                    m--;
                if (out[m - 1] == '.')
                    m--;
                if (m == 2 && out[0] == '-' && out[1] == '0')
                    out[0] = '0', m = 1;
                memcpy(s + o, out, m); /* m <= k - i: four decimals replace more */
                o += m;
            } else {
                memmove(s + o, s + i, k - i);
                o += k - i;
            }
            i = k;
        } else {
            s[o++] = s[i++];
        }
    }
    s[o] = '\0';
    return o;
}

/* The lesson: `seconds` of the model, its first `slow_s` at the speed
 * chosen (slow motion: the bounce), the rest at real time (the statistics
 * grow: the histogram fills, docs/live.md), a frame every 1/fps s of the
 * wall clock at the speed of its part; statistics every 0.5 s of the
 * model.  The page plays it at the speed recorded or faster. */
static int do_export(live_sim *ls, const char *path, double seconds, double slow_s, long fps)
{
    static char buf[LIVE_STATS_MAX];
    const live_speed slow = ls->speed;
    const double T_F_s = ls->m.derived.T_F_s;
    if (slow_s > seconds)
        slow_s = seconds;
    const double slow_rate = live_sim_rate(ls) * T_F_s; /* model s per wall s */
    const double frames_d = slow_s / slow_rate * (double)fps + (seconds - slow_s) * (double)fps;
    if (frames_d > 40000.0) {
        cli_error("live", "--export: %.0f s of the model, %.0f s of it at %s, is %.0f frames (at "
                          "most 40000): a shorter --seconds or --slow-seconds, or a faster --speed",
                  seconds, slow_s, live_speed_name(slow), frames_d);
        return 2;
    }
    size_t n = live_sim_config_json(ls, "recorded", buf, sizeof buf);
    if (n == 0) {
        cli_error("live", "--export: configuration too large");
        return 1;
    }
    grow rec = {0}, st = {0};
    char head[128];
    snprintf(head, sizeof head, "{\"fps\":%ld,\"config\":", fps);
    int bad = puts_g(&rec, head) || put(&rec, buf, n) || puts_g(&rec, ",\"frames\":[") ||
              puts_g(&st, "],\"stats\":[");
    cli_progress pg;
    cli_progress_start(&pg, "recording", seconds);
    const double t0 = dl_T_to_s(&ls->m.params, dl_time_to_double(ls->T));
    double t = 0.0, next_stats = 0.0;
    long k = 0;
    while (!bad && t <= seconds + 1e-9) {
        n = live_sim_frame_json(ls, k + 1, buf, sizeof buf);
        bad = !n || (k && puts_g(&rec, ",")) || put(&rec, buf, compact_json(buf, n));
        if (!bad && t >= next_stats - 1e-9) {
            n = live_sim_stats_json(ls, buf, sizeof buf);
            char pre[64];
            snprintf(pre, sizeof pre, "%s{\"frame\":%ld,\"stats\":", next_stats > 0.0 ? "," : "", k);
            bad = !n || puts_g(&st, pre) || put(&st, buf, compact_json(buf, n)) || puts_g(&st, "}");
            next_stats += 0.5;
        }
        /* the slow part, then real time; wall seconds of each frame */
        if (ls->speed != LIVE_SPEED_REAL && t >= slow_s - 1e-9)
            ls->speed = LIVE_SPEED_REAL;
        live_sim_advance(ls, 1.0 / (double)fps);
        t = dl_T_to_s(&ls->m.params, dl_time_to_double(ls->T)) - t0;
        k++;
        cli_progress_update(&pg, t < seconds ? t : seconds);
    }
    cli_progress_end(&pg);
    bad = bad || put(&rec, st.p, st.len) || puts_g(&rec, "]}");
    free(st.p);
    if (bad) {
        free(rec.p);
        cli_error("live", "--export: out of memory or a frame too large");
        return 1;
    }
    int rc = write_export(path, &rec);
    if (!rc)
        printf("droplab live: wrote %s (%.1f s of the model, the first %.1f s at %s, the rest at "
               "real time; %ld frames at %ld a second; scene %s, gamma/gamma_F = %g; %.1f MB)\n",
               path, seconds, slow_s, live_speed_name(slow), k, fps, ls->scene->name, ls->gamma,
               (double)rec.len / 1e6);
    free(rec.p);
    return rc;
}

/* ---- serving ---------------------------------------------------------------- */

static int serve(live_sim *ls, const opts *o, const live_server_opts *so, const start_state *st,
                 long fps, double duration)
{
    static live_hub hub;
    static char buf[LIVE_STATS_MAX];
    live_hub_init(&hub);
    live_server *srv;
    dl_err err;
    if (live_server_start(&srv, &hub, so, &err) != DL_OK) {
        cli_error("live", "%s", err.msg);
        live_hub_destroy(&hub);
        return 1;
    }
    const int port = live_server_port(srv);
    const int loopback = strcmp(so->addr, "127.0.0.1") == 0 || strcmp(so->addr, "::1") == 0;
    /* The viewers' URL (no token) is what the projected page shows with its
     * QR code.  The presenter's URL carries the token in its fragment; the
     * page takes it from there and clears it from the address bar at once
     * (docs/live.md).  The presenter opens it on this machine: through
     * loopback when listening on every address. */
    char host[INET6_ADDRSTRLEN + 2], url[256], presenter[320];
    static char viewer[LIVE_CONFIG_MAX / 2];
    public_host(so->addr, host, sizeof host);
    snprintf(url, sizeof url, "http://%s:%d/", host, port);
    if (strcmp(so->addr, "0.0.0.0") == 0)
        snprintf(presenter, sizeof presenter, "http://127.0.0.1:%d/#token=%s", port, so->token);
    else if (strcmp(so->addr, "::") == 0)
        snprintf(presenter, sizeof presenter, "http://[::1]:%d/#token=%s", port, so->token);
    else
        snprintf(presenter, sizeof presenter, "%s#token=%s", url, so->token);
    if (!viewer_json(url, loopback, viewer, sizeof viewer))
        viewer[0] = '\0';
    printf("droplab live: serving %s on %s port %d\n", ls->scene->label, so->addr, port);
    if (loopback) {
        printf("  viewers (this machine only; --listen 0.0.0.0 for the room): %s\n", url);
    } else {
        printf("  viewers (students' phones on this network): %s\n", url);
        print_qr(url);
    }
    if (o->open) {
        /* this terminal may be on the projector: the token goes to the browser only */
        printf("  presenter: opened in the browser (the token is not printed with --open)\n");
    } else {
        printf("  presenter (may change the run: open it on this machine, keep this line off the "
               "projector): %s\n", presenter);
        printf("  token: %s\n", so->token);
    }
    printf("  Ctrl-C stops.\n");
    fflush(stdout);
    if (o->open)
        open_browser(presenter);

    live_follow fw;
    follow_ctx fc = {ls, 0};
    const live_follow_cb cb = {&fc, follow_set, follow_log};
    static live_band lb;
    live_band_init(&lb);
    if (o->follow) {
        live_follow_init(&fw, o->follow);
        live_follow_poll(&fw, &cb);
    }
    const double period = 1.0 / (double)fps, t_start = mono_s();
    double last = t_start, next_stats = t_start, next_follow = t_start + 0.2;
    long tick = 0, late = 0;
    int config_dirty = 1;
    char last_scene[32] = "";
    double last_f = NAN;
    while (!stop_flag) {
        const double now = mono_s();
        if (duration > 0.0 && now - t_start >= duration)
            break;
        live_control ctl[LIVE_QUEUE_MAX];
        int n = live_hub_take(&hub, ctl, LIVE_QUEUE_MAX);
        for (int i = 0; i < n; i++)
            apply(ls, &ctl[i], st, period);
        if (o->follow && now >= next_follow) {
            live_follow_poll(&fw, &cb);
            follow_band(ls, &lb, &fw, now);
            next_follow = now + 0.2;
        }
        /* a stall of the process (suspended, swapped) does not fast-forward
         * the droplet: at most a quarter second per tick */
        double dt = now - last;
        last = now;
        live_sim_advance(ls, dt < 0.25 ? dt : 0.25);
        if (strcmp(last_scene, ls->scene->name) != 0 || ls->f_hz != last_f) {
            snprintf(last_scene, sizeof last_scene, "%s", ls->scene->name);
            last_f = ls->f_hz;
            config_dirty = 1;
        }
        if (config_dirty) {
            size_t len = config_json(ls, loopback ? "local" : "class", viewer[0] ? viewer : NULL,
                                     buf, sizeof buf);
            if (len)
                live_hub_publish(&hub, 'c', buf, len);
            config_dirty = 0;
        }
        size_t len = live_sim_frame_json(ls, tick + 1, buf, sizeof buf);
        if (len)
            live_hub_publish(&hub, 'f', buf, len);
        if (now >= next_stats || n || fc.changed) {
            len = live_sim_stats_json(ls, buf, sizeof buf);
            if (len)
                live_hub_publish(&hub, 's', buf, len);
            next_stats = now + 0.5;
            fc.changed = 0;
        }
        pthread_mutex_lock(&hub.mu);
        hub.sim_s = dl_T_to_s(&ls->m.params, dl_time_to_double(ls->T));
        hub.wall_s = now - t_start;
        hub.late_ticks = late;
        pthread_mutex_unlock(&hub.mu);
        /* the next tick on an absolute schedule; a tick that overran is
         * counted and the schedule moves on (no burst of catch-up ticks) */
        tick++;
        double due = t_start + (double)tick * period, after = mono_s();
        if (after > due + period) {
            late++;
            tick = (long)((after - t_start) / period) + 1;
            due = t_start + (double)tick * period;
        }
        struct timespec ts;
        ts.tv_sec = (time_t)due;
        ts.tv_nsec = (long)((due - (double)ts.tv_sec) * 1e9);
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR && !stop_flag) {
        }
    }
    live_band_finish(&lb);
    printf("droplab live: stopped after %.1f s (%ld frames, %ld late ticks, %ld viewers in all, "
           "%ld dropped for not reading, %ld requests refused)\n",
           mono_s() - t_start, tick, late, hub.n.viewers_total, hub.n.dropped_slow, hub.n.refused);
    fflush(stdout);
    live_server_stop(srv);
    live_hub_destroy(&hub);
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct option lo[] = {
        {"lab", required_argument, 0, 'l'},        {"gamma", required_argument, 0, 'g'},
        {"scene", required_argument, 0, 's'},      {"x0", required_argument, 0, 'x'},
        {"seed", required_argument, 0, 'S'},       {"speed", required_argument, 0, 'v'},
        {"strobe-detune", required_argument, 0, 'D'}, {"port", required_argument, 0, 'p'},
        {"listen", required_argument, 0, 'L'},     {"open", no_argument, 0, 'o'},
        {"follow", required_argument, 0, 'f'},     {"fps", required_argument, 0, 'F'},
        {"max-clients", required_argument, 0, 'c'}, {"max-per-ip", required_argument, 0, 'i'},
        {"timeout", required_argument, 0, 't'},    {"duration", required_argument, 0, 'd'},
        {"export", required_argument, 0, 'e'},     {"seconds", required_argument, 0, 'n'},
        {"quiet", no_argument, 0, 'q'},            {"help", no_argument, 0, 'h'},
        {"rate", required_argument, 0, 'r'},      {"slow-seconds", required_argument, 0, 'w'},
        {"scene-file", required_argument, 0, 'E'}, {"dt", required_argument, 0, 'T'},
        {"solver", required_argument, 0, 'V'},    {"tol", required_argument, 0, 'O'},
        {"starts", required_argument, 0, 'N'},    {"T-max", required_argument, 0, 'M'},
        {0, 0, 0, 0}};
    opts o;
    memset(&o, 0, sizeof o);
    int c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", lo, NULL)) != -1) {
        switch (c) {
        case 'l': o.lab = optarg; break;
        case 'g': o.gamma = optarg; break;
        case 's': o.scene = optarg; break;
        case 'x': o.x0 = optarg; break;
        case 'S': o.seed = optarg; break;
        case 'v': o.speed = optarg; break;
        case 'D': o.strobe = optarg; break;
        case 'p': o.port = optarg; break;
        case 'L': o.listen = optarg; break;
        case 'o': o.open = 1; break;
        case 'f': o.follow = optarg; break;
        case 'F': o.fps = optarg; break;
        case 'c': o.max_clients = optarg; break;
        case 'i': o.max_per_ip = optarg; break;
        case 't': o.timeout = optarg; break;
        case 'd': o.duration = optarg; break;
        case 'e': o.export_path = optarg; break;
        case 'n': o.seconds = optarg; break;
        case 'q': o.quiet = 1; break;
        case 'r': o.rate = optarg; break;
        case 'w': o.slow_seconds = optarg; break;
        case 'E': o.scene_file = optarg; break;
        case 'T': o.dt = optarg; break;
        case 'V': o.solver = optarg; break;
        case 'O': o.tol = optarg; break;
        case 'N': o.starts = optarg; break;
        case 'M': o.T_max = optarg; break;
        case 'h': help(); return 0;
        default: return cli_usage_error("live");
        }
    }
    if (optind < argc) {
        cli_error("live", "unexpected argument '%s'", argv[optind]);
        return cli_usage_error("live");
    }
    double x0 = NAN, strobe = 1.0, seconds = 60.0, slow_s = 2.0, duration = 0.0, rate = 20.0;
    long seed = 1, port = 8080, fps = 30, max_clients = 100, max_per_ip = 16, timeout = 10;
    live_speed speed = LIVE_SPEED_SLOW10;
    if ((o.x0 && cli_double("live", "--x0", o.x0, -1000.0, 1000.0, &x0)) ||
        (o.seed && cli_long("live", "--seed", o.seed, 0, 2147483647L, &seed)) ||
        (o.strobe && cli_double("live", "--strobe-detune", o.strobe, 0.01, 10.0, &strobe)) ||
        (o.port && cli_long("live", "--port", o.port, 0, 65535, &port)) ||
        (o.fps && cli_long("live", "--fps", o.fps, 1, 60, &fps)) ||
        (o.max_clients && cli_long("live", "--max-clients", o.max_clients, 1, 1000, &max_clients)) ||
        (o.max_per_ip && cli_long("live", "--max-per-ip", o.max_per_ip, 1, 1000, &max_per_ip)) ||
        (o.timeout && cli_long("live", "--timeout", o.timeout, 1, 3600, &timeout)) ||
        (o.duration && cli_double("live", "--duration", o.duration, 0.0, 1e7, &duration)) ||
        (o.seconds && cli_double("live", "--seconds", o.seconds, 0.1, 600.0, &seconds)) ||
        (o.slow_seconds && cli_double("live", "--slow-seconds", o.slow_seconds, 0.0, 60.0, &slow_s)) ||
        (o.rate && cli_double("live", "--rate", o.rate, 0.1, 10000.0, &rate)))
        return 2;
    if (o.speed && live_speed_parse(o.speed, &speed)) {
        cli_error("live", "--speed %s: allowed real, slow10, slow100, strobe", o.speed);
        return 2;
    }
    if (o.export_path && (o.follow || o.listen || o.port || o.open)) {
        cli_error("live", "--export writes a file and serves nothing: drop --port, --listen, "
                          "--open and --follow");
        return 2;
    }
    live_sim ls;
    dl_err err;
    const live_layers ly = {o.scene_file, o.lab, o.gamma, o.dt, o.solver, o.tol, o.starts, o.T_max};
    if (live_sim_init(&ls, &ly, o.scene ? o.scene : "paper", x0, (unsigned long)seed, strobe,
                      &err) != DL_OK) {
        cli_error("live", "%s", err.msg);
        live_sim_free(&ls);
        return 2;
    }
    ls.speed = speed;
    int rc;
    if (o.export_path) {
        rc = do_export(&ls, o.export_path, seconds, slow_s, fps);
    } else {
        char token[LIVE_TOKEN_HEX + 1];
        if (make_token(token)) {
            cli_error("live", "no random token: %s", strerror(errno));
            live_sim_free(&ls);
            return 1;
        }
        live_server_opts so = {o.listen ? o.listen : "127.0.0.1", (int)port,
                               (unsigned)max_clients, (unsigned)max_per_ip, (unsigned)timeout,
                               rate, 6.0 * rate, token, o.quiet};
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_stop;
        sigemptyset(&sa.sa_mask);
        sigaction(SIGINT, &sa, NULL);
        sigaction(SIGTERM, &sa, NULL);
        signal(SIGPIPE, SIG_IGN);
        start_state st = {"", ls.gamma, ls.x0, ls.speed};
        snprintf(st.scene, sizeof st.scene, "%s", ls.scene->name);
        rc = serve(&ls, &o, &so, &st, fps, duration);
    }
    live_sim_free(&ls);
    return rc;
}

const cli_command cmd_live = {"live", "a browser page of the model running, for a class", run};
