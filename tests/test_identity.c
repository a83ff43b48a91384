/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Bit identity across refactors: hashes of every event of the conformance
 * starts (each physics on each solver able to compute it) and of a 300-start
 * ensemble's statistics, against the values the code gave before the
 * architecture restructure (commit 83d4284, recorded by running this test
 * there with DL_IDENTITY_PRINT=1).  A refactor that changes one bit of one
 * event fails here; a change meant to alter the numbers updates the table and
 * says why in its commit.  Equality is exact on purpose: the build pins
 * -ffp-contract=off and no fast-math, so the same code gives the same bits. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "dl_ensemble.h"
#include "dl_sim.h"
#include "test_util.h"

static uint64_t fnv(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
    return h;
}

static uint64_t fnv_d(uint64_t h, double v)
{
    return fnv(h, &v, sizeof v);
}

static uint64_t hash_launch(uint64_t h, const dl_launch *s)
{
    h = fnv(h, &s->T.whole, sizeof s->T.whole);
    h = fnv_d(h, s->T.frac);
    h = fnv_d(h, s->x);
    h = fnv_d(h, s->y);
    h = fnv_d(h, s->vx);
    return fnv_d(h, s->vy);
}

/* The five starts of tests/model-vectors.txt. */
static const double starts[] = {0.10, 0.25, 0.37, 0.50, 0.80};

typedef struct variant {
    const char *name;
    const dl_solver *solver;
    dl_shadow_kind shadowing;
    int classic_law;
    double drag_scale; /* 0: off; else m.drag = dl_drag_rate * scale */
    double T_max;
    uint64_t expect;
} variant;

static uint64_t hash_trajectories(const variant *v, long *events)
{
    dl_params p;
    dl_params_default(&p);
    dl_model m;
    dl_err err;
    uint64_t h = 1469598103934665603ull;
    *events = 0;
    for (size_t k = 0; k < sizeof starts / sizeof starts[0]; k++) {
        assert_ok(dl_model_init(&m, &p, &err), err);
        m.shadowing = v->shadowing;
        if (v->classic_law)
            m.law = &dl_law_classic;
        if (v->drag_scale > 0.0)
            m.drag = dl_drag_rate(&p) * v->drag_scale;
        dl_sim s;
        dl_event ev;
        dl_sim_start(&s, &m, v->solver, starts[k], dl_time_make(0.0));
        while (dl_time_to_double(s.cur.T) < v->T_max) {
            assert_ok(dl_sim_next(&s, &ev, &err), err);
            h = fnv(h, &ev.kind, sizeof ev.kind);
            h = hash_launch(h, &ev.state);
            h = fnv_d(h, ev.t_flight);
            h = fnv_d(h, ev.We);
            h = fnv_d(h, ev.C_N);
            h = fnv_d(h, ev.C_T);
            h = fnv(h, &ev.shadow_start, sizeof ev.shadow_start);
            (*events)++;
        }
        h = fnv(h, &s.impacts, sizeof s.impacts);
        h = fnv(h, &s.snaps, sizeof s.snaps);
    }
    return h;
}

static int print_mode(void)
{
    const char *e = getenv("DL_IDENTITY_PRINT");
    return e && *e == '1';
}

static void check(const char *what, uint64_t got, uint64_t expect, long n)
{
    if (print_mode())
        print_message("%-28s 0x%016llxull  (%ld)\n", what, (unsigned long long)got, n);
    else if (got != expect)
        fail_msg("%s: hash 0x%016llx, expected 0x%016llx (%ld items): the numbers changed",
                 what, (unsigned long long)got, (unsigned long long)expect, n);
}

static void test_events(void **state)
{
    (void)state;
    /* Each physics on each solver that computes it (docs/solvers.md): the
     * paper's steps, the converged model, sticking, moving while
     * shadowing, the classic law, drag. */
    const variant vs[] = {
        {"paper, stepped", &dl_solver_paper, DL_SHADOW_PAPER, 0, 0.0, 40.0, 0x1522cc03933b704cull},
        {"paper, exact (converged)", &dl_solver_certified, DL_SHADOW_PAPER, 0, 0.0, 40.0,
         0x2c99b88ca5ee7406ull},
        {"stick, exact", &dl_solver_certified, DL_SHADOW_STICK, 0, 0.0, 40.0,
         0x471d0d96c05285f0ull},
        {"moving, stepped", &dl_solver_paper, DL_SHADOW_MOVING, 0, 0.0, 40.0,
         0x159d46642ae40846ull},
        {"classic law, stepped", &dl_solver_paper, DL_SHADOW_PAPER, 1, 0.0, 40.0,
         0x1e5818d1e9b232faull},
        {"drag, stepped", &dl_solver_paper, DL_SHADOW_PAPER, 0, 1.0, 40.0,
         0x687cb4b89ff7303eull},
    };
    for (size_t i = 0; i < sizeof vs / sizeof vs[0]; i++) {
        long n;
        uint64_t h = hash_trajectories(&vs[i], &n);
        check(vs[i].name, h, vs[i].expect, n);
    }
}

static uint64_t hash_result(const dl_ens_result *r)
{
    uint64_t h = 1469598103934665603ull;
    h = fnv(h, &r->impacts, sizeof r->impacts);
    h = fnv(h, &r->snaps, sizeof r->snaps);
    h = fnv(h, &r->vel_zeros, sizeof r->vel_zeros);
    h = fnv(h, &r->vel, sizeof r->vel);
    for (size_t i = 0; i < r->n_starts; i++)
        h = fnv(h, &r->vel_start[i], sizeof r->vel_start[i]);
    for (size_t b = 0; b < gsl_histogram_bins(r->hist); b++)
        h = fnv_d(h, gsl_histogram_get(r->hist, b));
    h = fnv(h, r->diff.paper, r->diff.K * sizeof *r->diff.paper);
    h = fnv(h, r->diff.code_sum2, r->diff.K * sizeof *r->diff.code_sum2);
    h = fnv(h, r->tail_disp, r->n_starts * r->tail * sizeof *r->tail_disp);
    return h;
}

static void test_ensemble(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_model m;
    dl_err err;
    assert_ok(dl_model_init(&m, &p, &err), err);
    enum { N = 300 };
    double x0[N];
    dl_starts_histogram(x0, N);
    const dl_solver *solvers[] = {&dl_solver_paper, &dl_solver_certified};
    const char *names[] = {"ensemble, paper", "ensemble, converged"};
    const uint64_t expect[] = {0x21ef3f05cbc36d2full, 0x52711897deb470e7ull};
    for (int k = 0; k < 2; k++) {
        dl_ens_config c;
        dl_ens_config_default(&c, &p);
        c.solver = solvers[k];
        c.T_max = 20.0;
        c.velocities = 1;
        c.disp_dT = 1.0;
        dl_ens_config_sampling(&c, c.solver, &m);
        dl_ens_result r;
        assert_ok(dl_ens_run(&c, &m, 1, x0, N, &r, &err), err);
        check(names[k], hash_result(&r), expect[k], (long)r.impacts);
        dl_ens_result_free(&r);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_events),
        cmocka_unit_test(test_ensemble),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
