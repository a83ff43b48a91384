/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* A shaker --hold session log read back by compare (dl_compare_session):
 * the measured gamma/gamma_F of the rows held (dl_gamma_band's readings) is
 * the experiment's (their mean), with its spread and the rows left out in
 * the note; the level's open-loop conversion is never taken for it. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include <cmocka.h>

#include "dl_compare.h"
#include "dl_params.h"
#include "test_util.h"

static void write_log(const char *path, int held_rows)
{
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    dl_params p;
    dl_params_default(&p);
    dl_write_header(fp, "shaker session log", &p);
    /* firmware/hold.h's HOLD_LOG_COLUMNS before the event, its
     * HOLD_LOG_TAIL_COLUMNS after it (a phone's h/v; "-" for one axis) */
    fprintf(fp, "t_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,"
                "measured_gamma_over_gammaF,measured_se,measured_g,harmonic2_pct,harmonic3_pct,"
                "hold,sensor,event,h_over_v_pct\n");
    fprintf(fp, "0.1,ramping-up,0.5,0.1,0.2,80,0,0,0,nan,nan,open,wait,\"\",nan\n");
    fprintf(fp, "1.0,running,1.08,0.216,0.216,80,1.03,4e-05,4.42,0.01,0.07,open,wait,"
                "\"gamma 1.047, start\",3.1\n");
    /* held: 1.046, 1.047, 1.048 alternating: mean 1.047, sd ~ 0.00082 */
    for (int i = 0; i < held_rows; i++)
        fprintf(fp, "%.1f,running,1.047,0.2168,0.2168,80,%.3f,4e-05,4.49,0.01,0.07,hold,ok,\"\",-\n",
                1.1 + 0.1 * i, 1.046 + 0.001 * (i % 3));
    /* then a sensor fault: the rows go on every 0.1 s */
    double t = 1.1 + 0.1 * held_rows;
    fprintf(fp, "%.1f,running,1.047,0.2168,0.2168,80,0,0,0,nan,nan,frozen,silent,\"\",nan\n", t);
    fprintf(fp, "%.1f,running,1.047,0.2168,0.2168,80,0,0,0,nan,nan,frozen,silent,\"\",nan\n", t + 0.1);
    fprintf(fp, "%.1f,ramping-down,0.9,0.1,0.2168,80,0,0,0,nan,nan,down,silent,\"\",nan\n", t + 0.2);
    fclose(fp);
}

static void test_hold_session(void **state)
{
    (void)state;
    char path[] = "/tmp/droplab-hold-session-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    write_log(path, 30);
    dl_params q;
    dl_params_default(&q);
    char note[1024];
    dl_err err;
    assert_ok(dl_compare_session(path, &q, note, sizeof note, &err), err);
    /* the readings (dl_gamma_band): the held rows but the first 5, within a
     * 0.5 s window of closing; i = 5..29 gives 8 x 1.046, 8 x 1.047, 9 x 1.048 */
    assert_close(q.gamma_ratio, (8 * 1.046 + 8 * 1.047 + 9 * 1.048) / 25, 1e-12);
    assert_contains(note, "measured gamma/gamma_F 1.04704 +/- ");
    assert_contains(note, "25 readings");
    /* the settling rows, the two frozen ones and the open-loop row (at 1.08) */
    assert_contains(note, "left out: 5 settling");
    assert_contains(note, "2 frozen or down on a sensor fault, 1 at an earlier target");
    /* no row held: the running rows' set gamma, as for an open-loop log */
    write_log(path, 0);
    dl_params_default(&q);
    assert_ok(dl_compare_session(path, &q, note, sizeof note, &err), err);
    assert_close(q.gamma_ratio, 1.047, 1e-12);
    assert_contains(note, "changed during the session");
    unlink(path);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hold_session),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
