/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The statistics commands' writers: each CSV (parameter lines from
 * dl_write_header, units in the column names) and its figure (PNG + SVG),
 * into the command's output folder. */
#include "stats_cli.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dl_params.h"
#include "dl_sampler.h"
#include "plot.h"

static FILE *csv_open(const st_opts *o, outdir *d, const char *name, const char *what,
                      const dl_params *p, size_t starts, double T_max, const double *gammas,
                      size_t ngamma);

FILE *st_csv_open(const st_opts *o, outdir *d, const char *name, const char *what,
                      const dl_params *p, size_t starts, double T_max)
{
    return csv_open(o, d, name, what, p, starts, T_max, NULL, 0);
}

/* The header of a file with one row per gamma, numerics said for either
 * solver: paper mode's dependence on dt, or the converged model's
 * tolerance. */
static FILE *csv_open(const st_opts *o, outdir *d, const char *name, const char *what,
                      const dl_params *p, size_t starts, double T_max, const double *gammas,
                      size_t ngamma)
{
    const char *path = outdir_file(d, name);
    FILE *fp = fopen(path, "w");
    if (!fp) {
        cli_error(o->cmd, "%s/%s: %s", d->final, name, strerror(errno));
        return NULL;
    }
    char buf[512];
    snprintf(buf, sizeof buf, "%s: %s (solver %s, %zu starts, T_max %g T_F)", o->cmd, what,
             o->solver, starts, T_max);
    if (gammas && ngamma)
        dl_write_header_swept(fp, buf, p, "bath", "gamma_ratio", gammas[0], gammas[ngamma - 1],
                              ngamma);
    else
        dl_write_header(fp, buf, p);
    if (strcmp(o->solver, "paper") == 0)
        fprintf(fp, "# numerics: paper mode, fixed search steps dt = %g T_F: its statistics "
                    "depend on dt (the converged model: --solver certified; droplab converge)\n",
                p->dt_TF);
    else
        fprintf(fp, "# numerics: the converged model (solver %s, tolerance %g T_F): no step, the "
                    "dt -> 0 limit; statistics move only with the tolerance (droplab converge)\n",
                o->solver, p->solver_tolerance);
    return fp;
}

int st_csv_close(const st_opts *o, outdir *d, FILE *fp, const char *name)
{
    int bad = ferror(fp) != 0;
    if (fclose(fp) != 0)
        bad = 1;
    if (bad)
        cli_error(o->cmd, "%s/%s: write error", d->final, name);
    return bad;
}

int st_figure(const st_opts *o, outdir *d, const plot *pl, const char *stem)
{
    if (o->no_figures) /* a scene that asks for the CSV only */
        return 0;
    char png[128], svg[128], ppath[1200], spath[1200];
    snprintf(png, sizeof png, "%s.png", stem);
    snprintf(svg, sizeof svg, "%s.svg", stem);
    snprintf(ppath, sizeof ppath, "%s", outdir_file(d, png));
    snprintf(spath, sizeof spath, "%s", outdir_file(d, svg));
    dl_err err;
    if (plot_write(pl, ppath, spath, &err) != DL_OK) {
        cli_error(o->cmd, "%s", err.msg);
        return 1;
    }
    return 0;
}

/* ---- velocity ------------------------------------------------------------ */

/* Display bins shared by one or two models: about 60 over mean +- 4.5 sd of
 * the wider, whole multiples of the fine bin width, edges on fine-bin
 * edges. */
typedef struct vel_bins {
    double lo, w;
    size_t n;
} vel_bins;

static vel_bins velocity_bins(const gsl_histogram *f, const st_velocity *v, const st_velocity *cv)
{
    double fw = (f->range[f->n] - f->range[0]) / (double)f->n;
    double sd = cv ? fmax(v->s.sd, cv->s.sd) : v->s.sd;
    double a = v->s.mean - 4.5 * sd, b = v->s.mean + 4.5 * sd;
    if (cv) {
        a = fmin(a, cv->s.mean - 4.5 * sd);
        b = fmax(b, cv->s.mean + 4.5 * sd);
    }
    vel_bins vb;
    vb.w = fmax(1.0, round(9.0 * sd / 60.0 / fw)) * fw;
    vb.lo = f->range[0] + floor((a - f->range[0]) / vb.w) * vb.w;
    vb.n = (size_t)ceil((b - vb.lo) / vb.w) + 1;
    return vb;
}

/* One model's histogram on the display bins: its CSV, and the bin centres,
 * densities and log densities for the figures (each vb.n long). */
static int velocity_csv(const st_opts *o, outdir *d, const char *name, const dl_params *p,
                        const dl_ens_result *r, const st_velocity *v, int stepped,
                        const vel_bins *vb, double *xc, double *dens, double *ld)
{
    gsl_histogram *h = dl_hist_rebin(r->hist, vb->lo, vb->lo + (double)vb->n * vb->w, vb->n);
    if (!h) {
        cli_error(o->cmd, "cannot rebin the velocity histogram");
        return 1;
    }
    FILE *fp = st_csv_open(o, d, name, "velocity histogram", p, r->n_starts, r->T_max);
    if (!fp) {
        gsl_histogram_free(h);
        return 1;
    }
    fprintf(fp, "# %ld velocities from %zu starts at gamma/gamma_F = %.6g, sampled every 1/30 s "
                "(%s); %ld exact zeros dropped; %ld outside the fine range\n",
            v->s.n, r->n_starts, r->gamma_ratio,
            stepped ? "first in-flight step after each boundary, paper mode's grid"
                    : "exactly at each boundary",
            r->vel_zeros, r->hist_outside);
    fprintf(fp, "# normal fit: mean %.6f cm/s, sd %.6f cm/s\n"
                "# the excess within |v| < 0.05 cm/s is the model's: stalls, a burst of impacts "
                "damping v_x to almost 0 (docs/findings.md, section 10)\n",
            v->s.mean, v->s.sd);
    fprintf(fp, "v_lo_cm_per_s,v_hi_cm_per_s,v_mid_cm_per_s,count,density_s_per_cm,"
                "log_density,fit_density_s_per_cm,fit_log_density\n");
    double total = (double)v->s.n;
    for (size_t i = 0; i < vb->n; i++) {
        double a, b;
        gsl_histogram_get_range(h, i, &a, &b);
        double c = gsl_histogram_get(h, i);
        xc[i] = 0.5 * (a + b);
        dens[i] = c / (total * vb->w);
        ld[i] = c > 0.0 ? log(dens[i]) : nan("");
        double fit = dl_normal_pdf(xc[i], v->s.mean, v->s.sd);
        fprintf(fp, "%.6f,%.6f,%.6f,%.0f,%.8g,%.8g,%.8g,%.8g\n", a, b, xc[i], c, dens[i], ld[i],
                fit, log(fit));
    }
    gsl_histogram_free(h);
    return st_csv_close(o, d, fp, name);
}

static int solver_stepped(const char *name)
{
    const dl_solver *s = dl_solver_find(name);
    return s && (s->caps & DL_SOLVER_STEPPED);
}

enum { VEL_NC = 300 }; /* points of a smooth fitted curve */

static void normal_curve(double a, double b, const st_velocity *v, double *cx, double *cy,
                         double *cl)
{
    for (int i = 0; i < VEL_NC; i++) {
        cx[i] = a + (b - a) * i / (VEL_NC - 1.0);
        cy[i] = dl_normal_pdf(cx[i], v->s.mean, v->s.sd);
        if (cl)
            cl[i] = log(cy[i]);
    }
}

/* The histogram figure: one model, or paper mode with the converged model
 * beside it (cv != NULL) on the same bins; then the bins holding v = 0 are
 * marked and their spike explained in the legend (the model's own:
 * docs/findings.md, section 10). */
static int velocity_figure(const st_opts *o, outdir *d, const dl_params *p,
                           const dl_ens_result *r, const st_velocity *v, const st_velocity *cv,
                           const vel_bins *vb, const double *xc, const double *dens,
                           const double *cdens)
{
    double cx[VEL_NC], cy[VEL_NC], ccy[VEL_NC];
    normal_curve(xc[0], xc[vb->n - 1], v, cx, cy, NULL);
    if (cv)
        normal_curve(xc[0], xc[vb->n - 1], cv, cx, ccy, NULL);
    char title[160], lab[4][96];
    snprintf(title, sizeof title, "Velocity distribution, γ/γ_F = %.3f (%zu starts, T = %g T_F)",
             r->gamma_ratio, r->n_starts, r->T_max);
    const int stepped = solver_stepped(o->solver);
    if (stepped)
        snprintf(lab[0], sizeof lab[0], "paper mode (dt = %g%s), 30 Hz samples", p->dt_TF,
                 dl_dt_as_published(p->dt_TF) ? ", as published" : "");
    else
        snprintf(lab[0], sizeof lab[0], "solver %s, 30 Hz samples", o->solver);
    snprintf(lab[1], sizeof lab[1], "%snormal fit: sd %.3f cm/s; excess kurtosis %.2f",
             cv ? "paper mode's " : "", v->s.sd, v->s.kurtosis);
    if (cv) {
        snprintf(lab[2], sizeof lab[2], "converged model (dt → 0), the same starts");
        snprintf(lab[3], sizeof lab[3], "converged model's normal fit: sd %.3f cm/s; excess kurtosis %.2f",
                 cv->s.sd, cv->s.kurtosis);
    }
    /* the bin holding v = 0, on each histogram */
    double zx[2], zy[2];
    size_t nz = 0, k0 = (size_t)floor((0.0 - vb->lo) / vb->w);
    if (cv && 0.0 >= vb->lo && k0 < vb->n) {
        zx[nz] = xc[k0];
        zy[nz++] = dens[k0];
        if (cv) {
            zx[nz] = xc[k0];
            zy[nz++] = cdens[k0];
        }
    }
    plot pl;
    plot_init(&pl, title, "v (cm/s)", "probability density (s/cm)");
    double top = 0.0;
    for (size_t i = 0; i < vb->n; i++)
        top = fmax(top, fmax(dens[i], cv ? cdens[i] : 0.0));
    pl.fixed_y = 1; /* room above the bars for the legend */
    pl.ymin = 0.0;
    pl.ymax = (cv ? 1.75 : 1.35) * top;
    /* bars first, then the fits over both */
    plot_series s[5] = {
        {.style = PLOT_BARS, .label = lab[0], .x = xc, .y = dens, .n = vb->n, .bar_width = vb->w,
         .rgb = {0.45, 0.62, 0.85}, .alpha = cv ? 0.6 : 1.0},
        {.style = PLOT_BARS, .label = lab[2], .x = xc, .y = cdens, .n = vb->n,
         .bar_width = vb->w, .rgb = {0.98, 0.65, 0.35}, .alpha = 0.5},
        {.style = PLOT_LINE, .label = lab[1], .x = cx, .y = cy, .n = VEL_NC,
         .rgb = {0.0, 0.3, 0.65}, .width = 2.5},
        {.style = PLOT_LINE, .label = lab[3], .x = cx, .y = ccy, .n = VEL_NC,
         .rgb = {0.85, 0.35, 0.05}, .width = 2.5},
        {.style = PLOT_POINTS, .label = "v = 0: its spike is stalls after bursts of impacts",
         .x = zx, .y = zy, .n = nz, .rgb = {0.1, 0.1, 0.1}, .width = 3.5},
    };
    if (!cv) { /* one model: its fit in red */
        s[2].rgb[0] = 0.8;
        s[2].rgb[1] = 0.1;
        s[2].rgb[2] = 0.1;
    }
    dl_err err;
    int rc = 0;
    for (size_t i = 0; !rc && i < 5; i++)
        if ((cv || (i != 1 && i != 3)) && (i != 4 || nz) && plot_add(&pl, &s[i], &err))
            rc = 1;
    if (!rc)
        rc = st_figure(o, d, &pl, "fig_velocity_histogram");
    plot_free(&pl);
    return rc;
}

/* The log density (the normal fit is the parabola); paper mode's. */
static int log_density_figure(const st_opts *o, outdir *d, const dl_ens_result *r,
                              const st_velocity *v, const vel_bins *vb, const double *xc,
                              const double *ld)
{
    double cx[VEL_NC], cy[VEL_NC], cl[VEL_NC];
    normal_curve(xc[0], xc[vb->n - 1], v, cx, cy, cl);
    char title[160];
    snprintf(title, sizeof title, "Log density of velocities, γ/γ_F = %.3f", r->gamma_ratio);
    plot pl;
    plot_init(&pl, title, "v (cm/s)", "ln(probability density / (s/cm))");
    plot_series sp = {.style = PLOT_POINTS, .label = "simulation", .x = xc, .y = ld, .n = vb->n,
                      .rgb = {0.0, 0.3, 0.65}};
    plot_series sl = {.style = PLOT_LINE, .label = "normal fit (parabola)", .x = cx, .y = cl,
                      .n = VEL_NC, .rgb = {0.8, 0.1, 0.1}};
    /* y limits from the data: the parabola falls without bound */
    double ymin = INFINITY, ymax = -INFINITY;
    for (size_t i = 0; i < vb->n; i++)
        if (isfinite(ld[i])) {
            ymin = fmin(ymin, ld[i]);
            ymax = fmax(ymax, ld[i]);
        }
    if (isfinite(ymin)) {
        pl.fixed_y = 1;
        pl.ymin = ymin - 0.5;
        pl.ymax = ymax + 0.5;
    }
    dl_err err;
    int rc = plot_add(&pl, &sp, &err) || plot_add(&pl, &sl, &err);
    if (!rc)
        rc = st_figure(o, d, &pl, "fig_log_density");
    plot_free(&pl);
    return rc;
}

int st_write_velocity_pair(const st_opts *o, outdir *d, const dl_params *p,
                           const dl_ens_result *r, const st_velocity *v, const dl_params *pc,
                           const dl_ens_result *rc, const st_velocity *cv)
{
    if (!rc)
        cv = NULL;
    vel_bins vb = velocity_bins(r->hist, v, cv);
    double *xc = malloc(4 * vb.n * sizeof *xc), *dens = xc + vb.n, *ld = xc + 2 * vb.n,
           *cdens = xc + 3 * vb.n;
    if (!xc)
        return 1;
    int bad = velocity_csv(o, d, "velocity_histogram.csv", p, r, v, solver_stepped(o->solver),
                           &vb, xc, dens, ld);
    if (!bad && cv) {
        /* the converged model's own CSV, its numerics in its header */
        st_opts oc = *o;
        oc.solver = "certified";
        double *cxc = malloc(2 * vb.n * sizeof *cxc);
        bad = !cxc || velocity_csv(&oc, d, "velocity_histogram_converged.csv", pc, rc, cv, 0, &vb,
                                   cxc, cdens, cxc + vb.n);
        free(cxc);
    }
    bad = bad || velocity_figure(o, d, p, r, v, cv, &vb, xc, dens, cdens) ||
          log_density_figure(o, d, r, v, &vb, xc, ld);
    free(xc);
    return bad;
}

int st_write_velocity(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                      const st_velocity *v)
{
    return st_write_velocity_pair(o, d, p, r, v, NULL, NULL, NULL);
}

/* ---- diffusion ----------------------------------------------------------- */

int st_write_diffusion(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                       const st_diff *df)
{
    const dl_diffusion *dd = &r->diff;
    size_t K = dd->K;
    FILE *fp = st_csv_open(o, d, "diffusion.csv", "diffusivity d(T)", p, r->n_starts, r->T_max);
    if (!fp)
        return 1;
    fprintf(fp, "# d(T) = (T_F/lambda_F^2) sigma^2(T)/(2T); paper: ensemble variance (N - 1) of "
                "x(T) - x0; code: mean square over N of x(last impact <= T) - x0\n"
                "# D = mean of d over the last %zu sample times: paper %.8g, code %.8g "
                "lambda_F^2/T_F; shown: %s\n",
            r->tail, df->D[0], df->D[1], st_conv_name(o->conv));
    fprintf(fp, "T_TF,t_s,d_paper_lambda2_per_TF,d_paper_se_lambda2_per_TF,d_code_lambda2_per_TF,"
                "msd_paper_lambda2\n");
    double *x = malloc(4 * K * sizeof *x), *y = x + K, *lo = x + 2 * K, *hi = x + 3 * K;
    if (!x) {
        fclose(fp);
        return 1;
    }
    for (size_t k = 0; k < K; k++) {
        double dp = dl_diffusion_d(dd, DL_DCONV_PAPER, k), se = dl_diffusion_d_se(dd, k);
        double dc = dl_diffusion_d(dd, DL_DCONV_CODE, k);
        fprintf(fp, "%.6f,%.6f,%.8g,%.8g,%.8g,%.8g\n", dd->T[k], dl_T_to_s(p, dd->T[k]), dp, se,
                dc, 2.0 * dd->T[k] * dp);
        x[k] = dd->T[k];
        y[k] = o->conv == DL_DCONV_PAPER ? dp : dc;
        lo[k] = y[k] - se;
        hi[k] = y[k] + se;
    }
    int rc = st_csv_close(o, d, fp, "diffusion.csv");
    char title[160], lab[160], blab[160];
    snprintf(title, sizeof title, "Diffusivity, γ/γ_F = %.3f (%zu starts, %s convention)",
             r->gamma_ratio, r->n_starts, st_conv_name(o->conv));
    snprintf(lab, sizeof lab, "D = %.4f [%.4f, %.4f] (last %zu T)", df->D[o->conv],
             df->ci[o->conv].lo, df->ci[o->conv].hi, r->tail);
    snprintf(blab, sizeof blab, "one-sigma band");
    plot pl;
    plot_init(&pl, title, "T (Faraday periods T_F)", "d(T) (λ_F²/T_F)");
    double Dv = df->D[o->conv];
    plot_series sb = {.style = PLOT_BAND, .label = blab, .x = x, .y = lo, .y2 = hi, .n = K,
                      .rgb = {0.45, 0.62, 0.85}, .alpha = 0.4};
    plot_series sl = {.style = PLOT_LINE, .label = "d(T)", .x = x, .y = y, .n = K,
                      .rgb = {0.0, 0.3, 0.65}};
    plot_series sD = {.style = PLOT_HLINE, .label = lab, .x = &Dv, .y = &Dv, .n = 1,
                      .rgb = {0.8, 0.1, 0.1}};
    dl_err err;
    pl.fixed_y = 1;
    pl.ymin = 0.0;
    pl.ymax = 0.0;
    for (size_t k = K / 10; k < K; k++)
        pl.ymax = fmax(pl.ymax, hi[k]);
    pl.ymax = pl.ymax > 0.0 ? 1.3 * pl.ymax : 1.0;
    if (!rc && (plot_add(&pl, &sb, &err) || plot_add(&pl, &sl, &err) || plot_add(&pl, &sD, &err)))
        rc = 1;
    if (!rc)
        rc = st_figure(o, d, &pl, "fig_diffusion");
    plot_free(&pl);
    free(x);
    return rc;
}

int st_write_dispersion(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r)
{
    if (!r->paths)
        return 0;
    size_t K = r->diff.K, N = r->n_starts;
    FILE *fp = st_csv_open(o, d, "dispersion.csv", "displacements of every start", p, r->n_starts,
                        r->T_max);
    if (!fp)
        return 1;
    fprintf(fp, "start,x0_lambda,T_TF,t_s,dx_lambda,dx_mm\n");
    for (size_t i = 0; i < N; i++)
        for (size_t k = 0; k < K; k++)
            fprintf(fp, "%zu,%.6f,%.6f,%.6f,%.8f,%.6f\n", i, r->x0[i], r->diff.T[k],
                    dl_T_to_s(p, r->diff.T[k]), r->paths[i * K + k],
                    dl_x_to_mm(p, r->paths[i * K + k]));
    int rc = st_csv_close(o, d, fp, "dispersion.csv");
    double *t = malloc((K + 1) * 3 * sizeof *t), *env = t + K + 1, *nenv = t + 2 * (K + 1);
    double *ys = malloc(N * (K + 1) * sizeof *ys);
    plot pl;
    char title[160];
    snprintf(title, sizeof title, "Dispersion of %zu trajectories, γ/γ_F = %.3f", N,
             r->gamma_ratio);
    plot_init(&pl, title, "t (s)", "x(t) − x₀ (mm)");
    dl_err err;
    if (!t || !ys)
        rc = 1;
    double D = dl_diffusion_D(&r->diff, DL_DCONV_PAPER, r->tail);
    for (size_t k = 0; !rc && k <= K; k++) {
        double T = k ? r->diff.T[k - 1] : 0.0;
        t[k] = dl_T_to_s(p, T);
        env[k] = dl_x_to_mm(p, 2.0 * sqrt(2.0 * D * T));
        nenv[k] = -env[k];
    }
    for (size_t i = 0; !rc && i < N; i++) {
        ys[i * (K + 1)] = 0.0;
        for (size_t k = 0; k < K; k++)
            ys[i * (K + 1) + k + 1] = dl_x_to_mm(p, r->paths[i * K + k]);
        plot_series s = {.style = PLOT_LINE, .x = t, .y = ys + i * (K + 1), .n = K + 1,
                         .rgb = {0.1, 0.3, 0.6}, .alpha = 0.25, .width = 0.8};
        if (i == 0)
            s.label = "one line per start";
        if (plot_add(&pl, &s, &err))
            rc = 1;
    }
    plot_series e1 = {.style = PLOT_DASHED, .label = "±2 √(2 D t)", .x = t, .y = env,
                      .n = K + 1, .rgb = {0.8, 0.1, 0.1}, .width = 2.5};
    plot_series e2 = e1;
    e2.label = NULL;
    e2.y = nenv;
    pl.legend = 2;
    if (!rc && (plot_add(&pl, &e1, &err) || plot_add(&pl, &e2, &err)))
        rc = 1;
    if (!rc)
        rc = st_figure(o, d, &pl, "fig_dispersion");
    plot_free(&pl);
    free(t);
    free(ys);
    return rc;
}

/* D against sqrt(gamma/gamma_F - 1), each point with its bootstrap interval
 * as a band: one model, or paper mode and the converged model (yc != NULL)
 * on the same starts. */
static int sweep_figure(const st_opts *o, const dl_params *p, outdir *d, const dl_ens_result *r,
                        size_t n, const double *x, const double *y, const double *lo,
                        const double *hi, const double *yc, const double *loc, const double *hic)
{
    char title[160], ylab[96], blab[64], plab[96];
    if (yc)
        snprintf(title, sizeof title, "D against forcing: paper mode and converged model (%zu "
                 "starts, T = %g T_F)", r[0].n_starts, r[0].T_max);
    else
        snprintf(title, sizeof title, "D against forcing, solver %s (%zu starts, T = %g T_F)",
                 o->solver, r[0].n_starts, r[0].T_max);
    snprintf(ylab, sizeof ylab, "D (λ_F²/T_F), d(T) as %s",
             o->conv == DL_DCONV_PAPER ? "in the paper" : "in the author's code");
    char cblab[64];
    snprintf(blab, sizeof blab, "%s%.0f %% bootstrap interval", yc ? "paper mode, " : "",
             100.0 * o->level);
    snprintf(cblab, sizeof cblab, "converged model, %.0f %% bootstrap interval",
             100.0 * o->level);
    if (solver_stepped(o->solver))
        snprintf(plab, sizeof plab, "paper mode (dt = %g%s)", p->dt_TF,
                 dl_dt_as_published(p->dt_TF) ? ", as published" : "");
    else
        snprintf(plab, sizeof plab, "solver %s", o->solver);
    plot pl;
    plot_init(&pl, title, "√(γ/γ_F − 1)", ylab);
    pl.legend = 2;
    plot_series s[6] = {
        {.style = PLOT_BAND, .label = blab, .x = x, .y = lo, .y2 = hi, .n = n,
         .rgb = {0.45, 0.62, 0.85}, .alpha = 0.4},
        {.style = PLOT_LINE, .x = x, .y = y, .n = n, .rgb = {0.0, 0.3, 0.65}, .width = 1.2},
        {.style = PLOT_POINTS, .label = plab, .x = x, .y = y, .n = n, .rgb = {0.0, 0.3, 0.65}},
        {.style = PLOT_BAND, .label = cblab, .x = x, .y = loc, .y2 = hic, .n = n,
         .rgb = {0.95, 0.6, 0.4}, .alpha = 0.35},
        {.style = PLOT_LINE, .x = x, .y = yc, .n = n, .rgb = {0.8, 0.3, 0.1}, .width = 1.2},
        {.style = PLOT_POINTS, .label = "converged model (dt → 0)", .x = x, .y = yc, .n = n,
         .rgb = {0.8, 0.3, 0.1}},
    };
    dl_err err;
    int rc = 0;
    for (size_t i = 0; !rc && i < (yc ? 6u : 3u); i++)
        rc = plot_add(&pl, &s[i], &err) != DL_OK;
    if (!rc)
        rc = st_figure(o, d, &pl, "fig_D_vs_forcing");
    plot_free(&pl);
    return rc;
}

int st_write_sweep(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                   const st_diff *df, size_t n, const st_diff *dfc)
{
    double *gs = malloc(n * sizeof *gs);
    if (!gs)
        return 1;
    for (size_t i = 0; i < n; i++)
        gs[i] = r[i].gamma_ratio;
    FILE *fp = csv_open(o, d, "sweep.csv", "D against forcing", p, r[0].n_starts, r[0].T_max, gs, n);
    free(gs);
    if (!fp)
        return 1;
    fprintf(fp, "# D = mean of d(T) over the last %zu sample times; intervals: percentile "
                "bootstrap over starts at level %g\n",
            r[0].tail, o->level);
    if (dfc)
        fprintf(fp, "# D_converged: the same starts with the converged model (certified solver, "
                    "the dt -> 0 limit of paper mode), paper convention\n");
    fprintf(fp, "gamma_ratio,sqrt_gamma_ratio_minus_1,D_paper_lambda2_per_TF,D_paper_lo_lambda2_per_TF,"
                "D_paper_hi_lambda2_per_TF,D_code_lambda2_per_TF,D_code_lo_lambda2_per_TF,"
                "D_code_hi_lambda2_per_TF,D_paper_mm2_per_s%s\n",
            dfc ? ",D_converged_lambda2_per_TF,D_converged_lo_lambda2_per_TF,"
                  "D_converged_hi_lambda2_per_TF"
                : "");
    double *x = malloc(7 * n * sizeof *x), *y = x + n, *lo = x + 2 * n, *hi = x + 3 * n;
    double *yc = x + 4 * n, *loc = x + 5 * n, *hic = x + 6 * n;
    if (!x) {
        fclose(fp);
        return 1;
    }
    for (size_t i = 0; i < n; i++) {
        x[i] = sqrt(fmax(r[i].gamma_ratio - 1.0, 0.0));
        y[i] = df[i].D[o->conv];
        lo[i] = df[i].ci[o->conv].lo;
        hi[i] = df[i].ci[o->conv].hi;
        fprintf(fp, "%.6f,%.6f,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g", r[i].gamma_ratio, x[i],
                df[i].D[0], df[i].ci[0].lo, df[i].ci[0].hi, df[i].D[1], df[i].ci[1].lo,
                df[i].ci[1].hi, dl_D_to_mm2_s(p, df[i].D[0]));
        if (dfc) {
            yc[i] = dfc[i].D[o->conv];
            loc[i] = dfc[i].ci[o->conv].lo;
            hic[i] = dfc[i].ci[o->conv].hi;
            fprintf(fp, ",%.8g,%.8g,%.8g", dfc[i].D[0], dfc[i].ci[0].lo, dfc[i].ci[0].hi);
        }
        fputc('\n', fp);
    }
    int rc = st_csv_close(o, d, fp, "sweep.csv");
    rc = rc || sweep_figure(o, p, d, r, n, x, y, lo, hi, dfc ? yc : NULL, loc, hic);
    free(x);
    return rc;
}

int st_write_regimes(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                     size_t n)
{
    FILE *fp = st_csv_open(o, d, "regimes.csv", "residence times near the lambda/2 sites", p,
                         r[0].n_starts, r[0].T_max);
    if (!fp)
        return 1;
    dl_regime_rule rule;
    dl_regime_rule_default(&rule);
    rule.tau_c = o->tau_c;
    fprintf(fp, "# a stay lasts while the droplet is within %g lambda_F of its site (sites at "
                "multiples of lambda_F/2); trapped: the longest stay >= %g of the run; otherwise "
                "transient confinement if the time-weighted stay sum(t^2)/sum(t) > %g T_F, "
                "else erratic\n",
            r[0].res ? r[0].res[0].radius : 0.5, rule.trapped_fraction, rule.tau_c);
    fprintf(fp, "gamma_ratio,start,x0_lambda,stays,mean_stay_TF,weighted_stay_TF,longest_stay_TF,"
                "regime\n");
    for (size_t g = 0; g < n; g++)
        for (size_t i = 0; i < r[g].n_starts; i++) {
            const dl_residence *s = &r[g].res[i];
            double stays = (double)s->episodes + 1.0;
            fprintf(fp, "%.6f,%zu,%.6f,%.0f,%.6f,%.6f,%.6f,%s\n", r[g].gamma_ratio, i, r[g].x0[i],
                    stays, s->sum_t / stays, dl_residence_weighted(s), s->max_t,
                    dl_regime_name(dl_regime_classify(s, r[g].T_max, &rule)));
        }
    return st_csv_close(o, d, fp, "regimes.csv");
}

int st_write_residence(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                       size_t n)
{
    FILE *fp = st_csv_open(o, d, "residence_times.csv", "distribution of the stays near a site", p,
                        r[0].n_starts, r[0].T_max);
    if (!fp)
        return 1;
    fprintf(fp, "# stays of every start pooled; two bins per octave; the last stay of each start "
                "is censored at T_max (counted with its length so far)\n");
    fprintf(fp, "gamma_ratio,stay_lo_TF,stay_hi_TF,count,density_per_TF\n");
    enum { B = DL_RES_BINS };
    double *lx = malloc(n * B * 2 * sizeof *lx), *ly = lx ? lx + n * B : NULL;
    int rc = lx ? 0 : 1;
    for (size_t g = 0; !rc && g < n; g++) {
        double c[B] = {0}, total = 0.0;
        for (size_t i = 0; i < r[g].n_starts; i++)
            for (int b = 0; b < B; b++)
                c[b] += (double)r[g].res[i].hist[b];
        for (int b = 0; b < B; b++)
            total += c[b];
        for (int b = 0; b < B; b++) {
            double a = dl_residence_bin_lo(b), e = dl_residence_bin_lo(b + 1);
            double dens = total > 0.0 ? c[b] / (total * (e - a)) : 0.0;
            fprintf(fp, "%.6f,%.6g,%.6g,%.0f,%.8g\n", r[g].gamma_ratio, a, e, c[b], dens);
            lx[g * B + (size_t)b] = log10(sqrt(a * e));
            ly[g * B + (size_t)b] = c[b] > 0.0 ? log10(dens) : nan("");
        }
    }
    rc = rc || st_csv_close(o, d, fp, "residence_times.csv");
    plot pl;
    char title[160], labs[6][64];
    snprintf(title, sizeof title, "Stays near a site (%zu starts, T = %g T_F)", r[0].n_starts,
             r[0].T_max);
    plot_init(&pl, title, "log₁₀(stay / T_F)", "log₁₀(probability density / (1/T_F))");
    dl_err err;
    for (size_t g = 0; !rc && g < n && g < 6; g++) {
        snprintf(labs[g], sizeof labs[g], "γ/γ_F = %.3f", r[g].gamma_ratio);
        plot_series sl = {.style = PLOT_LINE, .label = labs[g], .x = lx + g * B, .y = ly + g * B,
                          .n = B, .width = 1.8};
        plot_series sp = {.style = PLOT_POINTS, .x = lx + g * B, .y = ly + g * B, .n = B,
                          .width = 3.0};
        memcpy(sl.rgb, plot_colours[g % 6], sizeof sl.rgb);
        memcpy(sp.rgb, plot_colours[g % 6], sizeof sp.rgb);
        if (plot_add(&pl, &sl, &err) || plot_add(&pl, &sp, &err))
            rc = 1;
    }
    if (!rc)
        rc = st_figure(o, d, &pl, "fig_residence_times");
    plot_free(&pl);
    free(lx);
    return rc;
}

/* ---- trajectories -------------------------------------------------------- */

typedef struct traj_buf {
    double *t, *x;
    size_t n, cap;
    const dl_params *p;
} traj_buf;

static void traj_sample(void *user, long k, dl_time T, double x)
{
    (void)k;
    traj_buf *b = user;
    if (b->n < b->cap) {
        b->t[b->n] = dl_T_to_s(b->p, dl_time_to_double(T));
        b->x[b->n] = dl_x_to_mm(b->p, x);
        b->n++;
    }
}

int st_write_trajectories(const st_opts *o, outdir *d, const dl_params *p0, const double *gammas,
                          size_t n, double x0, double T_max)
{
    const double dT = 0.25; /* T_F: resolves the flights' scale in x(t) */
    size_t cap = (size_t)(T_max / dT) + 2;
    traj_buf *b = calloc(n, sizeof *b);
    int rc = b ? 0 : 1;
    for (size_t g = 0; !rc && g < n; g++) {
        dl_params p = *p0;
        p.gamma_ratio = gammas[g];
        dl_model m;
        dl_err err;
        const dl_solver *solver = dl_solver_find(o->solver);
        b[g].t = malloc(cap * sizeof(double));
        b[g].x = malloc(cap * sizeof(double));
        b[g].cap = cap;
        b[g].p = p0;
        if (!b[g].t || !b[g].x || dl_model_init(&m, &p, &err) != DL_OK) {
            rc = 1;
            break;
        }
        dl_sim s;
        dl_sim_start(&s, &m, solver, x0, dl_time_make(0.0));
        dl_sampler smp;
        dl_sampler_init(&smp, dl_time_make(0.0), dT, &s.cur);
        if (dl_sim_run_sampled(&s, dl_time_make(T_max), &smp, traj_sample, &b[g], NULL, NULL,
                               &err) != DL_OK) {
            cli_error(o->cmd, "%s", err.msg);
            rc = 1;
            break;
        }
    }
    FILE *fp = rc ? NULL : st_csv_open(o, d, "trajectories.csv", "x(t) of one start", p0, 1, T_max);
    if (fp) {
        fprintf(fp, "# x0 = %g lambda_F, positions every %g T_F\n", x0, dT);
        fprintf(fp, "gamma_ratio,t_s,x_mm\n");
        for (size_t g = 0; g < n; g++)
            for (size_t k = 0; k < b[g].n; k++)
                fprintf(fp, "%.6f,%.6f,%.6f\n", gammas[g], b[g].t[k], b[g].x[k]);
        rc = st_csv_close(o, d, fp, "trajectories.csv");
    } else {
        rc = 1;
    }
    /* one figure per gamma: the regimes move on very different scales */
    for (size_t g = 0; !rc && g < n; g++) {
        plot pl;
        char title[160], lab[96], stem[64];
        snprintf(title, sizeof title, "Trajectory at γ/γ_F = %.3f from x₀ = %g λ_F", gammas[g], x0);
        snprintf(lab, sizeof lab, "x(t), sampled every %g T_F", dT);
        snprintf(stem, sizeof stem, "fig_trajectory_g%04.0f", 1000.0 * gammas[g]);
        plot_init(&pl, title, "t (s)", "x (mm)");
        pl.legend = 2;
        dl_err err;
        plot_series s = {.style = PLOT_LINE, .label = lab, .x = b[g].t, .y = b[g].x, .n = b[g].n,
                         .width = 1.6};
        memcpy(s.rgb, plot_colours[g % 6], sizeof s.rgb);
        if (plot_add(&pl, &s, &err))
            rc = 1;
        if (!rc)
            rc = st_figure(o, d, &pl, stem);
        plot_free(&pl);
    }
    for (size_t g = 0; b && g < n; g++) {
        free(b[g].t);
        free(b[g].x);
    }
    free(b);
    return rc;
}
