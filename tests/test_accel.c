/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Accelerometer calibration: synthetic recordings with a known amplitude,
 * harmonics, noise and timestamp jitter (seeded gsl_rng), at 100 Hz (the
 * 80 Hz drive aliases to 20 Hz) and 400 Hz; the fit must recover the
 * amplitude within its reported uncertainty, with the right coverage, and
 * flag recordings that cannot be trusted.  Then the readers: phyphox CSV
 * (three separators, decimal comma, NaN cells), a phyphox zip, a generic
 * CSV with units, a WAV with a scale, and malformed files. */
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <sndfile.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zip.h>

#include "dl_accel.h"
#include "test_util.h"

#define G 9.81 /* m/s^2, the project's default gravity (9810 mm/s^2) */
#define F 80.0 /* Hz, the paper's drive */

typedef struct synth {
    double fs;       /* Hz */
    double seconds;  /* s */
    double amp;      /* vertical fundamental, m/s^2 */
    double h2, h3;   /* harmonics, m/s^2 */
    double hx;       /* horizontal (x) fundamental, m/s^2 */
    double noise;    /* white noise sd, m/s^2 */
    double jitter;   /* sample times uniform in +-jitter, s (stamped exactly) */
    double ts_err;   /* timestamp error sd, s: stamped t + error, sampled at t */
    double clip;     /* |a| clamped here, m/s^2; 0 = none */
    unsigned long seed;
} synth;

static void make(const synth *p, dl_accel_series *s)
{
    memset(s, 0, sizeof *s);
    size_t n = (size_t)(p->fs * p->seconds);
    s->n = n;
    s->t = malloc(n * sizeof *s->t);
    for (int k = 0; k < 3; k++)
        s->a[k] = malloc(n * sizeof *s->a[k]);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, p->seed);
    double ph1 = 2 * M_PI * gsl_rng_uniform(r), ph2 = 2 * M_PI * gsl_rng_uniform(r);
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / p->fs + p->jitter * (2 * gsl_rng_uniform(r) - 1);
        s->t[i] = 3.7 + t; /* phones start their clock anywhere */
        if (p->ts_err > 0)
            s->t[i] += gsl_ran_gaussian(r, p->ts_err);
        double w = 2 * M_PI * F * t;
        double z = G + p->amp * sin(w + ph1) + p->h2 * sin(2 * w + ph2) +
                   p->h3 * cos(3 * w + ph1) + gsl_ran_gaussian(r, p->noise);
        if (p->clip > 0)
            z = fmin(fmax(z, -p->clip), p->clip);
        s->a[2][i] = z;
        s->a[0][i] = p->hx * sin(w + ph2) + gsl_ran_gaussian(r, p->noise);
        s->a[1][i] = gsl_ran_gaussian(r, p->noise);
    }
    gsl_rng_free(r);
    snprintf(s->axis_name[2], sizeof s->axis_name[2], "z");
}

static dl_accel_report analyse(const synth *p)
{
    dl_accel_series s;
    make(p, &s);
    dl_accel_report r;
    dl_err err;
    assert_ok(dl_accel_analyse(&s, F, -1, G, &r, &err), err);
    dl_accel_free(&s);
    return r;
}

/* Tolerances of single fits: 4 reported standard errors (a Gaussian
 * estimate is outside with probability 6e-5; the seeds are fixed). */
/* At 1 kHz nothing aliases: all three harmonics are fitted and recovered. */
static void test_1khz_recovers_all_harmonics(void **state)
{
    (void)state;
    synth p = {.fs = 1000, .seconds = 4, .amp = 42.0, .h2 = 2.0, .h3 = 0.8, .noise = 0.6,
               .jitter = 1e-5, .seed = 12};
    dl_accel_report r = analyse(&p);
    const dl_accel_fit *v = &r.fit[2];
    for (int k = 0; k < 3; k++)
        assert_true(v->fitted[k]);
    assert_close(v->amp_m_s2[0], p.amp, 4 * v->amp_sd_m_s2[0]);
    assert_close(v->amp_m_s2[1], p.h2, 4 * v->amp_sd_m_s2[1]);
    assert_close(v->amp_m_s2[2], p.h3, 4 * v->amp_sd_m_s2[2]);
    assert_int_equal(r.flags, 0);
}

/* At 400 Hz, 3f = 240 Hz folds onto 160 Hz = 2f: the third harmonic is
 * dropped (and its content would show in the second's). */
static void test_400hz_recovers_amplitude_and_harmonics(void **state)
{
    (void)state;
    synth p = {.fs = 400, .seconds = 10, .amp = 42.0, .h2 = 2.0, .hx = 2.1,
               .noise = 0.6, .jitter = 2e-4, .seed = 11};
    dl_accel_report r = analyse(&p);
    const dl_accel_fit *v = &r.fit[2];
    assert_int_equal(r.vertical, 2);
    assert_close(v->amp_m_s2[0], p.amp, 4 * v->amp_sd_m_s2[0]);
    assert_close(v->amp_m_s2[1], p.h2, 4 * v->amp_sd_m_s2[1]);
    assert_false(v->fitted[2]);
    assert_contains(v->why[2], "aliases onto 160 Hz");
    assert_close(v->offset_m_s2, G, 4 * v->offset_sd_m_s2);
    assert_close(r.peak_g, p.amp / G, 4 * r.peak_sd_g);
    /* x shakes at 5 % of z; y not at all */
    assert_true(r.h_detected);
    assert_close(r.h_to_v, p.hx / p.amp, 4 * r.h_to_v_sd);
    /* the residual is the noise: its sd estimated from 4000 samples is
     * within 5 % (relative standard error 1/sqrt(2n) = 1.1 %) */
    assert_rel_close(v->resid_sd_m_s2, p.noise, 0.05);
    /* the standard error itself: sigma sqrt(2/n) for a sine in white noise */
    assert_rel_close(v->amp_sd_m_s2[0], p.noise * sqrt(2.0 / 4000), 0.1);
    assert_int_equal(r.flags, 0);
    assert_true(r.warnings[0] == '\0');
}

/* 80 Hz at 100 Hz shows at 20 Hz; 2f and 3f both alias onto 40 Hz, so the
 * third harmonic cannot be separated from the second and is dropped. */
static void test_100hz_aliased_drive_is_recovered(void **state)
{
    (void)state;
    synth p = {.fs = 100, .seconds = 20, .amp = 38.0, .h2 = 1.5, .hx = 1.0, .noise = 0.5,
               .jitter = 3e-4, .seed = 5};
    dl_accel_report r = analyse(&p);
    const dl_accel_fit *v = &r.fit[2];
    /* aliases from the mean rate, which the +-0.3 ms jitter of the end
     * samples moves by up to 100 Hz * 6e-4 s / 20 s = 0.003 Hz (times k) */
    assert_close(v->alias_hz[0], 20.0, 0.01);
    assert_close(v->alias_hz[1], 40.0, 0.02);
    assert_close(v->alias_hz[2], 40.0, 0.03);
    assert_close(v->amp_m_s2[0], p.amp, 4 * v->amp_sd_m_s2[0]);
    assert_close(v->amp_m_s2[1], p.h2, 4 * v->amp_sd_m_s2[1]);
    assert_true(v->fitted[1]);
    assert_false(v->fitted[2]);
    assert_contains(v->why[2], "aliases onto 40 Hz");
    assert_contains(v->why[2], "2nd harmonic");
    assert_int_equal(r.flags, DL_ACCEL_LOW_RATE); /* aliased, but nothing to distrust */
}

/* Coverage: over many seeds, |A - A_true| <= reported sd in ~68.3 % of the
 * fits.  With N = 200 the count is binomial, mean 136.5, sd 6.6: accept
 * 113..160 (+-3.5 sd), which fails if the uncertainty is off by ~25 %. */
static void coverage(double fs, double seconds, double noise)
{
    int inside = 0, inside2 = 0;
    const int N = 200;
    for (int i = 0; i < N; i++) {
        synth p = {.fs = fs, .seconds = seconds, .amp = 30.0, .h2 = 1.0, .noise = noise,
                   .jitter = 2e-4, .seed = 1000 + (unsigned long)i};
        dl_accel_report r = analyse(&p);
        double d = fabs(r.fit[2].amp_m_s2[0] - p.amp);
        inside += d <= r.fit[2].amp_sd_m_s2[0];
        inside2 += d <= 2 * r.fit[2].amp_sd_m_s2[0];
    }
    print_message("fs %g Hz: %d of %d within 1 sd, %d within 2 sd\n", fs, inside, N, inside2);
    assert_in_range(inside, 113, 160);
    /* 2 sd: p = 0.954, mean 190.9, sd 2.96: accept 180..199 */
    assert_in_range(inside2, 180, 199);
}

static void test_uncertainty_coverage_400hz(void **state)
{
    (void)state;
    coverage(400, 3, 2.0);
}

static void test_uncertainty_coverage_100hz(void **state)
{
    (void)state;
    coverage(100, 5, 2.0);
}

/* Must-fail: a drive at the sampling rate aliases onto 0 Hz (gravity); at
 * half of it onto the Nyquist frequency. */
static void test_unidentifiable_drive_is_refused(void **state)
{
    (void)state;
    synth p = {.fs = 80, .seconds = 10, .amp = 30, .noise = 0.5, .seed = 3};
    dl_accel_series s;
    make(&p, &s);
    dl_accel_report r;
    dl_err err;
    assert_int_equal(dl_accel_analyse(&s, F, 2, G, &r, &err), DL_ENUMERIC);
    assert_contains(err.msg, "0 Hz");
    dl_accel_free(&s);
    p.fs = 160;
    make(&p, &s);
    assert_int_equal(dl_accel_analyse(&s, F, 2, G, &r, &err), DL_ENUMERIC);
    assert_contains(err.msg, "Nyquist");
    dl_accel_free(&s);
}

/* At 120 Hz, 2f = 160 Hz aliases onto 40 Hz, where the fundamental shows:
 * the harmonic is inseparable and counted in the amplitude: flagged. */
static void test_harmonic_on_fundamental_is_flagged(void **state)
{
    (void)state;
    synth p = {.fs = 120, .seconds = 10, .amp = 30, .noise = 0.5, .seed = 8};
    dl_accel_report r = analyse(&p);
    assert_true(r.flags & DL_ACCEL_CONFOUNDED);
    assert_false(r.fit[2].fitted[1]);
    assert_contains(r.warnings, "aliases onto the fundamental");
}

static void test_untrustworthy_recordings_are_flagged(void **state)
{
    (void)state;
    synth base = {.fs = 400, .seconds = 10, .amp = 30, .noise = 0.5, .jitter = 1e-4, .seed = 21};
    dl_accel_report r = analyse(&base);
    assert_int_equal(r.flags, 0);
    /* x and y carry noise only: no ratio, a bound.  SE of each amplitude
     * 0.5 sqrt(2/4000) = 0.011 m/s^2, so H ~ 0.02 and the bound
     * (H + 2 SE) / 30 ~ 0.0015; 0.005 allows H up to 5 SE per axis */
    assert_false(r.h_detected);
    assert_true(r.h_to_v_upper > 0 && r.h_to_v_upper < 0.005);

    synth shortp = base;
    shortp.seconds = 0.4;
    shortp.fs = 1000;
    r = analyse(&shortp);
    assert_true(r.flags & DL_ACCEL_SHORT);
    assert_contains(r.warnings, "too short: 0.399 s, where at least 2 s are needed");
    assert_null(strstr(r.warnings, "samples"));

    /* D8: 10.1 s is long enough, 197 samples are not: the warning says
     * which limit is missed (it once read "short recording: 10.1 s, 197
     * samples (record at least 2 s and 200 samples)") */
    synth sparse = base;
    sparse.fs = 19.5;
    sparse.seconds = 10.1;
    r = analyse(&sparse);
    assert_true(r.flags & DL_ACCEL_SHORT);
    assert_contains(r.warnings, "too few samples: 196 (at 19.5 Hz over 10 s)");
    assert_contains(r.warnings, "where at least 200 are needed");
    assert_null(strstr(r.warnings, "too short"));

    /* the sensor's range at 3 g: the 40 m/s^2 peaks (plus gravity) pin */
    synth clipped = base;
    clipped.clip = 3 * G;
    r = analyse(&clipped);
    assert_true(r.flags & DL_ACCEL_CLIPPED);
    assert_contains(r.warnings, "axis z clipped");

    synth weak = base;
    weak.amp = 0.0;
    r = analyse(&weak);
    assert_true(r.flags & DL_ACCEL_WEAK);

    /* sampled at irregular times but stamped exactly (+-2 ms, 16 % of a
     * 12.5 ms period): harmless, a note only */
    synth jit = base;
    jit.fs = 100;
    jit.jitter = 2e-3;
    r = analyse(&jit);
    assert_false(r.flags & DL_ACCEL_JITTER);
    assert_contains(r.warnings, "irregular sampling");
    /* stamped 1 ms off (sd): w sigma = 0.5, the amplitude ~12 % low; the
     * slope of r^2 on a'^2 is then ~20 of its standard errors */
    synth bad = base;
    bad.fs = 100;
    bad.ts_err = 1e-3;
    r = analyse(&bad);
    assert_true(r.flags & DL_ACCEL_JITTER);
    /* the estimate within 30 % (the amplitude it is read against is itself
     * ~12 % low, and 1000 samples give the slope to ~5 %) */
    assert_true(r.timing_sd_s > 0.7e-3 && r.timing_sd_s < 1.3e-3);

    /* a hole of 0.5 s in the middle */
    dl_accel_series s;
    make(&base, &s);
    size_t keep = 0;
    for (size_t i = 0; i < s.n; i++) {
        if (s.t[i] - s.t[0] > 4.0 && s.t[i] - s.t[0] < 4.5)
            continue;
        s.t[keep] = s.t[i];
        for (int k = 0; k < 3; k++)
            s.a[k][keep] = s.a[k][i];
        keep++;
    }
    s.n = keep;
    dl_err err;
    assert_ok(dl_accel_analyse(&s, F, 2, G, &r, &err), err);
    assert_true(r.flags & DL_ACCEL_GAPS);
    dl_accel_free(&s);
}

/* ---- readers ------------------------------------------------------------ */

/* The recording as phyphox text: separator `sep`, decimal comma or point,
 * NaN every 50th sample of x. */
static char *phyphox_text(const dl_accel_series *s, char sep, int comma, int linear)
{
    size_t cap = 160 * (s->n + 2), used = 0;
    char *buf = malloc(cap);
    const char *pre = linear ? "Linear Acceleration" : "Acceleration";
    used += (size_t)snprintf(buf, cap,
                             "\"Time (s)\"%c\"%s x (m/s^2)\"%c\"%s y (m/s^2)\"%c\"%s z (m/s^2)\"%c"
                             "\"Absolute acceleration (m/s^2)\"\n",
                             sep, pre, sep, pre, sep, pre, sep);
    for (size_t i = 0; i < s->n; i++) {
        char line[200];
        double ax = s->a[0][i];
        if (i % 50 == 7)
            snprintf(line, sizeof line, "%.9E%cNaN%c%.9E%c%.9E%cNaN\n", s->t[i], sep, sep,
                     s->a[1][i], sep, s->a[2][i], sep);
        else
            snprintf(line, sizeof line, "%.9E%c%.9E%c%.9E%c%.9E%c%.9E\n", s->t[i], sep, ax, sep,
                     s->a[1][i], sep, s->a[2][i], sep, hypot(ax, s->a[2][i]));
        if (comma)
            for (char *c = line; *c; c++)
                if (*c == '.')
                    *c = ',';
        size_t l = strlen(line);
        memcpy(buf + used, line, l + 1);
        used += l;
    }
    return buf;
}

static const dl_accel_read_opts ropts = {0, G};

static void check_same(const dl_accel_series *got, const dl_accel_series *want, int x_nans)
{
    assert_int_equal(got->n, want->n);
    for (size_t i = 0; i < want->n; i += 37) {
        /* %.9E keeps 10 significant digits: relative 5e-10 */
        assert_close(got->t[i], want->t[i], 1e-9 * fabs(want->t[i]));
        assert_close(got->a[2][i], want->a[2][i], 1e-9 * fabs(want->a[2][i]) + 1e-18);
        if (x_nans && i % 50 == 7)
            assert_true(isnan(got->a[0][i]));
    }
}

static void test_phyphox_csv_variants(void **state)
{
    (void)state;
    synth p = {.fs = 100, .seconds = 10, .amp = 35, .h2 = 1, .noise = 0.5, .jitter = 2e-4,
               .seed = 4};
    dl_accel_series want;
    make(&p, &want);
    struct { char sep; int comma; int linear; const char *src; } v[] = {
        {',', 0, 0, "comma separated"},
        {'\t', 0, 1, "tab separated"},
        {';', 0, 0, "semicolon separated"},
        {'\t', 1, 0, "decimal comma"},
        {';', 1, 1, "decimal comma"},
    };
    for (size_t k = 0; k < sizeof v / sizeof v[0]; k++) {
        char *text = phyphox_text(&want, v[k].sep, v[k].comma, v[k].linear);
        dl_accel_series got;
        dl_err err;
        assert_ok(dl_accel_parse_csv(text, strlen(text), "rec.csv", &ropts, &got, &err), err);
        assert_contains(got.source, v[k].src);
        check_same(&got, &want, 1);
        assert_non_null(got.a[0]);
        assert_non_null(got.a[1]);
        dl_accel_report r;
        assert_ok(dl_accel_analyse(&got, F, -1, G, &r, &err), err);
        assert_int_equal(r.vertical, 2);
        assert_close(r.fit[2].amp_m_s2[0], p.amp, 4 * r.fit[2].amp_sd_m_s2[0]);
        assert_true(r.fit[0].n == want.n - want.n / 50); /* the NaN cells are skipped */
        dl_accel_free(&got);
        free(text);
    }
    dl_accel_free(&want);
}

static void test_phyphox_zip(void **state)
{
    (void)state;
    synth p = {.fs = 400, .seconds = 3, .amp = 35, .noise = 0.5, .seed = 9};
    dl_accel_series want;
    make(&p, &want);
    char *text = phyphox_text(&want, ',', 0, 0);
    char path[] = "/tmp/droplab-test-XXXXXX.zip";
    int fd = mkstemps(path, 4);
    assert_true(fd >= 0);
    close(fd);
    int zerr;
    zip_t *z = zip_open(path, ZIP_TRUNCATE, &zerr);
    assert_non_null(z);
    static const char device[] = "\"property\",\"value\"\n\"deviceModel\",\"test\"\n";
    static const char tm[] = "\"event\",\"experiment time\"\n\"START\",0.0\n";
    zip_source_t *s1 = zip_source_buffer(z, device, strlen(device), 0);
    zip_source_t *s2 = zip_source_buffer(z, tm, strlen(tm), 0);
    zip_source_t *s3 = zip_source_buffer(z, text, strlen(text), 0);
    assert_true(zip_dir_add(z, "meta", 0) >= 0);
    assert_true(zip_file_add(z, "meta/device.csv", s1, 0) >= 0);
    assert_true(zip_file_add(z, "meta/time.csv", s2, 0) >= 0);
    assert_true(zip_file_add(z, "Raw Data.csv", s3, 0) >= 0);
    assert_int_equal(zip_close(z), 0);
    free(text);
    dl_accel_series got;
    dl_err err;
    assert_ok(dl_accel_read(path, &ropts, &got, &err), err);
    assert_contains(got.source, "phyphox zip");
    check_same(&got, &want, 1);
    dl_accel_free(&got);

    /* a zip without a data set */
    z = zip_open(path, ZIP_TRUNCATE, &zerr);
    zip_source_t *s4 = zip_source_buffer(z, device, strlen(device), 0);
    assert_true(zip_file_add(z, "meta/device.csv", s4, 0) >= 0);
    assert_int_equal(zip_close(z), 0);
    assert_int_equal(dl_accel_read(path, &ropts, &got, &err), DL_EINVAL);
    assert_contains(err.msg, "no top-level .csv");

    /* several sensors: Gyroscope.csv first, the accelerometer after it */
    static const char gyro[] = "\"Time (s)\",\"Gyroscope x (rad/s)\",\"Gyroscope z (rad/s)\"\n"
                               "0,0.1,0.2\n0.01,0.1,0.2\n0.02,0.1,0.2\n";
    text = phyphox_text(&want, ',', 0, 0);
    z = zip_open(path, ZIP_TRUNCATE, &zerr);
    assert_true(zip_file_add(z, "Gyroscope.csv", zip_source_buffer(z, gyro, strlen(gyro), 0), 0) >= 0);
    assert_true(zip_file_add(z, "Accelerometer.csv", zip_source_buffer(z, text, strlen(text), 0), 0) >= 0);
    assert_int_equal(zip_close(z), 0);
    free(text);
    assert_ok(dl_accel_read(path, &ropts, &got, &err), err);
    check_same(&got, &want, 1);
    dl_accel_free(&got);
    /* and without one: the entries tried are named */
    z = zip_open(path, ZIP_TRUNCATE, &zerr);
    assert_true(zip_file_add(z, "Gyroscope.csv", zip_source_buffer(z, gyro, strlen(gyro), 0), 0) >= 0);
    assert_true(zip_file_add(z, "Magnetometer.csv", zip_source_buffer(z, gyro, strlen(gyro), 0), 0) >= 0);
    assert_int_equal(zip_close(z), 0);
    assert_int_not_equal(dl_accel_read(path, &ropts, &got, &err), DL_OK);
    assert_contains(err.msg, "no entry holds acceleration data: 'Gyroscope.csv' (a gyroscope "
                             "export (rotation rates): no acceleration columns");
    assert_contains(err.msg, "'Magnetometer.csv' (");
    unlink(path);
    dl_accel_free(&want);
}

static void test_wav_with_scale(void **state)
{
    (void)state;
    synth p = {.fs = 8000, .seconds = 3, .amp = 30, .h2 = 1, .noise = 0.3, .seed = 2};
    dl_accel_series want;
    make(&p, &want);
    double scale_g = 8.0; /* full scale = 8 g */
    char path[] = "/tmp/droplab-test-XXXXXX.wav";
    int fd = mkstemps(path, 4);
    close(fd);
    SF_INFO info = {.samplerate = 8000, .channels = 1, .format = SF_FORMAT_WAV | SF_FORMAT_FLOAT};
    SNDFILE *sf = sf_open(path, SFM_WRITE, &info);
    assert_non_null(sf);
    for (size_t i = 0; i < want.n; i++) {
        double v = want.a[2][i] / (scale_g * G);
        assert_int_equal(sf_writef_double(sf, &v, 1), 1);
    }
    sf_close(sf);
    dl_accel_series got;
    dl_err err;
    /* without --scale: refused, saying what is needed */
    assert_int_equal(dl_accel_read(path, &ropts, &got, &err), DL_EINVAL);
    assert_contains(err.msg, "--scale");
    dl_accel_read_opts o = {scale_g, G};
    assert_ok(dl_accel_read(path, &o, &got, &err), err);
    assert_contains(got.source, "8000 Hz");
    dl_accel_report r;
    assert_ok(dl_accel_analyse(&got, F, -1, G, &r, &err), err);
    /* the WAV's clock is exact (k/fs) while the synthetic samples were not
     * jittered either: the same fit, float32 storage adds 6e-8 relative */
    assert_close(r.fit[2].amp_m_s2[0], p.amp, 4 * r.fit[2].amp_sd_m_s2[0]);
    assert_int_equal(r.flags, 0);
    dl_accel_free(&got);
    unlink(path);
    dl_accel_free(&want);
}

static void test_generic_csv_with_units(void **state)
{
    (void)state;
    /* milliseconds and g, '#' comments, one unnamed-axis column */
    synth p = {.fs = 250, .seconds = 4, .amp = 20, .noise = 0.2, .seed = 6};
    dl_accel_series want;
    make(&p, &want);
    size_t cap = 64 * (want.n + 4), used = 0;
    char *text = malloc(cap);
    used += (size_t)snprintf(text, cap, "# logged by an Arduino + ADXL345\nt_ms,a_g\n");
    for (size_t i = 0; i < want.n; i++)
        used += (size_t)snprintf(text + used, cap - used, "%.6f,%.9g\n", 1e3 * want.t[i],
                                 want.a[2][i] / G);
    dl_accel_series got;
    dl_err err;
    assert_ok(dl_accel_parse_csv(text, used, "log.csv", &ropts, &got, &err), err);
    assert_null(got.a[0]);
    assert_non_null(got.a[2]);
    assert_contains(got.notes, "taken as vertical");
    dl_accel_report r;
    assert_ok(dl_accel_analyse(&got, F, -1, G, &r, &err), err);
    assert_close(r.peak_g, p.amp / G, 4 * r.peak_sd_g);
    assert_true(isnan(r.h_to_v));
    assert_close(got.t[10], want.t[10], 1e-9);
    dl_accel_free(&got);
    /* cm/s^2 is not m/s^2: the same peak from values 100x larger */
    used = (size_t)snprintf(text, cap, "t_s,az (cm/s^2)\n");
    for (size_t i = 0; i < want.n; i++)
        used += (size_t)snprintf(text + used, cap - used, "%.9f,%.9g\n", want.t[i],
                                 100 * want.a[2][i]);
    assert_ok(dl_accel_parse_csv(text, used, "cm.csv", &ropts, &got, &err), err);
    assert_ok(dl_accel_analyse(&got, F, -1, G, &r, &err), err);
    assert_close(r.peak_g, p.amp / G, 4 * r.peak_sd_g);
    dl_accel_free(&got);
    free(text);
    dl_accel_free(&want);
}

static void expect_csv_error(const char *text, const char *a, const char *b)
{
    dl_accel_series s;
    dl_err err;
    err.msg[0] = '\0';
    dl_status st = dl_accel_parse_csv(text, strlen(text), "bad.csv", &ropts, &s, &err);
    if (st == DL_OK)
        print_error("accepted: %s\n", text);
    assert_int_not_equal(st, DL_OK);
    assert_contains(err.msg, a);
    if (b)
        assert_contains(err.msg, b);
}

static void test_malformed_recordings(void **state)
{
    (void)state;
    expect_csv_error("", "empty", NULL);
    /* a repeated column is refused, not "first wins" */
    expect_csv_error("t,z,z\n0,9.8,1\n0.01,9.9,2\n0.02,9.7,3\n", "bad.csv:1:",
                     "columns 2 and 3 are both 'z'");
    expect_csv_error("\"Acceleration z (m/s^2)\",\"x\"\n1,2\n3,4\n", "bad.csv:1:",
                     "no time column");
    expect_csv_error("\"Time (s)\",\"Pressure (hPa)\"\n0,1000\n0.01,1001\n", "bad.csv:1:",
                     "no acceleration column");
    expect_csv_error("\"Time (s)\",\"Gyroscope x (rad/s)\",\"Gyroscope z (rad/s)\"\n0,1,2\n0.01,1,2\n",
                     "bad.csv:1:", "no acceleration column");
    expect_csv_error("\"Time (s)\",\"Acceleration z (m/s^2)\"\n0,9.8\n0.01,9.9\n0.02,oops\n",
                     "bad.csv:4:", "column 2 ('Acceleration z (m/s^2)'): 'oops' is not a number");
    expect_csv_error("\"Time (s)\",\"Acceleration z (m/s^2)\"\n0,9.8\n0.02,9.9\n0.01,9.7\n",
                     "bad.csv:4:", "does not increase");
    expect_csv_error("\"Time (s)\",\"Acceleration z (m/s^2)\"\n0,9.8\n0.01\n", "bad.csv:3:",
                     "truncated");
    expect_csv_error("\"Time (s)\",\"Acceleration z (m/s^2)\"\n0,9.8\n\"0.01,9.9\n", "bad.csv:3:",
                     "malformed");

    dl_accel_series s;
    dl_err err;
    assert_int_equal(dl_accel_read("/nonexistent/rec.csv", &ropts, &s, &err), DL_EIO);
    assert_contains(err.msg, "/nonexistent/rec.csv");

    /* all-NaN acceleration: read, but the fit refuses with a reason */
    const char *nan_text = "\"Time (s)\",\"Acceleration z (m/s^2)\"\n0,NaN\n0.01,NaN\n0.02,NaN\n"
                           "0.03,NaN\n0.04,NaN\n0.05,NaN\n0.06,NaN\n0.07,NaN\n0.08,NaN\n0.09,NaN\n";
    assert_ok(dl_accel_parse_csv(nan_text, strlen(nan_text), "nan.csv", &ropts, &s, &err), err);
    dl_accel_report r;
    assert_int_not_equal(dl_accel_analyse(&s, F, -1, G, &r, &err), DL_OK);
    assert_contains(err.msg, "too few");
    dl_accel_free(&s);

    /* an empty horizontal column only loses the ratio */
    synth p = {.fs = 400, .seconds = 3, .amp = 30, .noise = 0.5, .seed = 14};
    make(&p, &s);
    for (size_t i = 0; i < s.n; i++)
        s.a[0][i] = NAN;
    assert_ok(dl_accel_analyse(&s, F, 2, G, &r, &err), err);
    assert_false(r.have[0]);
    assert_true(r.have[1]);
    assert_contains(r.warnings, "axis x");
    assert_contains(r.warnings, "left out");
    assert_close(r.fit[2].amp_m_s2[0], p.amp, 4 * r.fit[2].amp_sd_m_s2[0]);
    dl_accel_free(&s);
}

/* Every prefix of a valid file parses or fails cleanly (run under ASan in
 * the sanitizer build): no crash, no leak, no read past the end. */
static void test_truncated_files_never_crash(void **state)
{
    (void)state;
    synth p = {.fs = 100, .seconds = 0.3, .amp = 35, .noise = 0.5, .seed = 4};
    dl_accel_series want;
    make(&p, &want);
    char *text = phyphox_text(&want, ';', 1, 0);
    size_t len = strlen(text);
    int ok = 0;
    for (size_t cut = 0; cut <= len; cut++) {
        dl_accel_series got;
        dl_err err;
        if (dl_accel_parse_csv(text, cut, "cut.csv", &ropts, &got, &err) == DL_OK) {
            ok++;
            dl_accel_free(&got);
        } else {
            assert_true(strlen(err.msg) > 0);
        }
    }
    assert_true(ok > 0);
    /* random bytes changed: parsed, analysed or refused, never a crash */
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 17);
    char *copy = malloc(len);
    static const char junk[] = "\t;, .\"\n\r#0-9eENa";
    for (int trial = 0; trial < 1000; trial++) {
        memcpy(copy, text, len);
        for (int c = 0; c < 1 + (int)gsl_rng_uniform_int(r, 4); c++)
            copy[gsl_rng_uniform_int(r, len)] = junk[gsl_rng_uniform_int(r, sizeof junk - 1)];
        dl_accel_series got;
        dl_err err;
        if (dl_accel_parse_csv(copy, len, "junk.csv", &ropts, &got, &err) == DL_OK) {
            dl_accel_report rep;
            if (dl_accel_analyse(&got, F, -1, G, &rep, &err) == DL_OK)
                assert_true(isfinite(rep.peak_g));
            dl_accel_free(&got);
        }
    }
    free(copy);
    gsl_rng_free(r);
    free(text);
    dl_accel_free(&want);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_1khz_recovers_all_harmonics),
        cmocka_unit_test(test_400hz_recovers_amplitude_and_harmonics),
        cmocka_unit_test(test_100hz_aliased_drive_is_recovered),
        cmocka_unit_test(test_uncertainty_coverage_400hz),
        cmocka_unit_test(test_uncertainty_coverage_100hz),
        cmocka_unit_test(test_unidentifiable_drive_is_refused),
        cmocka_unit_test(test_harmonic_on_fundamental_is_flagged),
        cmocka_unit_test(test_untrustworthy_recordings_are_flagged),
        cmocka_unit_test(test_phyphox_csv_variants),
        cmocka_unit_test(test_phyphox_zip),
        cmocka_unit_test(test_wav_with_scale),
        cmocka_unit_test(test_generic_csv_with_units),
        cmocka_unit_test(test_malformed_recordings),
        cmocka_unit_test(test_truncated_files_never_crash),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
