/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Parameters, units and lab files. */
#include <stdlib.h>
#include <string.h>

#include "dl_lab.h"
#include "dl_params.h"
#include "test_util.h"

/* The paper's values from model.md's tables, which print 6 significant
 * digits: a relative tolerance of 1e-5 covers that rounding. */
static void test_defaults_give_the_papers_dimensionless_set(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    assert_ok(dl_params_validate(&p, &err), err);
    dl_derived d;
    dl_params_derive(&p, &d);
    assert_rel_close(d.T_F_s, 0.025, 1e-15);
    assert_rel_close(d.Y_mm, 0.0388266, 1e-5);
    assert_rel_close(d.A_mm, 0.5, 1e-15); /* a sqrt(0.047) = 0.5 mm by construction */
    assert_rel_close(d.A_star, 12.8778, 1e-5);
    assert_rel_close(d.gamma_star, 4.49163, 1e-6);
    assert_rel_close(d.R_star, 7.21155, 1e-5);
    assert_rel_close(d.G, 16.0 * M_PI * M_PI, 1e-15);
    assert_rel_close(d.vx_mm_s, 190.0, 1e-15);
    assert_rel_close(d.vy_mm_s, 1.55306, 1e-5);
    /* frac(40 pi) = 0.66370614359172954, reduced in long double: the double
     * nearest is within half an ulp (5.6e-17). */
    assert_close(d.phi_star_frac, 0.66370614359172954, 1.2e-16);
    assert_close(p.wave_coupling_mm, 0.5 / sqrt(0.047), 4.5e-16);
}

static void test_no_wave_at_or_below_threshold(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_derived d;
    for (double r = 0.5; r <= 1.0; r += 0.25) {
        p.gamma_ratio = r;
        dl_params_derive(&p, &d);
        assert_true(d.A_star == 0.0);
        assert_rel_close(d.gamma_star, 4.29 * r, 1e-15);
    }
}

/* Every conversion and its inverse compose to the identity, to a few ulps
 * (two roundings each way). */
static void test_unit_round_trips(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    p.frequency_hz = 63.0; /* not the default: catches a hard-coded 80 Hz */
    p.wavelength_mm = 5.1;
    srand(7);
    for (int i = 0; i < 1000; i++) {
        double v = ((double)rand() / RAND_MAX - 0.5) * 200.0;
        assert_rel_close(dl_s_to_T(&p, dl_T_to_s(&p, v)), v, 4e-16);
        assert_rel_close(dl_mm_to_x(&p, dl_x_to_mm(&p, v)), v, 4e-16);
        assert_rel_close(dl_mm_to_y(&p, dl_y_to_mm(&p, v)), v, 4e-16);
        assert_rel_close(dl_mm_s_to_vx(&p, dl_vx_to_mm_s(&p, v)), v, 6e-16);
        assert_rel_close(dl_mm_s_to_vy(&p, dl_vy_to_mm_s(&p, v)), v, 6e-16);
    }
    /* and the scales themselves: T_F = 2/f, a velocity unit lambda/T_F */
    assert_rel_close(dl_T_to_s(&p, 1.0), 2.0 / 63.0, 1e-15);
    assert_rel_close(dl_vx_to_mm_s(&p, 1.0), 5.1 * 63.0 / 2.0, 1e-15);
    assert_rel_close(dl_vy_to_mm_s(&p, 1.0), dl_y_to_mm(&p, 1.0) / dl_T_to_s(&p, 1.0), 1e-15);
}

static void test_every_field_is_range_checked(void **state)
{
    (void)state;
    size_t n;
    const dl_field *f = dl_fields(&n);
    assert_true(n >= 20);
    for (size_t i = 0; i < n; i++) {
        dl_params p;
        dl_params_default(&p);
        dl_err err;
        assert_ok(dl_params_validate(&p, &err), err);
        assert_true(f[i].def >= f[i].min && f[i].def <= f[i].max);
        double bad[] = {f[i].max * 2.0 + 1.0, f[i].min - 1.0 - fabs(f[i].min), NAN, INFINITY};
        for (size_t j = 0; j < sizeof bad / sizeof bad[0]; j++) {
            *dl_field_ptr(&p, &f[i]) = bad[j];
            memset(err.msg, 0, sizeof err.msg);
            assert_int_equal(dl_params_validate(&p, &err), DL_EINVAL);
            assert_contains(err.msg, f[i].key);
            assert_contains(err.msg, "allowed");
        }
    }
}

static void test_set_by_name(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    assert_ok(dl_params_set(&p, "bath", "gamma_ratio", " 1.03 ", "", &err), err);
    assert_true(p.gamma_ratio == 1.03);
    assert_int_equal(dl_params_set(&p, "bath", "gamma_ratio", "1,03", "x: ", &err), DL_EINVAL);
    assert_contains(err.msg, "x: ");
    assert_contains(err.msg, "not a number");
    assert_int_equal(dl_params_set(&p, "bath", "gamma_ratio", "1.03abc", "", &err), DL_EINVAL);
    assert_int_equal(dl_params_set(&p, "bath", "gamma_ratio", "", "", &err), DL_EINVAL);
    assert_int_equal(dl_params_set(&p, "bath", "gamma_ratio", "nan", "", &err), DL_EINVAL);
    assert_int_equal(dl_params_set(&p, "bath", "gamma_ratio", "1e999", "", &err), DL_EINVAL);
    assert_int_equal(dl_params_set(&p, "oil", "gamma_ratio", "1", "", &err), DL_EINVAL);
    assert_contains(err.msg, "belongs in [bath]");
    assert_int_equal(dl_params_set(&p, "numerics", "max_halvings", "100.5", "", &err), DL_EINVAL);
    assert_contains(err.msg, "whole number");
    assert_true(p.gamma_ratio == 1.03); /* failures changed nothing */
}

static void test_lab_file_overrides(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    const char *text = "; a comment\n[bath]\ngamma_ratio = 1.03\nfrequency_hz=60\n"
                       "\n[shaker]\nlevel_at_threshold = 0.2 ; inline comment\n";
    assert_ok(dl_lab_load_string(text, "lab.ini", &p, &err), err);
    assert_true(p.gamma_ratio == 1.03);
    assert_true(p.frequency_hz == 60.0);
    assert_true(p.level_at_threshold == 0.2);
    assert_true(p.radius_mm == 0.28); /* untouched fields keep their defaults */
}

typedef struct bad_lab {
    const char *text;
    const char *needles[3];
} bad_lab;

static void test_lab_file_errors_name_file_line_and_field(void **state)
{
    (void)state;
    static const bad_lab cases[] = {
        {"[bath]\ngamma_ratio = 1.0\nwobble = 3\n", {"lab.ini:3:", "wobble", "unknown key"}},
        {"[bath]\n\ngamma_ratio = 1.o3\n", {"lab.ini:3:", "gamma_ratio", "not a number"}},
        {"[bath]\ngamma_ratio = 7\n", {"lab.ini:2:", "gamma_ratio", "allowed 0 to 2"}},
        {"[oil]\ndensity_kg_mm3 = 950\n", {"lab.ini:2:", "density_kg_mm3", "allowed"}},
        {"gamma_ratio = 1.0\n", {"lab.ini:1:", "outside any [section]", "gamma_ratio"}},
        {"[bath]\nthis is not ini\n", {"lab.ini:2:", "not an INI line", ""}},
        {"[numerics]\ndt_TF = -1\n", {"lab.ini:2:", "dt_TF", "allowed"}},
        {"[bath]\ngamma_ratio = 1.0\n  frequency_hz = 80\n", {"lab.ini:3:", "indented", "gamma_ratio"}},
        {"[bath]\ngamma_ratio = 1.0\n\ngamma_ratio = 1.01\n", {"lab.ini:4:", "set twice", "line 2"}},
        {"[numerics]\ndt_TF = 1e-7\nmax_flight_TF = 10\n", {"lab.ini", "steps per flight", "1e7"}},
        {"[channel]\nchannel_width_mm = 40\nchannel_radius_mm = 10\n",
         {"lab.ini:", "channel_width_mm", "diameter"}},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        dl_params p, before;
        dl_params_default(&p);
        before = p;
        dl_err err;
        memset(err.msg, 0, sizeof err.msg);
        assert_int_equal(dl_lab_load_string(cases[i].text, "lab.ini", &p, &err), DL_EINVAL);
        for (int j = 0; j < 3; j++)
            assert_contains(err.msg, cases[i].needles[j]);
        assert_memory_equal(&p, &before, sizeof p); /* nothing half-applied */
    }
}

/* Issue 16, fault 12: an underflow or an overflow is called so, not "not
 * a number". */
static void test_number_messages(void **state)
{
    (void)state;
    static const struct {
        const char *text, *says;
    } cases[] = {
        {"1e-320", "underflow"}, {"-1e-400", "underflow"}, {"1e400", "overflow"},
        {"-1e999", "overflow"},  {"1,5", "not a number"}, {"abc", "not a number"},
        {"inf", "not a finite number"}, {"-inf", "not a finite number"}, {"nan", "not a number"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        double v;
        dl_err err;
        assert_int_equal(dl_parse_double_range("--gamma", cases[i].text, 0, 2, &v, &err),
                         DL_EINVAL);
        assert_contains(err.msg, cases[i].says);
        assert_contains(err.msg, cases[i].text);
        dl_params p;
        dl_params_default(&p);
        assert_int_equal(dl_params_set(&p, "bath", "gamma_ratio", cases[i].text, "", &err),
                         DL_EINVAL);
        assert_contains(err.msg, cases[i].says);
        if (strcmp(cases[i].says, "not a number") != 0 && strstr(err.msg, "not a number")) {
            print_error("'%s': %s\n", cases[i].text, err.msg);
            fail();
        }
    }
    /* a subnormal is still refused, 0 and the smallest normal are numbers */
    double v;
    assert_int_equal(dl_parse_double("0", &v), DL_OK);
    assert_int_equal(dl_parse_double("2.3e-308", &v), DL_OK);
    assert_int_not_equal(dl_parse_double("1e-320", &v), DL_OK);
    /* blanks alone are no number, whatever blanks: the fuzzer's "\t\r\t"
     * passed as 0 when the trailing ones were skipped first */
    static const char *const blank[] = {"", " ", "\t", "\r", "\n", "\t\r\t", " \r\n", "\t\t\t\t\r\t"};
    for (size_t i = 0; i < sizeof blank / sizeof blank[0]; i++)
        assert_int_not_equal(dl_parse_double(blank[i], &v), DL_OK);
    assert_int_equal(dl_parse_double(" 1.5\r\n", &v), DL_OK);
    assert_true(v == 1.5);
}

static void test_lab_file_missing(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    assert_int_equal(dl_lab_load("/nonexistent/lab.ini", &p, &err), DL_EIO);
    assert_contains(err.msg, "/nonexistent/lab.ini");
}

static void test_drive_level_from_calibration(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    double level;
    assert_int_equal(dl_drive_level(&p, 1.0, &level, &err), DL_EINVAL);
    assert_contains(err.msg, "not calibrated");
    p.level_at_threshold = 0.2;
    assert_ok(dl_drive_level(&p, 1.03, &level, &err), err);
    assert_rel_close(level, 0.206, 1e-15);
    assert_rel_close(dl_drive_gamma_ratio(&p, level), 1.03, 1e-15);
    /* gain route: gamma = 1.03 * 4.29 g at 20 g per full scale */
    p.level_at_threshold = 0.0;
    p.gain_g_per_level = 20.0;
    assert_ok(dl_drive_level(&p, 1.03, &level, &err), err);
    assert_rel_close(level, 1.03 * 4.29 / 20.0, 1e-15);
    assert_rel_close(dl_drive_gamma_ratio(&p, level), 1.03, 1e-15);
    /* above max_level is refused, with the numbers */
    p.max_level = 0.2;
    assert_int_equal(dl_drive_level(&p, 1.03, &level, &err), DL_EINVAL);
    assert_contains(err.msg, "max_level");
    assert_int_equal(dl_drive_level(&p, -1.0, &level, &err), DL_EINVAL);
    assert_int_equal(dl_drive_level(&p, NAN, &level, &err), DL_EINVAL);
    /* the not-calibrated refusal names the way round it */
    p.gain_g_per_level = 0.0;
    assert_int_equal(dl_drive_level(&p, 1.0, &level, &err), DL_EINVAL);
    assert_contains(err.msg, "--level");
}

/* Both calibrations: one (the threshold seen in the dish) is used when they
 * agree within DL_CALIBRATION_AGREE; 4.5x apart, neither wins silently. */
static void test_two_calibrations(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    double level;
    p.level_at_threshold = 0.2;
    p.gain_g_per_level = p.threshold_g / 0.2 * 1.05; /* 5 % apart: one calibration */
    assert_ok(dl_drive_level(&p, 1.03, &level, &err), err);
    assert_rel_close(level, 0.206, 1e-15);
    p.gain_g_per_level = p.threshold_g / (0.2 * 4.5); /* puts gamma_F at level 0.9 */
    assert_int_equal(dl_drive_level(&p, 1.03, &level, &err), DL_EINVAL);
    assert_contains(err.msg, "disagree by a factor 4.5");
    assert_contains(err.msg, "level_at_threshold = 0.2");
    assert_contains(err.msg, "gain_g_per_level");
    p.gain_g_per_level = p.threshold_g / (0.2 / 4.5); /* the other way */
    assert_int_equal(dl_drive_level(&p, 1.03, &level, &err), DL_EINVAL);
    assert_contains(err.msg, "disagree by a factor 4.5");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_give_the_papers_dimensionless_set),
        cmocka_unit_test(test_no_wave_at_or_below_threshold),
        cmocka_unit_test(test_unit_round_trips),
        cmocka_unit_test(test_every_field_is_range_checked),
        cmocka_unit_test(test_set_by_name),
        cmocka_unit_test(test_two_calibrations),
        cmocka_unit_test(test_lab_file_overrides),
        cmocka_unit_test(test_lab_file_errors_name_file_line_and_field),
        cmocka_unit_test(test_lab_file_missing),
        cmocka_unit_test(test_number_messages),
        cmocka_unit_test(test_drive_level_from_calibration),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
