/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_params.h"

#include "dl_text.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define F(sec, key, unit, def, lo, hi, isint, doc)                            \
    { sec, #key, offsetof(dl_params, key), unit, def, lo, hi, isint, doc }

/* Ranges are the physically meaningful envelope, wide enough for every
 * experiment in the paper and its classroom version, narrow enough to catch
 * a unit mistake (a density in kg/m^3, a frequency in kHz). */
static const dl_field fields[] = {
    F("bath", frequency_hz, "Hz", 80.0, 1.0, 1000.0, 0, "bath frequency f"),
    F("bath", threshold_g, "g", 4.29, 0.01, 100.0, 0, "Faraday threshold gamma_F"),
    F("bath", gamma_ratio, "", DL_PAPER_GAMMA_RATIO, 0.0, 2.0, 0, "forcing gamma/gamma_F"),
    /* 0.5 mm / sqrt(0.047): the paper's A = 0.5 mm at gamma/gamma_F = 1.047 */
    F("bath", wave_coupling_mm, "mm", 2.3063280200722125, 0.0, 100.0, 0,
      "wave coupling a: A = a sqrt(gamma/gamma_F - 1)"),
    F("bath", wavelength_mm, "mm", 4.75, 0.1, 100.0, 0, "Faraday wavelength lambda_F"),
    F("bath", phase_pi_s, "pi s", 0.5, -1e6, 1e6, 0, "bath phase phi as a time, in units of pi seconds"),
    F("bath", gravity_mm_s2, "mm/s^2", 9810.0, 1.0, 1e5, 0, "gravity g"),
    F("oil", density_kg_mm3, "kg/mm^3", 9.5e-7, 1e-8, 1e-4, 0, "oil density rho"),
    F("oil", surface_tension_kg_s2, "kg/s^2", 0.0206, 1e-4, 1.0, 0, "surface tension sigma"),
    F("droplet", radius_mm, "mm", 0.28, 0.01, 5.0, 0, "droplet radius R"),
    F("air", air_viscosity_kg_mm_s, "kg/(mm s)", 1.84e-8, 0.0, 1e-5, 0, "air viscosity mu_a (drag variant)"),
    F("numerics", dt_TF, "T_F", 0.001, 1e-7, 0.1, 0, "paper-mode search step"),
    /* the gap's own rounding is ~1e-14 Y (terms of order 20 Y): a tolerance
     * must stay clear of it */
    F("numerics", tolerance_Y, "Y", 1e-4, 1e-12, 1.0, 0, "paper-mode bisection tolerance"),
    F("numerics", max_flight_TF, "T_F", 4.0, 0.01, 1000.0, 0, "longest flight searched"),
    F("numerics", solver_tolerance, "T_F", 1e-10, 1e-14, 1e-2, 0,
      "tolerance of the non-paper contact solvers on the impact time"),
    /* 60 halvings take a dt bracket to machine precision; fewer would
     * end bisections short of any tolerance */
    F("numerics", max_halvings, "", 10000.0, 60.0, 100000.0, 1, "bisection halvings at most"),
    F("shaker", level_at_threshold, "full scale", 0.0, 0.0, DL_LEVEL_CEILING, 0,
      "drive level at the Faraday threshold (0 = not calibrated)"),
    /* the threshold level holds at one frequency only (gamma_F depends on f):
     * the threshold finder stores the f it swept at */
    F("shaker", threshold_frequency_hz, "Hz", 0.0, 0.0, 1000.0, 0,
      "bath frequency at which level_at_threshold was measured (0 = unknown)"),
    F("shaker", gain_g_per_level, "g/full scale", 0.0, 0.0, 1000.0, 0,
      "peak acceleration per unit drive level (0 = not calibrated)"),
    F("shaker", max_level, "full scale", 0.5, 0.0, DL_LEVEL_CEILING, 0, "largest drive level ever sent"),
    /* the closed loop's sensor: its scale (written by calibrate from a
     * simultaneous phone recording, or by hand from the part's datasheet)
     * and its reading at the threshold, so that gamma/gamma_F is a ratio
     * of two readings of one sensor */
    F("sensor", g_per_full_scale, "g/full scale", 0.0, 0.0, 1000.0, 0,
      "sound-card input: peak acceleration at a full-scale sample (0 = not calibrated)"),
    F("sensor", threshold_measured_g, "g", 0.0, 0.0, 100.0, 0,
      "the sensor's reading at the marked Faraday threshold (0 = not measured)"),
    F("sensor", window_s, "s", 0.5, 0.05, 10.0, 0, "sliding window of the hold's measurement"),
    F("sensor", freeze_s, "s", 5.0, 0.5, 600.0, 0,
      "a sensor fault freezes the level this long, then the drive ramps down"),
    F("channel", channel_radius_mm, "mm", 66.3, 5.0, 500.0, 0, "centreline radius of the annular channel"),
    F("channel", channel_width_mm, "mm", 7.5, 0.5, 50.0, 0, "channel width"),
    F("channel", channel_depth_mm, "mm", 4.6, 0.5, 50.0, 0, "channel depth below the shelves"),
    F("channel", dish_diameter_mm, "mm", 158.0, 20.0, 1000.0, 0, "overall dish diameter"),
    /* The printed parts (droplab hardware): the cross-field rules (walls,
     * ledges, screws inside the island...) are in dl_hardware.c. */
    F("dish", shelf_width_mm, "mm", 3.0, 0.5, 50.0, 0,
      "width of each thin-layer shelf beside the channel (about 2 capillary lengths)"),
    F("dish", shelf_depth_mm, "mm", 1.0, 0.2, 5.0, 0, "oil depth over the shelves (fill level)"),
    F("dish", floor_thickness_mm, "mm", 2.0, 0.6, 20.0, 0, "plastic under the channel floor"),
    F("dish", rim_height_mm, "mm", 8.0, 1.0, 100.0, 0, "top of the outer rim above the shelves"),
    F("dish", island_height_mm, "mm", 3.0, 0.3, 100.0, 0, "top of the centre island above the shelves"),
    F("dish", lid_diameter_mm, "mm", 150.0, 10.0, 1000.0, 0, "transparent cover disc diameter"),
    F("dish", lid_thickness_mm, "mm", 3.0, 0.5, 20.0, 0, "cover thickness = depth of its seat"),
    F("dish", fit_clearance_mm, "mm", 0.3, 0.0, 2.0, 0, "printing clearance of every fit"),
    F("dish", min_wall_mm, "mm", 1.2, 0.4, 10.0, 0,
      "thinnest wall or ledge allowed (3 perimeters of a 0.4 mm nozzle)"),
    F("speaker", dust_cap_diameter_mm, "mm", 45.0, 5.0, 300.0, 0,
      "dust cap diameter at its joint with the cone"),
    F("speaker", dust_cap_height_mm, "mm", 12.0, 0.0, 100.0, 0, "dust cap dome height above the joint"),
    F("speaker", cone_slope_deg, "deg", 30.0, 0.0, 60.0, 0,
      "cone surface angle to the horizontal next to the dust cap"),
    F("speaker", cone_depth_mm, "mm", 30.0, 0.0, 200.0, 0,
      "depth of the dust-cap joint below the frame's top face"),
    F("speaker", frame_clearance_mm, "mm", 6.0, 1.0, 50.0, 0,
      "gap between the frame's top face and the dish underside"),
    F("speaker", adapter_wall_mm, "mm", 2.4, 0.8, 10.0, 0, "adapter tube wall and glue flange thickness"),
    F("speaker", glue_land_mm, "mm", 5.0, 1.0, 50.0, 0, "radial width of the glue flange on the cone"),
    F("speaker", plate_diameter_mm, "mm", 70.0, 10.0, 1000.0, 0, "adapter top plate under the dish"),
};
#undef F

_Static_assert(sizeof fields / sizeof fields[0] <= DL_MAX_FIELDS, "raise DL_MAX_FIELDS");

const dl_field *dl_fields(size_t *count)
{
    *count = sizeof fields / sizeof fields[0];
    return fields;
}

const dl_field *dl_field_find(const char *section, const char *key)
{
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; i++)
        if ((!section || strcmp(fields[i].section, section) == 0) &&
            strcmp(fields[i].key, key) == 0)
            return &fields[i];
    return NULL;
}

double *dl_field_ptr(dl_params *p, const dl_field *f)
{
    return (double *)(void *)((char *)p + f->offset);
}

double dl_field_get(const dl_params *p, const dl_field *f)
{
    double v;
    memcpy(&v, (const char *)p + f->offset, sizeof v);
    return v;
}

void dl_params_default(dl_params *p)
{
    memset(p, 0, sizeof *p);
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; i++)
        *dl_field_ptr(p, &fields[i]) = fields[i].def;
}

static dl_status check_field(const dl_field *f, double v, const char *where,
                             dl_err *err)
{
    if (!isfinite(v) || v < f->min || v > f->max)
        return dl_fail(err, DL_EINVAL,
                       "%s[%s] %s = %.10g%s%s is out of range: allowed %g to %g%s%s", where,
                       f->section, f->key, v, f->unit[0] ? " " : "", f->unit, f->min, f->max,
                       f->unit[0] ? " " : "", f->unit);
    if (f->integer && v != floor(v))
        return dl_fail(err, DL_EINVAL, "%s[%s] %s = %.10g must be a whole number",
                       where, f->section, f->key, v);
    return DL_OK;
}

dl_status dl_params_validate(const dl_params *p, dl_err *err)
{
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; i++) {
        dl_status s = check_field(&fields[i], dl_field_get(p, &fields[i]), "", err);
        if (s != DL_OK)
            return s;
    }
    if (p->max_flight_TF / p->dt_TF > 1e7)
        return dl_fail(err, DL_EINVAL,
                       "[numerics] max_flight_TF / dt_TF = %g / %g = %.3g steps per flight: "
                       "allowed at most 1e7 (raise dt_TF or lower max_flight_TF)",
                       p->max_flight_TF, p->dt_TF, p->max_flight_TF / p->dt_TF);
    if (p->channel_width_mm >= 2.0 * p->channel_radius_mm)
        return dl_fail(err, DL_EINVAL,
                       "[channel] channel_width_mm = %g mm must be less than the channel's "
                       "diameter 2 x channel_radius_mm = %g mm",
                       p->channel_width_mm, 2.0 * p->channel_radius_mm);
    if (2.0 * p->channel_radius_mm + p->channel_width_mm >= p->dish_diameter_mm)
        return dl_fail(err, DL_EINVAL,
                       "[channel] dish_diameter_mm = %g mm must exceed the channel's outer "
                       "diameter 2 x channel_radius_mm + channel_width_mm = %g mm",
                       p->dish_diameter_mm, 2.0 * p->channel_radius_mm + p->channel_width_mm);
    return DL_OK;
}

dl_status dl_parse_double(const char *text, double *out)
{
    if (!text)
        return DL_EINVAL;
    while (*text == ' ' || *text == '\t')
        text++;
    if (*text == '\0')
        return DL_EINVAL;
    /* strtod honours LC_NUMERIC: parse in the C locale whatever the program
     * set, so that a decimal comma is rejected, never misread. */
    char *end = NULL;
    errno = 0;
    dl_locale old = dl_c_locale_push();
    double v = strtod(text, &end);
    dl_c_locale_pop(old);
    /* nothing read (strtod leaves end at text): refused before the trailing
     * blanks are skipped, or "\r\t" would pass as 0 */
    if (end == text)
        return DL_EINVAL;
    while (end && (*end == ' ' || *end == '\t' || *end == '\r' || *end == '\n'))
        end++;
    if ((end && *end != '\0') || errno == ERANGE || !isfinite(v) ||
        strpbrk(text, "xX")) /* strtod reads 0x50 as 80: not a lab-file number */
        return DL_EINVAL;
    *out = v;
    return DL_OK;
}

const char *dl_number_problem(const char *text)
{
    double v;
    if (dl_parse_double(text, &v) == DL_OK)
        return NULL;
    if (!text)
        return "is not a number";
    while (*text == ' ' || *text == '\t')
        text++;
    char *end = NULL;
    errno = 0;
    dl_locale old = dl_c_locale_push();
    v = strtod(text, &end);
    const int range = errno == ERANGE;
    dl_c_locale_pop(old);
    while (end && (*end == ' ' || *end == '\t' || *end == '\r' || *end == '\n'))
        end++;
    if (end == text || (end && *end != '\0') || strpbrk(text, "xX"))
        return "is not a number";
    if (isnan(v))
        return "is not a number";
    if (!isfinite(v) && !range)
        return "is not a finite number";
    if (range && fabs(v) < 1.0)
        return "is too close to 0 to be held (underflow: give 0 or at least 2.3e-308 in "
               "magnitude)";
    return "is too large to be held (overflow: at most 1.8e308 in magnitude)";
}

dl_status dl_parse_double_range(const char *what, const char *text, double lo, double hi,
                                double *out, dl_err *err)
{
    double v;
    if (dl_parse_double(text, &v) != DL_OK)
        return dl_fail(err, DL_EINVAL, "%s: '%s' %s (allowed %g to %g, '.' as decimal point)",
                       what, text ? text : "", dl_number_problem(text), lo, hi);
    if (v < lo || v > hi)
        return dl_fail(err, DL_EINVAL, "%s: %g is out of range: allowed %g to %g", what, v, lo,
                       hi);
    *out = v;
    return DL_OK;
}

int dl_dt_as_published(double dt_TF)
{
    return dt_TF == dl_field_find("numerics", "dt_TF")->def;
}

size_t dl_gamma_count(double from, double to, double step)
{
    if (!isfinite(from) || !isfinite(to) || !isfinite(step) || !(step > 0.0) || to < from)
        return 0;
    const double n = floor((to - from) / step + 1e-9) + 1.0;
    return n <= (double)DL_GAMMA_MAX_VALUES ? (size_t)n : 0;
}

dl_status dl_params_set(dl_params *p, const char *section, const char *key,
                        const char *value, const char *where, dl_err *err)
{
    if (!where)
        where = "";
    const dl_field *f = dl_field_find(section, key);
    if (!f) {
        const dl_field *other = dl_field_find(NULL, key);
        if (other)
            return dl_fail(err, DL_EINVAL, "%sunknown key '%s' in section [%s]; it belongs in [%s]",
                           where, key, section ? section : "", other->section);
        return dl_fail(err, DL_EINVAL,
                       "%sunknown key '%s' in section [%s] (droplab params --keys lists them)",
                       where, key, section ? section : "");
    }
    double v;
    if (dl_parse_double(value, &v) != DL_OK)
    {
        const char *why = dl_number_problem(value);
        if (strcmp(why, "is not a number") != 0) /* an underflow, an overflow, inf */
            return dl_fail(err, DL_EINVAL, "%s[%s] %s: '%s' %s", where, f->section, f->key,
                           value, why);
        return dl_fail(err, DL_EINVAL, "%s[%s] %s: '%s' %s (use a '.' decimal point, e.g. %g)",
                       where, f->section, f->key, value ? value : "", why, f->def);
    }
    dl_status s = check_field(f, v, where, err);
    if (s != DL_OK)
        return s;
    *dl_field_ptr(p, f) = v;
    return DL_OK;
}

void dl_params_derive(const dl_params *p, dl_derived *d)
{
    const double w = 2.0 * M_PI * p->frequency_hz;
    d->T_F_s = 2.0 / p->frequency_hz;
    d->Y_mm = p->gravity_mm_s2 / (w * w);
    double excess = p->gamma_ratio - 1.0;
    d->A_mm = excess > 0.0 ? p->wave_coupling_mm * sqrt(excess) : 0.0;
    d->A_star = d->A_mm / d->Y_mm;
    d->gamma_star = p->threshold_g * p->gamma_ratio;
    d->R_star = p->radius_mm / d->Y_mm;
    d->G = 16.0 * M_PI * M_PI;
    /* phi* = f phi = (f phase_pi_s) pi, reduced once: the products are carried
     * with their exact rounding errors (fma) and pi as two doubles, so that
     * frac(40 pi) is right to ~1e-17 without relying on long double (which
     * is plain double on some targets of the firmware). */
    const double pi_lo = 1.2246467991473532e-16; /* pi - M_PI */
    double q = p->frequency_hz * p->phase_pi_s;
    double q_err = fma(p->frequency_hz, p->phase_pi_s, -q);
    double prod = q * M_PI;
    double prod_err = fma(q, M_PI, -prod);
    double fr = prod - floor(prod); /* exact for |prod| < 2^52 */
    fr += prod_err + q * pi_lo + q_err * M_PI;
    d->phi_star_frac = fr - floor(fr);
    d->vx_mm_s = p->wavelength_mm / d->T_F_s;
    d->vy_mm_s = d->Y_mm / d->T_F_s;
    d->Y_over_lambda = d->Y_mm / p->wavelength_mm;
    /* rho [kg/mm^3] R [mm] u^2 [mm^2/s^2] / sigma [kg/s^2] */
    d->weber_per_u2 = p->density_kg_mm3 * p->radius_mm / p->surface_tension_kg_s2;
}

double dl_T_to_s(const dl_params *p, double T) { return T * 2.0 / p->frequency_hz; }
double dl_s_to_T(const dl_params *p, double s) { return s * p->frequency_hz / 2.0; }
double dl_x_to_mm(const dl_params *p, double x) { return x * p->wavelength_mm; }
double dl_mm_to_x(const dl_params *p, double mm) { return mm / p->wavelength_mm; }

static double y_unit(const dl_params *p)
{
    const double w = 2.0 * M_PI * p->frequency_hz;
    return p->gravity_mm_s2 / (w * w);
}
double dl_y_to_mm(const dl_params *p, double y) { return y * y_unit(p); }
double dl_mm_to_y(const dl_params *p, double mm) { return mm / y_unit(p); }
double dl_vy_to_mm_s(const dl_params *p, double vy)
{
    return vy * y_unit(p) * p->frequency_hz / 2.0;
}
double dl_mm_s_to_vy(const dl_params *p, double v)
{
    return v * 2.0 / (y_unit(p) * p->frequency_hz);
}
double dl_D_to_mm2_s(const dl_params *p, double D)
{
    return D * p->wavelength_mm * p->wavelength_mm / dl_T_to_s(p, 1.0);
}

double dl_vx_to_mm_s(const dl_params *p, double vx)
{
    return vx * p->wavelength_mm * p->frequency_hz / 2.0;
}
double dl_mm_s_to_vx(const dl_params *p, double v)
{
    return v * 2.0 / (p->wavelength_mm * p->frequency_hz);
}

dl_status dl_drive_level(const dl_params *p, double gamma_ratio, double *level,
                         dl_err *err)
{
    const dl_field *gf = dl_field_find("bath", "gamma_ratio");
    if (!isfinite(gamma_ratio) || gamma_ratio < gf->min || gamma_ratio > gf->max)
        return dl_fail(err, DL_EINVAL, "gamma/gamma_F = %g is out of range: allowed %g to %g",
                       gamma_ratio, gf->min, gf->max);
    double l;
    if (p->level_at_threshold > 0.0 && p->gain_g_per_level > 0.0) {
        /* Two calibrations: the threshold seen in the dish wins, but only
         * when the accelerometer's gain agrees with it; far apart, one of
         * them is stale (another speaker, a moved phone) and choosing
         * silently would drive a gamma nobody measured. */
        double from_gain = p->threshold_g / p->gain_g_per_level;
        double r = p->level_at_threshold / from_gain;
        if (r > 1.0 + DL_CALIBRATION_AGREE || r < 1.0 / (1.0 + DL_CALIBRATION_AGREE))
            return dl_fail(err, DL_EINVAL,
                           "the lab file's two calibrations disagree by a factor %.3g: [shaker] "
                           "level_at_threshold = %g (the threshold finder) puts gamma_F at level "
                           "%.4g, gain_g_per_level = %g (droplab calibrate) at level %.4g; "
                           "remove the stale one (or measure again)",
                           r >= 1.0 ? r : 1.0 / r, p->level_at_threshold, p->level_at_threshold,
                           p->gain_g_per_level, from_gain);
    }
    if (p->level_at_threshold > 0.0)
        l = gamma_ratio * p->level_at_threshold;
    else if (p->gain_g_per_level > 0.0)
        l = gamma_ratio * p->threshold_g / p->gain_g_per_level;
    else
        return dl_fail(err, DL_EINVAL,
                       "the shaker is not calibrated: set [shaker] level_at_threshold "
                       "(from shaker --find-threshold) or gain_g_per_level (from droplab "
                       "calibrate) in the lab file, or drive by level instead of gamma "
                       "(shaker --level L, or the console's 'level L')");
    double limit = p->max_level < DL_LEVEL_CEILING ? p->max_level : DL_LEVEL_CEILING;
    if (l > limit)
        return dl_fail(err, DL_EINVAL,
                       "gamma/gamma_F = %g needs drive level %.4g, above [shaker] max_level = %g "
                       "(allowed 0 to %g)",
                       gamma_ratio, l, p->max_level, limit);
    *level = l;
    return DL_OK;
}

double dl_drive_gamma_ratio(const dl_params *p, double level)
{
    if (p->level_at_threshold > 0.0)
        return level / p->level_at_threshold;
    if (p->gain_g_per_level > 0.0)
        return level * p->gain_g_per_level / p->threshold_g;
    return NAN;
}

void dl_write_header(FILE *fp, const char *what, const dl_params *p)
{
    dl_write_header_swept(fp, what, p, NULL, NULL, 0.0, 0.0, 0);
}

void dl_write_header_swept(FILE *fp, const char *what, const dl_params *p, const char *section,
                           const char *key, double lo, double hi, size_t count)
{
    dl_locale old = dl_c_locale_push();
    fprintf(fp, "# droplab %s (%s): %s\n", DROPLAB_VERSION, DROPLAB_GIT, what);
    size_t n;
    const dl_field *f = dl_fields(&n);
    char num[32], num2[32];
    int swept_gamma = 0;
    for (size_t i = 0; i < n; i++) {
        if (section && key && strcmp(f[i].section, section) == 0 && strcmp(f[i].key, key) == 0) {
            fprintf(fp, "# %s.%s = swept, %s to %s%s%s (%zu values: each row has its own)\n",
                    f[i].section, f[i].key, dl_format_double(num, sizeof num, lo),
                    dl_format_double(num2, sizeof num2, hi), f[i].unit[0] ? " " : "", f[i].unit,
                    count);
            swept_gamma = strcmp(section, "bath") == 0 && strcmp(key, "gamma_ratio") == 0;
            continue;
        }
        fprintf(fp, "# %s.%s = %s%s%s\n", f[i].section, f[i].key,
                dl_format_double(num, sizeof num, dl_field_get(p, &f[i])),
                f[i].unit[0] ? " " : "", f[i].unit);
    }
    dl_derived d;
    dl_params_derive(p, &d);
    if (swept_gamma)
        /* A* and gamma* follow gamma: a row's own, not the first row's */
        fprintf(fp, "# derived: A* and gamma* follow the swept gamma (each row's own), R* = %.10g, "
                    "G = %.10g, frac(phi*) = %.17g, T_F = %.10g s, Y = %.10g mm\n",
                d.R_star, d.G, d.phi_star_frac, d.T_F_s, d.Y_mm);
    else
        fprintf(fp, "# derived: A* = %.10g, gamma* = %.10g, R* = %.10g, G = %.10g, frac(phi*) = %.17g, "
                    "T_F = %.10g s, Y = %.10g mm\n",
                d.A_star, d.gamma_star, d.R_star, d.G, d.phi_star_frac, d.T_F_s, d.Y_mm);
    dl_c_locale_pop(old);
}
