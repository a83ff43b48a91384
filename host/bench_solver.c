/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Contact solvers: cost against accuracy.
 *
 * (a) Each setting finds the first contact after the same launches:
 *  - random launches from the surface (A* in [0, 13], gamma* in [4.29, 4.5],
 *    v_x in [-0.5, 0.5] lambda_F/T_F, leaving at 1..60 Y/T_F);
 *  - grazing launches built so that the gap has a minimum of -dip at a known
 *    time, dips log-uniform in [1e-12, 1e-2] Y, with no earlier contact.
 * The reference shares no code with either solver: the gap in long double
 * on the product form of the surface (model.md), scanned on a 1e-3 T_F grid
 * in which an interval whose ends are both above C h^2/8 (C = G + M2 bounds
 * |h''| along the path) cannot hold a contact, and any other interval is
 * split in eight down to 1e-10 T_F; the first bracketed sign change is
 * bisected and polished by Newton in long double.  A launch whose scan ends
 * on an unresolved touch is a reference failure: counted, not discarded.
 * A contact is "missed" when a setting returns none or one more than 1e-3
 * T_F away from the reference (it skipped the first contact).
 * Cost: time per search (best of the same number of passes for every
 * setting), and whole trajectories (paper law, gamma/gamma_F = 1.047,
 * T = 80): ns per impact, ns per simulated T_F, trajectories per second.
 * (b) Ensemble statistics at gamma/gamma_F = 1.047 (dl_ens_run):
 * velocity spread and D with bootstrap intervals over the starts, each
 * setting against the finest of its own family (paper against paper
 * dt=1e-4, certified against certified 1e-12).  Both compute the paper's
 * physics (the certified rows its dt -> 0 limit, dl_limit.h), so paper
 * mode's statistics approach the certified ones as dt falls. */
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "dl_json.h"
#include "cli.h"
#include "dl_ensemble.h"
#include "dl_out.h"
#include "dl_params.h"
#include "dl_sim.h"
#include "dl_certified.h"
#include "plot.h"

typedef struct setting {
    const char *label;
    int certified;
    double dt;  /* paper: search step, T_F */
    double ptol;/* paper: bisection tolerance on the gap, Y */
    double tol; /* certified: tolerance, T_F (depth max(tol, 1e-12) Y or the rounding) */
    int ref;    /* index of the finest setting of its family (ensemble statistics) */
} setting;

/* paper: the dt grid at the author's tolerance 1e-4 Y, and finer
 * tolerances, so that "equal accuracy" can be judged; certified 1e-6..1e-12 */
static const setting settings[] = {
    {"paper dt=1e-2", 0, 1e-2, 1e-4, 0.0, 4},
    {"paper dt=1e-3", 0, 1e-3, 1e-4, 0.0, 4},
    {"paper dt=1e-3 ytol=1e-8", 0, 1e-3, 1e-8, 0.0, 4},
    {"paper dt=1e-3 ytol=1e-12", 0, 1e-3, 1e-12, 0.0, 4},
    {"paper dt=1e-4", 0, 1e-4, 1e-4, 0.0, 4},
    {"paper dt=1e-4 ytol=1e-12", 0, 1e-4, 1e-12, 0.0, 4},
    {"certified tol=1e-6", 1, 0.0, 0.0, 1e-6, 9},
    {"certified tol=1e-8", 1, 0.0, 0.0, 1e-8, 9},
    {"certified tol=1e-10", 1, 0.0, 0.0, 1e-10, 9},
    {"certified tol=1e-12", 1, 0.0, 0.0, 1e-12, 9},
};
#define NSET (sizeof settings / sizeof settings[0])
#define PAPER_DT3 1 /* the yardstick: paper dt = 1e-3 */
/* every setting: the fastest of this many passes (the machine is shared:
 * the minimum is the least disturbed measurement) */
#define PASSES 3

typedef struct sample {
    double A, gamma; /* A*, gamma* of this launch */
    dl_launch L;
    double t_ref;    /* first contact, T_F */
    int ref_ok;      /* the reference resolved the first contact */
    double dip;      /* grazing: depth of the minimum, Y (0 for random launches) */
} sample;

typedef struct result {
    double ns_search;       /* per first-contact search */
    double evals;           /* certified: gap evaluations per search (random launches) */
    double ns_impact;       /* per impact in whole trajectories */
    double ns_TF;           /* per simulated T_F in whole trajectories */
    double traj_per_s;
    double med[2], p99[2], max[2]; /* |t - t_ref| over the contacts found, T_F */
    long missed[2];         /* [0] random, [1] grazing */
    long missed_1e6;        /* grazing dips deeper than 1e-6 Y missed */
    long missed_deep;       /* grazing dips deeper than the declared threshold missed */
    long traj_failures;     /* trajectories that ended on an error before T = 80 */
    /* (b) ensemble statistics */
    dl_interval vsd, D;     /* velocity spread, cm/s; D (paper convention), lambda_F^2/T_F */
    int ens_ok;
    double ens_s;           /* wall time of the ensemble, s */
} result;

static double depth_of(const setting *s) { return s->tol > 1e-12 ? s->tol : 1e-12; }

static int search(const setting *s, dl_model *m, const sample *x, double *t, long *work)
{
    m->A = x->A;
    m->gamma = x->gamma;
    dl_verdict v;
    if (s->certified)
        v = dl_cert_contact(m, &x->L, 0.0, m->max_flight, depth_of(s), s->tol, t, work);
    else {
        m->params.dt_TF = s->dt;
        m->tol = s->ptol;
        v = dl_solver_paper.first_contact(m, &x->L, 0.0, t);
    }
    return v == DL_CONTACT_HIT || (!s->certified && v == DL_CONTACT_UNCONVERGED);
}

/* ---- the independent reference ---- */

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

static long double gap_l(const dl_model *m, const dl_launch *L, long double t)
{
    long double h, h1;
    gap_ld(m, L, t, &h, &h1);
    return h;
}

/* Scan state: C bounds |h''| along the path; `lo` is the left end of a
 * bracket once found. */
typedef struct rscan {
    const dl_model *m;
    const dl_launch *L;
    long double C;
    int unresolved;
} rscan;

/* The first t in [a, b] with h(t) <= 0, given h(a) = ha > 0, h(b) = hb:
 * 1 and the bracket [*lo, *hi] when found, 0 when none (proven by the
 * curvature bound), and r->unresolved set when a touch stays ambiguous. */
static int rscan_interval(rscan *r, long double a, long double b, long double ha, long double hb,
                          long double *lo, long double *hi)
{
    const long double h = b - a;
    if (hb <= 0.0L) {
        /* a crossing in [a, b]; an earlier double crossing would need a
         * dip between: excluded below before accepting this bracket */
    } else if ((ha < hb ? ha : hb) > r->C * h * h / 8.0L) {
        return 0;
    }
    if (h < 1e-10L) {
        if (hb <= 0.0L) {
            *lo = a;
            *hi = b;
            return 1;
        }
        r->unresolved = 1;
        return 0;
    }
    long double pa = a, pha = ha;
    for (int k = 1; k <= 8; k++) {
        const long double q = k == 8 ? b : a + h * k / 8.0L, hq = k == 8 ? hb : gap_l(r->m, r->L, q);
        if (rscan_interval(r, pa, q, pha, hq, lo, hi))
            return 1;
        if (r->unresolved)
            return 0;
        pa = q;
        pha = hq;
    }
    return 0;
}

static int reference(dl_model *m, sample *x)
{
    m->A = x->A;
    m->gamma = x->gamma;
    const dl_launch *L = &x->L;
    long double M2 = 0.0L;
    const long double w = 2.0L * 3.141592653589793238462643383279502884L;
    const long double f[3] = {1.0L + L->vx, 1.0L - L->vx, 2.0L};
    const long double amp[3] = {0.5L * m->A, 0.5L * m->A, m->gamma};
    for (int i = 0; i < 3; i++)
        M2 += amp[i] * (w * f[i]) * (w * f[i]);
    rscan r = {m, L, (long double)m->G + M2, 0};
    x->ref_ok = 0;
    const long double step = 1e-3L;
    long double a = 0.0L, ha = gap_l(m, L, 0.0L);
    if (!(ha > 0.0L)) {
        /* a launch on the surface: start just after it, where the motion
         * has lifted it (all launches here leave at >= 1 Y/T_F) */
        a = 1e-9L;
        ha = gap_l(m, L, a);
        if (!(ha > 0.0L))
            return 0;
    }
    long double lo = 0.0L, hi = 0.0L;
    int found = 0;
    for (long k = 1; !found && (long double)k * step <= (long double)m->max_flight; k++) {
        const long double b = (long double)k * step, hb = gap_l(m, L, b);
        found = rscan_interval(&r, a, b, ha, hb, &lo, &hi);
        if (r.unresolved)
            return 0;
        a = b;
        ha = hb;
    }
    if (!found)
        return 0;
    for (int it = 0; it < 200 && hi - lo > 1e-17L * (1.0L + hi); it++) {
        const long double mid = 0.5L * (lo + hi);
        if (gap_l(m, L, mid) > 0.0L)
            lo = mid;
        else
            hi = mid;
    }
    long double t = 0.5L * (lo + hi), h, h1;
    gap_ld(m, L, t, &h, &h1);
    if (h1 != 0.0L && fabsl(h / h1) < hi - lo + 1e-15L)
        t -= h / h1;
    x->t_ref = (double)t;
    x->ref_ok = 1;
    return 1;
}

/* ---- launches ---- */

/* The ranges: A* in [0, 13], gamma* in [4.29, 4.5], a phase, a
 * position, vx of both signs; the model takes A* and gamma*. */
static void draw_setting(gsl_rng *r, dl_model *m, sample *x)
{
    x->A = 13.0 * gsl_rng_uniform(r);
    x->gamma = 4.29 + 0.21 * gsl_rng_uniform(r);
    m->A = x->A;
    m->gamma = x->gamma;
    x->L.T = dl_time_make(gsl_rng_uniform(r));
    x->L.x = gsl_rng_uniform(r);
    x->L.vx = gsl_rng_uniform(r) - 0.5;
}

static void random_launch(gsl_rng *r, dl_model *m, sample *x)
{
    draw_setting(r, m, x);
    dl_launch *L = &x->L;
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

/* A launch whose gap has a minimum of -dip at tg (the construction) with no
 * earlier contact (checked on a grid); its reference is the scan above. */
static int grazing_launch(gsl_rng *r, dl_model *m, double dip, sample *x)
{
    for (int attempt = 0; attempt < 10000; attempt++) {
        draw_setting(r, m, x);
        dl_launch *L = &x->L;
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
        if (!clear)
            continue;
        x->dip = dip;
        /* the reference may still fail (counted); the construction's root
         * tg - sqrt(2 dip/curv) is where it must land otherwise */
        if (reference(m, x) && fabs(x->t_ref - (tg - sqrt(2.0 * dip / curv))) > 1e-2)
            x->ref_ok = 0;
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
    double wall = INFINITY;
    for (int rep = 0; rep < PASSES; rep++) {
        double t0 = bench_now_s();
        long work = 0;
        for (size_t i = 0; i < n; i++)
            hit[i] = (char)search(s, m, &xs[i], &ts[i], &work);
        if (set == 0)
            res->evals = (double)work / (double)n;
        wall = fmin(wall, bench_now_s() - t0);
    }
    if (set == 0)
        res->ns_search = 1e9 * wall / (double)n;
    for (size_t i = 0; i < n; i++) {
        if (!xs[i].ref_ok)
            continue; /* counted as a reference failure, not judged */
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

static void setting_model(const setting *s, dl_model *m)
{
    if (s->certified)
        m->solver_tol = s->tol;
    else {
        m->params.dt_TF = s->dt;
        m->tol = s->ptol;
    }
}

static void trajectories(const setting *s, long n, result *res)
{
    dl_model m;
    dl_err err;
    if (bench_default_model(&m))
        return;
    const dl_solver *solver = s->certified ? &dl_solver_certified : &dl_solver_paper;
    setting_model(s, &m);
    long impacts = 0, failures = 0;
    const double T_run = DL_PAPER_T_MAX;
    dl_time T_end = dl_time_make(T_run);
    /* per trajectory the fastest of PASSES runs (a shared machine preempts
     * a short run now and then, which would dominate a sum) */
    double wall = 0.0;
    for (long k = 0; k < n; k++) {
        double best = INFINITY;
        long imp = 0, fail = 0;
        for (int rep = 0; rep < PASSES; rep++) {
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
    res->ns_TF = 1e9 * wall / ((double)n * T_run);
    res->traj_per_s = (double)n / wall;
}

/* The yardstick comparison timed in rounds that alternate paper dt = 1e-3
 * and every certified setting (search loop and trajectories), each keeping
 * its fastest: on a shared machine the load drifts over a run, and two
 * settings timed minutes apart would carry different loads. */
#define PAIRED_ROUNDS 5
static void paired_timing(const dl_model *m0, const sample *xs, size_t n, long n_traj,
                          result *res)
{
    double *ts = malloc(n * sizeof *ts);
    if (!ts)
        return;
    for (int round = 0; round < PAIRED_ROUNDS; round++) {
        for (size_t i = 0; i < NSET; i++) {
            if (!settings[i].certified && i != PAPER_DT3)
                continue;
            dl_model m = *m0;
            long work = 0;
            const double t0 = bench_now_s();
            for (size_t k = 0; k < n; k++)
                search(&settings[i], &m, &xs[k], &ts[k], &work);
            const double ns = 1e9 * (bench_now_s() - t0) / (double)n;
            if (ns < res[i].ns_search)
                res[i].ns_search = ns;
            result tr = res[i];
            trajectories(&settings[i], n_traj, &tr);
            if (tr.ns_impact < res[i].ns_impact) {
                res[i].ns_impact = tr.ns_impact;
                res[i].ns_TF = tr.ns_TF;
                res[i].traj_per_s = tr.traj_per_s;
            }
        }
    }
    free(ts);
}

/* (b): one ensemble at gamma/gamma_F = 1.047 for a setting. */
static void ensemble(const setting *s, size_t n_starts, double T_max, long boot, result *res)
{
    dl_params p;
    dl_params_default(&p);
    p.gamma_ratio = DL_PAPER_GAMMA_RATIO;
    dl_model m;
    dl_err err;
    res->ens_ok = 0;
    if (dl_model_init(&m, &p, &err) != DL_OK)
        return;
    setting_model(s, &m);
    double *x0 = malloc(n_starts * sizeof *x0);
    if (!x0)
        return;
    dl_starts_diffusion(x0, n_starts);
    dl_ens_config c;
    dl_ens_config_default(&c, &p);
    c.solver = s->certified ? &dl_solver_certified : &dl_solver_paper;
    c.T_max = T_max;
    c.velocities = 1;
    /* paper sampling belongs to paper mode (first search step after each
     * boundary); the certified solver has no steps: exact sampling; both
     * compute the paper's physics (the certified rows its dt -> 0 limit) */
    dl_ens_config_sampling(&c, c.solver, &m);
    c.disp_dT = 1.0;
    c.threads = 2;
    dl_ens_result r;
    memset(&r, 0, sizeof r);
    const double t0 = bench_now_s();
    if (dl_ens_run(&c, &m, 1, x0, n_starts, &r, &err) == DL_OK &&
        dl_ens_boot_velocity_sd(&r, boot, DL_DEFAULT_LEVEL, 11, &res->vsd, &err) == DL_OK &&
        dl_ens_boot_D(&r, DL_DCONV_PAPER, boot, DL_DEFAULT_LEVEL, 12, &res->D, &err) == DL_OK)
        res->ens_ok = 1;
    else
        fprintf(stderr, "bench solver: ensemble for %s: %s\n", s->label, err.msg);
    res->ens_s = bench_now_s() - t0;
    dl_ens_result_free(&r);
    free(x0);
}

/* The difference of a statistic from its family's reference in units of
 * the combined bootstrap error (conservative: the runs share their starts,
 * so the errors are positively correlated). */
static double zscore(const dl_interval *a, const dl_interval *b)
{
    const double se = sqrt(a->se * a->se + b->se * b->se);
    return se > 0.0 ? (a->estimate - b->estimate) / se : 0.0;
}

/* ---- output ---- */

static void solver_json_errors(dl_json *j, const char *key, const result *r, int k)
{
    dl_json_object_begin(j, key);
    dl_json_num(j, "median_err_TF", r->med[k]);
    dl_json_num(j, "p99_err_TF", r->p99[k]);
    dl_json_num(j, "max_err_TF", r->max[k]);
    dl_json_int(j, "missed", r->missed[k]);
}

static void json(const result *res, size_t n_rand, size_t n_graz, long ref_fail[2],
                 size_t n_starts, double T_ens)
{
    dl_json j;
    dl_json_begin(&j, stdout);
    dl_json_str(&j, "suite", "solver");
    dl_json_int(&j, "random_launches", (long)n_rand);
    dl_json_int(&j, "grazing_launches", (long)n_graz);
    dl_json_str(&j, "reference",
                "long-double product-form scan with a curvature bound, bisection + Newton polish");
    dl_json_object_begin(&j, "reference_failures");
    dl_json_int(&j, "random", ref_fail[0]);
    dl_json_int(&j, "grazing", ref_fail[1]);
    dl_json_object_end(&j);
    dl_json_object_begin(&j, "ensemble");
    dl_json_num(&j, "gamma_ratio", DL_PAPER_GAMMA_RATIO);
    dl_json_int(&j, "starts", (long)n_starts);
    dl_json_num(&j, "T_max_TF", T_ens);
    dl_json_object_end(&j);
    dl_json_array_begin(&j, "settings");
    for (size_t i = 0; i < NSET; i++) {
        const setting *s = &settings[i];
        const result *r = &res[i];
        dl_json_object_begin(&j, NULL);
        dl_json_str(&j, "setting", s->label);
        dl_json_str(&j, "solver", s->certified ? "certified" : "paper");
        dl_json_num(&j, "dt_TF", s->certified ? 0.0 : s->dt);
        dl_json_num(&j, "ytol_Y", s->certified ? 0.0 : s->ptol);
        dl_json_num(&j, "tol_TF", s->certified ? s->tol : 0.0);
        dl_json_num(&j, "evals_per_search", s->certified ? r->evals : -1.0);
        dl_json_num(&j, "ns_per_search", r->ns_search);
        dl_json_num(&j, "ns_per_impact", r->ns_impact);
        dl_json_num(&j, "ns_per_TF", r->ns_TF);
        dl_json_num(&j, "trajectories_per_s", r->traj_per_s);
        solver_json_errors(&j, "random", r, 0);
        dl_json_object_end(&j);
        solver_json_errors(&j, "grazing", r, 1);
        dl_json_int(&j, "missed_dip_gt_1e-6", r->missed_1e6);
        dl_json_int(&j, "missed_deeper_than_threshold", s->certified ? r->missed_deep : -1L);
        dl_json_object_end(&j);
        dl_json_object_begin(&j, "ensemble");
        dl_json_int(&j, "ok", r->ens_ok);
        dl_json_num(&j, "velocity_sd_cm_s", r->vsd.estimate);
        dl_json_num(&j, "velocity_sd_lo", r->vsd.lo);
        dl_json_num(&j, "velocity_sd_hi", r->vsd.hi);
        dl_json_num(&j, "D_lambda2_per_TF", r->D.estimate);
        dl_json_num(&j, "D_lo", r->D.lo);
        dl_json_num(&j, "D_hi", r->D.hi);
        dl_json_str(&j, "reference", settings[s->ref].label);
        dl_json_num(&j, "z_velocity_sd", zscore(&r->vsd, &res[s->ref].vsd));
        dl_json_num(&j, "z_D", zscore(&r->D, &res[s->ref].D));
        dl_json_object_end(&j);
        dl_json_object_end(&j);
    }
    dl_json_array_end(&j);
    dl_json_end(&j);
}

static void table(const result *res, size_t n_rand, size_t n_graz, long ref_fail[2],
                  size_t n_starts, double T_ens)
{
    printf("solver: first contact after a launch vs an independent reference (long-double "
           "product form, curvature-bounded scan, polished)\n  %zu random launches (A* 0..13, "
           "gamma* 4.29..4.5, vx of both signs), %zu grazing launches (dips 1e-12..1e-2 Y)\n"
           "  reference failures (not judged, counted): %ld random, %ld grazing\n"
           "  errors |t - t_ref| in T_F; missed = no contact or a later one (> 1e-3 T_F off); "
           "times: best of %d passes for every setting\n\n",
           n_rand, n_graz, ref_fail[0], ref_fail[1], PASSES);
    printf("%-25s %5s %9s %9s %8s %7s | %8s %8s %8s %6s | %8s %6s %5s %4s\n", "setting", "evals",
           "ns/search", "ns/impact", "ns/T_F", "traj/s", "rand p50", "rand p99", "rand max",
           "missed", "graz p99", "missed", ">1e-6", ">thr");
    for (size_t i = 0; i < NSET; i++) {
        const result *r = &res[i];
        char thr[16], ev[16];
        snprintf(thr, sizeof thr, settings[i].certified ? "%ld" : "-", r->missed_deep);
        if (settings[i].certified)
            snprintf(ev, sizeof ev, "%.1f", r->evals);
        else
            snprintf(ev, sizeof ev, "-");
        printf("%-25s %5s %9.0f %9.0f %8.0f %7.1f | %8.1e %8.1e %8.1e %6ld | %8.1e %6ld %5ld %4s\n",
               settings[i].label, ev, r->ns_search, r->ns_impact, r->ns_TF, r->traj_per_s,
               r->med[0], r->p99[0], r->max[0], r->missed[0], r->p99[1], r->missed[1],
               r->missed_1e6, thr);
    }
    const result *p3 = &res[PAPER_DT3];
    printf("\n  against paper dt=1e-3 (ytol 1e-4 Y), where the setting is at least as accurate "
           "(rand p99 and grazing misses):\n");
    int met = 0;
    for (size_t i = 0; i < NSET; i++) {
        if (!settings[i].certified || !(res[i].p99[0] <= p3->p99[0]) ||
            res[i].missed[1] > p3->missed[1])
            continue;
        const double x_s = p3->ns_search / res[i].ns_search, x_i = p3->ns_impact / res[i].ns_impact,
                     x_T = p3->ns_TF / res[i].ns_TF;
        printf("    %-22s %5.1fx cheaper per search, %5.1fx per impact, %5.1fx per T_F\n",
               settings[i].label, x_s, x_i, x_T);
        met += x_s >= 10.0 && x_i >= 10.0;
    }
    printf("  target (>= 10x cheaper per impact at equal or better accuracy): %s\n",
           met ? "met by some certified setting" : "NOT met on this machine");
    for (size_t i = 0; i < NSET; i++)
        if (res[i].traj_failures)
            printf("  note: %s: %ld trajectories ended on an error before T = 80\n",
                   settings[i].label, res[i].traj_failures);
    printf("  (trajectories: paper law at gamma/gamma_F = " DL_STR(DL_PAPER_GAMMA_RATIO) " to T = "
        DL_STR(DL_PAPER_T_MAX) "; certified computes the "
           "paper's shadowing as its dt -> 0 limit, whose grazing cascades count as impacts: "
           "compare ns/T_F)\n");
    printf("\n  ensemble statistics at gamma/gamma_F = " DL_STR(DL_PAPER_GAMMA_RATIO)
        ": %zu starts to T = %g, 95%% bootstrap "
           "intervals over the starts;\n  z = difference from the family's finest setting over "
           "the combined bootstrap error (|z| < 2: consistent)\n",
           n_starts, T_ens);
    printf("  %-25s %8s %19s %6s | %9s %21s %6s | %6s\n", "setting", "v sd", "95% CI (cm/s)", "z",
           "D", "95% CI (lambda^2/T_F)", "z", "wall s");
    for (size_t i = 0; i < NSET; i++) {
        const result *r = &res[i];
        const size_t ref = settings[i].ref;
        if (!r->ens_ok) {
            printf("  %-25s (ensemble failed)\n", settings[i].label);
            continue;
        }
        printf("  %-25s %8.4f [%8.4f, %8.4f] %6.2f | %9.3e [%9.3e, %9.3e] %6.2f | %6.1f\n",
               settings[i].label, r->vsd.estimate, r->vsd.lo, r->vsd.hi,
               i == ref ? 0.0 : zscore(&r->vsd, &res[ref].vsd), r->D.estimate, r->D.lo, r->D.hi,
               i == ref ? 0.0 : zscore(&r->D, &res[ref].D), r->ens_s);
    }
    printf("  both families compute the paper's physics: the certified rows its dt -> 0 limit (the\n"
           "  converged model), so paper mode's statistics approach theirs as dt falls (droplab\n"
           "  converge measures that on the paper's own ensembles).\n");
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
                  "graz_missed_deeper_than_threshold = -1: no declared threshold (paper); "
                  "ensemble at gamma/gamma_F = " DL_STR(DL_PAPER_GAMMA_RATIO)
                      ", 95%% bootstrap intervals, z against the "
                  "family's finest setting\n");
    fprintf(o.fp, "setting,solver,dt_TF,tol_TF,ytol_Y,evals_per_search,ns_per_search,ns_per_impact,"
                  "ns_per_TF,trajectories_per_s,"
                  "rand_median_err_TF,rand_p99_err_TF,rand_max_err_TF,rand_missed,"
                  "graz_median_err_TF,graz_p99_err_TF,graz_max_err_TF,graz_missed,"
                  "graz_missed_dip_gt_1e-6,graz_missed_deeper_than_threshold,"
                  "vel_sd_cm_per_s,vel_sd_lo_cm_per_s,vel_sd_hi_cm_per_s,z_vel_sd,"
                  "D_lambda2_per_TF,D_lo_lambda2_per_TF,D_hi_lambda2_per_TF,z_D\n");
    for (size_t i = 0; i < NSET; i++) {
        const setting *s = &settings[i];
        const result *r = &res[i];
        fprintf(o.fp, "%s,%s,%g,%g,%g,%.2f,%.1f,%.1f,%.1f,%.3f,%.3g,%.3g,%.3g,%ld,%.3g,%.3g,%.3g,"
                      "%ld,%ld,%ld,%.5g,%.5g,%.5g,%.3g,%.5g,%.5g,%.5g,%.3g\n",
                s->label, s->certified ? "certified" : "paper", s->certified ? 0.0 : s->dt,
                s->certified ? s->tol : 0.0, s->certified ? 0.0 : s->ptol,
                s->certified ? r->evals : -1.0, r->ns_search, r->ns_impact, r->ns_TF,
                r->traj_per_s, r->med[0], r->p99[0], r->max[0], r->missed[0], r->med[1],
                r->p99[1], r->max[1], r->missed[1], r->missed_1e6,
                s->certified ? r->missed_deep : -1L, r->vsd.estimate, r->vsd.lo, r->vsd.hi,
                zscore(&r->vsd, &res[s->ref].vsd), r->D.estimate, r->D.lo, r->D.hi,
                zscore(&r->D, &res[s->ref].D));
    }
    if (dl_out_commit(&o, &err) != DL_OK) {
        cli_error("bench", "%s", err.msg);
        return 1;
    }
    return 0;
}

/* Cost per search (x) against the p99 impact-time error on random launches
 * (y), both logarithmic, each setting a labelled point (an error of 0 drawn
 * at 1e-17). */
static int write_plot(const char *dir, const result *res)
{
    double x[NSET], y[NSET], lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (size_t i = 0; i < NSET; i++) {
        x[i] = res[i].ns_search;
        y[i] = fmax(res[i].p99[0], 1e-17);
        lo[0] = fmin(lo[0], log10(x[i]));
        hi[0] = fmax(hi[0], log10(x[i]));
        lo[1] = fmin(lo[1], log10(y[i]));
        hi[1] = fmax(hi[1], log10(y[i]));
    }
    /* each family its own series, in setting order: certified, paper */
    double fx[2][NSET], fy[2][NSET];
    const char *lab[2][NSET];
    size_t nf[2] = {0, 0};
    for (size_t i = 0; i < NSET; i++) {
        const int k = settings[i].certified ? 0 : 1;
        fx[k][nf[k]] = x[i];
        fy[k][nf[k]] = y[i];
        lab[k][nf[k]++] = settings[i].label;
    }
    plot pl;
    plot_init(&pl, "droplab bench --suite solver: cost against accuracy (random launches)",
              "cost per contact search, ns (log scale)", "p99 impact-time error, T_F (log scale)");
    pl.log_x = pl.log_y = 1;
    pl.fixed_x = pl.fixed_y = 1; /* whole decades around the points */
    pl.xmin = pow(10.0, floor(lo[0] - 0.2));
    pl.xmax = pow(10.0, ceil(hi[0] + 0.2));
    pl.ymin = pow(10.0, floor(lo[1] - 0.5));
    pl.ymax = pow(10.0, ceil(hi[1] + 0.5));
    pl.legend = 2;
    const plot_series fam[2] = {
        {.style = PLOT_POINTS, .label = "certified", .x = fx[0], .y = fy[0], .n = nf[0],
         .rgb = {0.0, 0.35, 0.8}, .width = 5.0, .point_labels = lab[0]},
        {.style = PLOT_POINTS, .label = "paper (stepped)", .x = fx[1], .y = fy[1], .n = nf[1],
         .rgb = {0.85, 0.2, 0.1}, .width = 5.0, .point_labels = lab[1]},
    };
    dl_err err;
    char path[1024];
    snprintf(path, sizeof path, "%s/bench_solver.png", dir);
    int rc = 0;
    for (int k = 0; k < 2 && !rc; k++)
        if (nf[k] && plot_add(&pl, &fam[k], &err) != DL_OK)
            rc = 1;
    if (!rc && plot_write(&pl, path, NULL, &err) != DL_OK)
        rc = 1;
    if (rc)
        cli_error("bench", "%s", err.msg);
    plot_free(&pl);
    /* drop cairo's font caches, so that leak checkers see only our memory */
    plot_shutdown();
    return rc;
}

static int run(const bench_opts *o)
{
    dl_model m;
    if (bench_default_model(&m))
        return 1;
    const size_t n_rand = o->quick ? 1000 : 10000;
    const int per_decade = o->quick ? 10 : 100;
    const long n_traj = o->quick ? 10 : 60;
    const size_t n_starts = o->quick ? 20 : 200;
    const double T_ens = o->quick ? 40.0 : 400.0;
    const long boot = o->quick ? 100 : DL_DEFAULT_BOOTSTRAP;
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
    long ref_fail[2] = {0, 0};
    for (size_t i = 0; i < n_rand; i++) {
        random_launch(r, &m, &rand_s[i]);
        ref_fail[0] += !reference(&m, &rand_s[i]);
    }
    size_t ng = 0;
    for (int e = -12; e < -1; e++)
        for (int i = 0; i < per_decade; i++)
            if (grazing_launch(r, &m, pow(10.0, (double)e + gsl_rng_uniform(r)), &graz_s[ng])) {
                ref_fail[1] += !graz_s[ng].ref_ok;
                ng++;
            }
    cli_progress_update(&pg, 2.0);
    for (size_t i = 0; i < NSET; i++) {
        dl_model mm = m;
        evaluate(&settings[i], &mm, rand_s, n_rand, 0, &res[i], buf);
        evaluate(&settings[i], &mm, graz_s, ng, 1, &res[i], buf);
        trajectories(&settings[i], n_traj, &res[i]);
        ensemble(&settings[i], n_starts, T_ens, boot, &res[i]);
        cli_progress_update(&pg, (double)(i + 3));
    }
    paired_timing(&m, rand_s, n_rand, o->quick ? 5 : 20, res);
    cli_progress_end(&pg);
    if (o->json)
        json(res, n_rand, ng, ref_fail, n_starts, T_ens);
    else
        table(res, n_rand, ng, ref_fail, n_starts, T_ens);
    int rc = 0;
    if (o->out)
        rc = write_csv(o->out, res, &m.params) || write_plot(o->out, res);
    gsl_rng_free(r);
    free(rand_s);
    free(graz_s);
    free(buf);
    free(res);
    return rc;
}

const bench_suite bench_solver = {"solver",
                                  "contact solvers: cost vs impact-time error, missed contacts, "
                                  "ensemble statistics",
                                  run};
