/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The shaker's console commands: good lines do what they say, bad lines
 * get a message naming the problem and change nothing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "shaker_analysis.h"
#include "test_util.h"
#include "shk_cmd.h"
#include "shk_core.h"

static shk_ctl ctl;
static shk_console con;

/* level_at_threshold: 0 = not calibrated */
static void setup(double level_at_threshold)
{
    dl_params p;
    dl_params_default(&p);
    p.level_at_threshold = level_at_threshold;
    dl_err err;
    assert_int_equal(shk_ctl_init(&ctl, 48000.0, p.frequency_hz, p.max_level, 2.0, &err), DL_OK);
    shk_console_init(&con, &ctl, &p);
}

typedef struct snap {
    shk_status st;
    double gamma;
    double strobe_level;
} snap;

static void take(snap *s)
{
    memset(s, 0, sizeof *s);
    shk_ctl_status(&ctl, &s->st);
    s->gamma = con.gamma_ratio;
    s->strobe_level = atomic_load(&ctl.strobe_level);
}

static int same(const snap *a, const snap *b)
{
    return a->st.target_level == b->st.target_level && a->st.max_level == b->st.max_level &&
           a->st.frequency_hz == b->st.frequency_hz && a->st.ramp_s == b->st.ramp_s &&
           a->st.strobe == b->st.strobe && a->st.strobe_delta_hz == b->st.strobe_delta_hz &&
           a->st.run == b->st.run && a->st.fault == b->st.fault &&
           a->strobe_level == b->strobe_level &&
           (a->gamma == b->gamma || (isnan(a->gamma) && isnan(b->gamma)));
}

static void test_good_commands(void **state)
{
    (void)state;
    setup(0.2);
    shk_reply r;
    dl_err err;
    assert_int_equal(shk_cmd_exec(&con, "gamma 1.03", &r, &err), DL_OK);
    assert_close_msg(atomic_load(&ctl.target_level), 0.206, 1e-12, "gamma 1.03 -> level");
    assert_close_msg(con.gamma_ratio, 1.03, 0.0, "gamma remembered");
    assert_int_equal(shk_cmd_exec(&con, "  level\t0.1  # comment\r\n", &r, &err), DL_OK);
    assert_close_msg(atomic_load(&ctl.target_level), 0.1, 0.0, "level 0.1");
    assert_close_msg(con.gamma_ratio, 0.5, 1e-12,
                     "level 0.1 is gamma/gamma_F 0.5 at this calibration");
    assert_int_equal(shk_cmd_exec(&con, "frequency 79.5", &r, &err), DL_OK);
    assert_close_msg(atomic_load(&ctl.frequency_hz), 79.5, 0.0, "frequency");
    assert_int_equal(shk_cmd_exec(&con, "ramp 5", &r, &err), DL_OK);
    assert_close_msg(atomic_load(&ctl.ramp_s), 5.0, 0.0, "ramp");
    assert_int_equal(shk_cmd_exec(&con, "strobe half", &r, &err), DL_OK);
    assert_int_equal(atomic_load(&ctl.strobe), SHK_STROBE_HALF);
    assert_int_equal(shk_cmd_exec(&con, "strobe 0.5", &r, &err), DL_OK);
    assert_int_equal(atomic_load(&ctl.strobe), SHK_STROBE_DETUNE);
    assert_int_equal(shk_cmd_exec(&con, "start", &r, &err), DL_OK);
    assert_int_equal(atomic_load(&ctl.run), 1);
    assert_int_equal(shk_cmd_exec(&con, "stop", &r, &err), DL_OK);
    assert_int_equal(atomic_load(&ctl.run), 0);
    assert_int_equal(shk_cmd_exec(&con, "wait 2.5", &r, &err), DL_OK);
    assert_int_equal(r.action, SHK_ACT_WAIT);
    assert_close_msg(r.wait_s, 2.5, 0.0, "wait");
    assert_int_equal(shk_cmd_exec(&con, "status", &r, &err), DL_OK);
    assert_non_null(strstr(r.text, "state idle"));
    assert_int_equal(shk_cmd_exec(&con, "help", &r, &err), DL_OK);
    assert_non_null(r.help);
    assert_non_null(strstr(r.help, "gamma R"));
    assert_int_equal(shk_cmd_exec(&con, "quit", &r, &err), DL_OK);
    assert_int_equal(r.action, SHK_ACT_QUIT);
    assert_int_equal(shk_cmd_exec(&con, "", &r, &err), DL_OK);
    assert_int_equal(r.action, SHK_ACT_NONE);
    con.enter_marks = 1;
    assert_int_equal(shk_cmd_exec(&con, "\n", &r, &err), DL_OK);
    assert_int_equal(r.action, SHK_ACT_MARK);
    assert_int_equal(shk_cmd_exec(&con, "estop", &r, &err), DL_OK);
    assert_int_equal(atomic_load(&ctl.fault), 1);
    assert_int_equal(shk_cmd_exec(&con, "start", &r, &err), DL_EINVAL);
    assert_int_equal(shk_cmd_exec(&con, "reset", &r, &err), DL_OK);
    assert_int_equal(atomic_load(&ctl.fault), 0);
}

static void test_bad_commands(void **state)
{
    (void)state;
    static const struct {
        const char *line;
        const char *msg; /* must appear in the message */
        double calibration; /* level_at_threshold */
    } bad[] = {
        {"gama 1.03", "unknown command 'gama'", 0.2},
        {"gamma", "expected 1 value, got 0 (usage: gamma R)", 0.2},
        {"gamma 1.03 2", "expected 1 value, got 2", 0.2},
        {"gamma 1,03", "'1,03' is not a number", 0.2},
        {"gamma 1.03x", "not a number", 0.2},
        {"gamma 3", "out of range: allowed 0 to 2", 0.2},
        {"gamma 2", "above [shaker] max_level", 0.3},
        {"gamma nan", "not a number", 0.2},
        {"gamma 1.03", "not calibrated", 0},
        {"level -0.1", "out of range: allowed 0 to 0.5", 0.2},
        {"level 0.6", "out of range: allowed 0 to 0.5", 0.2},
        {"level inf", "not a finite number", 0.2},
        {"level 1e999", "too large to be held (overflow", 0.2},
        {"level 1e-320", "too close to 0 to be held (underflow", 0.2},
        {"frequency 0", "out of range: allowed 1 to 1000 Hz", 0.2},
        {"frequency 30000", "out of range", 0.2},
        {"ramp 0.001", "ramp 0.001 s is out of range: allowed 0.05", 0.2},
        {"ramp -5", "out of range", 0.2},
        {"strobe sometimes", "neither off, half nor a detuning", 0.2},
        {"strobe 100", "up to f - 5 = 76 Hz", 0.2},
        {"start now", "expected 0 values, got 1", 0.2},
        {"start", "no drive level set", 0.2},
        {"wait -1", "out of range", 0.2},
        {"a b c d e", "too many values", 0.2},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        setup(bad[i].calibration);
        shk_reply r;
        dl_err err;
        /* a state worth keeping: frequency, ramp and strobe away from defaults */
        assert_int_equal(shk_cmd_exec(&con, "ramp 3", &r, &err), DL_OK);
        assert_int_equal(shk_cmd_exec(&con, "frequency 81", &r, &err), DL_OK);
        assert_int_equal(shk_cmd_exec(&con, "strobe half", &r, &err), DL_OK);
        snap before, after;
        take(&before);
        memset(&err, 0, sizeof err);
        dl_status s = shk_cmd_exec(&con, bad[i].line, &r, &err);
        take(&after);
        if (s != DL_EINVAL || !strstr(err.msg, bad[i].msg) || !same(&before, &after) ||
            r.action != SHK_ACT_NONE) {
            print_error("'%s': status %d, message '%s' (want '%s'), state %s\n", bad[i].line,
                        (int)s, err.msg, bad[i].msg, same(&before, &after) ? "kept" : "CHANGED");
            fail();
        }
    }
    /* strobe on a one-channel output */
    setup(0.2);
    con.channels = 1;
    {
        shk_reply r1;
        dl_err e1;
        assert_int_equal(shk_cmd_exec(&con, "strobe half", &r1, &e1), DL_EINVAL);
        assert_non_null(strstr(e1.msg, "no second channel"));
        assert_int_equal(atomic_load(&ctl.strobe), SHK_STROBE_OFF);
    }
    /* an overlong line */
    setup(0.2);
    char line[400];
    memset(line, 'x', sizeof line - 1);
    line[sizeof line - 1] = '\0';
    shk_reply r;
    dl_err err;
    assert_int_equal(shk_cmd_exec(&con, line, &r, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "line too long"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_good_commands),
        cmocka_unit_test(test_bad_commands),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
