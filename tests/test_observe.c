/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Observation import: a model trajectory (dl_sim + dl_sampler at 30 Hz)
 * placed in the annular channel, with tracking noise from a seeded gsl_rng,
 * written in every supported format (Tracker with tab, semicolon + decimal
 * comma, comma and space delimiters, degrees and radians, m, mm, cm; trackpy
 * in pixels with a pandas index column; generic CSV; droplab's own output)
 * must read back to the trajectory within the noise.  Every malformed file
 * tried gets an error naming the line (and column), never a crash. */
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dl_model.h"
#include "dl_observe.h"
#include "dl_params.h"
#include "dl_sampler.h"
#include "dl_sim.h"
#include "test_util.h"

#define NOISE_MM 0.05 /* tracking noise per coordinate, mm: ~1 px at 20 px/mm */
#define RATE 30.0     /* frames per second */
#define RC 66.3       /* channel centreline radius, mm */

typedef struct track {
    size_t n;
    double t[400];     /* s */
    double s[400];     /* true arc position, mm */
    double x[400], y[400]; /* noisy positions about the centre, mm */
    double arc[400];   /* noisy arc position R_c * theta, for 1-D formats, mm */
    int unmarked[400]; /* the tracker left this frame blank */
} track;

typedef struct collect {
    track *tr;
    const dl_params *p;
} collect;

static void on_sample(void *user, long k, dl_time T, double x)
{
    collect *c = user;
    (void)T;
    if (k >= 0 && (size_t)k < 400) {
        c->tr->s[k] = dl_x_to_mm(c->p, x);
        c->tr->t[k] = (double)k / RATE;
        if ((size_t)k + 1 > c->tr->n)
            c->tr->n = (size_t)k + 1;
    }
}

/* 300 frames (10 s) of the erratic regime, from x0 = 0.37. */
static void make_track(track *tr, unsigned long seed)
{
    memset(tr, 0, sizeof *tr);
    dl_params p;
    dl_params_default(&p);
    dl_model m;
    dl_err err;
    assert_ok(dl_model_init(&m, &p, &err), err);
    dl_sim s;
    dl_time T0 = dl_time_make(0.0);
    dl_sim_start(&s, &m, &dl_solver_paper, 0.37, T0);
    dl_sampler smp;
    dl_sampler_init(&smp, T0, dl_s_to_T(&p, 1.0 / RATE), &s.cur);
    double T_max = dl_s_to_T(&p, 299.5 / RATE);
    dl_time T_end = dl_time_make(T_max);
    collect c = {tr, &p};
    dl_event ev;
    while (dl_sim_next(&s, &ev, &err) == DL_OK) {
        if (dl_time_cmp(ev.state.T, T_end) > 0)
            break;
        dl_sampler_event(&smp, &ev.state, on_sample, &c);
    }
    dl_sampler_advance(&smp, T_end, 1, on_sample, &c);
    assert_int_equal(tr->n, 300);
    /* Place the track so that it crosses theta = +-pi (tests unwrapping). */
    double lo = tr->s[0], hi = tr->s[0];
    for (size_t i = 0; i < tr->n; i++) {
        lo = fmin(lo, tr->s[i]);
        hi = fmax(hi, tr->s[i]);
    }
    double mid = 0.5 * (lo + hi);
    assert_true(hi - lo > 1.0); /* the droplet moves (erratic regime), > 1 mm */
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, seed);
    for (size_t i = 0; i < tr->n; i++) {
        tr->s[i] += M_PI * RC - mid; /* s = R_c theta, theta around pi */
        double th = tr->s[i] / RC;
        tr->x[i] = RC * cos(th) + gsl_ran_gaussian(r, NOISE_MM);
        tr->y[i] = RC * sin(th) + gsl_ran_gaussian(r, NOISE_MM);
        tr->arc[i] = tr->s[i] + gsl_ran_gaussian(r, NOISE_MM);
        tr->unmarked[i] = i % 23 == 11;
    }
    gsl_rng_free(r);
}

/* ---- writers ------------------------------------------------------------ */

typedef struct buf {
    char *s;
    size_t n, cap;
} buf;

static void put(buf *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

static void put(buf *b, const char *fmt, ...)
{
    if (!b->s) {
        b->cap = 1 << 16;
        b->s = malloc(b->cap);
        b->n = 0;
    }
    va_list ap;
    va_start(ap, fmt);
    int w = vsnprintf(b->s + b->n, b->cap - b->n, fmt, ap);
    va_end(ap);
    assert_true(w >= 0 && (size_t)w < b->cap - b->n);
    b->n += (size_t)w;
}

static void decimal_comma(buf *b)
{
    for (size_t i = 0; i < b->n; i++)
        if (b->s[i] == '.')
            b->s[i] = ',';
}

typedef enum kind {
    TRACKER_TAB_M_RAD,       /* t x y r θ_{r}, metres, radians, unformatted E numbers */
    TRACKER_SEMI_COMMA_DEG,  /* t;x;y;θ_{r} in mm and degrees, decimal comma */
    TRACKER_COMMA_THETA_RAD, /* t,θ_{r} only: radians must be given */
    TRACKER_SPACE_CM,        /* t x y in cm, space delimited */
    TRACKPY_PX,              /* pandas index, frame, x, y, mass, ... in pixels */
    GENERIC_1D,              /* # comment, t_s, x_mm */
    GENERIC_QUOTED_M,        /* "time (s)","x (m)","y (m)" */
    KINDS
} kind;

static const char *kind_name[] = {"tracker tab m rad", "tracker ; , deg", "tracker theta rad",
                                  "tracker space cm", "trackpy px", "generic 1d",
                                  "generic quoted m"};

#define PX_PER_MM 12.5
#define CX_PX 640.5
#define CY_PX 480.25

static void write_kind(const track *tr, kind k, buf *b)
{
    b->n = 0;
    switch (k) {
    case TRACKER_TAB_M_RAD:
        put(b, "mass_A\nt\tx\ty\tr\t\xCE\xB8_{r}\tstep\tframe\n");
        for (size_t i = 0; i < tr->n; i++) {
            if (tr->unmarked[i])
                put(b, "%.9E\t\t\t\t\t%zu\t%zu\n", tr->t[i], i, i);
            else
                put(b, "%.9E\t%.9E\t%.9E\t%.9E\t%.9E\t%zu\t%zu\n", tr->t[i], tr->x[i] / 1e3,
                    tr->y[i] / 1e3, hypot(tr->x[i], tr->y[i]) / 1e3, atan2(tr->y[i], tr->x[i]),
                    i, i);
        }
        break;
    case TRACKER_SEMI_COMMA_DEG:
        put(b, "droplet\nt;x;y;\xCE\xB8_{r}\n");
        for (size_t i = 0; i < tr->n; i++) {
            if (tr->unmarked[i])
                put(b, "%.4f;;;\n", tr->t[i]);
            else
                put(b, "%.4f;%.5f;%.5f;%.6f\n", tr->t[i], tr->x[i], tr->y[i],
                    atan2(tr->y[i], tr->x[i]) * 180 / M_PI);
        }
        decimal_comma(b);
        break;
    case TRACKER_COMMA_THETA_RAD:
        put(b, "mass_A\nt,\xCE\xB8_{r}\n");
        for (size_t i = 0; i < tr->n; i++)
            put(b, "%.9E,%.9E\n", tr->t[i], remainder(tr->arc[i] / RC, 2 * M_PI));
        break;
    case TRACKER_SPACE_CM:
        put(b, "mass_A\nt x y\n");
        for (size_t i = 0; i < tr->n; i++)
            put(b, "%.6f %.7f %.7f\n", tr->t[i], tr->x[i] / 10, tr->y[i] / 10);
        break;
    case TRACKPY_PX:
        put(b, ",y,x,mass,size,ecc,signal,raw_mass,ep,frame,particle\n");
        for (size_t i = 0, row = 0; i < tr->n; i++) {
            if (tr->unmarked[i])
                continue; /* trackpy simply has no row for a frame it missed */
            put(b, "%zu,%.6f,%.6f,812.3,2.1,0.05,40.1,9000.0,0.01,%zu,0\n", row++,
                CY_PX + tr->y[i] * PX_PER_MM, CX_PX + tr->x[i] * PX_PER_MM, i);
        }
        break;
    case GENERIC_1D:
        put(b, "# droplet position along the channel\n# made by test_observe\nt_s,x_mm\n");
        for (size_t i = 0; i < tr->n; i++)
            put(b, "%.9g,%.9g\n", tr->t[i], tr->arc[i]);
        break;
    case GENERIC_QUOTED_M:
        put(b, "\"time (s)\",\"x (m)\",\"y (m)\"\n");
        for (size_t i = 0; i < tr->n; i++)
            put(b, "%.9g,%.9g,%.9g\n", tr->t[i], tr->x[i] / 1e3, tr->y[i] / 1e3);
        break;
    default:
        fail();
    }
}

static void opts_for(kind k, dl_obs_opts *o)
{
    dl_obs_opts_default(o);
    o->radius_mm = RC;
    if (k == TRACKER_COMMA_THETA_RAD)
        o->angle = DL_ANGLE_RAD;
    if (k == TRACKPY_PX) {
        o->px_per_mm = PX_PER_MM;
        o->have_centre = 1;
        o->centre_x = CX_PX;
        o->centre_y = CY_PX;
        o->fps = RATE;
    }
}

/* Compares the import with the truth: same times; positions within 6
 * noise sd (300 samples: P(|z| > 6) ~ 6e-7) after removing a whole number
 * of turns (the unwrap starts from the first frame's wrapped angle); the rms
 * error within 25 % of the noise (5 sd of an rms over ~300 samples). */
static void check_round_trip(const track *tr, const dl_obs *obs, int has_unmarked, const char *what)
{
    size_t expect = 0;
    for (size_t i = 0; i < tr->n; i++)
        expect += !(has_unmarked && tr->unmarked[i]);
    if (obs->n != expect)
        print_error("%s: %zu frames, expected %zu\n", what, obs->n, expect);
    assert_int_equal(obs->n, expect);
    double turn = 2 * M_PI * RC, offset = NAN, ss = 0;
    for (size_t i = 0, j = 0; i < tr->n; i++) {
        if (has_unmarked && tr->unmarked[i])
            continue;
        assert_close(obs->t_s[j], tr->t[i], 1e-4); /* 4 decimals in the coarsest writer */
        double d = obs->x_mm[j] - tr->s[i];
        if (isnan(offset))
            offset = turn * round(d / turn);
        d -= offset;
        if (!(fabs(d) < 6 * NOISE_MM))
            print_error("%s: frame %zu off by %g mm\n", what, i, d);
        assert_true(fabs(d) < 6 * NOISE_MM);
        ss += d * d;
        j++;
    }
    double rms = sqrt(ss / (double)obs->n);
    assert_true(rms > 0.75 * NOISE_MM && rms < 1.25 * NOISE_MM);
    /* times written with 4 decimals round the 1/30 s step by up to 0.3 % */
    assert_rel_close(obs->frame_rate_hz, RATE, 0.005);
}

static void test_every_format_round_trips(void **state)
{
    (void)state;
    track *tr = malloc(sizeof *tr);
    make_track(tr, 77);
    /* the track crosses theta = +-pi */
    int pos = 0, neg = 0;
    for (size_t i = 0; i < tr->n; i++) {
        double th = atan2(tr->y[i], tr->x[i]);
        pos += th > 3.0;
        neg += th < -3.0;
    }
    assert_true(pos > 0 && neg > 0);
    buf b = {0};
    for (int k = 0; k < KINDS; k++) {
        write_kind(tr, (kind)k, &b);
        dl_obs_opts o;
        opts_for((kind)k, &o);
        dl_obs obs;
        dl_err err;
        dl_status st = dl_obs_parse(b.s, b.n, kind_name[k], &o, &obs, &err);
        if (st != DL_OK)
            print_error("%s: %s\n", kind_name[k], err.msg);
        assert_int_equal(st, DL_OK);
        int has_unmarked = k == TRACKER_TAB_M_RAD || k == TRACKER_SEMI_COMMA_DEG || k == TRACKPY_PX;
        check_round_trip(tr, &obs, has_unmarked, kind_name[k]);
        print_message("%-20s %s\n", kind_name[k], obs.how);
        switch (k) {
        case TRACKER_TAB_M_RAD:
            assert_int_equal(obs.format, DL_OBS_TRACKER);
            assert_string_equal(obs.title, "mass_A");
            assert_contains(obs.how, "radians (detected");
            assert_true(obs.unmarked > 0);
            break;
        case TRACKER_SEMI_COMMA_DEG:
            assert_true(obs.decimal_comma);
            assert_int_equal(obs.delim, ';');
            assert_contains(obs.how, "degrees (detected");
            break;
        case TRACKER_SPACE_CM:
            assert_int_equal(obs.delim, ' ');
            assert_contains(obs.how, "Lengths in cm (inferred");
            assert_contains(obs.how, "CAUTION: the length unit was only inferred");
            break;
        case TRACKPY_PX:
            assert_int_equal(obs.format, DL_OBS_TRACKPY);
            assert_contains(obs.how, "Lengths in px");
            break;
        case GENERIC_QUOTED_M:
            assert_contains(obs.how, "Lengths in m (from the header)");
            break;
        default:
            break;
        }
        dl_obs_free(&obs);
        if (k == TRACKER_SEMI_COMMA_DEG) {
            /* the same with Windows line ends and a byte order mark */
            buf w = {0};
            put(&w, "\xEF\xBB\xBF");
            for (size_t i = 0; i < b.n; i++) {
                if (b.s[i] == '\n')
                    put(&w, "\r");
                put(&w, "%c", b.s[i]);
            }
            assert_ok(dl_obs_parse(w.s, w.n, "crlf", &o, &obs, &err), err);
            check_round_trip(tr, &obs, 1, "crlf");
            assert_string_equal(obs.title, "droplet");
            dl_obs_free(&obs);
            free(w.s);
        }
    }
    free(b.s);
    free(tr);
}

/* The same file from disk, with units told instead of detected. */
static void test_read_from_file_with_given_units(void **state)
{
    (void)state;
    track *tr = malloc(sizeof *tr);
    make_track(tr, 78);
    buf b = {0};
    write_kind(tr, TRACKER_SEMI_COMMA_DEG, &b);
    char path[] = "/tmp/droplab-obs-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, b.s, b.n), (ssize_t)b.n);
    close(fd);
    dl_obs_opts o;
    opts_for(TRACKER_SEMI_COMMA_DEG, &o);
    o.angle = DL_ANGLE_DEG;
    o.length = DL_LEN_MM;
    o.format = DL_OBS_TRACKER;
    o.delimiter = ';';
    dl_obs obs;
    dl_err err;
    assert_ok(dl_obs_read(path, &o, &obs, &err), err);
    check_round_trip(tr, &obs, 1, "from file");
    dl_obs_free(&obs);
    /* x, y about an explicit centre (the origin here) rather than theta */
    o.have_centre = 1;
    assert_ok(dl_obs_read(path, &o, &obs, &err), err);
    assert_contains(obs.how, "about (0, 0)");
    check_round_trip(tr, &obs, 1, "about the centre");
    dl_obs_free(&obs);
    unlink(path);
    free(b.s);
    free(tr);
}

/* ---- malformed input ---------------------------------------------------- */

static void expect_error(const char *text, const dl_obs_opts *o, const char *a, const char *b2)
{
    dl_obs_opts d;
    if (!o) {
        dl_obs_opts_default(&d);
        o = &d;
    }
    dl_obs obs;
    dl_err err;
    err.msg[0] = '\0';
    dl_status st = dl_obs_parse(text, strlen(text), "bad.txt", o, &obs, &err);
    if (st == DL_OK) {
        print_error("accepted:\n%s\n", text);
        dl_obs_free(&obs);
    }
    assert_int_not_equal(st, DL_OK);
    if (!strstr(err.msg, a) || (b2 && !strstr(err.msg, b2)))
        print_error("for:\n%s\n", text);
    assert_contains(err.msg, a);
    if (b2)
        assert_contains(err.msg, b2);
}

static void test_malformed_files_get_clear_errors(void **state)
{
    (void)state;
    dl_obs_opts o;
    dl_obs_opts_default(&o);
    expect_error("", NULL, "bad.txt", "empty");
    /* a two-track Tracker export: refused, not "first track wins" */
    expect_error("mass_A\nt\tx\ty\tx\ty\n0\t66\t1\t-66\t1\n0.1\t66\t2\t-66\t2\n", NULL,
                 "bad.txt:2:", "columns 2 and 4 are both 'x'");
    expect_error("\n\n# only a comment\n", NULL, "bad.txt", "empty");
    expect_error("mass_A\nt\tx\ty\n", NULL, "bad.txt:1:", "no row of numbers");
    expect_error("mass_A\nt\ty\n0\t1\n0.1\t2\n", NULL, "bad.txt:2:", "no position column");
    expect_error("mass_A\nx\ty\n1\t1\n2\t2\n", NULL, "bad.txt:2:", "no time column");
    expect_error("mass_A\nt\tx\ty\n0\t66\t1\n0.1\t66\t2\n0.2\tabc\t3\n", NULL, "bad.txt:5:",
                 "column 2 ('x'): 'abc' is not a number");
    expect_error("mass_A\nt\tx\ty\n0\t66\t1\n0.1\t66\t2\n0.2\t66\n", NULL, "bad.txt:5:",
                 "truncated");
    {
        /* cells past the header (Tracker's stray cells): kept, dropped and
         * cautioned, naming the first such line; empty ones only noted */
        static const char wide[] = "mass_A\nt\tx\ty\n0\t66\t1\n0.1\t66\t2\t7\t8\n";
        static const char wide_empty[] = "mass_A\nt\tx\ty\n0\t66\t1\n0.1\t66\t2\t\t\n";
        dl_obs_opts d;
        dl_obs_opts_default(&d);
        d.length = DL_LEN_MM;
        dl_obs obs;
        dl_err err;
        assert_ok(dl_obs_parse(wide, sizeof wide - 1, "bad.txt", &d, &obs, &err), err);
        assert_int_equal(obs.n, 2);
        assert_contains(obs.how, "CAUTION: 1 row(s) hold more cells than the header names (first "
                                 "at line 4)");
        dl_obs_free(&obs);
        assert_ok(dl_obs_parse(wide_empty, sizeof wide_empty - 1, "bad.txt", &d, &obs, &err),
                  err);
        assert_int_equal(obs.n, 2);
        assert_null(strstr(obs.how, "CAUTION"));
        assert_contains(obs.how, "1 row(s) end with an extra empty cell (first at line 4)");
        dl_obs_free(&obs);
    }
    expect_error("mass_A\nt\tx\ty\n0\tNaN\tNaN\n0.1\t\t\n0.2\tNaN\tNaN\n", NULL, "bad.txt",
                 "every position cell is empty or NaN");
    expect_error("mass_A\nt\tx\ty\n0\t66\t1\n", NULL, "bad.txt", "1 marked frame (line 3)");
    expect_error("mass_A\nt\tx\ty\n0\t66\t1\n", NULL, "bad.txt", "at least 2 needed");
    expect_error("mass_A\nt\tx\ty\n0\t66\t1\n0.2\t66\t2\n0.1\t66\t3\n", NULL, "bad.txt:5:",
                 "does not increase");
    expect_error("mass_A\nt\tx\ty\n0\t66\t1\n0\t66\t2\n", NULL, "bad.txt:4:", "does not increase");
    expect_error("t,x\n0,\"66\n0.1,67\n", NULL, "bad.txt:2:", "malformed");
    {
        /* a NUL byte inside the text (a binary file): the length is given,
         * strlen would stop at the NUL and test nothing */
        static const char nul[] = "mass_A\nt\tx\ty\n0\t66\t1\n0.1\t6\0\t2\n0.2\t66\t3\n";
        dl_obs_opts d;
        dl_obs_opts_default(&d);
        dl_obs obs;
        dl_err err;
        assert_int_not_equal(dl_obs_parse(nul, sizeof nul - 1, "bad.txt", &d, &obs, &err), DL_OK);
        assert_contains(err.msg, "bad.txt:4:");
        assert_contains(err.msg, "NUL");
    }
    o.delimiter = ';';
    expect_error("mass_A\nt\tx\ty\n0\t66\t1\n0.1\t66\t2\n", &o, "bad.txt:2:",
                 "seems to use the tab");
    dl_obs_opts_default(&o);
    /* frames need a rate; pixels a centre and a scale: all said at once,
     * each with its reason; then what is still missing, alone */
    expect_error(",frame,x,y,mass\n0,0,700,500,1\n1,1,701,500,1\n", NULL,
                 "bad.txt:1: 3 options are needed for this file: --fps F (column 2 ('frame') "
                 "counts frames and there is no time column); --centre X,Y (positions in "
                 "pixels (column 'x') are about the image corner); --px-per-mm S",
                 "(positions are in pixels)");
    expect_error(",frame,x,y,mass,particle\n0,0,700,500,1,0\n1,0,300,500,1,4\n", NULL,
                 "bad.txt:1: 4 options are needed", "--particle N (column 6 ('particle') holds "
                 "several tracks: 2 particles, longest first: 0 (1 rows), 4 (1 rows));");
    o.have_centre = 1;
    o.px_per_mm = 10;
    expect_error(",frame,x,y,mass\n0,0,700,500,1\n1,1,701,500,1\n", &o, "bad.txt:1:",
                 "counts frames and there is no time column: give the frame rate with --fps");
    dl_obs_opts_default(&o);
    o.fps = 30;
    expect_error(",frame,x,y,mass\n0,0,700,500,1\n1,1,701,500,1\n", &o, "--centre", NULL);
    o.have_centre = 1;
    o.centre_x = 640;
    o.centre_y = 480;
    expect_error(",frame,x,y,mass\n0,0,700,500,1\n1,1,701,500,1\n", &o, "--px-per-mm", NULL);
    o.px_per_mm = 10;
    expect_error(",frame,x,y,mass,particle\n0,0,700,500,1,0\n1,0,300,500,1,4\n", &o,
                 "bad.txt:1:", "holds several tracks: 2 particles, longest first: 0 (1 rows), 4 "
                 "(1 rows); choose one with --particle N");
    dl_obs_opts_default(&o);
    /* an angle within +-pi and no x, y: the unit must be given */
    expect_error("mass_A\nt\t\xCE\xB8_{r}\n0\t0.5\n0.1\t0.6\n", NULL, "bad.txt:2:",
                 "--angle-unit");
    /* a lone x without a unit */
    expect_error("t,x\n0,1\n0.1,2\n", NULL, "bad.txt:1:", "--length-unit");
    /* x, y about a centre far from the track: the unit cannot be inferred */
    expect_error("t,x,y\n0,5000,1\n0.1,5001,2\n", NULL, "bad.txt:1:", "--length-unit");
    /* no unit, and the track's radius 30 % off R_c (pixels at ~1.3 px/mm
     * would look so): the unit must be given, not guessed as mm */
    {
        buf b = {0};
        put(&b, "t,x,y\n");
        for (int i = 0; i < 30; i++)
            put(&b, "%.4f,%.5f,%.5f\n", i / RATE, 1.3 * 66.3 * cos(0.05 * i),
                1.3 * 66.3 * sin(0.05 * i));
        expect_error(b.s, NULL, "bad.txt:1:", "30 % off the channel's");
        expect_error(b.s, NULL, "bad.txt:1:", "--length-unit");
        free(b.s);
    }
    /* T_TF counts Faraday periods: not a time in seconds */
    expect_error("T_TF,x_mm\n0,1\n1,2\n", NULL, "bad.txt:1:", "column 1 ('T_TF') is dimensionless");
    /* a one-column file: no delimiter splits it */
    expect_error("t\n0\n0.1\n", NULL, "bad.txt:1:", "delimiter");
}

/* An angle column's unit is judged from its steps, never from |angle| >
 * pi alone: an unwrapped radian angle (3.3 turns, 0.1 rad a frame) is
 * ambiguous and needs --angle-unit (it was once read as degrees, 57x too
 * small); a wrap by 360 or a step above pi means degrees. */
static void test_angle_unit_from_steps(void **state)
{
    (void)state;
    buf b = {0};
    put(&b, "mass_A\nt\t\xCE\xB8_{r}\n");
    for (int i = 0; 0.1 * i < 3.3 * 2 * M_PI; i++)
        put(&b, "%.4f\t%.6f\n", i / RATE, 0.1 * i);
    expect_error(b.s, NULL, "bad.txt:2:", "--angle-unit");
    dl_obs_opts o;
    dl_obs_opts_default(&o);
    o.radius_mm = RC;
    o.angle = DL_ANGLE_RAD;
    dl_obs obs;
    dl_err err;
    assert_int_equal(dl_obs_parse(b.s, b.n, "rad.txt", &o, &obs, &err), DL_OK);
    /* 3.3 turns of the centreline, exactly as written (6 decimals) */
    assert_close(obs.x_mm[obs.n - 1] - obs.x_mm[0], RC * 0.1 * (double)(obs.n - 1), 1e-4);
    dl_obs_free(&obs);
    /* degrees wrapped into [0, 360): detected from the wraps */
    b.n = 0;
    put(&b, "mass_A\nt\t\xCE\xB8_{r}\n");
    for (int i = 0; i < 200; i++)
        put(&b, "%.4f\t%.6f\n", i / RATE, fmod(5.0 * i, 360));
    o.angle = DL_ANGLE_AUTO;
    assert_int_equal(dl_obs_parse(b.s, b.n, "deg.txt", &o, &obs, &err), DL_OK);
    assert_contains(obs.how, "degrees (detected");
    assert_close(obs.x_mm[obs.n - 1] - obs.x_mm[0], RC * 199 * 5.0 * M_PI / 180, 1e-4);
    dl_obs_free(&obs);
    /* unwrapped degrees, 20 a frame: steps above pi rad mean degrees */
    b.n = 0;
    put(&b, "mass_A\nt\t\xCE\xB8_{r}\n");
    for (int i = 0; i < 50; i++)
        put(&b, "%.4f\t%.6f\n", i / RATE, 20.0 * i);
    assert_int_equal(dl_obs_parse(b.s, b.n, "deg2.txt", &o, &obs, &err), DL_OK);
    assert_contains(obs.how, "degrees (detected");
    dl_obs_free(&obs);
    free(b.s);
}

/* A frame-to-frame step of more than a quarter turn (a tracking glitch)
 * makes the unwrapping guess a direction: said, with the first line. */
static void test_big_steps_are_cautioned(void **state)
{
    (void)state;
    buf b = {0};
    put(&b, "t_s,theta_rad\n");
    for (int i = 0; i < 40; i++)
        put(&b, "%.4f,%.6f\n", i / RATE, 0.01 * i + (i == 20 ? 2.0 : 0.0));
    dl_obs_opts o;
    dl_obs_opts_default(&o);
    o.radius_mm = RC;
    dl_obs obs;
    dl_err err;
    assert_ok(dl_obs_parse(b.s, b.n, "glitch.csv", &o, &obs, &err), err);
    /* rows from line 2: the jump into row 20 is on line 22, and back out */
    assert_contains(obs.how, "CAUTION: 2 step(s) over a quarter turn between frames (first at line 22)");
    dl_obs_free(&obs);
    b.n = 0;
    put(&b, "t_s,theta_rad\n");
    for (int i = 0; i < 40; i++)
        put(&b, "%.4f,%.6f\n", i / RATE, 0.01 * i);
    assert_ok(dl_obs_parse(b.s, b.n, "smooth.csv", &o, &obs, &err), err);
    assert_null(strstr(obs.how, "quarter turn"));
    dl_obs_free(&obs);
    /* every note at once (x, y without a unit: the inferred-unit caution,
     * the big step, unmarked rows) fits the text whole */
    b.n = 0;
    put(&b, "t_s,x,y\n");
    for (int i = 0; i < 200; i++) {
        const double a = 0.02 * i + (i == 30 ? 2.5 : 0.0);
        if (i % 50 == 7)
            put(&b, "%.4f,,\n", i / RATE);
        else
            put(&b, "%.4f,%.6f,%.6f\n", i / RATE, 66.0 * cos(a), 66.0 * sin(a));
    }
    o.have_centre = 1;
    o.centre_x = o.centre_y = 0.0;
    assert_ok(dl_obs_parse(b.s, b.n, "all.csv", &o, &obs, &err), err);
    assert_contains(obs.how, "quarter turn");
    assert_contains(obs.how, "unmarked row(s) skipped. ");
    dl_obs_free(&obs);
    free(b.s);
}

/* Beside T_TF (Faraday periods) the time is t_s, whatever the order. */
static void test_time_in_seconds_preferred(void **state)
{
    (void)state;
    const char *text = "T_TF,t_s,x_mm\n0,0,1\n1,0.025,2\n2,0.05,3\n";
    dl_obs_opts o;
    dl_obs_opts_default(&o);
    dl_obs obs;
    dl_err err;
    assert_int_equal(dl_obs_parse(text, strlen(text), "tf.csv", &o, &obs, &err), DL_OK);
    assert_int_equal(obs.n, 3);
    assert_close(obs.t_s[2], 0.05, 1e-12); /* read as written */
    dl_obs_free(&obs);
}

/* The shared median of steps: the frame period despite a gap, and an
 * error (never NaN) when there is no step. */
static void test_median_step(void **state)
{
    (void)state;
    const double t[] = {0, 0.1, 0.2, 0.3, 1.3, 1.4};
    double step = NAN;
    dl_err err;
    assert_int_equal(dl_median_step(t, 6, &step, &err), DL_OK);
    assert_close(step, 0.1, 1e-15); /* differences of short decimals */
    assert_int_equal(dl_median_step(t, 1, &step, &err), DL_EINVAL);
    assert_contains(err.msg, "at least 2");
}

/* The shared appender: appends, and truncates at the buffer's end. */
static void test_appendf(void **state)
{
    (void)state;
    char b[8] = "ab";
    dl_appendf(b, sizeof b, "%d-%s", 12, "cd");
    assert_string_equal(b, "ab12-cd");
    dl_appendf(b, sizeof b, "xyz");
    assert_string_equal(b, "ab12-cd"); /* full: unchanged, still terminated */
    char c[6] = "";
    dl_appendf(c, sizeof c, "%s", "0123456789");
    assert_string_equal(c, "01234");
}

/* Every prefix of a valid Tracker file, and copies with random bytes
 * changed, parse or fail with a message: never a crash or a leak (the
 * sanitizer build runs this too). */
static void test_damaged_files_never_crash(void **state)
{
    (void)state;
    track *tr = malloc(sizeof *tr);
    make_track(tr, 79);
    tr->n = 40;
    buf b = {0};
    write_kind(tr, TRACKER_SEMI_COMMA_DEG, &b);
    dl_obs_opts o;
    dl_obs_opts_default(&o);
    int ok = 0, failed = 0;
    for (size_t cut = 0; cut <= b.n; cut++) {
        dl_obs obs;
        dl_err err;
        if (dl_obs_parse(b.s, cut, "cut.txt", &o, &obs, &err) == DL_OK) {
            ok++;
            dl_obs_free(&obs);
        } else {
            failed++;
            assert_true(strlen(err.msg) > 0);
        }
    }
    assert_true(ok > 0 && failed > 0);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 5);
    char *copy = malloc(b.n);
    static const char junk[] = "\t;, .\"\n\r#0-9eENaxy\xCE\xB8";
    for (int trial = 0; trial < 2000; trial++) {
        memcpy(copy, b.s, b.n);
        int changes = 1 + (int)gsl_rng_uniform_int(r, 4);
        for (int c = 0; c < changes; c++)
            copy[gsl_rng_uniform_int(r, b.n)] = junk[gsl_rng_uniform_int(r, sizeof junk - 1)];
        dl_obs obs;
        dl_err err;
        if (dl_obs_parse(copy, b.n, "junk.txt", &o, &obs, &err) == DL_OK) {
            for (size_t i = 0; i < obs.n; i++)
                assert_true(isfinite(obs.x_mm[i]) && isfinite(obs.t_s[i]));
            dl_obs_free(&obs);
        } else {
            assert_true(strlen(err.msg) > 0);
        }
    }
    free(copy);
    gsl_rng_free(r);
    free(b.s);
    free(tr);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_format_round_trips),
        cmocka_unit_test(test_read_from_file_with_given_units),
        cmocka_unit_test(test_malformed_files_get_clear_errors),
        cmocka_unit_test(test_angle_unit_from_steps),
        cmocka_unit_test(test_time_in_seconds_preferred),
        cmocka_unit_test(test_big_steps_are_cautioned),
        cmocka_unit_test(test_median_step),
        cmocka_unit_test(test_appendf),
        cmocka_unit_test(test_damaged_files_never_crash),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
