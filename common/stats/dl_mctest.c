/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_mctest.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_rng.h>

double dl_rank_p(size_t k, size_t M)
{
    return M == 0 ? (double)NAN : (double)(k + 1) / (double)(M + 1);
}

typedef struct holm_item {
    double p;
    size_t i;
} holm_item;

static int cmp_item(const void *a, const void *b)
{
    const holm_item *x = a, *y = b;
    if (x->p != y->p)
        return x->p < y->p ? -1 : 1;
    return x->i < y->i ? -1 : x->i > y->i;
}

size_t dl_holm(const double *p, size_t m, double alpha, int *reject)
{
    holm_item it[64];
    size_t n = 0;
    for (size_t i = 0; i < m; i++) {
        reject[i] = 0;
        if (isfinite(p[i]) && n < sizeof it / sizeof it[0])
            it[n++] = (holm_item){p[i], i};
    }
    qsort(it, n, sizeof it[0], cmp_item);
    for (size_t j = 0; j < n; j++) {
        if (!(it[j].p <= alpha / (double)(n - j)))
            break;
        reject[it[j].i] = 1;
    }
    return n;
}

void dl_rank_p_band(size_t k, size_t M, double *lo, double *hi)
{
    const double z = 1.96;
    if (M == 0) {
        *lo = *hi = NAN;
        return;
    }
    double n = (double)M, ph = (double)k / n;
    double c = (ph + z * z / (2 * n)) / (1 + z * z / n);
    double h = z * sqrt(ph * (1 - ph) / n + z * z / (4 * n * n)) / (1 + z * z / n);
    *lo = fmax(0.0, c - h);
    *hi = fmax(fmin(1.0, c + h), dl_rank_p(k, M));
}

int dl_holm_settled(const size_t *k, const size_t *M, size_t m, double alpha)
{
    double plo[64] = {0}, phi[64] = {0};
    int rlo[64], rhi[64];
    if (m > 64)
        m = 64;
    for (size_t i = 0; i < m; i++) {
        if (M[i] == 0) {
            plo[i] = phi[i] = NAN;
            continue;
        }
        dl_rank_p_band(k[i], M[i], &plo[i], &phi[i]);
    }
    dl_holm(plo, m, alpha, rlo);
    dl_holm(phi, m, alpha, rhi);
    for (size_t i = 0; i < m; i++)
        if (rlo[i] != rhi[i])
            return 0;
    return 1;
}

double dl_autocorr_time(const double *x, size_t n)
{
    if (n < 8)
        return 1.0;
    double mean = 0;
    for (size_t i = 0; i < n; i++)
        mean += x[i];
    mean /= (double)n;
    double var = 0;
    for (size_t i = 0; i < n; i++)
        var += (x[i] - mean) * (x[i] - mean);
    var /= (double)n;
    if (!(var > 0))
        return 1.0;
    double tau = 1.0;
    for (size_t lag = 1; lag < n / 4; lag++) {
        double c = 0;
        for (size_t i = 0; i + lag < n; i++)
            c += (x[i] - mean) * (x[i + lag] - mean);
        double rho = c / ((double)(n - lag) * var);
        if (!(rho > 0))
            break;
        tau += 2 * rho;
    }
    return tau;
}

size_t dl_block_length(const double *x, size_t n)
{
    if (n < 4)
        return 1;
    double L = fmax(3 * dl_autocorr_time(x, n), cbrt((double)n));
    double cap = (double)n / 4;
    L = fmin(L, cap);
    size_t b = (size_t)ceil(L);
    return b < 1 ? 1 : b;
}

void dl_block_resample(const double *x, size_t n, size_t L, gsl_rng *r, double *out)
{
    if (L < 1)
        L = 1;
    for (size_t at = 0; at < n;) {
        size_t s = (size_t)gsl_rng_uniform_int(r, n);
        for (size_t j = 0; j < L && at < n; j++)
            out[at++] = x[(s + j) % n];
    }
}

double dl_normality_p(const double *x, size_t n)
{
    if (n < 8)
        return NAN;
    double mean = 0;
    for (size_t i = 0; i < n; i++)
        mean += x[i];
    mean /= (double)n;
    double m2 = 0, m3 = 0, m4 = 0;
    for (size_t i = 0; i < n; i++) {
        double d = x[i] - mean, d2 = d * d;
        m2 += d2;
        m3 += d2 * d;
        m4 += d2 * d2;
    }
    m2 /= (double)n;
    m3 /= (double)n;
    m4 /= (double)n;
    if (!(m2 > 0))
        return 0.0; /* all equal: no normal spread to speak of */
    double S = m3 / pow(m2, 1.5), K = m4 / (m2 * m2) - 3;
    double jb = (double)n / 6 * (S * S + K * K / 4);
    return exp(-jb / 2); /* chi-square, 2 degrees of freedom */
}
