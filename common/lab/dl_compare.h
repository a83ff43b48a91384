/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_COMPARE_H
#define DROPLAB_DL_COMPARE_H

/* Observation against model: is a tracked droplet consistent with the
 * model at a given gamma/gamma_F?
 *
 * Method (a parametric bootstrap).  An observation is one droplet over a
 * limited time, sampled at its own frame rate, with holes where it was not
 * marked.  Its statistics are compared not with the model's infinite-ensemble
 * values but with the same statistics of M simulated recordings made like
 * it: same duration, frame rate, missing frames and (optionally) tracking
 * noise, each from a random start after a transient.  The spread of the
 * simulated values is then exactly the sampling spread a recording of this
 * length has under the model, autocorrelation included, which is what
 * makes the intervals and p-values honest for one short, correlated track.
 *
 * Statistics, computed by one function (dl_track_stats_compute) on both:
 *   - velocities between consecutive marked frames, cm/s: mean, sd,
 *     skewness, excess kurtosis (dl_moments of dl_stats.h);
 *   - d(tau) = var(x(t + tau) - x(t)) / (2 tau) over all windows of lag tau
 *     (dl_diffusion of dl_stats.h, one "start" per window), lambda_F^2/T_F,
 *     for lags up to a tenth of the recording (>= 10 independent windows),
 *     and D = mean of d over the upper half of the lags;
 *   - the two-sample Kolmogorov-Smirnov distance between the recording's
 *     velocities and the pooled simulated ones.
 * Each is tested against its simulated distribution (Student-t predictive
 * p, on the log for D and the KS distance, which are skewed; the rank p
 * beside it); the KS test's asymptotic p-value with an effective sample
 * size is reported for reference only (it ignores the correlation's
 * shape).  The verdict: inconsistent if any test rejects at alpha/m
 * (Bonferroni over the m statistics tested); too little data to tell if it does not and the recording is too
 * short for the tests to have power (fewer than 60 velocities, or a
 * simulated velocity spread scattering by more than 10 %); else consistent. */

#include <stddef.h>

#include <gsl/gsl_rng.h>

#include "dl_error.h"
#include "dl_model.h"
#include "dl_params.h"
#include "dl_stats.h"

#define DL_CMP_MAX_LAGS 20

/* Statistics of one recording on a uniform frame grid. */
typedef struct dl_track_stats {
    size_t n_frames;           /* grid length, frames */
    size_t n_marked;           /* frames with a position */
    double frame_dt_s;         /* frame interval, s */
    double *v_cm_s;            /* velocities, cm/s, sorted ascending (owned) */
    size_t n_v;
    dl_summary vel;            /* of v_cm_s */
    double vel_tau;            /* integrated autocorrelation time of v, frames (>= 1) */
    size_t K;                  /* lags */
    double lag_s[DL_CMP_MAX_LAGS]; /* s */
    double d[DL_CMP_MAX_LAGS];     /* d(lag), lambda_F^2/T_F */
    double D;                  /* lambda_F^2/T_F; NaN if too few windows */
    size_t windows;            /* windows used for d */
} dl_track_stats;

/* x_mm[i] at frame i of a grid with step frame_dt_s; marked[i] = 0 where the
 * frame has no position.  Holes of up to 3 frames are bridged linearly for
 * d(tau) (never for velocities).  Lags: K <= 20 whole-frame lags up to
 * n_frames / 10. */
dl_status dl_track_stats_compute(const double *x_mm, const unsigned char *marked,
                                 size_t n_frames, double frame_dt_s, const dl_params *p,
                                 dl_track_stats *s, dl_err *err);
void dl_track_stats_free(dl_track_stats *s);

/* Two-sample Kolmogorov-Smirnov distance sup |F_a - F_b| of sorted samples. */
double dl_ks_distance(const double *a, size_t na, const double *b, size_t nb);
/* Asymptotic p-value of distance D for effective size ne = na nb / (na + nb),
 * with Stephens' small-sample correction; exact enough for ne >= 4. */
double dl_ks_pvalue(double D, double ne);

/* Observed times to a frame grid (dl_frame_grid of dl_observe.h: the
 * period from the whole span and the frame numbers, or 1/fps when fps > 0;
 * t_round_s is the rounding of the written times).  Fails if a time is off
 * the grid by more than a quarter frame plus the rounding (irregular
 * sampling, or a wrong --fps). */
dl_status dl_frames_from_times(const double *t_s, const double *x_mm, size_t n, double fps,
                               double t_round_s, double **x_grid, unsigned char **marked,
                               size_t *n_frames, double *dt_s, dl_err *err);

typedef enum dl_cmp_verdict {
    DL_CMP_CONSISTENT = 0,
    DL_CMP_INCONSISTENT = 1,
    DL_CMP_TOO_LITTLE = 2
} dl_cmp_verdict;

typedef struct dl_compare_config {
    size_t n_sims;         /* simulated recordings; >= 20; default 100 */
    double noise_mm;       /* tracking noise added to simulated positions, mm sd; 0 */
    double transient_s;    /* discarded after the start from rest, s; 2 */
    unsigned long seed;    /* starts and noise; 1 */
    double alpha;          /* family-wise significance; 0.05 */
    int threads;           /* OpenMP threads; 0 = default */
    /* the model's contact search: NULL = paper mode at p's dt (as published);
     * the certified solver gives the converged model (dt -> 0) */
    const struct dl_solver *solver;
} dl_compare_config;

void dl_compare_config_default(dl_compare_config *c);

/* One statistic: observed, the simulated distribution, the test. */
typedef struct dl_cmp_stat {
    const char *name;      /* "velocity sd" ... */
    const char *unit;      /* "cm/s" ... */
    double obs;
    double sim_median, sim_lo, sim_hi; /* 2.5 / 50 / 97.5 % of the simulated values */
    double obs_lo, obs_hi; /* 95 % interval of the observed value: obs -+ 1.96 sd of the
                              simulated values (on the log scale for D, KS), the spread a
                              recording this long has */
    double z;              /* (obs - mean) / sd of the simulated (log for D, KS) */
    double p;              /* two-sided (KS: one-sided) predictive p: Student t_{M-1} with
                              scale sd sqrt(1 + 1/M) of the M simulated values; NaN = not
                              tested (no observed or too few simulated values) */
    double p_emp;          /* rank p (beyond + 1) / (M + 1): shape-free, >= 1/(M + 1) */
    size_t beyond;         /* simulated recordings at least as far out */
} dl_cmp_stat;

enum { DL_CMP_SD = 0, DL_CMP_MEAN, DL_CMP_D, DL_CMP_KS, DL_CMP_NSTATS };

typedef struct dl_compare_result {
    double gamma_ratio;
    dl_track_stats obs;
    size_t M;
    dl_cmp_stat stat[DL_CMP_NSTATS];
    double ks_p_asymptotic;     /* classic KS p with n_eff = n_v / vel_tau (and the pool) */
    double d_sim_median[DL_CMP_MAX_LAGS], d_sim_lo[DL_CMP_MAX_LAGS], d_sim_hi[DL_CMP_MAX_LAGS];
    double *pool_v;             /* all simulated velocities, cm/s, sorted (owned) */
    size_t n_pool;
    double sd_cv;               /* relative scatter of the simulated velocity sd */
    dl_cmp_verdict verdict;
    char verdict_text[1024];    /* for a student: the verdict and why */
} dl_compare_result;

/* One simulated recording as the comparison makes them: m from rest above
 * x0 (contact search `solver`; NULL = paper mode), the position every dt_s
 * after transient_s, in mm, plus Gaussian tracking noise of sd noise_mm
 * drawn from r (r may be NULL when noise_mm = 0), into x_mm[0..n_frames). */
dl_status dl_compare_record(const dl_model *m, const struct dl_solver *solver, double x0,
                            double transient_s, double dt_s, double noise_mm, gsl_rng *r,
                            double *x_mm, size_t n_frames, dl_err *err);

/* Simulates c->n_sims recordings of model m (its parameters, law,
 * shadowing and variants; the contact search c->solver) like the observed
 * grid and compares.  DL_EINVAL for a grid too short to compute anything (under
 * 10 frames), DL_ENUMERIC from the simulation. */
dl_status dl_compare_run(const double *x_mm, const unsigned char *marked, size_t n_frames,
                         double frame_dt_s, const dl_model *m, const dl_compare_config *c,
                         dl_compare_result *r, dl_err *err);
void dl_compare_free(dl_compare_result *r);

const char *dl_cmp_verdict_name(dl_cmp_verdict v);

/* The experiment's parameters from what the shaker left behind, applied on
 * top of *p:
 *   - a drive recording (WAV or another sound file): its comment string's
 *     key=value pairs (gamma_ratio, frequency_hz, threshold_g);
 *   - a text file with droplab's '# section.key = value unit' header lines
 *     (a session log, or any droplab CSV); when it has the session log's
 *     rows (state, gamma_over_gammaF), gamma/gamma_F is the value while
 *     "running" (the last one if it changed: said in `note`).
 * Fails, naming the file (and line), when nothing usable is found. */
dl_status dl_compare_session(const char *path, dl_params *p, char *note, size_t note_size,
                             dl_err *err);

#endif
