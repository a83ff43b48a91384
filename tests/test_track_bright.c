/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The tracker on bright-lit frames: animate's renderer (dl_render) draws the
 * dish and the droplet walking along the channel; here two fixed bright
 * spots that flicker (a lamp's reflections on the bath: one in 35 % of the
 * frames, as bright as the droplet, one in 60 %) and a broad reflection
 * drifting along the channel are added, and the frames are written as
 * numbered PGM images: every frame (30 fps), and every 44th (as the walkers'
 * sets are).  Measured against the truth: the fraction of frames within
 * 2 px, the fraction marked ok, and the precision of ok (of the ok frames,
 * those within 2 px), which must be 99 % at least: "ok" is a promise. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dl_render.h"
#include "dl_track.h"
#include "test_util.h"

#define W 640
#define H 480

typedef struct truth {
    long frame;
    double x, y;
} truth;

static double urand(unsigned long long *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return (double)((*s * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

/* adds a Gaussian spot of peak amp (grey levels) and sd sig px at (x, y) */
static void add_spot(unsigned char *g, double x, double y, double amp, double sig)
{
    int r = (int)ceil(4 * sig);
    for (int yy = (int)y - r; yy <= (int)y + r; yy++)
        for (int xx = (int)x - r; xx <= (int)x + r; xx++) {
            if (xx < 0 || yy < 0 || xx >= W || yy >= H)
                continue;
            double d2 = (xx - x) * (xx - x) + (yy - y) * (yy - y);
            double v = g[yy * W + xx] + amp * exp(-d2 / (2 * sig * sig));
            g[yy * W + xx] = (unsigned char)(v > 255 ? 255 : v);
        }
}

/* a binary PGM: the quickest image FFmpeg's image2 reads */
static void write_pgm(const char *path, const unsigned char *g)
{
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    fprintf(fp, "P5\n%d %d\n255\n", W, H);
    assert_int_equal(fwrite(g, 1, (size_t)W * H, fp), (size_t)W * H);
    assert_int_equal(fclose(fp), 0);
}

/* Renders n frames, frame numbers 0, every, 2 every...; the walk is the
 * same in time whatever the spacing. */
static void render_set(const char *dir, int n, int every, truth *tr)
{
    dl_render_opts ro;
    dl_render_opts_default(&ro);
    ro.width = W;
    ro.height = H;
    ro.noise_sd = 3;
    ro.blur_px = 0.8;
    ro.vignette = 0.2;
    ro.seed = 7;
    dl_render rd;
    dl_err err;
    assert_ok(dl_render_init(&rd, &ro, &err), err);
    unsigned char *g = malloc(W * H);
    assert_non_null(g);
    unsigned long long rng = 0x9E3779B97F4A7C15ull;
    double s = 0, v = 12; /* mm, mm/s: a walker's speed */
    const double Rc = ro.channel_radius_mm, dt = 1.0 / 30;
    double ax, ay, bx, by;
    dl_render_map(&rd, Rc * cos(1.0), Rc * sin(1.0), &ax, &ay);
    dl_render_map(&rd, Rc * cos(-2.0), Rc * sin(-2.0), &bx, &by);
    long f = 0;
    for (int k = 0; k < n; k++) {
        for (; f < (long)k * every; f++) { /* the walk, frame by frame */
            v += (12 - v) / 2.0 * dt + 6.0 * sqrt(dt) * (urand(&rng) - 0.5) * 3.46;
            s += v * dt;
        }
        double sub[4];
        for (int i = 0; i < 4; i++)
            sub[i] = s + v * dt * 0.5 * ((i + 0.5) / 4 - 0.5);
        double x, y;
        dl_render_frame(&rd, sub, 4, g, &x, &y);
        tr[k] = (truth){(long)k * every, x, y};
        /* the lamp's reflections flicker with the bath's surface */
        unsigned long long h = (unsigned long long)(k + 1) * 0x2545F4914F6CDD1Dull;
        if ((h >> 33) % 100 < 35)
            add_spot(g, ax, ay, 110, 1.8);
        if ((h >> 17) % 100 < 60)
            add_spot(g, bx, by, 80, 1.5);
        /* a broad, faint reflection drifting along the channel */
        double a = 0.3 + 0.9 * k / n;
        double rx, ry;
        dl_render_map(&rd, Rc * cos(a), Rc * sin(a), &rx, &ry);
        add_spot(g, rx, ry, 22, 9);
        char path[512];
        snprintf(path, sizeof path, "%s/f%ld.pgm", dir, (long)k * every);
        write_pgm(path, g);
    }
    free(g);
    dl_render_free(&rd);
}

typedef struct score {
    int frames, within, ok, ok_within;
} score;

static score track_set(const char *dir, const truth *tr, int n)
{
    dl_track_opts o;
    dl_track_opts_default(&o);
    o.fps = 30;
    dl_track_result r;
    dl_err err;
    assert_ok(dl_track_run(dir, &o, &r, &err), err);
    assert_int_equal(r.n, n);
    score sc = {0};
    for (size_t i = 0; i < r.n; i++) {
        const dl_track_row *row = &r.rows[i];
        assert_int_equal(row->frame, tr[i].frame);
        sc.frames++;
        int good = !isnan(row->x_px) && hypot(row->x_px - tr[i].x, row->y_px - tr[i].y) <= 2;
        sc.within += good;
        if (row->status == DL_FRAME_OK) {
            sc.ok++;
            sc.ok_within += good;
        }
    }
    dl_track_free(&r);
    return sc;
}

static void cleanup(const char *dir, const truth *tr, int n)
{
    for (int k = 0; k < n; k++) {
        char path[512];
        snprintf(path, sizeof path, "%s/f%ld.pgm", dir, tr[k].frame);
        unlink(path);
    }
    rmdir(dir);
}

static void run_case(int n, int every, double min_within, double min_ok)
{
    char dir[] = "/tmp/droplab-bright-XXXXXX";
    assert_non_null(mkdtemp(dir));
    truth *tr = calloc((size_t)n, sizeof *tr);
    assert_non_null(tr);
    render_set(dir, n, every, tr);
    score sc = track_set(dir, tr, n);
    cleanup(dir, tr, n);
    free(tr);
    double within = (double)sc.within / sc.frames, okf = (double)sc.ok / sc.frames;
    double prec = sc.ok ? (double)sc.ok_within / sc.ok : 1;
    print_message("every %d frame(s): %d frames, %.1f %% within 2 px, %.1f %% ok, of the ok "
                  "%.1f %% within 2 px\n", every, sc.frames, 100 * within, 100 * okf,
                  100 * prec);
    /* "ok" is a promise: 99 % of the ok frames within 2 px */
    assert_true(prec >= 0.99);
    assert_true(within >= min_within);
    assert_true(okf >= min_ok);
}

static void test_bright_every_frame(void **state)
{
    (void)state;
    run_case(90, 1, 0.95, 0.80);
}

static void test_bright_every_44th_frame(void **state)
{
    (void)state;
    run_case(90, 44, 0.93, 0.80); /* measured 95.6 % within, 95.6 % ok: 3 frames lost */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bright_every_frame),
        cmocka_unit_test(test_bright_every_44th_frame),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
