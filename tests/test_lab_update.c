/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* dl_lab_update: one key rewritten in place, everything else kept, bad
 * values refused with the file untouched. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "dl_lab.h"

static char dir[] = "/tmp/droplab-labupd-XXXXXX";
static char path[256];

static void put(const char *text)
{
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    fputs(text, fp);
    fclose(fp);
}

static char *get(void)
{
    static char buf[4096];
    FILE *fp = fopen(path, "r");
    assert_non_null(fp);
    size_t n = fread(buf, 1, sizeof buf - 1, fp);
    fclose(fp);
    buf[n] = '\0';
    return buf;
}

static void expect(const char *before, const char *section, const char *key,
                   const char *value, const char *after)
{
    put(before);
    dl_err err;
    dl_status s = dl_lab_update(path, section, key, value, &err);
    if (s != DL_OK) {
        print_error("update failed: %s\n", err.msg);
        fail();
    }
    const char *got = get();
    if (strcmp(got, after) != 0) {
        print_error("before:\n%s\nexpected:\n%s\ngot:\n%s\n", before, after, got);
        fail();
    }
    /* and it loads, with the value set */
    dl_params p;
    dl_params_default(&p);
    assert_int_equal(dl_lab_load(path, &p, &err), DL_OK);
    const dl_field *f = dl_field_find(section, key);
    assert_non_null(f);
    assert_true(dl_field_get(&p, f) == strtod(value, NULL));
}

static void test_replace_add(void **state)
{
    (void)state;
    /* replaced in place, comments and other lines kept */
    expect("; my bath\n[bath]\ngamma_ratio = 1.03 ; classroom\n\n[shaker]\n# measured\n"
           "level_at_threshold = 0.1\nmax_level = 0.4\n",
           "shaker", "level_at_threshold", "0.215",
           "; my bath\n[bath]\ngamma_ratio = 1.03 ; classroom\n\n[shaker]\n# measured\n"
           "level_at_threshold = 0.215\nmax_level = 0.4\n");
    /* the ':' separator and odd spacing are recognised */
    expect("[shaker]\n  level_at_threshold:0.1\n", "shaker", "level_at_threshold", "0.3",
           "[shaker]\nlevel_at_threshold = 0.3\n");
    /* an inline comment survives */
    expect("[shaker]\nlevel_at_threshold = 0.1 ; old\n", "shaker", "level_at_threshold", "0.2",
           "[shaker]\nlevel_at_threshold = 0.2 ; old\n");
    /* same key in another section untouched (max_level is only in [shaker],
     * so use a key that would be wrong elsewhere: inserted in its section) */
    expect("[shaker]\nmax_level = 0.4\n\n[bath]\ngamma_ratio = 1.1\n", "shaker",
           "level_at_threshold", "0.2",
           "[shaker]\nmax_level = 0.4\nlevel_at_threshold = 0.2\n\n[bath]\ngamma_ratio = 1.1\n");
    /* absent section: appended */
    expect("[bath]\ngamma_ratio = 1.1", "shaker", "level_at_threshold", "0.2",
           "[bath]\ngamma_ratio = 1.1\n\n[shaker]\nlevel_at_threshold = 0.2\n");
    /* empty file */
    expect("", "shaker", "level_at_threshold", "0.2", "[shaker]\nlevel_at_threshold = 0.2\n");
    /* missing file: created */
    unlink(path);
    dl_err err;
    assert_int_equal(dl_lab_update(path, "shaker", "level_at_threshold", "0.25", &err), DL_OK);
    assert_string_equal(get(), "[shaker]\nlevel_at_threshold = 0.25\n");
}

static void test_refused(void **state)
{
    (void)state;
    const char *orig = "[shaker]\nlevel_at_threshold = 0.1\nmax_level = 0.4\n";
    static const struct {
        const char *section, *key, *value, *msg;
    } bad[] = {
        {"shaker", "level_at_threshold", "0.95", "out of range: allowed 0 to 0.9"},
        {"shaker", "level_at_threshold", "0,2", "not a number"},
        {"shaker", "level_at_treshold", "0.2", "unknown key"},
        {"bath", "level_at_threshold", "0.2", "it belongs in [shaker]"},
        {"shaker", "max_level", "-1", "out of range"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        put(orig);
        dl_err err;
        memset(&err, 0, sizeof err);
        dl_status s = dl_lab_update(path, bad[i].section, bad[i].key, bad[i].value, &err);
        if (s != DL_EINVAL || !strstr(err.msg, bad[i].msg) || !strstr(err.msg, path)) {
            print_error("%s.%s = %s: status %d, message '%s'\n", bad[i].section, bad[i].key,
                        bad[i].value, (int)s, err.msg);
            fail();
        }
        assert_string_equal(get(), orig);
    }
    /* a file that does not load stays as it was */
    put("[shaker]\nnot an ini line\n");
    dl_err err;
    assert_int_not_equal(dl_lab_update(path, "shaker", "max_level", "0.3", &err), DL_OK);
    assert_string_equal(get(), "[shaker]\nnot an ini line\n");
}

static void put_bytes(const char *bytes, size_t n)
{
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(bytes, 1, n, fp), n);
    fclose(fp);
}

/* Issue 16, fault 4: a NUL hid the rest of the file from the validation
 * (dl_lab_load_string stops at it) while the file reader went past it: the
 * update reported success and wrote a file that does not load.  Now the
 * updater and the loader both refuse a NUL, naming the line. */
static void test_nul_refused(void **state)
{
    (void)state;
    static const char bytes[] = "\0\nwobble = 3\n";
    put_bytes(bytes, sizeof bytes - 1);
    dl_err err;
    memset(&err, 0, sizeof err);
    assert_int_equal(dl_lab_update(path, "shaker", "max_level", "0.3", &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "NUL"));
    assert_non_null(strstr(err.msg, ":1:"));
    dl_params p;
    dl_params_default(&p);
    assert_int_not_equal(dl_lab_load(path, &p, &err), DL_OK);
    assert_non_null(strstr(err.msg, "NUL"));
    /* the file is as it was */
    FILE *fp = fopen(path, "rb");
    char back[64];
    size_t n = fread(back, 1, sizeof back, fp);
    fclose(fp);
    assert_int_equal(n, sizeof bytes - 1);
    assert_memory_equal(back, bytes, n);
}

/* Issue 16, fault 5: the rest of a line after a NUL was dropped
 * ("gamma_ratio = 1.0<NUL>47" read as 1.0). */
static void test_nul_in_line(void **state)
{
    (void)state;
    static const char bytes[] = "[bath]\ngamma_ratio = 1.0\0" "47\n";
    put_bytes(bytes, sizeof bytes - 1);
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    memset(&err, 0, sizeof err);
    assert_int_equal(dl_lab_load(path, &p, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, ":2:"));
    assert_non_null(strstr(err.msg, "NUL"));
}

/* Issue 16, fault 11: the loader and the updater agree on a section name
 * written with spaces inside its brackets. */
static void test_section_spaces(void **state)
{
    (void)state;
    put("[ shaker ]\nmax_level = 0.4\n");
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    if (dl_lab_load(path, &p, &err) != DL_OK) {
        print_error("%s\n", err.msg);
        fail();
    }
    assert_true(p.max_level == 0.4);
    expect("[ shaker]\nmax_level = 0.4\n", "shaker", "level_at_threshold", "0.2",
           "[ shaker]\nmax_level = 0.4\nlevel_at_threshold = 0.2\n");
    expect("[\tshaker ]\nmax_level = 0.4\n", "shaker", "max_level", "0.3",
           "[\tshaker ]\nmax_level = 0.3\n");
}

static int setup(void **state)
{
    (void)state;
    if (!mkdtemp(dir))
        return -1;
    snprintf(path, sizeof path, "%s/lab.ini", dir);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    unlink(path);
    return rmdir(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_replace_add),
        cmocka_unit_test(test_refused),
        cmocka_unit_test(test_nul_refused),
        cmocka_unit_test(test_nul_in_line),
        cmocka_unit_test(test_section_spaces),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
