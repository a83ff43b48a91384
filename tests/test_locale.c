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

#include "dl_io.h"
#include "dl_lab.h"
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
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_decimal_point_under_a_comma_locale),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
