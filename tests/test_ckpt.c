/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The checkpoint log (dl_ckpt): records come back as written, a reopened
 * log resumes them, a torn or corrupt tail is cut (and only it), another
 * manifest is refused naming the line's key, a second writer is refused. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "dl_ckpt.h"
#include "dl_ensemble.h"

static const char manifest[] = "command = test\nT_max = 80\nstarts = 10\n";

static void record(unsigned char *buf, size_t job, size_t len)
{
    for (size_t k = 0; k < len; k++)
        buf[k] = (unsigned char)(job * 31 + k * 7);
}

static char dir[64], logp[96];

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "/tmp/dl_test_ckpt_XXXXXX");
    if (!mkdtemp(dir))
        return -1;
    strcat(dir, "/ck"); /* created by dl_ckpt_open */
    snprintf(logp, sizeof logp, "%s/jobs.log", dir);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[160];
    dir[strlen(dir) - 3] = '\0';
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd);
}

static long file_size(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0 ? (long)sb.st_size : -1;
}

static void test_roundtrip_resume_torn(void **state)
{
    (void)state;
    dl_ckpt *ck;
    dl_err err;
    unsigned char rec[100], got[100];
    size_t len;
    assert_int_equal(dl_ckpt_open(&ck, dir, manifest, 10, sizeof rec, &err), DL_OK);
    assert_int_equal(dl_ckpt_done(ck), 0);
    /* jobs finish out of order, with different lengths (0 bytes too) */
    const size_t jobs[] = {3, 0, 7, 5}, lens[] = {100, 1, 0, 50};
    for (int k = 0; k < 4; k++) {
        record(rec, jobs[k], lens[k]);
        assert_int_equal(dl_ckpt_put(ck, jobs[k], rec, lens[k], &err), DL_OK);
    }
    /* a job put twice is kept once */
    assert_int_equal(dl_ckpt_put(ck, 3, rec, 10, &err), DL_OK);
    assert_int_equal(dl_ckpt_done(ck), 4);
    /* a second writer is refused while the first holds the log */
    dl_ckpt *other;
    assert_int_equal(dl_ckpt_open(&other, dir, manifest, 10, sizeof rec, &err), DL_EIO);
    assert_non_null(strstr(err.msg, "in use"));
    dl_ckpt_close(ck);
    long whole = file_size(logp);

    /* reopened: the same records */
    assert_int_equal(dl_ckpt_open(&ck, dir, manifest, 10, sizeof rec, &err), DL_OK);
    assert_int_equal(dl_ckpt_resumed(ck), 4);
    for (int k = 0; k < 4; k++) {
        assert_true(dl_ckpt_has(ck, jobs[k]));
        assert_int_equal(dl_ckpt_get(ck, jobs[k], got, &len, &err), DL_OK);
        assert_int_equal(len, lens[k]);
        record(rec, jobs[k], lens[k]);
        assert_memory_equal(got, rec, len);
    }
    assert_false(dl_ckpt_has(ck, 1));
    assert_int_not_equal(dl_ckpt_get(ck, 1, got, &len, &err), DL_OK);
    /* a record too long or a job out of range is refused */
    assert_int_equal(dl_ckpt_put(ck, 10, rec, 1, &err), DL_EINVAL);
    assert_int_equal(dl_ckpt_put(ck, 1, rec, sizeof rec + 1, &err), DL_EINVAL);
    dl_ckpt_close(ck);

    /* a torn last frame (a write cut short) is cut off: the others stay */
    assert_int_equal(truncate(logp, whole - 20), 0);
    assert_int_equal(dl_ckpt_open(&ck, dir, manifest, 10, sizeof rec, &err), DL_OK);
    assert_int_equal(dl_ckpt_resumed(ck), 3);
    assert_false(dl_ckpt_has(ck, 5));
    record(rec, 5, 50);
    assert_int_equal(dl_ckpt_put(ck, 5, rec, 50, &err), DL_OK);
    dl_ckpt_close(ck);
    assert_int_equal(file_size(logp), whole);

    /* a flipped byte in job 0's record: its CRC fails, it and what follows
     * are redone (the log is cut there) */
    FILE *fp = fopen(logp, "r+b");
    assert_non_null(fp);
    fseek(fp, 24 + 100 + 24, SEEK_SET); /* job 3's frame, then job 0's record */
    fputc(0xff ^ (int)(0 * 31), fp);
    fclose(fp);
    assert_int_equal(dl_ckpt_open(&ck, dir, manifest, 10, sizeof rec, &err), DL_OK);
    assert_int_equal(dl_ckpt_resumed(ck), 1);
    assert_true(dl_ckpt_has(ck, 3));
    dl_ckpt_close(ck);
}

static void test_manifest_refused(void **state)
{
    (void)state;
    dl_ckpt *ck;
    dl_err err;
    assert_int_equal(dl_ckpt_open(&ck, dir, manifest, 10, 16, &err), DL_OK);
    dl_ckpt_close(ck);
    assert_int_equal(dl_ckpt_open(&ck, dir, "command = test\nT_max = 100\nstarts = 10\n", 10, 16,
                                  &err),
                     DL_EINVAL);
    assert_null(ck);
    assert_non_null(strstr(err.msg, "line 2 (T_max)"));
    assert_non_null(strstr(err.msg, "'T_max = 80'"));
    assert_non_null(strstr(err.msg, "'T_max = 100'"));
    /* a manifest with a line more is another run too */
    assert_int_equal(dl_ckpt_open(&ck, dir, "command = test\nT_max = 80\nstarts = 10\nx = 1\n",
                                  10, 16, &err),
                     DL_EINVAL);
    assert_non_null(strstr(err.msg, "line 4 (x)"));
    /* a folder that cannot be made */
    assert_int_equal(dl_ckpt_open(&ck, "/proc/no/such/dir", manifest, 10, 16, &err), DL_EIO);
    assert_non_null(strstr(err.msg, "cannot create folder"));
}

/* An ensemble's manifest: the same inputs give the same text; a value its
 * lines spell out changes that line; one they do not (the second model's
 * bath frequency, a middle start) changes only the crc32 line. */
static void test_ensemble_manifest(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_model m[2];
    dl_err err;
    assert_int_equal(dl_model_init(&m[0], &p, &err), DL_OK);
    p.gamma_ratio = 1.04;
    assert_int_equal(dl_model_init(&m[1], &p, &err), DL_OK);
    dl_ens_config c;
    dl_ens_config_default(&c, &m[0].params);
    c.command = "test";
    double x0[5];
    dl_starts_diffusion(x0, 5);
    char *a = dl_ckpt_manifest(&c, m, 2, x0, 5), *b = dl_ckpt_manifest(&c, m, 2, x0, 5);
    assert_non_null(a);
    assert_non_null(b);
    assert_string_equal(a, b);
    assert_non_null(strstr(a, "\ncommand = test\n"));
    assert_non_null(strstr(a, "\nmodel 1 = gamma/gamma_F 1.04\n"));
    free(b);
    /* only the checksum sees these */
    const char *crc = strstr(a, "\ncrc32 = ");
    assert_non_null(crc);
    m[1].params.frequency_hz = 81.0;
    b = dl_ckpt_manifest(&c, m, 2, x0, 5);
    assert_non_null(b);
    assert_memory_equal(a, b, (size_t)(crc - a));
    assert_string_not_equal(a, b);
    free(b);
    m[1].params.frequency_hz = m[0].params.frequency_hz;
    x0[2] += 1e-9;
    b = dl_ckpt_manifest(&c, m, 2, x0, 5);
    assert_memory_equal(a, b, (size_t)(crc - a));
    assert_string_not_equal(a, b);
    free(b);
    x0[2] -= 1e-9;
    /* a line that names it */
    c.T_max = 40.0;
    b = dl_ckpt_manifest(&c, m, 2, x0, 5);
    assert_non_null(strstr(b, "\nT_max = 40\n"));
    free(b);
    free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_roundtrip_resume_torn, setup, teardown),
        cmocka_unit_test_setup_teardown(test_manifest_refused, setup, teardown),
        cmocka_unit_test(test_ensemble_manifest),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
