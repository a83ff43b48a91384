/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The one JSON writer: separators at every depth, escapes, non-finite
 * numbers as null, exact numbers that read back to the same double. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dl_json.h"
#include "test_util.h"

static char *written(void (*fill)(dl_json *))
{
    static char buf[4096];
    FILE *fp = fmemopen(buf, sizeof buf, "w");
    assert_non_null(fp);
    dl_json j;
    dl_json_begin(&j, fp);
    fill(&j);
    dl_json_end(&j);
    fclose(fp);
    return buf;
}

static void nested(dl_json *j)
{
    dl_json_str(j, "a", "x");
    dl_json_array_begin(j, "rows");
    for (int i = 0; i < 2; i++) {
        dl_json_object_begin(j, NULL);
        dl_json_int(j, "i", i);
        dl_json_bool(j, "odd", i & 1);
        dl_json_object_end(j);
    }
    dl_json_array_end(j);
    dl_json_object_begin(j, "o");
    dl_json_num(j, "nan", NAN);
    dl_json_num(j, "inf", INFINITY);
    dl_json_object_end(j);
    dl_json_num(j, "last", 0.5);
}

static void test_structure(void **state)
{
    (void)state;
    assert_string_equal(written(nested),
                        "{\"a\": \"x\", \"rows\": [{\"i\": 0, \"odd\": false}, "
                        "{\"i\": 1, \"odd\": true}], \"o\": {\"nan\": null, \"inf\": null}, "
                        "\"last\": 0.5}\n");
}

static void escapes(dl_json *j) { dl_json_str(j, "s", "q\"b\\n\nt\tc\x01"); }

static void test_escapes(void **state)
{
    (void)state;
    assert_string_equal(written(escapes), "{\"s\": \"q\\\"b\\\\n\\nt\\tc\\u0001\"}\n");
}

static void numbers(dl_json *j)
{
    dl_json_num(j, "n", 1.25);
    dl_json_exact(j, "e", 0.1 + 0.2);
}

/* (the same under a decimal-comma locale: test_locale.c) */
static void test_numbers(void **state)
{
    (void)state;
    char *s = written(numbers);
    assert_contains(s, "\"n\": 1.25");
    const char *e = strstr(s, "\"e\": ");
    assert_non_null(e);
    assert_true(strtod(e + 5, NULL) == 0.1 + 0.2); /* exact: reads back bit for bit */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_structure),
        cmocka_unit_test(test_escapes),
        cmocka_unit_test(test_numbers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
