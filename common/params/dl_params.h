/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_PARAMS_H
#define DROPLAB_DL_PARAMS_H

/* Parameters and units: the one source of truth for the physics that both
 * the simulator (host/) and the shaker (firmware/) use.  Fill a dl_params
 * with dl_params_default(), change fields (directly, from a lab file with
 * dl_lab_load(), or by name with dl_params_set()), then dl_params_validate().
 *
 * Physical fields are in mm, s, kg, Hz and g (multiples of gravity) as named;
 * the dimensionless model of docs/model.md is derived from them by
 * dl_params_derive(). */

#include <stddef.h>
#include <stdio.h>

#include "dl_error.h"

typedef struct dl_params {
    /* [bath] */
    double frequency_hz;      /* f, bath frequency, Hz; 80 */
    double threshold_g;       /* gamma_F, Faraday threshold, g; 4.29 */
    double gamma_ratio;       /* gamma/gamma_F, the forcing knob; 1.047 */
    double wave_coupling_mm;  /* a, wave amplitude A = a sqrt(gamma/gamma_F - 1), mm; 0.5/sqrt(0.047) */
    double wavelength_mm;     /* lambda_F, Faraday wavelength, mm; 4.75 */
    double phase_pi_s;        /* phi/pi: bath phase as a time, in units of pi seconds; 0.5 (phi = pi/2 s) */
    double gravity_mm_s2;     /* g, gravity, mm/s^2; 9810 */
    /* [oil] */
    double density_kg_mm3;        /* rho, oil density, kg/mm^3; 9.5e-7 */
    double surface_tension_kg_s2; /* sigma, kg/s^2 (= N/m); 0.0206 */
    /* [droplet] */
    double radius_mm;             /* R, droplet radius, mm; 0.28 */
    /* [air] */
    double air_viscosity_kg_mm_s; /* mu_a, kg/(mm s), drag variant only; 1.84e-8 */
    /* [numerics] (paper mode: the author's fixed step and bisection) */
    double dt_TF;             /* search step, Faraday periods; 0.001 */
    double tolerance_Y;       /* bisection stop |gap| < tol, units of Y; 1e-4 */
    double max_flight_TF;     /* longest flight searched, Faraday periods; 4 */
    double solver_tolerance;  /* other solvers (--solver): impact-time tolerance, T_F; 1e-10 */
    double max_halvings;      /* bisection halvings at most (integer); 10000 */
    /* [shaker] calibration and limits */
    double level_at_threshold; /* drive level (fraction of full scale) at gamma_F; 0 = not calibrated */
    double threshold_frequency_hz; /* f at which level_at_threshold was measured, Hz; 0 = unknown */
    double gain_g_per_level;   /* peak acceleration per unit drive level, g; 0 = not calibrated */
    double max_level;          /* the shaker's configured limit, fraction of full scale; 0.5 */
    /* [sensor] the accelerometer that holds gamma (shaker --hold) */
    double g_per_full_scale;   /* sound-card input: peak g at a full-scale sample 1.0; 0 = not
                                  calibrated */
    double threshold_measured_g; /* the sensor's reading at the marked Faraday threshold, g;
                                    0 = not measured (then gamma_F = [bath] threshold_g) */
    double window_s;           /* the measurement's sliding window, s; 0.5 */
    double freeze_s;           /* a sensor fault freezes the level this long, then the drive
                                  ramps down, s; 5 */
    /* [channel] the printed dish */
    double channel_radius_mm;  /* centreline radius of the annular channel, mm; 66.3 */
    double channel_width_mm;   /* mm; 7.5 */
    double channel_depth_mm;   /* mm; 4.6 */
    double dish_diameter_mm;   /* overall diameter, mm; 158 */
    /* [dish] the rest of the printed dish (common/lab/dl_hardware.h) */
    double shelf_width_mm;     /* each thin-layer shelf, inside and outside the channel, mm; 3 */
    double shelf_depth_mm;     /* oil depth over the shelves (fill level), mm; 1 */
    double floor_thickness_mm; /* plastic under the channel floor, mm; 2 */
    double rim_height_mm;      /* top of the outer rim above the shelves, mm; 8 */
    double island_height_mm;   /* top of the centre island above the shelves, mm; 3 */
    double lid_diameter_mm;    /* transparent cover disc, mm; 150 */
    double lid_thickness_mm;   /* cover thickness = depth of its seat, mm; 3 */
    double fit_clearance_mm;   /* printing clearance of every fit, mm; 0.3 */
    double min_wall_mm;        /* thinnest wall or ledge allowed, mm; 1.2 */
    /* [speaker] the adapter between the speaker cone and the dish */
    double dust_cap_diameter_mm; /* dust cap outer diameter at the cone joint, mm; 45 */
    double dust_cap_height_mm;   /* dome height above the cone joint, mm; 12 */
    double cone_slope_deg;       /* cone surface angle to the horizontal at the joint, degrees; 30 */
    double cone_depth_mm;        /* cone joint below the frame's top face, mm; 30 */
    double frame_clearance_mm;   /* gap from the frame's top face to the dish underside, mm; 6 */
    double adapter_wall_mm;      /* tube wall and glue-flange thickness, mm; 2.4 */
    double glue_land_mm;         /* radial width of the glue flange on the cone, mm; 5 */
    double plate_diameter_mm;    /* adapter's top plate under the dish, mm; 70 */
} dl_params;

/* The paper's numbers that are droplab's defaults, written once: the
 * parameter registry (below), the built-in scenes (dl_scene.c, whose
 * text is built from these), the ensemble and convergence configurations
 * and every command's defaults and --help use them.  Plain literals, so that
 * DL_STR puts them into text (a scene, a help line) as written here. */

#define DL_PAPER_GAMMA_RATIO 1.047 /* gamma/gamma_F of the erratic regime */
#define DL_PAPER_STARTS 300        /* diffusion: x0 = k/300, k = 0..299 */
#define DL_PAPER_VEL_STARTS 299    /* velocity histogram: x0 = k/300, k = 1..299 */
#define DL_PAPER_T_MAX 80          /* length of each run, T_F */
#define DL_PAPER_SWEEP "1.000:1.047:0.001" /* the sweep of D against gamma/gamma_F */
#define DL_DEFAULT_BOOTSTRAP 1000  /* bootstrap resamples of the starts */
#define DL_DEFAULT_LEVEL 0.95      /* confidence level of the intervals */

/* A macro's value as a string literal: DL_STR(DL_PAPER_STARTS) is "300". */
#define DL_STR_(x) #x
#define DL_STR(x) DL_STR_(x)


/* Absolute ceiling of any drive level: max_level may be set lower, never
 * higher.  Shared so that the firmware and the lab-file check agree. */
#define DL_LEVEL_CEILING 0.9
/* The converged model's impact-time tolerance (T_F): the certified solver
 * at 1e-12 is the model's own answer (docs/solvers.md: statistics agree
 * with every finer setting); the `exact` preset, the `converged` scene and
 * every "converged" column use it, so they print the same digits. */
#define DL_CONVERGED_TOL 1e-12

/* The registry: every field with its lab-file section and key, unit, default
 * and allowed closed range.  Parsing, validation, printing and defaults all
 * read this one table. */
typedef struct dl_field {
    const char *section;
    const char *key;
    size_t offset;
    const char *unit;
    double def;
    double min;
    double max;
    int integer;      /* value must be a whole number */
    const char *doc;
} dl_field;

/* The registry holds at most this many fields (per-field bookkeeping). */
#define DL_MAX_FIELDS 64

const dl_field *dl_fields(size_t *count);
const dl_field *dl_field_find(const char *section, const char *key);
double *dl_field_ptr(dl_params *p, const dl_field *f);
double dl_field_get(const dl_params *p, const dl_field *f);

void dl_params_default(dl_params *p);

/* Checks every field against its range and the cross-field rules (steps
 * per flight, the channel within the dish).  The drive at the requested
 * gamma is checked against max_level where it is computed (dl_drive_level):
 * a lab file without a calibration is valid for the simulation.  The
 * message names the section.key, its value and the allowed range. */
dl_status dl_params_validate(const dl_params *p, dl_err *err);

/* Sets one field from text, as a lab file or the command line gives it.
 * `where` prefixes the message (e.g. "lab.ini:12: " or "--gamma: "). */
dl_status dl_params_set(dl_params *p, const char *section, const char *key,
                        const char *value, const char *where, dl_err *err);

/* Parses a whole-string number in the C locale: "1.5", "2e-3".  No trailing
 * text, finite only, decimal only (no hexadecimal). */
dl_status dl_parse_double(const char *text, double *out);

/* Why dl_parse_double refuses text, for messages: "is not a number" (nan
 * included), "is not a finite number" (inf), "is too close to 0 ... (underflow ...)", "is too
 * large ... (overflow ...)"; NULL when it is a number. */
const char *dl_number_problem(const char *text);

/* dl_parse_double and a range check, for command-line values: the message
 * names `what` (an option), the text and the allowed range. */
dl_status dl_parse_double_range(const char *what, const char *text, double lo, double hi,
                                double *out, dl_err *err);

/* A gamma/gamma_F range FROM:TO:STEP holds at most this many values. */
#define DL_GAMMA_MAX_VALUES 100000
/* How many values FROM, FROM + STEP, ... up to TO (with a 1e-9 slack, so
 * that 1.000:1.047:0.001 keeps its end point); 0 when the range is not
 * finite, empty, STEP <= 0, or it would hold more than DL_GAMMA_MAX_VALUES. */
size_t dl_gamma_count(double from, double to, double step);

/* Whether a paper-mode search step is the author's own (the registry's
 * default dt_TF, 1e-3 T_F): the one test of "as published". */
int dl_dt_as_published(double dt_TF);

/* Derived scales and the dimensionless set of model.md. */
typedef struct dl_derived {
    double T_F_s;        /* Faraday period 2/f, s */
    double Y_mm;         /* vertical scale g/(2 pi f)^2, mm */
    double A_mm;         /* wave amplitude, mm (0 at or below threshold) */
    double A_star;       /* A* = A / Y */
    double gamma_star;   /* gamma* = gamma / g (in g) */
    double R_star;       /* R* = R / Y */
    double G;            /* 16 pi^2 */
    double phi_star_frac;/* frac(f phi), reduced once in long double */
    double vx_mm_s;      /* horizontal velocity unit lambda_F/T_F, mm/s */
    double vy_mm_s;      /* vertical velocity unit Y/T_F, mm/s */
    double Y_over_lambda;/* anisotropy of the scales */
    double weber_per_u2; /* We = weber_per_u2 * u_n^2 with u_n in mm/s */
} dl_derived;

void dl_params_derive(const dl_params *p, dl_derived *d);

/* Unit conversions (dimensionless <-> physical) for the given parameters. */
double dl_T_to_s(const dl_params *p, double T);
double dl_s_to_T(const dl_params *p, double s);
double dl_x_to_mm(const dl_params *p, double x);
double dl_mm_to_x(const dl_params *p, double mm);
double dl_vx_to_mm_s(const dl_params *p, double vx);
/* A diffusivity: lambda_F^2/T_F to mm^2/s. */
double dl_D_to_mm2_s(const dl_params *p, double D);
double dl_mm_s_to_vx(const dl_params *p, double v);
double dl_y_to_mm(const dl_params *p, double y);
double dl_vy_to_mm_s(const dl_params *p, double vy);
double dl_mm_s_to_vy(const dl_params *p, double v);
double dl_mm_to_y(const dl_params *p, double mm);

/* How far the two calibrations (level_at_threshold, gain_g_per_level) may
 * disagree and still be one: 10 %, a phone's mass loading the dish
 * (calibrate's note) and a few percent of the threshold finder's step. */
#define DL_CALIBRATION_AGREE 0.10
/* The drive level (fraction of full scale) for a forcing gamma/gamma_F, from
 * the calibration: level_at_threshold * ratio, else ratio * gamma_F / gain.
 * Fails, naming the fields, when the lab file holds no calibration, holds
 * two that disagree by more than DL_CALIBRATION_AGREE, or the level would
 * exceed max_level. */
dl_status dl_drive_level(const dl_params *p, double gamma_ratio, double *level,
                         dl_err *err);
/* The inverse: gamma/gamma_F driven by a level (NaN if not calibrated). */
double dl_drive_gamma_ratio(const dl_params *p, double level);

/* The '#' lines that open every droplab CSV: program, version, command and
 * every parameter with its unit, then the derived dimensionless set. */
void dl_write_header(FILE *fp, const char *what, const dl_params *p);
/* The same for a file whose rows each have their own value of one field (a
 * sweep): that field's line says so, with its range and count, instead of
 * the first row's value; for a swept gamma the derived A* and gamma* (which
 * follow it) are not printed as if they were one. */
void dl_write_header_swept(FILE *fp, const char *what, const dl_params *p, const char *section,
                           const char *key, double lo, double hi, size_t count);

#endif
