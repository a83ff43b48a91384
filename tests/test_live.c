/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* droplab live's parts that take input, on buffers: routes, the token, the
 * control form, the session log's rows and its tail; and the simulation
 * behind the page (its clock, its drawing invariants). */
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "test_util.h"

#include "dl_params.h"
#include "live_follow.h"
#include "live_http.h"
#include "live_req.h"
#include "live_sim.h"

static void test_routes(void **state)
{
    (void)state;
    const live_asset *a;
    assert_int_equal(live_route_find("GET", "/", &a), LIVE_ROUTE_ASSET);
    assert_string_equal(a->path, "/index.html");
    assert_int_equal(live_route_find("GET", "/app.js?x=1", &a), LIVE_ROUTE_ASSET);
    assert_int_equal(live_route_find("HEAD", "/app.css", &a), LIVE_ROUTE_ASSET);
    assert_int_equal(live_route_find("GET", "/stream", &a), LIVE_ROUTE_STREAM);
    assert_int_equal(live_route_find("GET", "/api/state", &a), LIVE_ROUTE_STATE);
    assert_int_equal(live_route_find("POST", "/api/control", &a), LIVE_ROUTE_CONTROL);
    /* only exact paths: nothing is looked up on the file system */
    static const char *const bad[] = {"/../index.html", "/./app.js", "//app.js", "/app.js/",
                                      "/APP.JS", "/page/app.js", "/etc/passwd",
                                      "/stream/x", "/api/state/../control"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        assert_int_equal(live_route_find("GET", bad[i], &a), LIVE_ROUTE_NOT_FOUND);
        assert_null(a);
    }
    /* not origin-form at all: a fragment (the fuzzer's "/#.." routed to
     * index.html before), no leading "/", a space, a backslash, a control
     * or non-ASCII byte */
    static const char *const invalid[] = {"/#..", "/#", "/index.html#x", "", "app.js", "*",
                                          "http://x/", "/a b", "/index.html\\", "/\x01",
                                          "/\xc3\xa9", "/<script>", "/app.js\"", "/{x}"};
    for (size_t i = 0; i < sizeof invalid / sizeof invalid[0]; i++) {
        assert_int_equal(live_route_find("GET", invalid[i], &a), LIVE_ROUTE_BAD_REQUEST);
        assert_null(a);
    }
    assert_int_equal(live_route_find("GET", "/app.js?x=%41&y=a:b@c", &a), LIVE_ROUTE_ASSET);
    char longurl[LIVE_URL_MAX + 10];
    memset(longurl, 'a', sizeof longurl - 1);
    longurl[0] = '/';
    longurl[sizeof longurl - 1] = '\0';
    assert_int_equal(live_route_find("GET", longurl, &a), LIVE_ROUTE_NOT_FOUND);
    assert_int_equal(live_route_find("POST", "/", &a), LIVE_ROUTE_BAD_METHOD);
    assert_int_equal(live_route_find("GET", "/api/control", &a), LIVE_ROUTE_BAD_METHOD);
    assert_int_equal(live_route_find("DELETE", "/stream", &a), LIVE_ROUTE_BAD_METHOD);
    assert_int_equal(live_route_find(NULL, "/", &a), LIVE_ROUTE_NOT_FOUND);
    char nul[] = "/index.html%00.js", ok[] = "/app%2Ejs", plus[] = "a+b%20c";
    assert_int_equal(live_url_unescape(nul), strlen("/index.html%00.js"));
    assert_int_equal(live_route_find("GET", nul, &a), LIVE_ROUTE_NOT_FOUND);
    live_url_unescape(ok);
    assert_string_equal(ok, "/app.js");
    live_url_unescape(plus);
    assert_string_equal(plus, "a+b c"); /* '+' is a space in forms only */
}

static void test_token(void **state)
{
    (void)state;
    const char *t = "0123456789abcdef0123456789abcdef";
    assert_true(live_token_ok(t, "0123456789abcdef0123456789abcdef"));
    assert_false(live_token_ok(t, NULL));
    assert_false(live_token_ok(t, ""));
    assert_false(live_token_ok(t, "0123456789abcdef0123456789abcde"));   /* a prefix */
    assert_false(live_token_ok(t, "0123456789abcdef0123456789abcdef0")); /* longer */
    assert_false(live_token_ok(t, "1123456789abcdef0123456789abcdef"));
    assert_false(live_token_ok("", ""));
}

static int parse(const char *body, live_control *c, char *why)
{
    return live_control_parse(body, strlen(body), c, why, 256);
}

static void test_control(void **state)
{
    (void)state;
    live_control c;
    char why[256];
    assert_int_equal(parse("gamma=1.03", &c, why), 0);
    assert_int_equal(c.set, LIVE_SET_GAMMA);
    assert_close(c.gamma, 1.03, 0.0);
    assert_int_equal(parse("speed=strobe&pause=1&scene=drag&restart=random", &c, why), 0);
    assert_int_equal(c.set, LIVE_SET_SPEED | LIVE_SET_PAUSE | LIVE_SET_SCENE | LIVE_SET_RESTART);
    assert_int_equal(c.speed, LIVE_SPEED_STROBE);
    assert_int_equal(c.pause, 1);
    assert_string_equal(c.scene, "drag");
    assert_true(isnan(c.x0));
    assert_int_equal(parse("step=1&reset=1", &c, why), 0);
    assert_int_equal(c.set, LIVE_SET_STEP | LIVE_SET_RESET);
    assert_int_equal(parse("restart=%2D0.25", &c, why), 0); /* percent-encoded */
    assert_close(c.x0, -0.25, 0.0);
    /* the registry's range, both ends included */
    const dl_field *f = dl_field_find("bath", "gamma_ratio");
    char body[64];
    snprintf(body, sizeof body, "gamma=%.17g", f->max);
    assert_int_equal(parse(body, &c, why), 0);
    snprintf(body, sizeof body, "gamma=%.17g", f->max + 1e-9);
    assert_int_equal(parse(body, &c, why), -1);
    assert_non_null(strstr(why, "out of range"));
    snprintf(body, sizeof body, "gamma=%.17g", f->min - 1e-9);
    assert_int_equal(parse(body, &c, why), -1);
    static const char *const bad[] = {
        "", "gamma", "gamma=", "gamma=nan", "gamma=inf", "gamma=1e999", "gamma=1,03",
        "gamma=1.0x", "gamma=0x1p0", "gamma=1&gamma=1", "colour=red", "pause=yes",
        "speed=warp", "scene=/etc/passwd", "restart=2000", "&", "=1", "gamma=1.0%00",
        "step=0", "step=", "reset=2", "step=1&step=1"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        why[0] = '\0';
        if (parse(bad[i], &c, why) != -1)
            fail_msg("'%s' was accepted", bad[i]);
        assert_true(why[0] != '\0');
    }
    /* sizes: the limit and one past it; a NUL inside the body */
    char big[LIVE_BODY_MAX + 2];
    memset(big, '0', sizeof big);
    memcpy(big, "gamma=1.", 8);
    assert_int_equal(live_control_parse(big, LIVE_BODY_MAX, &c, why, sizeof why), 0);
    assert_int_equal(live_control_parse(big, LIVE_BODY_MAX + 1, &c, why, sizeof why), -1);
    assert_int_equal(live_control_parse("gamma=1\0x", 9, &c, why, sizeof why), -1);
    assert_non_null(strstr(why, "NUL"));
}

static void test_follow_row(void **state)
{
    (void)state;
    double g, f;
    char why[256];
    assert_int_equal(live_follow_parse_row("0.100000,running,1.03,0.2,0.2,80,\"\"", &g, &f, why,
                                           sizeof why),
                     LIVE_ROW_DATA);
    assert_close(g, 1.03, 0.0);
    assert_close(f, 80.0, 0.0);
    assert_int_equal(live_follow_parse_row("1.5,idle,nan,0,0,79.5,\"level 0.3, go\"", &g, &f, why,
                                           sizeof why),
                     LIVE_ROW_DATA);
    assert_true(isnan(g)); /* not calibrated */
    assert_close(f, 79.5, 0.0);
    /* the shaker's state names (shk_state_name) */
    assert_int_equal(live_follow_parse_row("0.2,ramping-up,0.5,0.1,0.3,80,\"\"", &g, &f, why,
                                           sizeof why),
                     LIVE_ROW_DATA);
    /* shaker --hold's rows: seven measurement columns before the event */
    assert_int_equal(live_follow_parse_row("t_s,state,gamma_over_gammaF,level_fullscale,"
                                           "target_fullscale,frequency_hz,"
                                           "measured_gamma_over_gammaF,measured_se,measured_g,"
                                           "harmonic2_pct,harmonic3_pct,hold,sensor,event",
                                           &g, &f, why, sizeof why),
                     LIVE_ROW_HEADER);
    assert_int_equal(live_follow_parse_row("3.2,running,1.047,0.2168,0.2168,80,1.04702,4e-05,"
                                           "4.4917,0.01,0.07,hold,ok,\"\"",
                                           &g, &f, why, sizeof why),
                     LIVE_ROW_DATA);
    assert_close(g, 1.047, 0.0);
    assert_int_equal(live_follow_parse_row("3.2,running,1.047,0.2168,0.2168,80,1.04702,4e-05,"
                                           "4.4917,hold,ok,\"\"",
                                           &g, &f, why, sizeof why),
                     LIVE_ROW_BAD); /* two measurement columns missing */
    /* since the shaker logs h/v: one more column after the event, a
     * number, nan or '-' (one axis); the event may hold commas and "" */
    assert_int_equal(live_follow_parse_row("t_s,state,gamma_over_gammaF,level_fullscale,"
                                           "target_fullscale,frequency_hz,"
                                           "measured_gamma_over_gammaF,measured_se,measured_g,"
                                           "harmonic2_pct,harmonic3_pct,hold,sensor,event,"
                                           "h_over_v_pct",
                                           &g, &f, why, sizeof why),
                     LIVE_ROW_HEADER);
    static const char *const hv[] = {",3.1", ",-", ",nan", ""};
    for (size_t i = 0; i < sizeof hv / sizeof hv[0]; i++) {
        char row[256];
        snprintf(row, sizeof row,
                 "3.2,running,1.047,0.2168,0.2168,80,1.04702,4e-05,4.4917,0.01,0.07,frozen,"
                 "stalled,\"sensor: no new samples for 1 s, \"\"phyphox\"\" stalled\"%s",
                 hv[i]);
        if (live_follow_parse_row(row, &g, &f, why, sizeof why) != LIVE_ROW_DATA)
            fail_msg("'%s' refused: %s", row, why);
    }
    assert_int_equal(live_follow_parse_row("3.2,running,1.047,0.2168,0.2168,80,1.04702,4e-05,"
                                           "4.4917,0.01,0.07,hold,ok,\"\",x",
                                           &g, &f, why, sizeof why),
                     LIVE_ROW_BAD); /* h/v not a number */
    assert_int_equal(live_follow_parse_row("0.1,running,1.03,0.2,0.2,80,\"\",3.1", &g, &f, why,
                                           sizeof why),
                     LIVE_ROW_BAD); /* no h/v column without the measurement's */
    assert_int_equal(live_follow_parse_row("0.1,running,1.03,0.2,0.2,80,\"a\"b\"", &g, &f, why,
                                           sizeof why),
                     LIVE_ROW_BAD); /* a lone quote inside the event */
    assert_int_equal(live_follow_parse_row("# droplab", &g, &f, why, sizeof why), LIVE_ROW_COMMENT);
    assert_int_equal(live_follow_parse_row("t_s,state,gamma_over_gammaF,level_fullscale,"
                                           "target_fullscale,frequency_hz,event",
                                           &g, &f, why, sizeof why),
                     LIVE_ROW_HEADER);
    static const char *const bad[] = {
        "",
        "0.1,running,1.03,0.2,0.2,80",          /* cut before the event */
        "0.1,running,1.03,0.2,0.2,80,\"",       /* cut inside it */
        "0.1,running,1.0",                      /* cut mid-line */
        "-1,running,1.03,0.2,0.2,80,\"\"",      /* negative time */
        "0.1,Running!,1.03,0.2,0.2,80,\"\"",    /* not a state */
        "0.1,running,2.5,0.2,0.2,80,\"\"",      /* gamma out of the registry's range */
        "0.1,running,1.03,0.2,0.2,0.5,\"\"",    /* f out of range */
        "0.1,running,1.03,x,0.2,80,\"\"",
        "0.1,running,1,03,0.2,0.2,80,\"\"",     /* a decimal comma */
        "0.1,,1.03,0.2,0.2,80,\"\""};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        why[0] = '\0';
        if (live_follow_parse_row(bad[i], &g, &f, why, sizeof why) != LIVE_ROW_BAD)
            fail_msg("'%s' was not refused", bad[i]);
        assert_true(why[0] != '\0');
    }
}

typedef struct seen {
    double gamma[16], f[16];
    int n;
    char logs[4096];
} seen;

static void on_set(void *user, double g, double f)
{
    seen *s = user;
    if (s->n < 16) {
        s->gamma[s->n] = g;
        s->f[s->n] = f;
        s->n++;
    }
}

static void on_log(void *user, const char *msg)
{
    seen *s = user;
    strncat(s->logs, msg, sizeof s->logs - strlen(s->logs) - 2);
    strcat(s->logs, "\n");
}

static void append(const char *path, const char *text, const char *mode)
{
    FILE *fp = fopen(path, mode);
    assert_non_null(fp);
    fputs(text, fp);
    fclose(fp);
}

static void test_follow_tail(void **state)
{
    (void)state;
    char dir[] = "/tmp/droplab-follow-XXXXXX", path[256], tmp[300];
    assert_non_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/session.csv", dir);
    live_follow fw;
    seen s;
    memset(&s, 0, sizeof s);
    const live_follow_cb cb = {&s, on_set, on_log};
    live_follow_init(&fw, path);
    live_follow_poll(&fw, &cb);
    assert_non_null(strstr(s.logs, "not there"));
    static const char hdr[] =
        "t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,event\n";
    append(path, "# shaker\n", "w");
    append(path, hdr, "a");
    append(path, "0.0,running,1.02,0.2,0.2,80,\"\"\n0.1,running,1.0", "a");
    live_follow_poll(&fw, &cb);
    assert_int_equal(s.n, 1); /* the cut row waits for its newline */
    assert_close(s.gamma[0], 1.02, 0.0);
    assert_close(s.f[0], 80.0, 0.0);
    append(path, "35,0.2,0.2,80,\"\"\n0.2,running,1.035,0.2,0.2,80,\"\"\n", "a");
    live_follow_poll(&fw, &cb);
    assert_int_equal(s.n, 2); /* the unchanged repeat is no change */
    assert_close(s.gamma[1], 1.035, 0.0);
    assert_true(isnan(s.f[1]));
    append(path, "junk\n0.3,running,1.04,0.2,0.2,81,\"\"\n0.4,running,1.0", "a");
    live_follow_poll(&fw, &cb);
    assert_non_null(strstr(s.logs, "session.csv:6: skipped"));
    assert_int_equal(s.n, 3);
    assert_close(s.f[2], 81.0, 0.0);
    /* replaced while a line was cut: read from the start, the cut said */
    snprintf(tmp, sizeof tmp, "%s.new", path);
    append(tmp, hdr, "w");
    append(tmp, "0.0,running,1.01,0.2,0.2,81,\"\"\n", "a");
    assert_int_equal(rename(tmp, path), 0);
    live_follow_poll(&fw, &cb);
    assert_non_null(strstr(s.logs, "cut mid-line"));
    assert_non_null(strstr(s.logs, "replaced"));
    assert_int_equal(s.n, 4);
    assert_close(s.gamma[3], 1.01, 0.0);
    /* shrunk in place: again from the start (the header first) */
    append(path, "0.0,running,1.015,0.2,0.2,81,\"\"\n", "w");
    live_follow_poll(&fw, &cb);
    assert_non_null(strstr(s.logs, "shrank"));
    assert_non_null(strstr(s.logs, "a row before the header"));
    assert_int_equal(s.n, 4);
    /* an overlong line is skipped whole */
    char *huge = malloc(LIVE_FOLLOW_LINE_MAX * 2);
    assert_non_null(huge);
    memset(huge, '1', LIVE_FOLLOW_LINE_MAX * 2 - 2);
    huge[LIVE_FOLLOW_LINE_MAX * 2 - 2] = '\n';
    huge[LIVE_FOLLOW_LINE_MAX * 2 - 1] = '\0';
    append(path, huge, "a");
    free(huge);
    live_follow_poll(&fw, &cb);
    assert_non_null(strstr(s.logs, "longer than"));
    unlink(path);
    rmdir(dir);
}

/* A finished log (the shaker renames its file at its end) read at once:
 * no replay of its rows down to the bath at rest; one change, the last
 * driven state; its end said.  A shaker still writing that ramps down is
 * not followed down either. */
static void test_follow_ended(void **state)
{
    (void)state;
    char dir[] = "/tmp/droplab-follow-XXXXXX", path[256], tmp[300];
    assert_non_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/session.csv", dir);
    snprintf(tmp, sizeof tmp, "%s.tmp.Xy12Zq", path);
    static const char log[] =
        "# droplab shaker session log\n"
        "t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,event\n"
        "0.000000,ramping-up,0,0,0.25,80,\"\"\n"
        "0.100000,ramping-up,0.5,0.12,0.25,80,\"\"\n"
        "0.200000,running,1.03,0.25,0.25,80,\"\"\n"
        "0.300000,running,1.03,0.25,0.25,80,\"\"\n"
        "0.400000,ramping-down,0.5,0.12,0,80,\"\"\n"
        "0.500000,stopped,0,0,0,80,\"\"\n";
    live_follow fw;
    seen s;
    memset(&s, 0, sizeof s);
    const live_follow_cb cb = {&s, on_set, on_log};
    append(path, log, "w");
    live_follow_init(&fw, path);
    live_follow_poll(&fw, &cb);
    assert_int_equal(s.n, 1);
    assert_close(s.gamma[0], 1.03, 0.0);
    assert_close(s.f[0], 80.0, 0.0);
    assert_non_null(strstr(s.logs, "the shaker is ramping-down (t = 0.4 s)"));
    assert_non_null(strstr(s.logs, "log ended (t = 0.5 s, stopped): the model keeps the last "
                                   "driven state, gamma/gamma_F = 1.03, f = 80 Hz"));
    live_follow_poll(&fw, &cb);
    assert_int_equal(s.n, 1);
    assert_null(strstr(strstr(s.logs, "log ended") + 1, "log ended")); /* said once */
    /* a new run in progress beside it, newer: followed; its ramp down is not */
    memset(&s, 0, sizeof s);
    append(tmp, "t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,"
                "event\n0.0,running,1.04,0.25,0.25,80,\"\"\n", "w");
    struct timespec ts[2] = {{time(NULL) + 5, 0}, {time(NULL) + 5, 0}};
    utimensat(AT_FDCWD, tmp, ts, 0);
    live_follow_poll(&fw, &cb);
    assert_int_equal(s.n, 1);
    assert_close(s.gamma[0], 1.04, 0.0);
    append(tmp, "0.1,ramping-down,0.6,0.1,0,80,\"\"\n0.2,stopped,0,0,0,80,\"\"\n", "a");
    live_follow_poll(&fw, &cb);
    assert_int_equal(s.n, 1);
    assert_null(strstr(s.logs, "log ended")); /* not under its final name yet */
    assert_int_equal(rename(tmp, path), 0);
    live_follow_poll(&fw, &cb);
    assert_int_equal(s.n, 1);
    assert_non_null(strstr(s.logs, "log ended (t = 0.2 s, stopped)"));
    unlink(path);
    rmdir(dir);
}

static void test_sim_clock(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    live_sim ls;
    dl_err err;
    assert_int_equal(live_sim_init(&ls, NULL, "paper", 0.25, 1, 0.5, &err), DL_OK);
    /* the rates: real time is 1/T_F periods a second; strobe-matched D */
    assert_close(live_sim_rate(&ls), 40.0, 1e-12);
    ls.speed = LIVE_SPEED_SLOW100;
    assert_close(live_sim_rate(&ls), 0.4, 1e-12);
    ls.speed = LIVE_SPEED_STROBE;
    assert_close(live_sim_rate(&ls), 0.5, 0.0);
    ls.speed = LIVE_SPEED_REAL;
    /* advancing: T moves by wall time x rate, exactly in the whole/fraction
     * time (1e-9 T_F: the sum of 3000 additions of 4/3) */
    for (int k = 0; k < 3000; k++)
        live_sim_advance(&ls, 1.0 / 30.0);
    assert_close(dl_time_to_double(ls.T), 4000.0, 1e-9);
    assert_true(ls.events > 3000); /* about one impact a period */
    ls.paused = 1;
    const double T = dl_time_to_double(ls.T);
    live_sim_advance(&ls, 10.0);
    assert_close(dl_time_to_double(ls.T), T, 0.0);
    ls.paused = 0;
    /* the statistics: bounded x(t), the histogram fed */
    assert_true(ls.xt_n <= LIVE_XT_MAX && ls.xt_n > LIVE_XT_MAX / 4);
    assert_true(ls.vel.n > 2900);
    assert_true(ls.diff.n > 100);
    static char buf[LIVE_STATS_MAX];
    assert_true(live_sim_stats_json(&ls, buf, sizeof buf) > 0);
    assert_true(live_sim_config_json(&ls, "local", buf, sizeof buf) > 0);
    assert_int_equal(live_sim_frame_json(&ls, 1, buf, 100), 0); /* too small: refused, not cut */
    live_sim_free(&ls);
}

/* The picture's invariant: the droplet drawn is never inside the surface
 * (a shadowing step may put the model a step below it), and the wave
 * profile sent is the model's surface at the droplet's x. */
static void test_sim_frames(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    live_sim ls;
    dl_err err;
    static const char *const scenes[] = {"paper", "converged", "moving", "classic", "drag"};
    for (size_t s = 0; s < sizeof scenes / sizeof scenes[0]; s++) {
        assert_int_equal(live_sim_init(&ls, NULL, scenes[s], 0.25, 1, 1.0, &err), DL_OK);
        ls.speed = LIVE_SPEED_SLOW10;
        for (int k = 0; k < 600; k++) {
            live_sim_advance(&ls, 1.0 / 30.0);
            char buf[LIVE_FRAME_MAX];
            size_t n = live_sim_frame_json(&ls, k, buf, sizeof buf);
            assert_true(n > 0);
            double x, y;
            const char *px = strstr(buf, "\"x\": "), *py = strstr(buf, "\"y\": ");
            assert_non_null(px);
            assert_non_null(py);
            x = strtod(px + 5, NULL);
            y = strtod(py + 5, NULL);
            dl_surf su;
            dl_surface(&ls.m, ls.T.frac, x, &su);
            /* 1e-6 Y: the %.10g printing */
            if (!(y >= su.psi + dl_radius_offset(&ls.m, su.psi_x) - 1e-6 * (1.0 + fabs(y))))
                fail_msg("%s frame %d: droplet at y = %g inside the surface %g", scenes[s], k, y,
                         su.psi);
            /* the middle wave sample is the surface under the droplet */
            const char *ps = strstr(buf, "\"psi\": [");
            assert_non_null(ps);
            ps += 8;
            for (int i = 0; i < LIVE_WAVE_SAMPLES / 2; i++)
                ps = strchr(ps, ',') + 1;
            assert_close_msg(strtod(ps, NULL), su.psi, 1e-4 * (1.0 + fabs(su.psi)), scenes[s]);
        }
        assert_string_equal(ls.notice, "");
        live_sim_free(&ls);
    }
    /* a gamma change goes on from the flight; out of range is refused */
    assert_int_equal(live_sim_init(&ls, NULL, "paper", 0.25, 1, 1.0, &err), DL_OK);
    live_sim_advance(&ls, 0.5);
    assert_int_equal(live_sim_set_gamma(&ls, 1.01, &err), DL_OK);
    assert_close(ls.gamma, 1.01, 0.0);
    assert_int_equal(live_sim_set_gamma(&ls, 5.0, &err), DL_EINVAL);
    assert_close(ls.gamma, 1.01, 0.0);
    assert_int_equal(live_sim_set_frequency(&ls, 70.0, &err), DL_OK);
    assert_close(ls.m.derived.T_F_s, 2.0 / 70.0, 1e-15);
    assert_int_equal(live_sim_set_scene(&ls, "nope", &err), DL_EINVAL);
    assert_int_equal(live_sim_set_scene(&ls, "converged", &err), DL_OK);
    live_sim_advance(&ls, 0.5);
    live_sim_free(&ls);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_routes),      cmocka_unit_test(test_token),
        cmocka_unit_test(test_control),     cmocka_unit_test(test_follow_row),
        cmocka_unit_test(test_follow_tail), cmocka_unit_test(test_follow_ended),
        cmocka_unit_test(test_sim_clock),
        cmocka_unit_test(test_sim_frames),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
