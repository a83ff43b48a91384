/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Scene reduction: exact reductions equal the full model; variants. */
#include <stdlib.h>
#include <string.h>

#include "dl_plan.h"
#include "dl_scene_run.h"
#include "dl_sim.h"
#include "test_util.h"

static dl_model model_from(const dl_scene *sc, dl_plan *plan)
{
    dl_err err;
    dl_model m;
    if (dl_plan_compile(sc, plan, &err) != DL_OK || dl_model_init(&m, &sc->params, &err) != DL_OK) {
        print_error("%s\n", err.msg);
        fail();
    }
    dl_plan_apply(plan, &m);
    return m;
}

/* A flat bath skips the wave: the same events as a wave of amplitude
 * 1e-300 evaluated in full (its terms are below every rounding). */
static void test_flat_bath_reduction_is_exact(void **state)
{
    (void)state;
    dl_scene sc;
    dl_err err;
    assert_ok(dl_scene_load_string(dl_scene_builtin("bouncing-ball")->text, "b", &sc, &err), err);
    sc.law = DL_LAW_PAPER; /* the paper law is all this branch has */
    sc.shadowing = DL_SHADOW_PAPER; /* and the paper solver the paper's shadowing */
    sc.restitution_normal = sc.restitution_tangential = -1.0;
    dl_plan plan;
    dl_model flat = model_from(&sc, &plan);
    assert_int_equal(plan.wave, 0);
    assert_int_equal(plan.horizontal, 0);
    dl_model full = flat;
    full.A = 1e-300;
    dl_sim a, b;
    dl_sim_start(&a, &flat, &dl_solver_paper, 0.3, dl_time_make(0.0));
    dl_sim_start(&b, &full, &dl_solver_paper, 0.3, dl_time_make(0.0));
    for (int i = 0; i < 500; i++) {
        dl_event ea, eb;
        assert_ok(dl_sim_next(&a, &ea, &err), err);
        assert_ok(dl_sim_next(&b, &eb, &err), err);
        assert_int_equal(ea.kind, eb.kind);
        assert_true(ea.state.T.whole == eb.state.T.whole && ea.state.T.frac == eb.state.T.frac);
        assert_true(ea.state.vy == eb.state.vy);
        assert_true(ea.state.x == 0.3 && ea.state.vx == 0.0); /* no sideways motion */
    }
}

/* Moving while shadowing: each snap moves x by v_x dt (paper: frozen). */
static void test_moving_shadow_variant(void **state)
{
    (void)state;
    dl_scene sc;
    dl_scene_default(&sc);
    sc.shadowing = DL_SHADOW_MOVING;
    sc.outputs = DL_OUT_DIFFUSION;
    dl_plan plan;
    dl_model m = model_from(&sc, &plan);
    assert_int_equal(m.shadowing, DL_SHADOW_MOVING);
    dl_sim s;
    dl_sim_start(&s, &m, &dl_solver_paper, 0.25, dl_time_make(0.0));
    dl_event ev, prev;
    dl_err err;
    memset(&prev, 0, sizeof prev);
    int snaps = 0;
    for (int i = 0; i < 5000; i++) {
        assert_ok(dl_sim_next(&s, &ev, &err), err);
        if (ev.kind == DL_EV_SNAP) {
            assert_close(ev.state.x, prev.state.x + prev.state.vx * m.params.dt_TF, 1e-15);
            snaps += prev.state.vx != 0.0;
        }
        prev = ev;
    }
    assert_true(snaps > 100);
}

/* The ring: the bath has period one wavelength, so a start one whole ring
 * further round gives the same events (to the rounding of x + N). */
static void test_ring_is_periodic(void **state)
{
    (void)state;
    dl_scene sc;
    dl_err err;
    assert_ok(dl_scene_load_string(dl_scene_builtin("ring")->text, "r", &sc, &err), err);
    dl_plan plan;
    dl_model m = model_from(&sc, &plan);
    assert_true(plan.ring_wavelengths == 88.0);
    dl_sim a, b;
    dl_sim_start(&a, &m, &dl_solver_paper, 0.37, dl_time_make(0.0));
    dl_sim_start(&b, &m, &dl_solver_paper, 0.37 + 88.0, dl_time_make(0.0));
    for (int i = 0; i < 40; i++) {
        dl_event ea, eb;
        assert_ok(dl_sim_next(&a, &ea, &err), err);
        assert_ok(dl_sim_next(&b, &eb, &err), err);
        assert_int_equal(ea.kind, eb.kind);
        /* x + 88 carries ~1.4e-14 of rounding; early events amplify it
         * little (chaos needs tens of impacts to grow it) */
        assert_close(eb.state.x - 88.0, ea.state.x, 1e-9);
        assert_close(dl_time_diff(eb.state.T, ea.state.T), 0.0, 1e-9);
    }
}

static void test_plan_records_only_what_outputs_need(void **state)
{
    (void)state;
    dl_scene sc;
    dl_err err;
    dl_plan plan;
    assert_ok(dl_scene_load_string(dl_scene_builtin("diffusion")->text, "d", &sc, &err), err);
    assert_ok(dl_plan_compile(&sc, &plan, &err), err);
    assert_true(plan.displacements && !plan.samples && !plan.paths && !plan.residence);
    assert_ok(dl_scene_load_string(dl_scene_builtin("histogram")->text, "h", &sc, &err), err);
    assert_ok(dl_plan_compile(&sc, &plan, &err), err);
    assert_true(plan.samples && !plan.displacements && !plan.paths);
    assert_true(plan.sample_rate_hz == 30.0);
    sc.outputs = 0;
    assert_int_equal(dl_plan_compile(&sc, &plan, &err), DL_EINVAL);
    assert_contains(err.msg, "no output");
}

/* A sweep whose scene gamma is below threshold still has its wave at the
 * gammas above it: the plan looks at every gamma the run reaches, and each
 * model's own wave is its gamma's (dl_scene_models). */
static void test_sweep_keeps_the_wave_above_threshold(void **state)
{
    (void)state;
    dl_scene sc;
    dl_err err;
    assert_ok(dl_scene_load_string("[scene]\nname = s\n[bath]\ngamma_ratio = 0.9\n"
                                   "[ensemble]\nstarts = 2\nx0_step = 0.5\nT_max = 5\n"
                                   "sweep = 0.95:1.05:0.05\n[outputs]\nstatistics = sweep\n",
                                   "s.ini", &sc, &err),
              err);
    dl_plan plan;
    assert_ok(dl_plan_compile(&sc, &plan, &err), err);
    assert_int_equal(plan.wave, 1);
    dl_model *m;
    double *g;
    size_t n;
    assert_ok(dl_scene_models(&sc, &plan, &m, &g, &n, &err), err);
    assert_int_equal(n, 3);
    assert_true(m[0].A == 0.0 && m[1].A == 0.0); /* 0.95 and 1.00: no wave */
    assert_true(m[2].A > 0.0 && g[2] == 0.95 + 2 * 0.05);
    free(m);
    free(g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_flat_bath_reduction_is_exact),
        cmocka_unit_test(test_moving_shadow_variant),
        cmocka_unit_test(test_ring_is_periodic),
        cmocka_unit_test(test_plan_records_only_what_outputs_need),
        cmocka_unit_test(test_sweep_keeps_the_wave_above_threshold),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
