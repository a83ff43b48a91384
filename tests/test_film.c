/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* dl_film (animate's run and timing): interpolation exact on straight
 * flights and held at the ends, time stamps on the frame grid or within
 * half the jitter of it and always increasing, the shutter's positions
 * centred on the frame, and the filmed run equal to the sampled model; the
 * one sampling loop under it (dl_sim_follow) resumed after a budget. */
#include "solver_util.h"

#include <stdlib.h>
#include <string.h>

#include "dl_film.h"
#include "dl_sampler.h"

static void test_at_interpolates_and_holds(void **state)
{
    (void)state;
    double x[4] = {0.0, 1.0, 3.0, 6.0};
    dl_film f = {.x = x, .n = 4, .cap = 4, .dt_s = 0.5};
    /* linear between samples: exact in binary for these quarters */
    assert_true(dl_film_at(&f, 0.25) == 0.5);
    assert_true(dl_film_at(&f, 0.75) == 2.0);
    assert_true(dl_film_at(&f, 1.0) == 3.0);
    assert_true(dl_film_at(&f, -1.0) == 0.0);
    assert_true(dl_film_at(&f, 99.0) == 6.0);
}

static void test_frame_pts(void **state)
{
    (void)state;
    unsigned long long js = 1;
    /* no jitter: k / fps exactly in a 1/240 s time base */
    for (long k = 0; k < 50; k++)
        assert_int_equal(dl_film_frame_pts(k, 30.0, 0.0, &js, 1, 240), 8 * k);
    /* jitter 0.9 frames: within 0.45 frames (+ the rounding to 1/90000 s)
     * of the grid, so still strictly increasing */
    js = 0x2545F4914F6CDD1Dull;
    int64_t prev = -1;
    for (long k = 0; k < 2000; k++) {
        int64_t p = dl_film_frame_pts(k, 30.0, 0.9, &js, 1, 90000);
        assert_true(p > prev);
        assert_true(llabs(p - 3000 * k) <= 1350 + 1);
        prev = p;
    }
}

static void test_exposure(void **state)
{
    (void)state;
    double x[3] = {0.0, 10.0, 20.0}; /* 10 wavelengths a second: a straight flight */
    dl_film f = {.x = x, .n = 3, .cap = 3, .dt_s = 1.0};
    double s[DL_FILM_SUBFRAMES];
    assert_int_equal(dl_film_exposure(&f, 1.0, 0.0, 10.0, 2.0, s), 1);
    assert_true(s[0] == 20.0);
    assert_int_equal(dl_film_exposure(&f, 1.0, 0.5, 10.0, 2.0, s), DL_FILM_SUBFRAMES);
    /* open 0.05 s, centred on 1 s: from 19.5 to 20.5 mm, mean 20 */
    double mean = 0;
    for (int i = 0; i < DL_FILM_SUBFRAMES; i++) {
        assert_true(s[i] > 19.5 - 1e-12 && s[i] < 20.5 + 1e-12);
        mean += s[i] / DL_FILM_SUBFRAMES;
    }
    assert_true(fabs(mean - 20.0) < 1e-12);
}

typedef struct sampled {
    double x[64];
    long n;
} sampled;

static void keep(void *user, long k, dl_time T, double x)
{
    (void)T;
    sampled *s = user;
    if (k < 64) {
        s->x[k] = x;
        s->n = k + 1;
    }
}

/* The film is the sampled run at 4 kHz from T = 0, no more and no less. */
static void test_run_is_the_sampled_model(void **state)
{
    (void)state;
    dl_model m = model_at(1.047);
    const dl_solver *solver = dl_solver_find("paper");
    assert_non_null(solver);
    dl_err err;
    dl_film f;
    const double t_end = 60.0 / DL_FILM_RATE_HZ;
    assert_int_equal(dl_film_run(&f, &m, solver, 0.37, t_end, NULL, NULL, &err), DL_OK);
    dl_sim s;
    dl_sim_start(&s, &m, solver, 0.37, dl_time_make(0));
    dl_sampler smp;
    dl_sampler_init(&smp, dl_time_make(0), dl_s_to_T(&m.params, 1.0 / DL_FILM_RATE_HZ), &s.cur);
    sampled want = {{0}, 0};
    assert_int_equal(dl_sim_run_sampled(&s, dl_time_make(dl_s_to_T(&m.params, t_end)), &smp, keep,
                                        &want, NULL, NULL, &err),
                     DL_OK);
    assert_int_equal(f.n, want.n);
    for (long k = 0; k < f.n; k++)
        assert_true(f.x[k] == want.x[k]);
    assert_true(f.x[0] == 0.37);
    dl_film_free(&f);
    assert_null(f.x);
    /* a duration that is not one */
    assert_int_equal(dl_film_run(&f, &m, solver, 0.37, -1.0, NULL, NULL, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "-1 s"));
    assert_int_equal(dl_film_run(&f, &m, solver, 0.37, NAN, NULL, NULL, &err), DL_EINVAL);
}

typedef struct counted {
    long events;
    double T[8192];
} counted;

static void count_event(void *user, const dl_sim *s, const dl_event *ev)
{
    (void)s;
    counted *c = user;
    if (c->events < 8192)
        c->T[c->events] = dl_time_to_double(ev->state.T);
    c->events++;
}

/* dl_sim_follow: a budget stops it after that many events, the event
 * ahead kept, and going on from there meets the same events at the same
 * times as one call without a budget (the live page's ticks). */
static void test_follow_budget_resumes(void **state)
{
    (void)state;
    dl_model m = model_at(1.047);
    const dl_solver *solver = dl_solver_find("paper");
    dl_err err;
    const dl_time T_to = dl_time_make(3.0);
    dl_sim a, b;
    dl_event na, nb;
    static counted ca, cb;
    dl_sim_start(&a, &m, solver, 0.37, dl_time_make(0));
    assert_int_equal(dl_sim_next(&a, &na, &err), DL_OK);
    assert_int_equal(dl_sim_follow(&a, &na, T_to, 1, NULL, NULL, NULL, NULL, count_event, &ca, &err),
                     DL_OK);
    if (!(ca.events > 4 && ca.events <= 8192))
        fail_msg("%ld events to T = 3", ca.events);
    assert_true(dl_time_cmp(na.state.T, T_to) > 0); /* the event ahead is past the end */
    dl_sim_start(&b, &m, solver, 0.37, dl_time_make(0));
    assert_int_equal(dl_sim_next(&b, &nb, &err), DL_OK);
    long budget = 3;
    assert_int_equal(dl_sim_follow(&b, &nb, T_to, 1, &budget, NULL, NULL, NULL, count_event, &cb, &err),
                     DL_OK);
    assert_int_equal(cb.events, 3);
    assert_int_equal(budget, 0);
    assert_true(dl_time_to_double(nb.state.T) == ca.T[3]); /* the fourth, kept ahead */
    while (dl_time_cmp(nb.state.T, T_to) <= 0) {
        budget = 2;
        assert_int_equal(dl_sim_follow(&b, &nb, T_to, 1, &budget, NULL, NULL, NULL, count_event,
                                       &cb, &err),
                         DL_OK);
    }
    assert_int_equal(cb.events, ca.events);
    for (long k = 0; k < ca.events; k++)
        assert_true(cb.T[k] == ca.T[k]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_at_interpolates_and_holds),
        cmocka_unit_test(test_frame_pts),
        cmocka_unit_test(test_exposure),
        cmocka_unit_test(test_run_is_the_sampled_model),
        cmocka_unit_test(test_follow_budget_resumes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
