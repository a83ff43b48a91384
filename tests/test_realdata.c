/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Real files from real classrooms (../shared/real-data, read in place,
 * never copied): every one is read right, with the numbers it must give,
 * or refused with a message saying what it is and what to do.  Then files
 * like them built here (test names say "constructed"): decimal commas, a
 * byte order mark, CRLF, a zip with the GPS export first, a multi-track
 * Tracker export, a .trk with a rotated and scaled coordinate system, an
 * .xlsx workbook, Sensor Logger without seconds_elapsed (the .xls reader's
 * constructed workbooks are in test_xls).
 *
 * None of the real accelerometer files was recorded on a shaker: a phone
 * on a table, in a hand, in a lift.  "Right" for them is no 80 Hz shake:
 * the fitted amplitude is flagged as noise (DL_ACCEL_WEAK: under 5
 * standard errors) and is small. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zip.h>

#include "dl_accel.h"
#include "dl_compare.h"
#include "dl_observe.h"
#include "dl_sheet.h"
#include "dl_table.h"
#include "dl_trk.h"
#include "test_util.h"

/* the link tests/run.sh points at the real files (tests/real_data.sh) */
#ifndef DL_REAL_DATA
#define DL_REAL_DATA "build/real-data/"
#endif
#define REAL DL_REAL_DATA
#define G 9.81

static const dl_accel_read_opts ropts = {0, G};

static int have_real(void)
{
    return access(REAL "README.md", R_OK) == 0;
}

#define NEED_REAL()                                                                      \
    do {                                                                                 \
        if (!have_real()) {                                                              \
            print_message("skip: " REAL " is not there: make real-data fetches the files\n");\
            skip();                                                                      \
        }                                                                                \
    } while (0)

/* ---- accelerometer recordings ------------------------------------------- */

typedef struct accel_case {
    const char *file;
    size_t n;          /* samples: the file's data rows */
    int axes;          /* acceleration axes found */
    double offset;     /* the vertical axis' constant, m/s^2 (gravity or ~0), NaN = any */
    double rate_hz;    /* mean rate, NaN = any */
    const char *source; /* part of the source description */
} accel_case;

/* Reads, analyses at 80 Hz and checks "no shake": the amplitude is noise
 * (flagged weak) and below 0.02 g (a driven dish is near 1 g and more). */
static void read_no_shake(const accel_case *c, dl_accel_series *s, dl_accel_report *r)
{
    dl_err err;
    assert_ok(dl_accel_read(c->file, &ropts, s, &err), err);
    assert_int_equal(s->n, c->n);
    int axes = (s->a[0] != NULL) + (s->a[1] != NULL) + (s->a[2] != NULL);
    assert_int_equal(axes, c->axes);
    assert_contains(s->source, c->source);
    assert_ok(dl_accel_analyse(s, 80.0, -1, G, r, &err), err);
    if (!(r->flags & DL_ACCEL_WEAK))
        print_error("%s: peak %.3g +- %.2g g not flagged weak\n", c->file, r->peak_g,
                    r->peak_sd_g);
    assert_true(r->flags & DL_ACCEL_WEAK);
    assert_true(r->peak_g < 0.02);
    if (!isnan(c->offset))
        /* the mean of a phone at rest: gravity 9.8 with g, ~0 without; the
         * phones' own calibration is off by up to ~0.3 m/s^2 */
        assert_close_msg(r->fit[r->vertical].offset_m_s2, c->offset, 0.4, c->file);
    if (!isnan(c->rate_hz))
        assert_close_msg(r->rate_hz, c->rate_hz, 0.01 * c->rate_hz, c->file);
}

static void test_real_phyphox_recordings_show_no_shake(void **state)
{
    (void)state;
    NEED_REAL();
    static const accel_case cases[] = {
        /* flat on a table, with g: the vertical axis is z at +9.8 */
        {REAL "phyphox/ckenz0_RawData.csv", 7504, 3, 9.84, 411.6, "phyphox CSV"},
        {REAL "phyphox/ckenz0_acel_com_g.zip", 7504, 3, 9.84, 411.6, "entry 'Raw Data.csv'"},
        {REAL "phyphox/ciccarafa_acel_com_g.zip", 1991, 3, NAN, 198.9, "phyphox zip"},
        {REAL "phyphox/ciccarafa_Elevador.csv", 3890, 3, NAN, 198.9, "phyphox CSV"},
        /* renamed headers "Accel_X (m/s^2)", "X (m/s^2)": still accelerations */
        {REAL "phyphox/adtngrha_Accelerometer.csv", 6070, 3, NAN, 101.1, "CSV"},
        {REAL "phyphox/adtngrha_LinearAcceleration.csv", 6068, 3, 0.0, 101.1, "phyphox CSV"},
        {REAL "phyphox/dmitrytroshkov_Accelerometer.csv", 29884, 3, NAN, 99.5, "CSV"},
        {REAL "phyphox/soerenarlt_Accelerometer.csv", 4647, 3, NAN, 99.6, "phyphox CSV"},
        {REAL "phyphox/soerenarlt_LinearAcceleration.csv", 4647, 3, NAN, 99.6, "phyphox CSV"},
        /* tab separated, with "Absolute acceleration": three axes, not four */
        {REAL "phyphox/williamlebe_RawData.csv", 2305, 3, NAN, 100.1, "tab separated"},
        {REAL "phyphox/wld16_Accelerometer_semicolon.csv", 12093, 3, NAN, 406.1,
         "semicolon separated"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        dl_accel_series s;
        dl_accel_report r;
        read_no_shake(&cases[k], &s, &r);
        if (strstr(cases[k].file, "ckenz0")) {
            assert_int_equal(r.vertical, 2);
            assert_non_null(strstr(s.axis_name[2], "Acceleration z"));
        }
        if (strstr(cases[k].file, "soerenarlt"))
            assert_true(r.flags & DL_ACCEL_GAPS); /* the README: "exports with gaps" */
        dl_accel_free(&s);
    }
}

/* phyphox's own Excel export (BIFF8 in a compound file of 512-byte
 * sectors), which FreeXL 1.0.6 would not open (an empty shared string: the
 * device's 'deviceBaseOS').  Its sheets hold another recording than the CSVs
 * beside it (7375 samples over 72.9 s against 6070 over 60.0 s, other
 * values: a finding), so what is compared with the CSV is what two
 * recordings of one phone share: the sampling rate (the same sensor
 * setting: within 0.1 %, where the two rates differ by 0.01 %) and the
 * verdict (no 80 Hz shake; the two amplitudes, both noise, within 3
 * combined standard errors).  The cells themselves are checked against
 * sums over the NUMBER records decoded by a separate script (struct
 * unpacking of the stream): equal to the last bits, as the rendering
 * writes each double so that it reads back exactly. */
static void test_real_phyphox_xls(void **state)
{
    (void)state;
    NEED_REAL();
    dl_sheet *sh;
    size_t n;
    dl_err err;
    assert_ok(dl_xls_sheets(REAL "phyphox/adtngrha_experiment.xls", &sh, &n, &err), err);
    static const char *names[] = {"Accelerometer", "Gyroscope", "Linear Acceleration",
                                  "Metadata Device", "Metadata Time"};
    assert_int_equal(n, 5);
    for (size_t k = 0; k < n; k++)
        assert_string_equal(sh[k].name, names[k]);
    static const char head[] = "\"Time (s)\"\t\"Acceleration x (m/s^2)\"\t\"Acceleration y "
                               "(m/s^2)\"\t\"Acceleration z (m/s^2)\"\n0.062716784\t"
                               "0.8344969153404236\t9.212666511535645\t2.697608470916748\n";
    assert_int_equal(strncmp(sh[0].text, head, strlen(head)), 0);
    assert_contains(sh[3].text, "\"deviceBaseOS\"\t\"\"\n");
    assert_contains(sh[4].text, "\"PAUSE\"\t73.001748097\t1681645022.959\t");
    dl_sheets_free(sh, n);
    dl_accel_series x, c;
    dl_accel_report rx, rc;
    accel_case xc = {REAL "phyphox/adtngrha_experiment.xls", 7375, 3, NAN, 101.1,
                     "Excel workbook (.xls), sheet 'Accelerometer'"};
    accel_case cc = {REAL "phyphox/adtngrha_Accelerometer.csv", 6070, 3, NAN, 101.1, "CSV"};
    read_no_shake(&xc, &x, &rx);
    read_no_shake(&cc, &c, &rc);
    static const double sums[4] = {269335.75897127885, 6340.23883548507, 67025.35388370603,
                                   7283.716833589657};
    double got[4] = {0};
    for (size_t i = 0; i < x.n; i++) {
        got[0] += x.t[i];
        for (int a = 0; a < 3; a++)
            got[a + 1] += x.a[a][i];
    }
    for (int a = 0; a < 4; a++) /* the same sums in the same order: bit for bit */
        assert_close(got[a], sums[a], 0);
    assert_close(rx.rate_hz, rc.rate_hz, 1e-3 * rc.rate_hz);
    double both = sqrt(rx.peak_sd_g * rx.peak_sd_g + rc.peak_sd_g * rc.peak_sd_g);
    assert_close(rx.peak_g, rc.peak_g, 3 * both);
    dl_accel_free(&x);
    dl_accel_free(&c);
}

/* D4: Sensor Logger's 'time' is ns since 1970; 'seconds_elapsed' is the
 * clock.  Read as seconds, 'time' made "the fit at 80 Hz is singular". */
static void test_real_sensor_logger(void **state)
{
    (void)state;
    NEED_REAL();
    accel_case c = {REAL "sensorlogger/sewonm_sensorlogger_Accelerometer.csv", 6560, 3, 0.0,
                    NAN, "CSV"};
    dl_accel_series s;
    dl_accel_report r;
    read_no_shake(&c, &s, &r);
    assert_close(s.t[0], 0.024709716796875, 1e-12); /* the first seconds_elapsed */
    assert_close(s.t[s.n - 1], 65.53169311523438, 1e-9);
    assert_contains(s.notes, "time from column 'seconds_elapsed'");
    assert_close(r.rate_hz, 6559 / (65.53169311523438 - 0.024709716796875), 1e-9);
    dl_accel_free(&s);
}

/* A refusal whose message holds a (and b unless NULL). */
static void check_refused(dl_status st, const dl_err *err, const char *file, const char *a,
                          const char *b)
{
    if (st == DL_OK)
        print_error("%s: accepted\n", file);
    assert_int_not_equal(st, DL_OK);
    assert_contains(err->msg, a);
    if (b)
        assert_contains(err->msg, b);
}

static void expect_accel_refusal(const char *file, const char *a, const char *b)
{
    dl_accel_series s;
    dl_err err;
    err.msg[0] = '\0';
    dl_status st = dl_accel_read(file, &ropts, &s, &err);
    if (st == DL_OK)
        dl_accel_free(&s);
    check_refused(st, &err, file, a, b);
}

/* D3, D5: what is not an acceleration recording says what it is. */
static void test_real_non_acceleration_files_are_named(void **state)
{
    (void)state;
    NEED_REAL();
    /* "Altitude (m)" and "Horizontal Accuracy (m)" were taken as
     * acceleration: 7.5 g and an 8-sigma "detection" from a GPS log */
    expect_accel_refusal(REAL "phyphox/chrishatten_gps_RawData.csv",
                         "a GPS (location) export: no acceleration columns",
                         "record 'Acceleration (without g)'");
    expect_accel_refusal(REAL "phyphox/dmitrytroshkov_Location.csv",
                         "dmitrytroshkov_Location.csv:1: a GPS (location) export", NULL);
    expect_accel_refusal(REAL "phyphox/adtngrha_Gyroscope.csv", "a gyroscope export", NULL);
    expect_accel_refusal(REAL "phyphox/wld16_Magnetometer_semicolon.csv",
                         "a magnetometer export", NULL);
    expect_accel_refusal(REAL "tracker/tracker_car.trk", "an XML file (a Tracker project?)",
                         NULL);
    expect_accel_refusal(REAL "walkers/control/frames/0.jpg", "an image", NULL);
}

/* ---- tracks --------------------------------------------------------------- */

static dl_obs_opts track_opts(void)
{
    dl_obs_opts o;
    dl_obs_opts_default(&o);
    return o;
}

static void read_track(const char *file, const dl_obs_opts *o, dl_obs *obs)
{
    dl_err err;
    assert_ok(dl_obs_read(file, o, obs, &err), err);
}

/* A track's grid as compare sees it. */
static void grid_of(const dl_obs *obs, double fps, size_t *nf, double *dt)
{
    double *xg;
    unsigned char *mk;
    dl_err err;
    assert_ok(dl_compare_frames(obs->t_s, obs->x_mm, obs->n, fps, obs->t_round_s, &xg, &mk,
                                nf, dt, &err),
              err);
    free(xg);
    free(mk);
}

/* D1: a 30 fps track written to 3 decimals.  The median step (0.033 s)
 * put frame 25 a quarter frame off; the period from the span is exact. */
static void test_real_tracker_30fps_tracks_fit_their_grid(void **state)
{
    (void)state;
    NEED_REAL();
    dl_obs_opts o = track_opts();
    dl_obs obs;
    size_t nf;
    double dt;
    o.angle = DL_ANGLE_RAD;
    read_track(REAL "tracker/qiudylan_fast_data_final_angular.txt", &o, &obs);
    assert_int_equal(obs.n, 91);
    assert_close(obs.t_round_s, 0.0005, 1e-12); /* "0.033": 3 decimals */
    /* 0 .. 3.000 s in 90 frames: 30 frames/s to the rounding (0.5 ms / 3 s) */
    assert_close(obs.frame_rate_hz, 30.0, 30.0 * 0.001 / 3.0);
    grid_of(&obs, 0, &nf, &dt);
    assert_int_equal(nf, 91);
    assert_close(1 / dt, 30.0, 0.01);
    grid_of(&obs, 30, &nf, &dt); /* --fps 30 now helps too */
    assert_close(dt, 1.0 / 30, 1e-15);
    dl_obs_free(&obs);

    o = track_opts();
    o.length = DL_LEN_M;
    read_track(REAL "tracker/qiudylan_Workshop6_TrackerData.txt", &o, &obs);
    assert_int_equal(obs.n, 28);
    /* 28 marks over 0.934 s: 29.97 frames/s (NTSC video), one frame unmarked */
    grid_of(&obs, 0, &nf, &dt);
    assert_int_equal(nf, 29);
    assert_close(1 / dt, 29.97, 0.03);
    dl_obs_free(&obs);
}

/* D2: Tracker 6 leaves v and a empty in the first rows and ends the header
 * with a tab; one row has a stray cell past the header. */
static void test_real_tracker6_exports_with_empty_cells(void **state)
{
    (void)state;
    NEED_REAL();
    static const struct {
        const char *file;
        size_t n, unmarked;
    } cases[] = {
        {REAL "tracker/qiudylan_fast_data_final.txt", 91, 0},
        {REAL "tracker/qiudylan_finaldata1.txt", 223, 18},
        {REAL "tracker/qiudylan_finaldata2.txt", 91, 0},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        dl_obs_opts o = track_opts();
        o.length = DL_LEN_M;
        o.delimiter = k == 1 ? '\t' : 0; /* "--delimiter tab" failed differently */
        dl_obs obs;
        read_track(cases[k].file, &o, &obs);
        assert_int_equal(obs.n, cases[k].n);
        assert_int_equal(obs.unmarked, cases[k].unmarked);
        assert_string_equal(obs.title, "mass A");
        assert_close(obs.frame_rate_hz, 30.0, 0.02);
        if (k == 0)
            assert_contains(obs.how, "CAUTION: 1 row(s) hold more cells than the header names "
                                     "(first at line 33)");
        dl_obs_free(&obs);
    }
}

/* Older Tracker exports: their length, rate and range. */
static void test_real_tracker_old_exports(void **state)
{
    (void)state;
    NEED_REAL();
    dl_obs_opts o = track_opts();
    o.length = DL_LEN_M;
    dl_obs obs;
    read_track(REAL "tracker/strandlie_bane.txt", &o, &obs); /* CRLF */
    assert_int_equal(obs.n, 109);
    assert_close(obs.frame_rate_hz, 100.0, 1e-6);
    assert_close(obs.t_s[0], 0.0, 0);
    assert_close(obs.t_s[obs.n - 1], 1.08, 1e-12);
    dl_obs_free(&obs);
    read_track(REAL "tracker/strandlie_fulltrack.txt", &o, &obs);
    assert_int_equal(obs.n, 4587);
    assert_close(obs.frame_rate_hz, 100.0, 1e-6);
    assert_close(obs.t_s[obs.n - 1] - obs.t_s[0], 45.86, 1e-9);
    /* about the file's origin the track is 125.5 mm out, the channel 66.3:
     * the caution compare now prints too (D6) */
    assert_contains(obs.how, "CAUTION: the track's median radius is 125.5 mm");
    dl_obs_free(&obs);
    read_track(REAL "tracker/qiudylan_workshop2data.txt", &o, &obs);
    assert_int_equal(obs.n, 99);
    assert_close(obs.frame_rate_hz, 20.0, 1e-6);
    assert_string_equal(obs.title, "mass_C");
    dl_obs_free(&obs);
}

static void expect_track_refusal(const char *file, const dl_obs_opts *o, const char *a,
                                 const char *b)
{
    dl_obs obs;
    dl_err err;
    err.msg[0] = '\0';
    dl_status st = dl_obs_read(file, o, &obs, &err);
    if (st == DL_OK)
        dl_obs_free(&obs);
    check_refused(st, &err, file, a, b);
}

static void test_real_track_refusals_say_what_the_file_is(void **state)
{
    (void)state;
    NEED_REAL();
    dl_obs_opts o = track_opts();
    expect_track_refusal(REAL "tracker/qiudylan_final_data_velocity.txt", &o,
                         "no position column", "velocities only");
    expect_track_refusal(REAL "tracker/qiudylan_4bardata.txt", &o,
                         "the file starts with numbers: no header line names the columns", NULL);
    expect_track_refusal(REAL "tracker/qiudylan_workshop3_cam_obj_data.txt", &o,
                         "no position column", "'cam_x'");
    expect_track_refusal(REAL "tracker/tracker_Sinusoid.txt", &o, "no time column",
                         "this file has 'x', 'y'");
    expect_track_refusal(REAL "tracker/qiudylan_fast_data_final_angular.txt", &o,
                         "--angle-unit", NULL);
    expect_track_refusal(REAL "tracker/tracker_asinewave.trk", &o,
                         "a Tracker project with no point-mass track (Tracker 5.1.2): only the "
                         "model track(s) 'model A'", "add a Point Mass");
    expect_track_refusal(REAL "walkers/control/labels/0.txt", &o, "YOLO annotations", NULL);
    expect_track_refusal(REAL "walkers/faraday/frames/0.jpg", &o, "an image", NULL);
    expect_track_refusal(REAL "phyphox/ckenz0_acel_com_g.zip", &o, "a zip archive", NULL);
}

/* A Tracker project: the point-mass track in Tracker's world coordinates. */
static void test_real_tracker_project(void **state)
{
    (void)state;
    NEED_REAL();
    char *text;
    size_t len;
    dl_err err;
    assert_ok(dl_read_file(REAL "tracker/tracker_car.trk", &text, &len, &err), err);
    dl_trk trk;
    assert_ok(dl_trk_parse(text, len, "car.trk", &trk, &err), err);
    free(text);
    assert_int_equal(trk.ntracks, 1);
    assert_string_equal(trk.tracks[0].name, "masa A");
    assert_contains(trk.models, "'modelo A'");
    assert_string_equal(trk.length_unit, "m");
    const dl_trk_track *tr = &trk.tracks[0];
    assert_int_equal(tr->n, 53);
    assert_int_equal(tr->frame[0], 0);
    assert_int_equal(tr->frame[52], 52);
    assert_close(trk.frame_dt_s, 4.166666666666667e-3, 1e-18); /* 240 frames/s */
    assert_close(tr->t_s[52], 52 / 240.0, 1e-15);
    /* the conversion is a rotation and a uniform scale (xscale = yscale):
     * each step is the pixel step / 5763.38 px per m.  Frames 0 and 1 are
     * (737.667, 539.851) and (666.998, 535.881) px in the file. */
    double dpx =
        hypot(737.6674937965261 - 666.9975186104219, 539.8511166253102 - 535.8808933002482);
    assert_close(hypot(tr->x[1] - tr->x[0], tr->y[1] - tr->y[0]), dpx / 5763.384311147731,
                 1e-15);
    /* the range: a car in a loop of about 0.1 m across */
    double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
    for (size_t i = 0; i < tr->n; i++) {
        xlo = fmin(xlo, tr->x[i]);
        xhi = fmax(xhi, tr->x[i]);
        ylo = fmin(ylo, tr->y[i]);
        yhi = fmax(yhi, tr->y[i]);
    }
    assert_true(xhi - xlo > 0.03 && xhi - xlo < 0.3);
    assert_true(yhi - ylo > 0.03 && yhi - ylo < 0.3);
    dl_trk_free(&trk);

    dl_obs_opts o = track_opts();
    dl_obs obs;
    read_track(REAL "tracker/tracker_car.trk", &o, &obs);
    assert_int_equal(obs.n, 53);
    assert_int_equal(obs.format, DL_OBS_TRK);
    assert_close(obs.frame_rate_hz, 240.0, 1e-9);
    assert_contains(obs.how, "track 'masa A', 53 marked frames");
    assert_contains(obs.how, "Lengths in m (from the header)");
    dl_obs_free(&obs);
    snprintf(o.track, sizeof o.track, "masa_B");
    expect_track_refusal(REAL "tracker/tracker_car.trk", &o, "--track 'masa_B': no such",
                         "'masa A' (53 frames)");
    snprintf(o.track, sizeof o.track, "MASA_A"); /* Tracker's old '_' and any case */
    read_track(REAL "tracker/tracker_car.trk", &o, &obs);
    assert_int_equal(obs.n, 53);
    dl_obs_free(&obs);
}

/* D7: trackpy's own output holds 412 particles of up to 5 frames. */
static void test_real_trackpy_particles(void **state)
{
    (void)state;
    NEED_REAL();
    dl_obs_opts o = track_opts();
    o.fps = 10;
    /* every option it needs, in one message */
    expect_track_refusal(REAL "trackpy/trackpy_reproduce_v0.3.1.csv", &o,
                         "3 options are needed for this file: --particle N (column 11 "
                         "('particle') holds several tracks: 412 particles, longest first: 1 (5 "
                         "rows)", "); --centre X,Y (positions in pixels (column 'x') are about "
                         "the image corner); --px-per-mm S (positions are in pixels)");
    o.have_particle = 1;
    o.particle = 0;
    o.px_per_mm = 1;
    o.have_centre = 1;
    o.centre_x = 512;
    o.centre_y = 60;
    o.have_particle = 0;
    /* one alone: its own message, with the longest tracks listed */
    expect_track_refusal(REAL "trackpy/trackpy_reproduce_v0.3.1.csv", &o,
                         "column 11 ('particle') holds several tracks: 412 particles, longest "
                         "first: 1 (5 rows)", "choose one with --particle N");
    o.have_particle = 1;
    o.particle = 0;
    o.px_per_mm = 1;
    o.have_centre = 1;
    o.centre_x = 512;
    o.centre_y = 60;
    dl_obs obs;
    read_track(REAL "trackpy/trackpy_reproduce_v0.3.1.csv", &o, &obs);
    /* particle 0: frames 0, 1, 2 at (512.007, 4.274) px */
    assert_int_equal(obs.n, 3);
    assert_close(obs.t_s[2], 0.2, 1e-15);
    assert_close(obs.frame_rate_hz, 10.0, 1e-12);
    dl_obs_free(&obs);
    o.particle = 100000;
    expect_track_refusal(REAL "trackpy/trackpy_reproduce_v0.3.1.csv", &o, "no particle 100000",
                         "412 particles");
}

/* ---- constructed files ------------------------------------------------------ */

/* D1 on a long track: 60 s at 30 fps, times written to 3 decimals (what
 * Tracker does).  The old grid (the median step, 0.033 s) is off by a
 * quarter frame after 25 frames. */
static void test_constructed_long_30fps_track_with_rounded_times(void **state)
{
    (void)state;
    enum { N = 1800 };
    static double t[N], x[N];
    for (size_t i = 0; i < N; i++) {
        t[i] = round(1000.0 * (double)i / 30.0) / 1000.0;
        x[i] = 0.1 * (double)i;
    }
    double med;
    dl_err err;
    assert_ok(dl_median_step(t, N, &med, &err), err);
    assert_close(med, 0.033, 1e-12);
    /* the old grid (t / median step) drifts past a quarter frame, the
     * limit it refused beyond, within about a second */
    size_t off = 0;
    while (off < N && fabs(t[off] / med - (double)off) <= 0.25)
        off++;
    assert_true(off > 20 && off < 40);
    double *xg, dt;
    unsigned char *mk;
    size_t nf;
    assert_ok(dl_compare_frames(t, x, N, 0, 0.0005, &xg, &mk, &nf, &dt, &err), err);
    assert_int_equal(nf, N);
    /* least squares over 1800 frames with +-0.5 ms rounding: dt to ~1e-8 s */
    assert_close(dt, 1.0 / 30, 1e-7);
    for (size_t i = 0; i < N; i++)
        assert_true(mk[i]);
    assert_close(xg[N - 1], 0.1 * (N - 1), 1e-12);
    free(xg);
    free(mk);
    /* a wrong --fps is refused, naming the time off the grid */
    assert_int_equal(dl_compare_frames(t, x, N, 25, 0.0005, &xg, &mk, &nf, &dt, &err),
                     DL_EINVAL);
    assert_contains(err.msg, "frames off the grid");
    assert_contains(err.msg, "from --fps");
}

static dl_obs parse_track(const char *text, const dl_obs_opts *o)
{
    dl_obs obs;
    dl_err err;
    assert_ok(dl_obs_parse(text, strlen(text), "constructed.txt", o, &obs, &err), err);
    return obs;
}

/* Tracker with a decimal comma (semicolon delimited), a byte order mark
 * and CRLF line ends, 3-decimal times at 30 fps. */
static void test_constructed_tracker_decimal_comma_bom_crlf(void **state)
{
    (void)state;
    char text[8192] = "\xEF\xBB\xBFmass_A\r\nt;x;y\r\n";
    for (int i = 0; i < 60; i++) {
        char row[128];
        double th = 0.01 * i;
        snprintf(row, sizeof row, "%.3f;%.5f;%.5f\r\n", i / 30.0, 66.3 * cos(th), 66.3 * sin(th));
        for (char *c = row; *c; c++)
            if (*c == '.')
                *c = ',';
        strcat(text, row);
    }
    dl_obs_opts o = track_opts();
    o.length = DL_LEN_MM;
    dl_obs obs = parse_track(text, &o);
    assert_int_equal(obs.n, 60);
    assert_true(obs.decimal_comma);
    assert_string_equal(obs.title, "mass_A");
    assert_close(obs.t_round_s, 0.0005, 1e-15);
    assert_close(obs.frame_rate_hz, 30.0, 30 * 0.001 / 1.9);
    assert_close(obs.x_mm[59], 66.3 * 0.59, 66.3 * 1e-5); /* arc = R theta */
    size_t nf;
    double dt;
    grid_of(&obs, 0, &nf, &dt);
    assert_int_equal(nf, 60);
    dl_obs_free(&obs);
}

/* Two tracks in one Tracker 6 export: names above their columns, t shared. */
static void test_constructed_multi_track_export(void **state)
{
    (void)state;
    static const char text[] = "\tmass A\t\tmass B\t\n"
                               "t\tx\ty\tx\ty\n"
                               "0.000\t66.3\t0\t0\t66.3\n"
                               "0.033\t66.2\t1\t-1\t66.2\n"
                               "0.067\t66.1\t2\t-2\t66.1\n";
    dl_obs_opts o = track_opts();
    o.length = DL_LEN_MM;
    dl_obs obs;
    dl_err err;
    assert_int_equal(dl_obs_parse(text, strlen(text), "two.txt", &o, &obs, &err), DL_EINVAL);
    assert_contains(err.msg, "2 tracks in this Tracker export ('mass A', 'mass B'): choose one "
                             "with --track NAME");
    snprintf(o.track, sizeof o.track, "mass_B");
    obs = parse_track(text, &o);
    assert_int_equal(obs.n, 3);
    assert_string_equal(obs.title, "mass B");
    /* mass B starts at a quarter turn: s = R_c pi/2 */
    assert_close(obs.x_mm[0], 66.3 * M_PI / 2, 1e-9);
    dl_obs_free(&obs);
    snprintf(o.track, sizeof o.track, "mass C");
    assert_int_equal(dl_obs_parse(text, strlen(text), "two.txt", &o, &obs, &err), DL_EINVAL);
    assert_contains(err.msg, "--track 'mass C': no such track; the tracks are 'mass A', 'mass B'");
}

static const char rot_trk[] =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    "<object class=\"org.opensourcephysics.cabrillo.tracker.TrackerPanel\">\n"
    " <property name=\"videoclip\" type=\"object\"><object "
    "class=\"org.opensourcephysics.media.core.VideoClip\">\n"
    "  <property name=\"startframe\" type=\"int\">2</property>\n"
    "  <property name=\"starttime\" type=\"double\">100.0</property>\n"
    " </object></property>\n"
    " <property name=\"clipcontrol\" type=\"object\"><object "
    "class=\"org.opensourcephysics.media.core.StepperClipControl\">\n"
    "  <property name=\"delta_t\" type=\"double\">20.0</property>\n"
    " </object></property>\n"
    " <property name=\"coords\" type=\"object\"><object "
    "class=\"org.opensourcephysics.media.core.ImageCoordSystem\">\n"
    "  <property name=\"framedata\" type=\"array\">\n"
    "   <property name=\"[0]\" type=\"object\"><object class=\"F\">\n"
    "    <property name=\"xorigin\" type=\"double\">100</property>\n"
    "    <property name=\"yorigin\" type=\"double\">200</property>\n"
    "    <property name=\"angle\" type=\"double\">1.5707963267948966</property>\n"
    "    <property name=\"xscale\" type=\"double\">2</property>\n"
    "    <property name=\"yscale\" type=\"double\">2</property>\n"
    "   </object></property>\n"
    "  </property>\n"
    " </object></property>\n"
    " <property name=\"length_unit\" type=\"string\">mm</property>\n"
    " <property name=\"tracks\" type=\"collection\">\n"
    "  <property name=\"item\" type=\"object\"><object "
    "class=\"org.opensourcephysics.cabrillo.tracker.PointMass\">\n"
    "   <property name=\"name\" type=\"string\">drop</property>\n"
    "   <property name=\"framedata\" type=\"array\">\n"
    "    <property name=\"[2]\" type=\"object\"><object class=\"P\">\n"
    "     <property name=\"x\" type=\"double\">100</property>\n"
    "     <property name=\"y\" type=\"double\">180</property></object></property>\n"
    "    <property name=\"[4]\" type=\"object\"><object class=\"P\">\n"
    "     <property name=\"x\" type=\"double\">120</property>\n"
    "     <property name=\"y\" type=\"double\">200</property></object></property>\n"
    "   </property>\n"
    "  </object></property>\n"
    " </property>\n"
    "</object>\n";

/* A .trk whose coordinate system is rotated by 90 degrees, 2 px per mm,
 * origin (100, 200): Tracker's x axis points up the image.  A point 20 px
 * above the origin (image y 180) is x = +10 mm, y = 0; 20 px right of it
 * is y = -10 mm (world y is x rotated counter-clockwise). */
static void test_constructed_trk_coordinates(void **state)
{
    (void)state;
    dl_trk t;
    dl_err err;
    assert_ok(dl_trk_parse(rot_trk, strlen(rot_trk), "rot.trk", &t, &err), err);
    assert_int_equal(t.ntracks, 1);
    const dl_trk_track *tr = &t.tracks[0];
    assert_int_equal(tr->n, 2);
    assert_close(tr->x[0], 10.0, 1e-12);
    assert_close(tr->y[0], 0.0, 1e-12);
    assert_close(tr->x[1], 0.0, 1e-12);
    assert_close(tr->y[1], -10.0, 1e-12);
    /* frame 2 is the start frame at 100 ms; frame 4 two frames of 20 ms on */
    assert_close(tr->t_s[0], 0.1, 1e-15);
    assert_close(tr->t_s[1], 0.14, 1e-15);
    dl_trk_free(&t);
    /* damaged and foreign XML get what they are */
    static const char broken[] = "<?xml version=\"1.0\"?>\n<object class=\"x\"><property>\n";
    assert_int_equal(dl_trk_parse(broken, strlen(broken), "b.trk", &t, &err), DL_EINVAL);
    assert_contains(err.msg, "not well-formed XML");
    static const char svg[] = "<svg xmlns=\"http://www.w3.org/2000/svg\"/>";
    assert_int_equal(dl_trk_parse(svg, strlen(svg), "s.trk", &t, &err), DL_EINVAL);
    assert_contains(err.msg, "not a Tracker project (the root is <svg");
}

/* A zip member's bytes added from a static string. */
static void zip_put(zip_t *z, const char *name, const char *text)
{
    zip_source_t *s = zip_source_buffer(z, text, strlen(text), 0);
    assert_non_null(s);
    assert_true(zip_file_add(z, name, s, ZIP_FL_OVERWRITE) >= 0);
}

static char *phyphox_csv(const char *sep, size_t n)
{
    size_t cap = 64 * (n + 2);
    char *t = malloc(cap);
    assert_non_null(t);
    size_t k = (size_t)snprintf(t, cap,
                                "\"Time (s)\"%s\"Acceleration x (m/s^2)\"%s\"Acceleration z "
                                "(m/s^2)\"\n",
                                sep, sep);
    for (size_t i = 0; i < n; i++) {
        double tt = (double)i / 400;
        k += (size_t)snprintf(t + k, cap - k, "%.9E%s%.9E%s%.9E\n", tt, sep, 0.0, sep,
                              9.81 + 3.0 * sin(2 * M_PI * 80 * tt));
    }
    return t;
}

/* D3: a zip with the GPS export first is read from its accelerometer. */
static void test_constructed_zip_with_gps_first(void **state)
{
    (void)state;
    char path[] = "/tmp/droplab-constructed-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    int ze;
    zip_t *z = zip_open(path, ZIP_TRUNCATE, &ze);
    assert_non_null(z);
    static const char gps[] = "\"Time (s)\",\"Latitude (\xc2\xb0)\",\"Longitude (\xc2\xb0)\","
                              "\"Altitude (m)\",\"Horizontal Accuracy (m)\"\n"
                              "0,50,8,120,14\n1,50,8,121,13\n2,50,8,119,15\n3,50,8,122,14\n"
                              "4,50,8,120,14\n5,50,8,121,13\n6,50,8,119,15\n7,50,8,122,14\n"
                              "8,50,8,120,14\n9,50,8,121,13\n";
    char *acc = phyphox_csv(",", 1600);
    zip_put(z, "Location.csv", gps);
    zip_put(z, "Accelerometer.csv", acc);
    assert_int_equal(zip_close(z), 0);
    dl_accel_series s;
    dl_err err;
    assert_ok(dl_accel_read(path, &ropts, &s, &err), err);
    assert_int_equal(s.n, 1600);
    assert_contains(s.source, "entry 'Accelerometer.csv'");
    assert_contains(s.notes, "'Location.csv' (a GPS (location) export");
    dl_accel_report r;
    assert_ok(dl_accel_analyse(&s, 80, -1, G, &r, &err), err);
    assert_int_equal(r.vertical, 2);
    assert_close(r.peak_g, 3.0 / G, 1e-9); /* exact samples: the fit is exact */
    dl_accel_free(&s);
    unlink(path);
    free(acc);
}

/* A phyphox-like .xlsx: a GPS sheet first, then the accelerometer (shared
 * strings for the header, inline strings, numbers as written). */
static void test_constructed_xlsx_workbook(void **state)
{
    (void)state;
    char path[] = "/tmp/droplab-constructed-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    int ze;
    zip_t *z = zip_open(path, ZIP_TRUNCATE, &ze);
    assert_non_null(z);
    zip_put(z, "[Content_Types].xml", "<?xml version=\"1.0\"?><Types/>");
    zip_put(z, "xl/workbook.xml",
            "<?xml version=\"1.0\"?><workbook "
            "xmlns=\"http://schemas.openxmlformats.org/spreadsheetml/2006/main\" "
            "xmlns:r=\"http://schemas.openxmlformats.org/officeDocument/2006/relationships\">"
            "<sheets><sheet name=\"Location\" sheetId=\"1\" r:id=\"rId1\"/>"
            "<sheet name=\"Accelerometer\" sheetId=\"2\" r:id=\"rId2\"/></sheets></workbook>");
    zip_put(z, "xl/_rels/workbook.xml.rels",
            "<?xml version=\"1.0\"?><Relationships "
            "xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">"
            "<Relationship Id=\"rId1\" Target=\"worksheets/sheet1.xml\"/>"
            "<Relationship Id=\"rId2\" Target=\"/xl/worksheets/sheet2.xml\"/></Relationships>");
    zip_put(z, "xl/sharedStrings.xml",
            "<?xml version=\"1.0\"?><sst><si><t>Time (s)</t></si>"
            "<si><r><t>Acceleration </t></r><r><t>z (m/s^2)</t></r></si></sst>");
    zip_put(z, "xl/worksheets/sheet1.xml",
            "<?xml version=\"1.0\"?><worksheet><sheetData>"
            "<row r=\"1\"><c r=\"A1\" t=\"s\"><v>0</v></c><c r=\"B1\" t=\"inlineStr\"><is><t>"
            "Latitude (\xc2\xb0)</t></is></c></row>"
            "<row r=\"2\"><c r=\"A2\"><v>0</v></c><c r=\"B2\"><v>50.1</v></c></row>"
            "<row r=\"3\"><c r=\"A3\"><v>1</v></c><c r=\"B3\"><v>50.2</v></c></row>"
            "</sheetData></worksheet>");
    /* 1000 rows at 400 Hz: 2 g at 80 Hz on 1 g */
    size_t cap = 200000, k = 0;
    char *ws = malloc(cap);
    assert_non_null(ws);
    k += (size_t)snprintf(ws + k, cap - k, "<?xml version=\"1.0\"?><worksheet><sheetData>"
                                           "<row r=\"1\"><c r=\"A1\" t=\"s\"><v>0</v></c>"
                                           "<c r=\"B1\" t=\"s\"><v>1</v></c></row>");
    for (int i = 0; i < 1000; i++) {
        double t = i / 400.0;
        k += (size_t)snprintf(ws + k, cap - k,
                              "<row r=\"%d\"><c r=\"A%d\"><v>%.17g</v></c><c r=\"B%d\"><v>%.17g"
                              "</v></c></row>",
                              i + 2, i + 2, t, i + 2, 9.81 + 2 * 9.81 * sin(2 * M_PI * 80 * t));
    }
    snprintf(ws + k, cap - k, "</sheetData></worksheet>");
    zip_put(z, "xl/worksheets/sheet2.xml", ws);
    assert_int_equal(zip_close(z), 0);
    free(ws);
    dl_accel_series s;
    dl_err err;
    assert_ok(dl_accel_read(path, &ropts, &s, &err), err);
    assert_int_equal(s.n, 1000);
    assert_contains(s.source, "Excel workbook (.xlsx), sheet 'Accelerometer'");
    assert_contains(s.notes, "'Location' (a GPS (location) export");
    assert_string_equal(s.axis_name[2], "Acceleration z (m/s^2)");
    dl_accel_report r;
    assert_ok(dl_accel_analyse(&s, 80, -1, G, &r, &err), err);
    assert_close(r.peak_g, 2.0, 1e-9);
    assert_close(r.fit[2].offset_m_s2, 9.81, 1e-9);
    dl_accel_free(&s);
    unlink(path);
}

/* D3: a name and a unit must both say acceleration; D4: 'time' in ns
 * since 1970 without seconds_elapsed is read as ns, said so. */
static void test_constructed_columns_by_name_and_unit(void **state)
{
    (void)state;
    size_t cap = 100000, k = 0;
    char *t = malloc(cap);
    assert_non_null(t);
    k += (size_t)snprintf(t + k, cap - k, "t (s),altitude (m),az (m/s^2),a_rad_s\n");
    for (int i = 0; i < 500; i++) {
        double tt = i / 250.0;
        k += (size_t)snprintf(t + k, cap - k, "%.6f,%.3f,%.9f,%.3f\n", tt, 100.0 + i,
                              sin(2 * M_PI * 80 * tt), 5.0);
    }
    dl_accel_series s;
    dl_err err;
    assert_ok(dl_accel_parse_csv(t, k, "constructed.csv", &ropts, &s, &err), err);
    assert_null(s.a[0]);
    assert_null(s.a[1]);
    assert_string_equal(s.axis_name[2], "az (m/s^2)");
    dl_accel_free(&s);
    /* an acceleration name with a length unit is not an acceleration */
    static const char alt[] = "time (s),acceleration z (m)\n0,1\n0.1,2\n0.2,3\n";
    assert_int_equal(dl_accel_parse_csv(alt, strlen(alt), "c.csv", &ropts, &s, &err), DL_EINVAL);
    assert_contains(err.msg, "no acceleration columns");
    /* Sensor Logger's epoch nanoseconds without seconds_elapsed */
    k = (size_t)snprintf(t, cap, "time,z,y,x\n");
    for (int i = 0; i < 500; i++)
        k += (size_t)snprintf(t + k, cap - k, "%lld,%.9f,0,0\n",
                              1742324422348709600LL + 4000000LL * i,
                              sin(2 * M_PI * 80 * (i * 0.004)));
    assert_ok(dl_accel_parse_csv(t, k, "logger.csv", &ropts, &s, &err), err);
    assert_contains(s.notes, "read as nanoseconds since 1970");
    assert_close(s.t[0], 0, 0);
    /* 4e6 ns steps, with the doubles' 256 ns spacing at 1.7e18 */
    assert_close(s.t[499], 499 * 0.004, 1e-6);
    dl_accel_report r;
    assert_ok(dl_accel_analyse(&s, 80, -1, G, &r, &err), err);
    assert_close(r.fit[2].amp_m_s2[0], 1.0, 1e-3);
    dl_accel_free(&s);
    /* a phyphox export with a byte order mark and CRLF */
    char *bom = phyphox_csv(";", 800);
    size_t n = strlen(bom);
    char *crlf = malloc(2 * n + 4);
    assert_non_null(crlf);
    size_t j = 0;
    memcpy(crlf, "\xEF\xBB\xBF", 3);
    j = 3;
    for (size_t i = 0; i < n; i++) {
        if (bom[i] == '\n')
            crlf[j++] = '\r';
        crlf[j++] = bom[i];
    }
    assert_ok(dl_accel_parse_csv(crlf, j, "bom.csv", &ropts, &s, &err), err);
    assert_int_equal(s.n, 800);
    assert_contains(s.source, "phyphox CSV (semicolon separated)");
    dl_accel_free(&s);
    free(crlf);
    free(bom);
    free(t);
}

/* Every prefix of a project and of a workbook (a download cut short):
 * refused or read, never a crash (the sanitizer pass checks the memory). */
static void test_constructed_truncated_projects_and_workbooks(void **state)
{
    (void)state;
    size_t n = strlen(rot_trk);
    for (size_t k = 0; k < n; k++) {
        dl_obs obs;
        dl_err err;
        dl_obs_opts o = track_opts();
        if (dl_obs_parse(rot_trk, k, "cut.trk", &o, &obs, &err) == DL_OK)
            dl_obs_free(&obs);
    }
    /* a small workbook's bytes, cut every 7 bytes and with bytes flipped */
    char path[] = "/tmp/droplab-constructed-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    int ze;
    zip_t *z = zip_open(path, ZIP_TRUNCATE, &ze);
    assert_non_null(z);
    zip_put(z, "xl/workbook.xml",
            "<workbook xmlns:r=\"http://schemas.openxmlformats.org/officeDocument/2006/"
            "relationships\"><sheets><sheet name=\"A\" r:id=\"r1\"/></sheets></workbook>");
    zip_put(z, "xl/_rels/workbook.xml.rels",
            "<Relationships><Relationship Id=\"r1\" Target=\"worksheets/s.xml\"/>"
            "</Relationships>");
    zip_put(z, "xl/worksheets/s.xml",
            "<worksheet><sheetData><row r=\"1\"><c r=\"A1\" t=\"inlineStr\"><is><t>t_s</t>"
            "</is></c><c r=\"B1\" t=\"inlineStr\"><is><t>az (g)</t></is></c></row>"
            "<row r=\"2\"><c r=\"A2\"><v>0</v></c><c r=\"B2\"><v>1</v></c></row>"
            "<row r=\"3\"><c r=\"ZZZZ9\"><v>1</v></c></row></sheetData></worksheet>");
    assert_int_equal(zip_close(z), 0);
    char *data;
    size_t len;
    dl_err err;
    assert_ok(dl_read_file(path, &data, &len, &err), err);
    unlink(path);
    dl_sheet *sh;
    size_t ns;
    assert_ok(dl_xlsx_sheets(data, len, "w.xlsx", &sh, &ns, &err), err);
    assert_int_equal(ns, 1);
    assert_string_equal(sh[0].name, "A");
    /* an impossible cell reference (ZZZZ9) takes the next column of its row */
    assert_string_equal(sh[0].text, "\"t_s\"\t\"az (g)\"\n0\t1\n1\n");
    dl_sheets_free(sh, ns);
    for (size_t k = 0; k < len; k += 7) {
        dl_accel_series s;
        if (dl_accel_parse(data, k, "cut.xlsx", &ropts, &s, &err) == DL_OK)
            dl_accel_free(&s);
        char c = data[k];
        data[k] = (char)(c ^ 0x5a);
        if (dl_accel_parse(data, len, "flip.xlsx", &ropts, &s, &err) == DL_OK)
            dl_accel_free(&s);
        data[k] = c;
    }
    free(data);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_real_phyphox_recordings_show_no_shake),
        cmocka_unit_test(test_real_sensor_logger),
        cmocka_unit_test(test_real_phyphox_xls),
        cmocka_unit_test(test_real_non_acceleration_files_are_named),
        cmocka_unit_test(test_real_tracker_30fps_tracks_fit_their_grid),
        cmocka_unit_test(test_real_tracker6_exports_with_empty_cells),
        cmocka_unit_test(test_real_tracker_old_exports),
        cmocka_unit_test(test_real_track_refusals_say_what_the_file_is),
        cmocka_unit_test(test_real_tracker_project),
        cmocka_unit_test(test_real_trackpy_particles),
        cmocka_unit_test(test_constructed_long_30fps_track_with_rounded_times),
        cmocka_unit_test(test_constructed_tracker_decimal_comma_bom_crlf),
        cmocka_unit_test(test_constructed_multi_track_export),
        cmocka_unit_test(test_constructed_trk_coordinates),
        cmocka_unit_test(test_constructed_zip_with_gps_first),
        cmocka_unit_test(test_constructed_xlsx_workbook),
        cmocka_unit_test(test_constructed_columns_by_name_and_unit),
        cmocka_unit_test(test_constructed_truncated_projects_and_workbooks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
