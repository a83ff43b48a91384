/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Paper mode against the author's own code: tests/model-vectors.txt (a copy
 * of shared/spec/model-vectors.txt) lists, for five starts, the first
 * ordinary impacts of the author's MATLAB code under GNU Octave.  Paper mode
 * must reproduce every row to 1e-6 (the spec's requirement; the file prints
 * 10 decimals, so its own rounding is 5e-11), with no extra or missing
 * impact in between. */
#include <stdlib.h>
#include <string.h>

#include "dl_sim.h"
#include "test_util.h"

#define MAX_ROWS 64
#define TOL 1e-6

typedef struct block {
    double x0, gamma;
    int n;
    double row[MAX_ROWS][4]; /* T, x, vx, vy */
} block;

static int read_blocks(const char *path, block *b, int max)
{
    FILE *fp = fopen(path, "r");
    if (!fp)
        return -1;
    char line[512];
    int nb = -1;
    while (fgets(line, sizeof line, fp)) {
        double x0, g;
        int n;
        if (sscanf(line, "# x0=%lf gamma/gammaF=%lf impacts=%d", &x0, &g, &n) == 3) {
            if (++nb >= max)
                break;
            b[nb].x0 = x0;
            b[nb].gamma = g;
            b[nb].n = 0;
            continue;
        }
        if (line[0] == '#' || nb < 0)
            continue;
        double *r = b[nb].row[b[nb].n];
        if (sscanf(line, "%lf %lf %lf %lf", &r[0], &r[1], &r[2], &r[3]) == 4 && b[nb].n < MAX_ROWS)
            b[nb].n++;
    }
    fclose(fp);
    return nb + 1;
}

static void check_block(const block *b)
{
    dl_params p;
    dl_params_default(&p);
    p.gamma_ratio = b->gamma;
    dl_model m;
    dl_err err;
    assert_ok(dl_model_init(&m, &p, &err), err);
    dl_sim s;
    dl_sim_start(&s, &m, &dl_solver_paper, b->x0, dl_time_make(0.0));
    int i = 0;
    while (i < b->n) {
        dl_event ev;
        assert_ok(dl_sim_next(&s, &ev, &err), err);
        if (ev.kind == DL_EV_SNAP)
            continue;
        const double got[4] = {dl_time_to_double(ev.state.T), ev.state.x, ev.state.vx, ev.state.vy};
        for (int c = 0; c < 4; c++) {
            if (fabs(got[c] - b->row[i][c]) > TOL) {
                print_error("x0 = %g, gamma/gamma_F = %g, impact %d, column %d: got %.10f, "
                            "author's code %.10f (tolerance %g)\n",
                            b->x0, b->gamma, i + 1, c, got[c], b->row[i][c], TOL);
                fail();
            }
        }
        i++;
    }
}

static void test_vectors(void **state)
{
    (void)state;
    block b[8];
    int nb = read_blocks("tests/model-vectors.txt", b, 8);
    assert_int_equal(nb, 5); /* the file lists five starts */
    int rows = 0;
    for (int i = 0; i < nb; i++) {
        assert_true(b[i].n >= 5);
        check_block(&b[i]);
        rows += b[i].n;
    }
    assert_int_equal(rows, 5 + 7 + 12 + 6 + 7);
}

/* The checker itself must be able to fail: a perturbed row is caught. */
static void test_checker_detects_a_wrong_row(void **state)
{
    (void)state;
    block b[8];
    assert_int_equal(read_blocks("tests/model-vectors.txt", b, 8), 5);
    dl_params p;
    dl_params_default(&p);
    p.gamma_ratio = b[0].gamma;
    dl_model m;
    dl_err err;
    assert_ok(dl_model_init(&m, &p, &err), err);
    dl_sim s;
    dl_sim_start(&s, &m, &dl_solver_paper, b[0].x0, dl_time_make(0.0));
    dl_event ev;
    assert_ok(dl_sim_next(&s, &ev, &err), err);
    /* A change of the bath phase by 1e-3 turns moves the first impact by
     * far more than the tolerance. */
    p.phase_pi_s += 1e-3 / (p.frequency_hz * M_PI);
    dl_model m2;
    assert_ok(dl_model_init(&m2, &p, &err), err);
    dl_sim s2;
    dl_sim_start(&s2, &m2, &dl_solver_paper, b[0].x0, dl_time_make(0.0));
    dl_event ev2;
    assert_ok(dl_sim_next(&s2, &ev2, &err), err);
    assert_close(dl_time_to_double(ev.state.T), b[0].row[0][0], TOL);
    assert_true(fabs(ev2.state.vy - b[0].row[0][3]) > TOL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vectors),
        cmocka_unit_test(test_checker_detects_a_wrong_row),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
