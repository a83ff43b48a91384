/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Numbers are read and written with a '.' decimal point even when a
 * program has switched to a locale with a decimal comma (a GUI front end, a
 * library that calls setlocale).  The test builds de_DE.UTF-8 into a private
 * LOCPATH with localedef (Debian's `locales` package has its source), so it
 * runs without root and without the locale installed. */
#include <locale.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dl_accel.h"
#include "dl_json.h"
#include "dl_text.h"
#include "dl_params.h"
#include "dl_lab.h"
#include "dl_observe.h"
#include "dl_table.h"
#include "test_util.h"

static char dir[64];

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "/tmp/droplab-locale-XXXXXX");
    if (!mkdtemp(dir))
        return -1;
    char cmd[256];
    snprintf(cmd, sizeof cmd, "localedef -i de_DE -f UTF-8 %s/de_DE.UTF-8 >/dev/null 2>&1", dir);
    if (system(cmd) == 0) {
        setenv("LOCPATH", dir, 1);
        if (setlocale(LC_ALL, "de_DE.UTF-8"))
            return 0;
    }
    return 0; /* the test itself reports the skip */
}

static int teardown(void **state)
{
    (void)state;
    setlocale(LC_ALL, "C");
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    return system(cmd) == 0 ? 0 : -1;
}

static void test_decimal_point_under_a_comma_locale(void **state)
{
    (void)state;
    if (strcmp(localeconv()->decimal_point, ",") != 0) {
        print_message("no de_DE.UTF-8 (localedef or the locales package missing): skipped\n");
        skip();
    }
    char buf[64];
    snprintf(buf, sizeof buf, "%.2f", 1.5); /* the locale is really in force */
    assert_string_equal(buf, "1,50");
    double v;
    assert_int_equal(dl_parse_double("1.047", &v), DL_OK);
    assert_true(v == 1.047);
    assert_int_equal(dl_parse_double("1,047", &v), DL_EINVAL);
    assert_string_equal(dl_format_double(buf, sizeof buf, 0.0001), "0.0001");
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    assert_ok(dl_lab_load_string("[bath]\ngamma_ratio = 1.03\n", "lab.ini", &p, &err), err);
    assert_true(p.gamma_ratio == 1.03);
    FILE *fp = tmpfile();
    assert_non_null(fp);
    dl_write_header(fp, "test", &p);
    rewind(fp);
    char line[256];
    int found = 0;
    while (fgets(line, sizeof line, fp))
        found += strcmp(line, "# bath.gamma_ratio = 1.03\n") == 0;
    fclose(fp);
    assert_int_equal(found, 1);
    /* the JSON writer too */
    char js[128];
    fp = fmemopen(js, sizeof js, "w");
    assert_non_null(fp);
    dl_json j;
    dl_json_begin(&j, fp);
    dl_json_num(&j, "n", 1.25);
    dl_json_end(&j);
    fclose(fp);
    assert_string_equal(js, "{\"n\": 1.25}\n");
}

/* The lab readers (tables, Tracker, phyphox): a '.' file still reads with
 * '.', a decimal-comma file by its own detection, never by the locale. */
static void test_readers_ignore_the_process_locale(void **state)
{
    (void)state;
    if (strcmp(localeconv()->decimal_point, ",") != 0) {
        print_message("no de_DE.UTF-8 (localedef or the locales package missing): skipped\n");
        skip();
    }
    double v;
    assert_int_equal(dl_table_parse_number("1.25E-2", 0, &v), 0);
    assert_true(v == 0.0125);
    assert_int_equal(dl_table_parse_number("1,25E-2", 1, &v), 0);
    assert_true(v == 0.0125);
    assert_int_not_equal(dl_table_parse_number("1,25", 0, &v), 0);

    static const char tracker[] = "mass_A\nt\tx\n0.0\t1.5\n0.1\t2.5\n0.2\t3.5\n";
    dl_obs_opts o;
    dl_obs_opts_default(&o);
    o.length = DL_LEN_MM;
    dl_obs obs;
    dl_err err;
    assert_ok(dl_obs_parse(tracker, strlen(tracker), "t.txt", &o, &obs, &err), err);
    assert_false(obs.decimal_comma);
    assert_true(obs.x_mm[1] == 2.5 && obs.t_s[2] == 0.2);
    dl_obs_free(&obs);
    static const char comma[] = "mass_A\nt;x\n0,0;1,5\n0,1;2,5\n0,2;3,5\n";
    assert_ok(dl_obs_parse(comma, strlen(comma), "c.txt", &o, &obs, &err), err);
    assert_true(obs.decimal_comma);
    assert_true(obs.x_mm[1] == 2.5 && obs.t_s[2] == 0.2);
    dl_obs_free(&obs);

    static const char phyphox[] = "\"Time (s)\",\"Acceleration z (m/s^2)\"\n"
                                  "1.0E-2,9.81\n2.0E-2,9.5\n3.0E-2,10.1\n";
    dl_accel_read_opts ro = {0, 9.81};
    dl_accel_series s;
    assert_ok(dl_accel_parse_csv(phyphox, strlen(phyphox), "p.csv", &ro, &s, &err), err);
    assert_true(s.t[1] == 0.02 && s.a[2][2] == 10.1);
    dl_accel_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_decimal_point_under_a_comma_locale),
        cmocka_unit_test(test_readers_ignore_the_process_locale),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
