/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Paper mode against the author's own code: tests/model-vectors.txt (a copy
 * of shared/spec/model-vectors.txt) lists, for five starts, the first
 * ordinary impacts of the author's MATLAB code under GNU Octave.  Paper mode
 * must reproduce every row to 1e-6 (the spec's requirement; the file prints
 * 10 decimals, so its own rounding is 5e-11), with no extra or missing
 * impact in between. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "dl_sim.h"
#include "test_util.h"

#define MAX_ROWS 64
#define TOL 1e-6
#define VECTORS "tests/model-vectors.txt"
/* The runs were "cut near T = 3": the header counts are those of a loop
 * that goes on while the current launch time (after an impact or a
 * shadowing snap) is below 3, i.e. every impact whose flight began before
 * T = 3.  The x0 = 0.37 block's header counts 13 impacts but lists 12 rows:
 * its 13th (T = 3.68, launched at T < 3) is missing from the file, and the
 * count check below confirms it took place. */
#define CUT_T 3.0

typedef struct block {
    double x0, gamma;
    int header_n; /* impacts=N of the block's header */
    int n;        /* rows listed */
    double row[MAX_ROWS][4]; /* T, x, vx, vy */
} block;

static int read_blocks(const char *path, block *b, int max)
{
    FILE *fp = fopen(path, "r");
    if (!fp) {
        print_error("%s: %s (run from the repository root)\n", path, strerror(errno));
        return -1;
    }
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
            b[nb].header_n = n;
            b[nb].n = 0;
            continue;
        }
        if (line[0] == '#' || nb < 0 || b[nb].n >= MAX_ROWS)
            continue;
        double *r = b[nb].row[b[nb].n];
        if (sscanf(line, "%lf %lf %lf %lf", &r[0], &r[1], &r[2], &r[3]) == 4)
            b[nb].n++;
    }
    fclose(fp);
    return nb + 1;
}

/* Runs the block's start; returns the number of values off by more than
 * TOL (printing each) and stores the number of impacts launched before CUT_T. */
static int check_block(const block *b, int *impacts_before_cut)
{
    dl_params p;
    dl_params_default(&p);
    p.gamma_ratio = b->gamma;
    dl_model m;
    dl_err err;
    assert_ok(dl_model_init(&m, &p, &err), err);
    dl_sim s;
    dl_sim_start(&s, &m, &dl_solver_paper, b->x0, dl_time_make(0.0));
    int i = 0, bad = 0;
    *impacts_before_cut = 0;
    for (;;) {
        double launched = dl_time_to_double(s.cur.T);
        dl_event ev;
        assert_ok(dl_sim_next(&s, &ev, &err), err);
        if (ev.kind == DL_EV_SNAP)
            continue;
        double T = dl_time_to_double(ev.state.T);
        if (launched >= CUT_T && i >= b->n)
            break;
        if (launched < CUT_T)
            (*impacts_before_cut)++;
        if (i < b->n) {
            const double got[4] = {T, ev.state.x, ev.state.vx, ev.state.vy};
            for (int c = 0; c < 4; c++)
                if (fabs(got[c] - b->row[i][c]) > TOL) {
                    print_error("x0 = %g, gamma/gamma_F = %g, impact %d, column %d: got %.10f, "
                                "author's code %.10f (tolerance %g)\n",
                                b->x0, b->gamma, i + 1, c, got[c], b->row[i][c], TOL);
                    bad++;
                }
            i++;
        }
    }
    return bad;
}

static void test_vectors(void **state)
{
    (void)state;
    block b[8];
    int nb = read_blocks(VECTORS, b, 8);
    assert_int_equal(nb, 5); /* the file lists five starts */
    int rows = 0;
    for (int i = 0; i < nb; i++) {
        int counted;
        assert_true(b[i].n >= 5);
        assert_int_equal(check_block(&b[i], &counted), 0);
        assert_int_equal(counted, b[i].header_n);
        rows += b[i].n;
    }
    assert_int_equal(rows, 37);
}

/* The checker itself fails on a wrong row, by a little more than TOL. */
static void test_checker_detects_a_wrong_row(void **state)
{
    (void)state;
    block b[8];
    assert_int_equal(read_blocks(VECTORS, b, 8), 5);
    int counted;
    b[2].row[6][1] += 2.0 * TOL;
    assert_int_equal(check_block(&b[2], &counted), 1);
    b[2].row[6][1] -= 2.0 * TOL;
    b[2].row[6][1] += 0.5 * TOL;
    assert_int_equal(check_block(&b[2], &counted), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vectors),
        cmocka_unit_test(test_checker_detects_a_wrong_row),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
