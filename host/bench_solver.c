/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Contact solvers: cost against accuracy (issue: solver, part a).
 *
 * Each setting finds the first contact after the same launches:
 *  - random launches from the surface (A* in [0, 13], gamma* in [4.29, 4.5],
 *    v_x in [-0.5, 0.5] lambda_F/T_F, leaving at 1..60 Y/T_F);
 *  - grazing launches built so that the gap has a minimum of -dip at a known
 *    time, dips log-uniform in [1e-12, 1e-2] Y, with no earlier contact.
 * The reference is the certified search at depth 1e-13 Y and tolerance
 * 1e-14 T_F, polished by Newton steps in long double on the product form of
 * the surface (model.md), so that it does not share the solver's gap code.
 * A contact is "missed" when a setting returns none or one more than 1e-3
 * T_F away from the reference (it skipped the first contact).
 * Cost: time per search; and whole trajectories (paper law, gamma/gamma_F =
 * 1.047, T = 80) for ns per impact and trajectories per second.
 * TODO(issue 3b): ensemble statistics (velocity spread, diffusivity at
 * 1.047) against the finest setting, once the statistics module lands. */
#include <cairo.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "cli.h"
#include "dl_io.h"
#include "dl_sim.h"

typedef struct setting {
    const char *label;
    int certified;
    double dt;  /* paper: search step, T_F (bisection to the paper's 1e-4 Y) */
    double tol; /* certified: tolerance, T_F (depth max(tol, 1e-12) Y) */
} setting;

static const setting settings[] = {
    {"paper dt=1e-2", 0, 1e-2, 0.0},      {"paper dt=1e-3", 0, 1e-3, 0.0},
    {"paper dt=1e-4", 0, 1e-4, 0.0},      {"certified tol=1e-6", 1, 0.0, 1e-6},
    {"certified tol=1e-8", 1, 0.0, 1e-8}, {"certified tol=1e-10", 1, 0.0, 1e-10},
    {"certified tol=1e-12", 1, 0.0, 1e-12},
};
#define NSET (sizeof settings / sizeof settings[0])

typedef struct sample {
    double A, gamma; /* A*, gamma* of this launch */
    dl_launch L;
    double t_ref;    /* first contact, T_F */
    double dip;      /* grazing: depth of the minimum, Y (0 for random launches) */
} sample;

typedef struct result {
    double ns_search;       /* per first-contact search */
    double evals;           /* certified: gap evaluations per search (random launches) */
    double ns_impact;       /* per impact in whole trajectories */
    double traj_per_s;
    double med[2], p99[2], max[2]; /* |t - t_ref| over the contacts found, T_F */
    long missed[2];         /* [0] random, [1] grazing */
    long missed_1e6;        /* grazing dips deeper than 1e-6 Y missed */
    long missed_deep;       /* grazing dips deeper than the declared threshold missed */
    long traj_failures;     /* trajectories that ended on an error before T = 80 */
} result;

static double depth_of(const setting *s) { return s->tol > 1e-12 ? s->tol : 1e-12; }

static int search(const setting *s, dl_model *m, const sample *x, double *t, long *work)
{
    m->A = x->A;
    m->gamma = x->gamma;
    dl_verdict v;
    if (s->certified)
        v = dl_certified_contact(m, &x->L, 0.0, m->max_flight, depth_of(s), s->tol, t, work);
    else {
        m->dt = s->dt;
        v = dl_solver_paper.first_contact(m, &x->L, 0.0, t);
    }
    return v == DL_CONTACT_HIT || (!s->certified && v == DL_CONTACT_UNCONVERGED);
}

/* The gap and its rate in long double, product form of model.md. */
static void gap_ld(const dl_model *m, const dl_launch *L, long double t, long double *h,
                   long double *h1)
{
    const long double w = 2.0L * 3.141592653589793238462643383279502884L;
    const long double tau = (long double)L->T.frac + t, X = (long double)L->x + L->vx * t;
    const long double c1 = cosl(w * tau), s1 = sinl(w * tau), cx = cosl(w * X), sx = sinl(w * X);
    const long double a2 = w * (2.0L * tau - (long double)m->phi), c2 = cosl(a2), s2 = sinl(a2);
    const long double psi = m->A * c1 * cx + m->gamma * c2;
    const long double pT = -w * m->A * s1 * cx - 2.0L * w * m->gamma * s2;
    const long double px = -w * m->A * c1 * sx;
    *h = (long double)L->y + L->vy * t - 0.5L * m->G * t * t - psi - m->R;
    *h1 = L->vy - m->G * t - (pT + px * L->vx);
}

static int reference(dl_model *m, sample *x)
{
    m->A = x->A;
    m->gamma = x->gamma;
    double t;
    if (dl_certified_contact(m, &x->L, 0.0, m->max_flight, 1e-13, 1e-14, &t, NULL) !=
        DL_CONTACT_HIT)
        return 0;
    long double tl = t;
    for (int i = 0; i < 4; i++) {
        long double h, h1;
        gap_ld(m, &x->L, tl, &h, &h1);
        if (h1 == 0.0L)
            break;
        long double d = h / h1;
        if (fabsl(d) > 1e-9L)
            break; /* not in Newton's basin: keep the certified root */
        tl -= d;
    }
    x->t_ref = (double)tl;
    return 1;
}

static void random_launch(gsl_rng *r, dl_model *m, sample *x)
{
    x->A = 13.0 * gsl_rng_uniform(r);
    x->gamma = 4.29 + 0.21 * gsl_rng_uniform(r);
    m->A = x->A;
    m->gamma = x->gamma;
    dl_launch *L = &x->L;
    L->T = dl_time_make(gsl_rng_uniform(r));
    L->x = gsl_rng_uniform(r);
    L->vx = gsl_rng_uniform(r) - 0.5;
    dl_surf sf;
    dl_surface(m, L->T.frac, L->x, &sf);
    L->y = sf.psi + m->R;
    L->vy = sf.psi_T + sf.psi_x * L->vx + 1.0 + 59.0 * gsl_rng_uniform(r);
    x->dip = 0.0;
}

/* Psi, dPsi/dt, d2Psi/dt2 along the path at (tau, X). */
static void path3(const dl_model *m, double tau, double X, double vx, double d[3])
{
    const double w = 2.0 * M_PI, c1 = cos(w * tau), s1 = sin(w * tau), cx = cos(w * X),
                 sx = sin(w * X), a2 = w * (2.0 * tau - m->phi), c2 = cos(a2), s2 = sin(a2);
    d[0] = m->A * c1 * cx + m->gamma * c2;
    d[1] = -w * m->A * s1 * cx - 2.0 * w * m->gamma * s2 - w * m->A * c1 * sx * vx;
    d[2] = -w * w * m->A * c1 * cx - 4.0 * w * w * m->gamma * c2 +
           2.0 * vx * w * w * m->A * s1 * sx - vx * vx * w * w * m->A * c1 * cx;
}

static int grazing_launch(gsl_rng *r, dl_model *m, double dip, sample *x)
{
    for (int attempt = 0; attempt < 10000; attempt++) {
        x->A = 13.0 * gsl_rng_uniform(r);
        x->gamma = 4.29 + 0.21 * gsl_rng_uniform(r);
        m->A = x->A;
        m->gamma = x->gamma;
        dl_launch *L = &x->L;
        L->T = dl_time_make(gsl_rng_uniform(r));
        L->x = gsl_rng_uniform(r);
        L->vx = gsl_rng_uniform(r) - 0.5;
        const double tg = 0.05 + 0.5 * gsl_rng_uniform(r);
        double d[3];
        path3(m, L->T.frac + tg, L->x + L->vx * tg, L->vx, d);
        const double curv = -m->G - d[2];
        if (curv < 5.0)
            continue;
        L->vy = d[1] + m->G * tg;
        L->y = d[0] + m->R - dip - L->vy * tg + 0.5 * m->G * tg * tg;
        const double lo = tg - 3.0 * sqrt(2.0 * dip / curv);
        int clear = lo > 0.0;
        for (int j = 0; j <= 2000 && clear; j++) {
            const double t = lo * j / 2000.0, g = dl_gap(m, L, t);
            clear = g > 0.0 && (t > tg - 0.05 || g > 1e-3);
        }
        if (!clear || !reference(m, x) || fabs(x->t_ref - tg) > 0.05)
            continue;
        x->dip = dip;
        return 1;
    }
    return 0;
}

static void quantiles(double *e, size_t n, double *med, double *p99, double *mx)
{
    if (n == 0) {
        *med = *p99 = *mx = (double)NAN;
        return;
    }
    gsl_sort(e, 1, n);
    *med = gsl_stats_quantile_from_sorted_data(e, 1, n, 0.5);
    *p99 = gsl_stats_quantile_from_sorted_data(e, 1, n, 0.99);
    *mx = e[n - 1];
}

static void evaluate(const setting *s, dl_model *m, const sample *xs, size_t n, int set,
                     result *res, double *err_buf)
{
    size_t found = 0;
    long missed = 0;
    double *ts = err_buf; /* times first, errors after (timing excludes the bookkeeping) */
    char *hit = calloc(n, 1);
    if (!hit)
        return;
    /* the fastest of five passes: the machine is shared, the minimum is
     * the least disturbed measurement */
    double wall = INFINITY;
    for (int rep = 0; rep < 5; rep++) {
        double t0 = bench_now_s();
        long work = 0;
        for (size_t i = 0; i < n; i++)
            hit[i] = (char)search(s, m, &xs[i], &ts[i], &work);
        if (set == 0)
            res->evals = (double)work / (double)n;
        wall = fmin(wall, bench_now_s() - t0);
        if (!s->certified && s->dt < 1e-3)
            break; /* 5 s a pass: one is enough */
    }
    if (set == 0)
        res->ns_search = 1e9 * wall / (double)n;
    for (size_t i = 0; i < n; i++) {
        double e = fabs(ts[i] - xs[i].t_ref);
        if (!hit[i] || e > 1e-3) {
            missed++;
            if (set == 1 && xs[i].dip > 1e-6)
                res->missed_1e6++;
            if (set == 1 && s->certified && xs[i].dip > depth_of(s))
                res->missed_deep++;
            continue;
        }
        err_buf[found++] = e;
    }
    free(hit);
    res->missed[set] = missed;
    quantiles(err_buf, found, &res->med[set], &res->p99[set], &res->max[set]);
}

static void trajectories(const setting *s, long n, result *res)
{
    dl_params p;
    dl_params_default(&p);
    dl_model m;
    dl_err err;
    dl_model_init(&m, &p, &err);
    const dl_solver *solver = s->certified ? &dl_solver_certified : &dl_solver_paper;
    if (s->certified)
        m.solver_tol = s->tol;
    else
        m.dt = s->dt;
    long impacts = 0, failures = 0;
    dl_time T_end = dl_time_make(80.0);
    /* per trajectory the fastest of a few runs (a shared machine preempts
     * a 0.3 ms run now and then, which would dominate a sum) */
    const int reps = s->certified ? 5 : (s->dt < 1e-3 ? 1 : 2);
    double wall = 0.0;
    for (long k = 0; k < n; k++) {
        double best = INFINITY;
        long imp = 0, fail = 0;
        for (int rep = 0; rep < reps; rep++) {
            dl_sim sim;
            dl_event ev;
            dl_status st;
            imp = 0;
            double t0 = bench_now_s();
            dl_sim_start(&sim, &m, solver, ((double)k + 0.5) / (double)n, dl_time_make(0.0));
            while ((st = dl_sim_next(&sim, &ev, &err)) == DL_OK &&
                   dl_time_cmp(ev.state.T, T_end) <= 0)
                imp += ev.kind == DL_EV_IMPACT || ev.kind == DL_EV_FIRST_IMPACT;
            best = fmin(best, bench_now_s() - t0);
            fail = st != DL_OK;
        }
        wall += best;
        impacts += imp;
        failures += fail;
    }
    res->traj_failures = failures;
    res->ns_impact = impacts ? 1e9 * wall / (double)impacts : (double)NAN;
    res->traj_per_s = (double)n / wall;
}

/* ---- output ---- */

static void json(const result *res, size_t n_rand, size_t n_graz)
{
    printf("{\"suite\": \"solver\", \"random_launches\": %zu, \"grazing_launches\": %zu, "
           "\"reference\": \"certified depth 1e-13 tol 1e-14, long-double Newton polish\", "
           "\"settings\": [",
           n_rand, n_graz);
    for (size_t i = 0; i < NSET; i++) {
        const setting *s = &settings[i];
        const result *r = &res[i];
        printf("%s{\"setting\": \"%s\", \"solver\": \"%s\", \"dt_TF\": %g, \"tol_TF\": %g, "
               "\"evals_per_search\": %.2f, "
               "\"ns_per_search\": %.1f, \"ns_per_impact\": %.1f, \"trajectories_per_s\": %.3f, "
               "\"random\": {\"median_err_TF\": %.3g, \"p99_err_TF\": %.3g, \"max_err_TF\": %.3g, "
               "\"missed\": %ld}, "
               "\"grazing\": {\"median_err_TF\": %.3g, \"p99_err_TF\": %.3g, \"max_err_TF\": %.3g, "
               "\"missed\": %ld, \"missed_dip_gt_1e-6\": %ld, \"missed_deeper_than_threshold\": %ld}}",
               i ? ", " : "", s->label, s->certified ? "certified" : "paper",
               s->certified ? 0.0 : s->dt, s->certified ? s->tol : 0.0,
               s->certified ? r->evals : -1.0, r->ns_search,
               r->ns_impact, r->traj_per_s, r->med[0], r->p99[0], r->max[0], r->missed[0],
               r->med[1], r->p99[1], r->max[1], r->missed[1], r->missed_1e6,
               s->certified ? r->missed_deep : -1L);
    }
    printf("]}\n");
}

static void table(const result *res, size_t n_rand, size_t n_graz)
{
    printf("solver: first contact after a launch vs a reference (certified at 1e-14, long-double "
           "polish)\n  %zu random launches (A* 0..13, gamma* 4.29..4.5, vx of both signs), %zu "
           "grazing launches (dips 1e-12..1e-2 Y)\n  errors |t - t_ref| in T_F; missed = no "
           "contact or a later one (> 1e-3 T_F off)\n\n",
           n_rand, n_graz);
    printf("%-20s %6s %9s %9s %8s | %9s %9s %9s %6s | %9s %6s %6s %5s\n", "setting", "evals",
           "ns/search", "ns/impact", "traj/s", "rand p50", "rand p99", "rand max", "missed", "graz p99",
           "missed", ">1e-6", ">thr");
    for (size_t i = 0; i < NSET; i++) {
        const result *r = &res[i];
        char thr[16];
        if (settings[i].certified)
            snprintf(thr, sizeof thr, "%ld", r->missed_deep);
        else
            snprintf(thr, sizeof thr, "-");
        char ev[16];
        if (settings[i].certified)
            snprintf(ev, sizeof ev, "%.1f", r->evals);
        else
            snprintf(ev, sizeof ev, "-");
        printf("%-20s %6s %9.0f %9.0f %8.1f | %9.2e %9.2e %9.2e %6ld | %9.2e %6ld %6ld %5s\n",
               settings[i].label, ev, r->ns_search, r->ns_impact, r->traj_per_s, r->med[0], r->p99[0],
               r->max[0], r->missed[0], r->p99[1], r->missed[1], r->missed_1e6, thr);
    }
    const result *p3 = &res[1];
    printf("\n  against paper dt=1e-3 (where the setting is at least as accurate at p99):\n");
    for (size_t i = 3; i < NSET; i++)
        if (res[i].p99[0] <= p3->p99[0])
            printf("    %-20s %6.1fx cheaper per search, %6.1fx per impact in trajectories\n",
                   settings[i].label, p3->ns_search / res[i].ns_search,
                   p3->ns_impact / res[i].ns_impact);
    for (size_t i = 0; i < NSET; i++)
        if (res[i].traj_failures)
            printf("  note: %s: %ld trajectories ended on an error before T = 80\n",
                   settings[i].label, res[i].traj_failures);
    printf("  (trajectories: paper law at gamma/gamma_F = 1.047 to T = 80; certified replaces "
           "shadowing by sticking, so its impact counts differ)\n");
    printf("  TODO (issue 3b): ensemble statistics vs the finest setting, after the statistics "
           "module lands\n");
}

static int write_csv(const char *dir, const result *res, const dl_params *p)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/bench_solver.csv", dir);
    dl_out o = {0};
    dl_err err;
    if (dl_out_open(&o, path, &err) != DL_OK) {
        cli_error("bench", "--out %s", err.msg);
        return 1;
    }
    dl_write_header(o.fp, "bench --suite solver", p);
    fprintf(o.fp, "# errors |t - t_ref| over the contacts found; missed = none or > 1e-3 T_F off; "
                  "evals_per_search = -1: not counted (paper); "
                  "graz_missed_deeper_than_threshold = -1: no declared threshold (paper)\n");
    fprintf(o.fp, "setting,solver,dt_TF,tol_TF,evals_per_search,ns_per_search,ns_per_impact,trajectories_per_s,"
                  "rand_median_err_TF,rand_p99_err_TF,rand_max_err_TF,rand_missed,"
                  "graz_median_err_TF,graz_p99_err_TF,graz_max_err_TF,graz_missed,"
                  "graz_missed_dip_gt_1e-6,graz_missed_deeper_than_threshold\n");
    for (size_t i = 0; i < NSET; i++) {
        const setting *s = &settings[i];
        const result *r = &res[i];
        fprintf(o.fp, "%s,%s,%g,%g,%.2f,%.1f,%.1f,%.3f,%.3g,%.3g,%.3g,%ld,%.3g,%.3g,%.3g,%ld,%ld,%ld\n",
                s->label, s->certified ? "certified" : "paper", s->certified ? 0.0 : s->dt,
                s->certified ? s->tol : 0.0, s->certified ? r->evals : -1.0, r->ns_search, r->ns_impact, r->traj_per_s, r->med[0],
                r->p99[0], r->max[0], r->missed[0], r->med[1], r->p99[1], r->max[1], r->missed[1],
                r->missed_1e6, s->certified ? r->missed_deep : -1L);
    }
    if (dl_out_commit(&o, &err) != DL_OK) {
        cli_error("bench", "%s", err.msg);
        return 1;
    }
    return 0;
}

static cairo_status_t png_write(void *closure, const unsigned char *data, unsigned int len)
{
    return fwrite(data, 1, len, closure) == len ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

/* Cost per search (x) against the p99 impact-time error on random launches
 * (y), both logarithmic. */
static int write_plot(const char *dir, const result *res)
{
    const int W = 720, H = 480, L = 90, R = 30, T = 40, B = 70;
    double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
    for (size_t i = 0; i < NSET; i++) {
        double x = log10(res[i].ns_search), y = log10(fmax(res[i].p99[0], 1e-17));
        xmin = fmin(xmin, x);
        xmax = fmax(xmax, x);
        ymin = fmin(ymin, y);
        ymax = fmax(ymax, y);
    }
    xmin = floor(xmin - 0.2);
    xmax = ceil(xmax + 0.2);
    ymin = floor(ymin - 0.5);
    ymax = ceil(ymax + 0.5);
    cairo_surface_t *sf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    cairo_t *cr = cairo_create(sf);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.0);
    cairo_rectangle(cr, L, T, W - L - R, H - T - B);
    cairo_stroke(cr);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 12);
#define PX(v) (L + ((v) - xmin) / (xmax - xmin) * (W - L - R))
#define PY(v) (H - B - ((v) - ymin) / (ymax - ymin) * (H - T - B))
    char buf[64];
    for (double v = xmin; v <= xmax + 1e-9; v += 1.0) {
        cairo_move_to(cr, PX(v), H - B);
        cairo_line_to(cr, PX(v), H - B + 5);
        cairo_stroke(cr);
        snprintf(buf, sizeof buf, "1e%+.0f", v);
        cairo_move_to(cr, PX(v) - 14, H - B + 20);
        cairo_show_text(cr, buf);
    }
    for (double v = ymin; v <= ymax + 1e-9; v += 1.0) {
        cairo_move_to(cr, L - 5, PY(v));
        cairo_line_to(cr, L, PY(v));
        cairo_stroke(cr);
        snprintf(buf, sizeof buf, "1e%+.0f", v);
        cairo_move_to(cr, L - 50, PY(v) + 4);
        cairo_show_text(cr, buf);
    }
    cairo_move_to(cr, L + 120, H - 20);
    cairo_show_text(cr, "cost per contact search, ns (log scale)");
    cairo_save(cr);
    cairo_move_to(cr, 22, H - B - 20);
    cairo_rotate(cr, -M_PI / 2);
    cairo_show_text(cr, "p99 impact-time error, T_F (log scale)");
    cairo_restore(cr);
    cairo_move_to(cr, L, T - 12);
    cairo_show_text(cr, "droplab bench --suite solver: cost against accuracy (random launches)");
    for (size_t i = 0; i < NSET; i++) {
        double x = PX(log10(res[i].ns_search)), y = PY(log10(fmax(res[i].p99[0], 1e-17)));
        if (settings[i].certified)
            cairo_set_source_rgb(cr, 0.0, 0.35, 0.8);
        else
            cairo_set_source_rgb(cr, 0.85, 0.2, 0.1);
        cairo_arc(cr, x, y, 5, 0, 2 * M_PI);
        cairo_fill(cr);
        cairo_text_extents_t te;
        cairo_text_extents(cr, settings[i].label, &te);
        /* labels right of the point, or left of it near the right edge */
        cairo_move_to(cr, x + 8 + te.width > W - R ? x - 8 - te.width : x + 8, y - 6);
        cairo_show_text(cr, settings[i].label);
    }
#undef PX
#undef PY
    cairo_destroy(cr);
    char path[1024];
    snprintf(path, sizeof path, "%s/bench_solver.png", dir);
    dl_out o = {0};
    dl_err err;
    int rc = 0;
    if (dl_out_open(&o, path, &err) != DL_OK) {
        cli_error("bench", "--out %s", err.msg);
        rc = 1;
    } else if (cairo_surface_write_to_png_stream(sf, png_write, o.fp) != CAIRO_STATUS_SUCCESS) {
        dl_out_abort(&o);
        cli_error("bench", "%s: could not write the PNG", path);
        rc = 1;
    } else if (dl_out_commit(&o, &err) != DL_OK) {
        cli_error("bench", "%s", err.msg);
        rc = 1;
    }
    cairo_surface_destroy(sf);
    /* drop cairo's font caches, so that leak checkers see only our memory */
    cairo_debug_reset_static_data();
    return rc;
}

static int run(const bench_opts *o)
{
    dl_params p;
    dl_params_default(&p);
    dl_model m;
    dl_err err;
    if (dl_model_init(&m, &p, &err) != DL_OK) {
        cli_error("bench", "%s", err.msg);
        return 1;
    }
    const size_t n_rand = o->quick ? 1000 : 10000;
    const int per_decade = o->quick ? 10 : 100;
    const long n_traj = o->quick ? 10 : 60;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 20260001);
    sample *rand_s = malloc(n_rand * sizeof *rand_s);
    sample *graz_s = malloc((size_t)(11 * per_decade) * sizeof *graz_s);
    double *buf = malloc((n_rand > 1100 ? n_rand : 1100) * sizeof *buf);
    result *res = calloc(NSET, sizeof *res);
    if (!rand_s || !graz_s || !buf || !res) {
        cli_error("bench", "out of memory");
        return 1;
    }
    cli_progress pg;
    cli_progress_start(&pg, "bench solver", (double)(NSET + 2));
    size_t nr = 0;
    while (nr < n_rand) {
        random_launch(r, &m, &rand_s[nr]);
        if (reference(&m, &rand_s[nr]))
            nr++;
    }
    size_t ng = 0;
    for (int e = -12; e < -1; e++)
        for (int i = 0; i < per_decade; i++)
            if (grazing_launch(r, &m, pow(10.0, (double)e + gsl_rng_uniform(r)), &graz_s[ng]))
                ng++;
    cli_progress_update(&pg, 2.0);
    for (size_t i = 0; i < NSET; i++) {
        dl_model mm = m;
        evaluate(&settings[i], &mm, rand_s, nr, 0, &res[i], buf);
        evaluate(&settings[i], &mm, graz_s, ng, 1, &res[i], buf);
        trajectories(&settings[i], n_traj, &res[i]);
        cli_progress_update(&pg, (double)(i + 3));
    }
    cli_progress_end(&pg);
    if (o->json)
        json(res, nr, ng);
    else
        table(res, nr, ng);
    int rc = 0;
    if (o->out)
        rc = write_csv(o->out, res, &p) || write_plot(o->out, res);
    gsl_rng_free(r);
    free(rand_s);
    free(graz_s);
    free(buf);
    free(res);
    return rc;
}

const bench_suite bench_solver = {"solver",
                                  "contact solvers: cost vs impact-time error, missed contacts "
                                  "(issue: solver)",
                                  run};
