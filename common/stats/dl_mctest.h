/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_MCTEST_H
#define DROPLAB_DL_MCTEST_H

/* Tests a simulation can support, and intervals of one correlated series.
 *
 *   - Monte Carlo rank p: with M simulated values, k of them at least as far
 *     out as the observed one, p = (k + 1)/(M + 1) is exact under the model
 *     (the observed value is one more draw) and never below 1/(M + 1).
 *   - Holm's step-down rule over m such p-values: the family-wise error
 *     stays at alpha whatever their dependence.
 *   - Sequential M in the manner of Besag and Clifford: a decision is
 *     "settled" when moving every p to either end of its Monte Carlo band
 *     leaves Holm's decision unchanged; otherwise more simulations are due.
 *   - The moving-block bootstrap (circular blocks) of a correlated series,
 *     with the block length from the series' own autocorrelation. */

#include <stddef.h>

#include <gsl/gsl_rng.h>

/* (k + 1)/(M + 1); NaN for M = 0. */
double dl_rank_p(size_t k, size_t M);

/* Holm at level alpha over p[0..m): reject[i] = 1 where rejected.  NaN
 * p-values are not tested (reject 0) and do not count in m.  Returns the
 * number tested. */
size_t dl_holm(const double *p, size_t m, double alpha, int *reject);

/* The Monte Carlo band of a rank p with k of M beyond: the p of the
 * simulation's limit lies in [lo, hi] with about 95 % confidence (Wilson
 * interval for the share k/M, z = 1.96); hi never below the rank p.  With
 * none beyond, hi is about 3.8/M: a rejection at 0.05/4 is settled from
 * M = 400 on. */
void dl_rank_p_band(size_t k, size_t M, double *lo, double *hi);

/* 1 when Holm's decision on every statistic is the same with each p at
 * the low and at the high end of its band (Holm is monotone in each p, so
 * the two extremes bound every case); k[i] beyond of M[i] (M[i] = 0: not
 * tested). */
int dl_holm_settled(const size_t *k, const size_t *M, size_t m, double alpha);

/* Integrated autocorrelation time of x[0..n) in samples (>= 1): 1 + 2 sum
 * rho(lag), summed while rho > 0 (the first non-positive lag ends it),
 * lags below n / 4. */
double dl_autocorr_time(const double *x, size_t n);

/* Block length for the block bootstrap of x: three times its
 * autocorrelation time, and at least n^(1/3) (the order that balances the
 * variance estimate's bias and noise for short correlations), at most
 * n / 4 (>= 1).  Measured on AR(1) series of tau = 9, n = 1000: 2 tau
 * blocks cover the mean at 88 % for a 95 % interval, 3 tau at 93 %. */
size_t dl_block_length(const double *x, size_t n);

/* One circular moving-block resample of x[0..n) into out[0..n): blocks of
 * L consecutive values (wrapping round the end) from uniform starts. */
void dl_block_resample(const double *x, size_t n, size_t L, gsl_rng *r, double *out);

/* Jarque-Bera p of x[0..n) against a normal distribution (chi-square with
 * 2 degrees of freedom for n S^2/6 + n K^2/24); NaN below n = 8. */
double dl_normality_p(const double *x, size_t n);

#endif
