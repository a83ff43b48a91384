/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_STATS_H
#define DROPLAB_DL_STATS_H

/* Statistics of docs/model.md ("Statistics"), as streaming
 * accumulators that need no stored samples, so that memory does not grow
 * with the length of a run:
 *
 *   - moments (mean, spread, skewness, excess kurtosis) with the
 *     Jarque-Bera normality test, mergeable in a fixed order;
 *   - the velocity histogram (gsl_histogram) with the fitted normal;
 *   - d(T) for every sample time in one pass, in the paper's and in the
 *     author's code convention, and D from its tail;
 *   - bootstrap confidence intervals over starts (seeded gsl_rng);
 *   - residence times near the lambda/2-spaced sites and the regime.
 *
 * Units: the accumulators are unit-free; callers document what they feed
 * (velocities in cm/s, displacements in lambda_F, times in T_F). */

#include <stddef.h>
#include <stdint.h>

#include <gsl/gsl_histogram.h>

#include "dl_error.h"

/* ---- moments ------------------------------------------------------------ */

/* Running central moments (Welford/Terriberry updates; Chan et al. merge). */
typedef struct dl_moments {
    double n;              /* number of values */
    double mean;           /* running mean */
    double M2, M3, M4;     /* sums of powers of deviations from the mean */
} dl_moments;

void dl_moments_init(dl_moments *m);
void dl_moments_add(dl_moments *m, double x);
/* a <- a merged with b.  Merging is deterministic but not associative in
 * floating point: merge in a fixed order for reproducible results. */
void dl_moments_merge(dl_moments *a, const dl_moments *b);

typedef struct dl_summary {
    long n;
    double mean;        /* sample mean */
    double sd;          /* sample standard deviation (N - 1) */
    double skewness;    /* g1 = m3 / m2^1.5 (population moments) */
    double kurtosis;    /* excess kurtosis g2 = m4 / m2^2 - 3 */
    double jb;          /* Jarque-Bera statistic n/6 (g1^2 + g2^2/4): chosen over
                           Anderson-Darling because it needs only the four
                           moments, so it streams like everything else */
    double jb_p;        /* its p-value, chi-square with 2 degrees of freedom
                           (asymptotic: fine for n >~ 1000) */
} dl_summary;

/* NaN fields where undefined (n < 2, zero spread). */
void dl_moments_summary(const dl_moments *m, dl_summary *s);

/* ---- histogram with a fitted normal -------------------------------------- */

/* The normal distribution fitted to a sample is its maximum-likelihood fit:
 * the sample mean and spread (we report the N - 1 spread, which differs from
 * the ML one by a factor sqrt(N/(N-1)), negligible for the paper's ~2e4
 * velocities).  Fitting the histogram by least squares would depend on the
 * binning; the moment fit does not. */
double dl_normal_pdf(double x, double mean, double sd);

/* Rebins the fine counts of `fine` (equal-width bins) into `bins` equal
 * bins over [lo, hi] chosen by the caller: each fine bin goes whole into the
 * coarse bin holding its centre.  Returns NULL on allocation failure or bad
 * arguments.  The caller frees it with gsl_histogram_free(). */
gsl_histogram *dl_hist_rebin(const gsl_histogram *fine, double lo, double hi,
                             size_t bins);

/* ---- diffusion ----------------------------------------------------------- */

/* d(T_k) = sigma^2(T_k) / (2 T_k) for K sample times, the displacements
 * x_i(T_k) - x0_i fed one start at a time (in a fixed start order).  In
 * dimensionless units (x in lambda_F, T in T_F) d comes out in
 * lambda_F^2/T_F, which is (T_F/lambda_F^2) sigma^2/(2T) of model.md.
 *
 * Two conventions:
 *   paper: sigma^2 = ensemble sample variance of x(T) - x0 (N - 1);
 *   code:  the author's code, the mean square of x(T_last impact) - x0
 *          over N (no mean removed). */
typedef struct dl_diffusion {
    size_t K;             /* number of sample times */
    double *T;            /* sample times, T_F (owned copy) */
    dl_moments *paper;    /* per time: moments of the displacement */
    double *code_sum2;    /* per time: sum of squares, code convention */
    long n;               /* starts added */
} dl_diffusion;

dl_status dl_diffusion_init(dl_diffusion *d, size_t K, const double *T, dl_err *err);
void dl_diffusion_free(dl_diffusion *d);
/* disp[k] = x(T_k) - x0 (paper), disp_code[k] = x(last impact <= T_k) - x0
 * (code; may be NULL to reuse disp). */
void dl_diffusion_add(dl_diffusion *d, const double *disp, const double *disp_code);

typedef enum dl_dconv { DL_DCONV_PAPER = 0, DL_DCONV_CODE = 1 } dl_dconv;

/* d(T_k) in lambda_F^2/T_F; NaN with fewer than two starts. */
double dl_diffusion_d(const dl_diffusion *d, dl_dconv c, size_t k);
/* One-sigma standard error of d(T_k), from the fourth moment of the
 * displacements (the standard error of a sample variance,
 * sqrt((m4 - s^4 (N - 3)/(N - 1)) / N)); paper convention. */
double dl_diffusion_d_se(const dl_diffusion *d, size_t k);
/* D = mean of d over the last `tail` sample times (all if fewer). */
double dl_diffusion_D(const dl_diffusion *d, dl_dconv c, size_t tail);

/* D from a matrix of tail displacements: rows = starts (only those listed
 * in idx[0..n-1], repeats allowed: a bootstrap resample), columns = the
 * last `tail` sample times T[0..tail-1]. */
double dl_D_from_tail(const double *disp, size_t stride, const size_t *idx, size_t n,
                      const double *T, size_t tail, dl_dconv c);

/* ---- bootstrap ----------------------------------------------------------- */

/* A statistic of a resample: idx[0..n-1] are indices into the caller's n
 * items (with repeats). */
typedef double (*dl_boot_stat)(void *user, const size_t *idx, size_t n);

typedef struct dl_interval {
    double estimate; /* the statistic of the whole sample */
    double lo, hi;   /* percentile bootstrap interval */
    double se;       /* bootstrap standard deviation of the statistic */
    double level;    /* the stated coverage, e.g. 0.95 */
} dl_interval;

/* Percentile bootstrap over the n items (the starts: trajectories are
 * independent, samples within one are not).  `reps` resamples from a
 * gsl_rng mt19937 seeded with `seed`: the same seed gives the same
 * interval.  DL_EINVAL for n < 2, reps < 10 or a level outside (0, 1);
 * DL_ENOMEM. */
dl_status dl_bootstrap(size_t n, dl_boot_stat stat, void *user, long reps, double level,
                       unsigned long seed, dl_interval *out, dl_err *err);

/* ---- residence times and regimes ----------------------------------------- */

/* Sites are at x = m/2 (lambda_F units), the antinodes of the wave.  An
 * episode starts at the site nearest to the droplet and lasts while the
 * droplet stays within `radius` (default 1/2: "less than half a wavelength")
 * of it; the hysteresis keeps a droplet hopping around one site in one
 * episode.  Positions are fed at every event (impacts and snaps). */
/* Stay lengths are also counted in DL_RES_BINS logarithmic bins, two per
 * octave from 0.5 T_F: bin b holds [0.5 * 2^(b/2), 0.5 * 2^((b+1)/2)) T_F
 * (shorter stays in bin 0, longer ones in the last). */
#define DL_RES_BINS 32

double dl_residence_bin_lo(int b); /* T_F */

typedef struct dl_residence {
    uint32_t hist[DL_RES_BINS]; /* stays per bin, the final (censored) one included */
    double radius;       /* lambda_F */
    double site;         /* current site, lambda_F */
    double t_enter;      /* T_F */
    long episodes;       /* completed episodes */
    double sum_t, sum_t2;/* T_F, T_F^2, completed and the final (censored) one */
    double max_t;        /* longest episode, T_F (the final one included) */
    int started;
} dl_residence;

void dl_residence_init(dl_residence *r, double radius);
void dl_residence_add(dl_residence *r, double T, double x);
/* Closes the last episode at T_end (censored: it counts with its length so
 * far, so a droplet that never leaves its site has one stay of the whole run). */
void dl_residence_end(dl_residence *r, double T_end);

typedef enum dl_regime {
    DL_REGIME_TRAPPED = 0,     /* one site for (nearly) the whole run */
    DL_REGIME_CONFINED = 1,    /* transient confinement: long stays, jumps */
    DL_REGIME_ERRATIC = 2      /* short stays everywhere: diffusive */
} dl_regime;

const char *dl_regime_name(dl_regime r);

typedef struct dl_regime_rule {
    double trapped_fraction; /* trapped if the longest stay >= this fraction of
                                the run; default 0.9 */
    double tau_c;            /* T_F; erratic if the time-weighted mean stay
                                sum(t^2)/sum(t) <= tau_c, default 20 ("each site
                                visited for <~ 10 T_F" vs ">> 10 T_F") */
} dl_regime_rule;

void dl_regime_rule_default(dl_regime_rule *r);
/* Time-weighted mean stay sum(t^2)/sum(t), T_F: the length of the stay an
 * observer at a random time finds (plain means are dominated by the many
 * short stays of a droplet leaving and re-entering). */
double dl_residence_weighted(const dl_residence *r);
dl_regime dl_regime_classify(const dl_residence *r, double T_run, const dl_regime_rule *rule);

#endif
