/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The lab readers (tables, Tracker, phyphox) under a decimal-comma locale:
 * a '.' file still reads with '.', a decimal-comma file by its own
 * detection, never by the process locale.  The locale is built with
 * localedef into a private LOCPATH, as in test_locale.c. */
#include <locale.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dl_accel.h"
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
        setlocale(LC_ALL, "de_DE.UTF-8");
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    setlocale(LC_ALL, "C");
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    return system(cmd) == 0 ? 0 : -1;
}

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
    dl_observe_opts o;
    dl_observe_opts_default(&o);
    o.length = DL_LEN_MM;
    dl_obs obs;
    dl_err err;
    assert_ok(dl_observe_parse(tracker, strlen(tracker), "t.txt", &o, &obs, &err), err);
    assert_false(obs.decimal_comma);
    assert_true(obs.x_mm[1] == 2.5 && obs.t_s[2] == 0.2);
    dl_obs_free(&obs);
    static const char comma[] = "mass_A\nt;x\n0,0;1,5\n0,1;2,5\n0,2;3,5\n";
    assert_ok(dl_observe_parse(comma, strlen(comma), "c.txt", &o, &obs, &err), err);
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
        cmocka_unit_test(test_readers_ignore_the_process_locale),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
