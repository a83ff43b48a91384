/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_stats.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_histogram.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>

/* ---- moments ------------------------------------------------------------ */

void dl_moments_init(dl_moments *m) { memset(m, 0, sizeof *m); }

void dl_moments_add(dl_moments *m, double x)
{
    double n1 = m->n, n = n1 + 1.0;
    double delta = x - m->mean, dn = delta / n, dn2 = dn * dn, term1 = delta * dn * n1;
    m->mean += dn;
    m->M4 += term1 * dn2 * (n * n - 3.0 * n + 3.0) + 6.0 * dn2 * m->M2 - 4.0 * dn * m->M3;
    m->M3 += term1 * dn * (n - 2.0) - 3.0 * dn * m->M2;
    m->M2 += term1;
    m->n = n;
}

void dl_moments_merge(dl_moments *a, const dl_moments *b)
{
    if (b->n == 0.0)
        return;
    if (a->n == 0.0) {
        *a = *b;
        return;
    }
    double na = a->n, nb = b->n, n = na + nb;
    double d = b->mean - a->mean, d2 = d * d;
    double M4 = a->M4 + b->M4 + d2 * d2 * na * nb * (na * na - na * nb + nb * nb) / (n * n * n) +
                6.0 * d2 * (na * na * b->M2 + nb * nb * a->M2) / (n * n) +
                4.0 * d * (na * b->M3 - nb * a->M3) / n;
    double M3 = a->M3 + b->M3 + d2 * d * na * nb * (na - nb) / (n * n) +
                3.0 * d * (na * b->M2 - nb * a->M2) / n;
    double M2 = a->M2 + b->M2 + d2 * na * nb / n;
    a->mean += d * nb / n;
    a->M2 = M2;
    a->M3 = M3;
    a->M4 = M4;
    a->n = n;
}

void dl_moments_summary(const dl_moments *m, dl_summary *s)
{
    s->n = (long)m->n;
    s->mean = m->n > 0.0 ? m->mean : nan("");
    s->sd = s->skewness = s->kurtosis = s->jb = s->jb_p = nan("");
    if (m->n < 2.0)
        return;
    s->sd = sqrt(m->M2 / (m->n - 1.0));
    double m2 = m->M2 / m->n;
    if (!(m2 > 0.0))
        return;
    s->skewness = (m->M3 / m->n) / pow(m2, 1.5);
    s->kurtosis = (m->M4 / m->n) / (m2 * m2) - 3.0;
    s->jb = m->n / 6.0 * (s->skewness * s->skewness + 0.25 * s->kurtosis * s->kurtosis);
    s->jb_p = gsl_cdf_chisq_Q(s->jb, 2.0);
}

/* ---- histogram ----------------------------------------------------------- */

double dl_normal_pdf(double x, double mean, double sd)
{
    double z = (x - mean) / sd;
    return exp(-0.5 * z * z) / (sd * sqrt(2.0 * M_PI));
}

gsl_histogram *dl_hist_rebin(const gsl_histogram *fine, double lo, double hi, size_t bins)
{
    if (!fine || bins == 0 || !(hi > lo))
        return NULL;
    gsl_histogram *h = gsl_histogram_alloc(bins);
    if (!h)
        return NULL;
    gsl_histogram_set_ranges_uniform(h, lo, hi);
    for (size_t i = 0; i < gsl_histogram_bins(fine); i++) {
        double a, b;
        gsl_histogram_get_range(fine, i, &a, &b);
        double c = 0.5 * (a + b), w = gsl_histogram_get(fine, i);
        if (w != 0.0 && c >= lo && c < hi)
            gsl_histogram_accumulate(h, c, w);
    }
    return h;
}

/* ---- diffusion ----------------------------------------------------------- */

dl_status dl_diffusion_init(dl_diffusion *d, size_t K, const double *T, dl_err *err)
{
    memset(d, 0, sizeof *d);
    if (K == 0)
        return dl_fail(err, DL_EINVAL, "diffusion: no sample times");
    for (size_t k = 0; k < K; k++)
        if (!(T[k] > 0.0) || (k > 0 && !(T[k] > T[k - 1])))
            return dl_fail(err, DL_EINVAL,
                           "diffusion: sample time %zu is %g: times must be positive and increasing",
                           k, T[k]);
    d->T = malloc(K * sizeof *d->T);
    d->paper = calloc(K, sizeof *d->paper);
    d->code_sum2 = calloc(K, sizeof *d->code_sum2);
    if (!d->T || !d->paper || !d->code_sum2) {
        dl_diffusion_free(d);
        return dl_fail(err, DL_ENOMEM, "diffusion: out of memory for %zu sample times", K);
    }
    memcpy(d->T, T, K * sizeof *T);
    d->K = K;
    return DL_OK;
}

void dl_diffusion_free(dl_diffusion *d)
{
    free(d->T);
    free(d->paper);
    free(d->code_sum2);
    memset(d, 0, sizeof *d);
}

void dl_diffusion_add(dl_diffusion *d, const double *disp, const double *disp_code)
{
    if (!disp_code)
        disp_code = disp;
    for (size_t k = 0; k < d->K; k++) {
        dl_moments_add(&d->paper[k], disp[k]);
        d->code_sum2[k] += disp_code[k] * disp_code[k];
    }
    d->n++;
}

double dl_diffusion_d(const dl_diffusion *d, dl_dconv c, size_t k)
{
    if (k >= d->K || d->n < 2)
        return nan("");
    double var = c == DL_DCONV_PAPER ? d->paper[k].M2 / (d->paper[k].n - 1.0)
                                     : d->code_sum2[k] / (double)d->n;
    return var / (2.0 * d->T[k]);
}

double dl_diffusion_d_se(const dl_diffusion *d, size_t k)
{
    if (k >= d->K || d->n < 4)
        return nan("");
    const dl_moments *m = &d->paper[k];
    double n = m->n, s2 = m->M2 / (n - 1.0), m4 = m->M4 / n;
    double v = (m4 - s2 * s2 * (n - 3.0) / (n - 1.0)) / n;
    return sqrt(fmax(v, 0.0)) / (2.0 * d->T[k]);
}

double dl_diffusion_D(const dl_diffusion *d, dl_dconv c, size_t tail)
{
    if (d->K == 0)
        return nan("");
    if (tail == 0 || tail > d->K)
        tail = d->K;
    double s = 0.0;
    for (size_t k = d->K - tail; k < d->K; k++)
        s += dl_diffusion_d(d, c, k);
    return s / (double)tail;
}

double dl_D_from_tail(const double *disp, size_t stride, const size_t *idx, size_t n,
                      const double *T, size_t tail, dl_dconv c)
{
    if (n < 2 || tail == 0)
        return nan("");
    double D = 0.0;
    for (size_t j = 0; j < tail; j++) {
        double var;
        if (c == DL_DCONV_PAPER) {
            /* two passes (mean, then squared deviations): as accurate as the
             * streaming moments and several times cheaper, which matters
             * here because the bootstrap calls this B times per gamma */
            double sum = 0.0;
            for (size_t i = 0; i < n; i++)
                sum += disp[idx[i] * stride + j];
            const double mean = sum / (double)n;
            double ss = 0.0;
            for (size_t i = 0; i < n; i++) {
                double d = disp[idx[i] * stride + j] - mean;
                ss += d * d;
            }
            var = ss / ((double)n - 1.0);
        } else {
            double s2 = 0.0;
            for (size_t i = 0; i < n; i++) {
                double x = disp[idx[i] * stride + j];
                s2 += x * x;
            }
            var = s2 / (double)n;
        }
        D += var / (2.0 * T[j]);
    }
    return D / (double)tail;
}

/* ---- bootstrap ----------------------------------------------------------- */

dl_status dl_bootstrap(size_t n, dl_boot_stat stat, void *user, long reps, double level,
                       unsigned long seed, dl_interval *out, dl_err *err)
{
    if (n < 2)
        return dl_fail(err, DL_EINVAL, "bootstrap: %zu items: at least 2 are needed", n);
    if (reps < 10)
        return dl_fail(err, DL_EINVAL, "bootstrap: %ld resamples: at least 10 are needed", reps);
    if (!(level > 0.0 && level < 1.0))
        return dl_fail(err, DL_EINVAL, "bootstrap: level %g outside (0, 1)", level);
    size_t *idx = malloc(n * sizeof *idx);
    double *v = malloc((size_t)reps * sizeof *v);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    if (!idx || !v || !r) {
        free(idx);
        free(v);
        if (r)
            gsl_rng_free(r);
        return dl_fail(err, DL_ENOMEM, "bootstrap: out of memory");
    }
    gsl_rng_set(r, seed);
    for (size_t i = 0; i < n; i++)
        idx[i] = i;
    out->estimate = stat(user, idx, n);
    out->level = level;
    long good = 0;
    for (long b = 0; b < reps; b++) {
        for (size_t i = 0; i < n; i++)
            idx[i] = (size_t)gsl_rng_uniform_int(r, (unsigned long)n);
        double s = stat(user, idx, n);
        if (isfinite(s))
            v[good++] = s;
    }
    dl_status st = DL_OK;
    if (good < 10) {
        st = dl_fail(err, DL_ENUMERIC, "bootstrap: only %ld of %ld resamples gave a finite value",
                     good, reps);
    } else {
        gsl_sort(v, 1, (size_t)good);
        double a = 0.5 * (1.0 - level);
        out->lo = gsl_stats_quantile_from_sorted_data(v, 1, (size_t)good, a);
        out->hi = gsl_stats_quantile_from_sorted_data(v, 1, (size_t)good, 1.0 - a);
        out->se = gsl_stats_sd(v, 1, (size_t)good);
    }
    gsl_rng_free(r);
    free(idx);
    free(v);
    return st;
}

/* ---- residence ----------------------------------------------------------- */

void dl_residence_init(dl_residence *r, double radius)
{
    memset(r, 0, sizeof *r);
    r->radius = radius;
}

double dl_residence_bin_lo(int b) { return 0.5 * pow(2.0, 0.5 * b); }

static void close_episode(dl_residence *r, double T)
{
    double t = T - r->t_enter;
    double b = t > 0.5 ? floor(2.0 * log2(t / 0.5)) : 0.0;
    r->hist[b < DL_RES_BINS - 1 ? (int)b : DL_RES_BINS - 1]++;
    r->sum_t += t;
    r->sum_t2 += t * t;
    if (t > r->max_t)
        r->max_t = t;
}

void dl_residence_add(dl_residence *r, double T, double x)
{
    if (!r->started) {
        r->started = 1;
        r->site = 0.5 * round(2.0 * x);
        r->t_enter = T;
        return;
    }
    if (fabs(x - r->site) < r->radius)
        return;
    close_episode(r, T);
    r->episodes++;
    r->site = 0.5 * round(2.0 * x);
    r->t_enter = T;
}

void dl_residence_end(dl_residence *r, double T_end)
{
    if (r->started && T_end > r->t_enter)
        close_episode(r, T_end);
    r->started = 0;
}

const char *dl_regime_name(dl_regime r)
{
    switch (r) {
    case DL_REGIME_TRAPPED: return "trapped";
    case DL_REGIME_CONFINED: return "transient confinement";
    case DL_REGIME_ERRATIC: return "erratic";
    }
    return "unknown";
}

void dl_regime_rule_default(dl_regime_rule *r)
{
    r->trapped_fraction = 0.9;
    r->tau_c = 20.0;
}

double dl_residence_weighted(const dl_residence *r)
{
    return r->sum_t > 0.0 ? r->sum_t2 / r->sum_t : nan("");
}

dl_regime dl_regime_classify(const dl_residence *r, double T_run, const dl_regime_rule *rule)
{
    if (r->max_t >= rule->trapped_fraction * T_run)
        return DL_REGIME_TRAPPED;
    return dl_residence_weighted(r) > rule->tau_c ? DL_REGIME_CONFINED : DL_REGIME_ERRATIC;
}
