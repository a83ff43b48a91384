/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* droplab calibrate --accel FILE --level L: the shaker's gain from an
 * accelerometer recording of the dish (see dl_accel.h for the method). */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "dl_json.h"
#include "dl_accel.h"
#include "dl_text.h"
#include "dl_params.h"
#include "dl_lab.h"

static void help(void)
{
    printf("usage: droplab calibrate --accel FILE [--level L] [--axis x|y|z|auto]\n"
           "                         [--scale S] [--sensor FILE] [--lab FILE [--update [--force]]]\n"
           "                         [--json]\n\n"
           "Fits the acceleration of the dish at the drive frequency ([bath] frequency_hz of\n"
           "the lab file, 80 Hz by default) from an accelerometer recording, using the\n"
           "recorded timestamps, so phones sampling below twice the drive frequency work.\n"
           "Gravity (the constant) is removed; the peak acceleration is reported in g with\n"
           "its standard error, with the harmonics and the horizontal-to-vertical ratio,\n"
           "and every reason the data may not be trusted.\n\n"
           "  --accel FILE   phyphox CSV, zip or Excel (.xls, .xlsx) export, a Sensor Logger\n"
           "                 CSV, a CSV with a time column and acceleration column(s) (units\n"
           "                 from the header: m/s^2, cm/s^2, mm/s^2 or g; time in s, ms, us\n"
           "                 or ns), or a WAV/FLAC sound file (needs --scale); a zip or\n"
           "                 workbook is read from the part holding acceleration\n"
           "  --level L      the drive level of the recording (fraction of full scale,\n"
           "                 0 < L <= %g): gives the gain in g per unit level\n"
           "  --axis A       the vertical axis: x, y, z or auto (default auto: the axis\n"
           "                 shaking most at the drive frequency)\n"
           "  --scale S      sound files: acceleration in g at full-scale sample 1.0\n"
           "  --sensor FILE  the hold's sound-card accelerometer recorded at the same time\n"
           "                 (a WAV of the input): gives its scale, [sensor]\n"
           "                 g_per_full_scale = the --accel peak g / its peak in full scale\n"
           "  --lab FILE     lab file: frequency, gravity (and where --update writes)\n"
           "  --update       store [shaker] gain_g_per_level = g/level (with --level) and\n"
           "                 [sensor] g_per_full_scale (with --sensor) in the lab file\n"
           "                 (atomically); refused when the data cannot be trusted\n"
           "  --force        update even so\n"
           "  --json         the result as one JSON object on standard output (the report\n"
           "                 then goes to standard error)\n"
           "  --help         this text\n",
           DL_LEVEL_CEILING);
}

typedef struct cal_opts {
    const char *accel, *lab, *scale_text, *sensor;
    double level, scale;
    int axis, update, force, json;
} cal_opts;

static const char *fmt_g(char *buf, size_t n, double a_m_s2, double sd_m_s2, double g)
{
    snprintf(buf, n, "%.4g +- %.2g g", a_m_s2 / g, sd_m_s2 / g);
    return buf;
}

/* A ratio in percent for a reader: no exponent ("1010 %", not
 * "1.01e+03 %"), and a word when a harmonic outgrows the fundamental (the
 * fit at f is then weak, or the sensor clips). */
static const char *fmt_pct(char *buf, size_t n, double ratio)
{
    double pc = 100.0 * ratio;
    if (!isfinite(pc))
        snprintf(buf, n, "? %%");
    else if (fabs(pc) >= 100.0)
        snprintf(buf, n, "%.0f %% (larger than the fundamental: a weak drive or a clipping sensor)",
                 pc);
    else
        snprintf(buf, n, "%.3g %%", pc);
    return buf;
}

/* Numbers are written exactly (the shortest text that reads back). */
static void print_json(const cal_opts *o, const dl_accel_series *s, const dl_accel_report *r,
                       double g, double gain, double gain_sd)
{
    const dl_accel_fit *v = &r->fit[r->vertical];
    const char axis[2] = {(char)('x' + r->vertical), '\0'};
    dl_json j;
    dl_json_begin(&j, stdout);
    dl_json_str(&j, "file", o->accel);
    dl_json_str(&j, "source", s->source);
    dl_json_int(&j, "samples", (long)s->n);
    dl_json_exact(&j, "duration_s", r->duration_s);
    dl_json_exact(&j, "rate_hz", r->rate_hz);
    dl_json_exact(&j, "jitter_s", r->jitter_s);
    dl_json_exact(&j, "timing_sd_s", r->timing_sd_s);
    dl_json_exact(&j, "frequency_hz", r->f_hz);
    dl_json_str(&j, "vertical_axis", axis);
    dl_json_exact(&j, "gravity_offset_m_per_s2", v->offset_m_s2);
    dl_json_exact(&j, "peak_g", r->peak_g);
    dl_json_exact(&j, "peak_sd_g", r->peak_sd_g);
    dl_json_array_begin(&j, "harmonics");
    for (int k = 0; k < DL_ACCEL_HARMONICS; k++) {
        dl_json_object_begin(&j, NULL);
        dl_json_int(&j, "k", k + 1);
        dl_json_bool(&j, "fitted", v->fitted[k]);
        dl_json_exact(&j, "alias_hz", v->alias_hz[k]);
        dl_json_exact(&j, "peak_g", v->amp_m_s2[k] / g);
        dl_json_exact(&j, "peak_sd_g", v->amp_sd_m_s2[k] / g);
        dl_json_str(&j, "why_not", v->fitted[k] ? "" : v->why[k]);
        dl_json_object_end(&j);
    }
    dl_json_array_end(&j);
    dl_json_exact(&j, "horizontal_to_vertical", r->h_to_v);
    dl_json_exact(&j, "horizontal_to_vertical_sd", r->h_to_v_sd);
    dl_json_bool(&j, "horizontal_detected", r->h_detected);
    dl_json_exact(&j, "horizontal_to_vertical_upper", r->h_to_v_upper);
    dl_json_exact(&j, "residual_sd_m_per_s2", v->resid_sd_m_s2);
    dl_json_exact(&j, "level", o->level > 0 ? o->level : (double)NAN);
    dl_json_exact(&j, "gain_g_per_level", gain);
    dl_json_exact(&j, "gain_sd_g_per_level", gain_sd);
    dl_json_bool(&j, "trusted", !(r->flags & ~(unsigned)DL_ACCEL_LOW_RATE));
    dl_json_str(&j, "warnings", r->warnings);
    dl_json_end(&j);
}

/* --sensor: the sound-card accelerometer's scale from its recording made
 * with the reference's; *scale NaN when it cannot be had (said). */
static int sensor_scale(const cal_opts *o, const dl_params *p, const dl_accel_report *ref,
                        FILE *out, double *scale, int *distrust)
{
    *scale = NAN;
    /* read at 1 g per full scale: its "g" are then fractions of full scale */
    double g = p->gravity_mm_s2 / 1000.0;
    dl_accel_read_opts ro = {1.0, g};
    dl_accel_series s;
    dl_accel_report r;
    dl_err err;
    if (dl_accel_read(o->sensor, &ro, &s, &err) != DL_OK) {
        cli_error("calibrate", "--sensor %s", err.msg);
        return 1;
    }
    dl_status st = dl_accel_analyse(&s, p->frequency_hz, -1, g, &r, &err);
    dl_accel_free(&s);
    if (st != DL_OK) {
        cli_error("calibrate", "--sensor %s: %s", o->sensor, err.msg);
        return 1;
    }
    if (!(r.peak_g > 0) || r.peak_g < 10 * r.peak_sd_g) {
        cli_error("calibrate", "--sensor %s: the drive is not in it (%.3g +- %.2g of full "
                  "scale): is the accelerometer wired to this input?",
                  o->sensor, r.peak_g, r.peak_sd_g);
        return 1;
    }
    *scale = ref->peak_g / r.peak_g;
    double rel = hypot(ref->peak_sd_g / ref->peak_g, r.peak_sd_g / r.peak_g);
    fprintf(out, "  sensor %s: %.5g +- %.2g of full scale at %.5g Hz: %.6g +- %.2g g per full "
            "scale\n", o->sensor, r.peak_g, r.peak_sd_g, r.f_hz, *scale, *scale * rel);
    if (r.flags & DL_ACCEL_CLIPPED) {
        fprintf(out, "  CAUTION: the sensor's recording clips: lower the input gain\n");
        *distrust = 1;
    }
    return 0;
}

static int calibrate(const cal_opts *o)
{
    dl_params p;
    if (cli_params("calibrate", o->lab, NULL, &p))
        return 1;
    double g = p.gravity_mm_s2 / 1000.0; /* m/s^2, the g the lab file's accelerations use */
    dl_accel_read_opts ro = {o->scale, g};
    dl_accel_series s;
    dl_err err;
    if (dl_accel_read(o->accel, &ro, &s, &err) != DL_OK) {
        cli_error("calibrate", "%s", err.msg);
        return 1;
    }
    dl_accel_report r;
    if (dl_accel_analyse(&s, p.frequency_hz, o->axis, g, &r, &err) != DL_OK) {
        cli_error("calibrate", "%s: %s", o->accel, err.msg);
        dl_accel_free(&s);
        return 1;
    }
    const dl_accel_fit *v = &r.fit[r.vertical];
    /* with --json the readable report goes to stderr, the object to stdout */
    FILE *out = o->json ? stderr : stdout;
    char b1[64], b2[96];
    fprintf(out, "droplab calibrate: %s (%s)\n", o->accel, s.source);
    if (s.notes[0])
        fprintf(out, "  read: %s\n", s.notes);
    fprintf(out, "  %zu samples over %.4g s, mean rate %.5g Hz, steps scatter by %.3g ms\n",
           s.n, r.duration_s, r.rate_hz, 1e3 * r.jitter_s);
    if (r.flags & DL_ACCEL_LOW_RATE)
        fprintf(out, "  the %.5g Hz drive is sampled below %.5g Hz and shows aliased at %.4g Hz: the "
               "fit at %.5g Hz on the recorded timestamps recovers it\n",
               r.f_hz, 2 * r.f_hz, v->alias_hz[0], r.f_hz);
    fprintf(out, "  vertical axis %c ('%s'%s): gravity + offset %.5g +- %.2g m/s^2, removed\n",
           'x' + r.vertical, s.axis_name[r.vertical], o->axis < 0 ? ", shaking most" : "",
           v->offset_m_s2, v->offset_sd_m_s2);
    fprintf(out, "  peak acceleration at %.5g Hz: %.5g +- %.2g g (%.5g +- %.2g m/s^2)\n", r.f_hz,
           r.peak_g, r.peak_sd_g, v->amp_m_s2[0], v->amp_sd_m_s2[0]);
    for (int k = 1; k < DL_ACCEL_HARMONICS; k++) {
        if (v->fitted[k])
            fprintf(out, "  harmonic %d (%.5g Hz): %s, %s of the fundamental%s\n", k + 1,
                   (k + 1) * r.f_hz, fmt_g(b1, sizeof b1, v->amp_m_s2[k], v->amp_sd_m_s2[k], g),
                   fmt_pct(b2, sizeof b2, v->amp_m_s2[k] / v->amp_m_s2[0]),
                   k == 1 && !v->fitted[2] && fabs(v->alias_hz[2] - v->alias_hz[1]) < 1.0 / r.duration_s
                       ? " (includes any 3rd harmonic, aliased onto it)"
                       : "");
        else
            fprintf(out, "  harmonic %d (%.5g Hz): not fitted: %s\n", k + 1, (k + 1) * r.f_hz,
                   v->why[k]);
    }
    if (!isnan(r.h_to_v)) {
        if (r.h_detected)
            fprintf(out, "  horizontal / vertical at %.5g Hz: %.3g +- %.2g (", r.f_hz, r.h_to_v,
                    r.h_to_v_sd);
        else
            fprintf(out, "  horizontal / vertical at %.5g Hz: < %.2g (not detected: below 3 "
                    "standard errors; ", r.f_hz, r.h_to_v_upper);
        const char *sep = "";
        for (int k = 0; k < 3; k++)
            if (r.have[k] && k != r.vertical) {
                fprintf(out, "%s%c %s", sep, 'x' + k,
                       fmt_g(b1, sizeof b1, r.fit[k].amp_m_s2[0], r.fit[k].amp_sd_m_s2[0], g));
                sep = ", ";
            }
        fprintf(out, ")%s\n",
                r.h_detected && r.h_to_v > 0.1 ? ": the dish rocks; check the mounting" : "");
    }
    fprintf(out, "  residual noise %.3g m/s^2 (standard deviation after the fit)\n", v->resid_sd_m_s2);
    double gain = NAN, gain_sd = NAN;
    if (o->level > 0) {
        gain = r.peak_g / o->level;
        gain_sd = r.peak_sd_g / o->level;
        fprintf(out, "  gain at level %.4g: %.6g +- %.2g g per unit level", o->level, gain, gain_sd);
        double at = p.threshold_g / gain;
        double limit = p.max_level < DL_LEVEL_CEILING ? p.max_level : DL_LEVEL_CEILING;
        if (p.threshold_g > 0 && at <= limit)
            fprintf(out, " (the Faraday threshold, %.4g g, at level %.4g)", p.threshold_g, at);
        else if (p.threshold_g > 0)
            fprintf(out, "\n  the Faraday threshold (%.4g g) cannot be reached at this gain: it "
                    "would need level %.3g, above [shaker] max_level = %g%s", p.threshold_g, at,
                    limit, limit < DL_LEVEL_CEILING ? "" : " (the ceiling of every drive)");
        fprintf(out, "\n");
    }
    fprintf(out, "  note: a phone (or sensor) on the dish adds its mass and loads the shaker; the dish\n"
           "        alone may shake harder at the same level.  Use the lightest sensor, or check\n"
           "        the result against the Faraday-threshold calibration.\n");
    unsigned distrust = r.flags & ~(unsigned)DL_ACCEL_LOW_RATE;
    if (distrust)
        fprintf(out, "  CAUTION, the data cannot be fully trusted:\n");
    for (const char *line = r.warnings; *line;) {
        const char *nl = strchr(line, '\n');
        int len = nl ? (int)(nl - line) : (int)strlen(line);
        fprintf(out, "    - %.*s\n", len, line);
        line += len + (nl ? 1 : 0);
    }
    if (!distrust)
        fprintf(out, "  trust: rate, length, timestamps and range are fine\n");
    if (o->json)
        print_json(o, &s, &r, g, gain, gain_sd);
    dl_accel_free(&s);
    double scale = NAN;
    int sensor_distrust = 0;
    if (o->sensor && sensor_scale(o, &p, &r, out, &scale, &sensor_distrust))
        return 1;
    if (sensor_distrust)
        distrust |= 1u;

    if (o->update) {
        if (distrust && !o->force) {
            cli_error("calibrate", "%s not updated: the data cannot be trusted (see CAUTION "
                      "above); --force stores the gain anyway", o->lab);
            return 1;
        }
        char num[32];
        if (o->level > 0) {
            dl_format_double(num, sizeof num, gain);
            if (dl_lab_update(o->lab, "shaker", "gain_g_per_level", num, &err) != DL_OK) {
                cli_error("calibrate", "%s", err.msg);
                return 1;
            }
            fprintf(out, "  stored [shaker] gain_g_per_level = %s in %s\n", num, o->lab);
        }
        if (o->sensor) {
            dl_format_double(num, sizeof num, scale);
            if (dl_lab_update(o->lab, "sensor", "g_per_full_scale", num, &err) != DL_OK) {
                cli_error("calibrate", "%s", err.msg);
                return 1;
            }
            fprintf(out, "  stored [sensor] g_per_full_scale = %s in %s\n", num, o->lab);
        }
    }
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct option opts[] = {
        {"accel", required_argument, 0, 'a'}, {"level", required_argument, 0, 'L'},
        {"axis", required_argument, 0, 'x'},  {"scale", required_argument, 0, 's'},
        {"lab", required_argument, 0, 'l'},   {"update", no_argument, 0, 'u'},
        {"force", no_argument, 0, 'f'},       {"json", no_argument, 0, 'j'},
        {"help", no_argument, 0, 'h'},        {"sensor", required_argument, 0, 'S'},
        {0, 0, 0, 0}};
    cal_opts o = {.axis = -1};
    int c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'a': o.accel = optarg; break;
        case 'L':
            if (cli_double("calibrate", "--level", optarg, 1e-6, DL_LEVEL_CEILING, &o.level))
                return 2;
            break;
        case 'x':
            if (strcmp(optarg, "auto") == 0)
                o.axis = -1;
            else if (strlen(optarg) == 1 && optarg[0] >= 'x' && optarg[0] <= 'z')
                o.axis = optarg[0] - 'x';
            else {
                cli_error("calibrate", "--axis: '%s' is not an axis (allowed x, y, z, auto)",
                          optarg);
                return 2;
            }
            break;
        case 's':
            if (cli_double("calibrate", "--scale", optarg, 1e-9, 1e6, &o.scale))
                return 2;
            break;
        case 'l': o.lab = optarg; break;
        case 'S': o.sensor = optarg; break;
        case 'u': o.update = 1; break;
        case 'f': o.force = 1; break;
        case 'j': o.json = 1; break;
        case 'h': help(); return 0;
        default: return cli_usage_error(argv[0]);
        }
    }
    if (optind < argc) {
        cli_error("calibrate", "unexpected argument '%s'", argv[optind]);
        return 2;
    }
    if (!o.accel) {
        cli_error("calibrate", "--accel FILE is required (the accelerometer recording)");
        return 2;
    }
    if (o.update && (!o.lab || !(o.level > 0 || o.sensor))) {
        cli_error("calibrate", "--update needs --lab FILE (where to store) and --level L (the "
                  "drive level of the recording) or --sensor FILE (the input's recording)");
        return 2;
    }
    return calibrate(&o);
}

const cli_command cmd_calibrate = {"calibrate", "shaker gain from an accelerometer recording", run};
