/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_COMPARE_H
#define DROPLAB_DL_COMPARE_H

/* Observation against model: is a tracked droplet consistent with the
 * model at a given gamma/gamma_F?  (docs/statistics.md says what each
 * number means.)
 *
 * Method (a Monte Carlo test).  An observation is one droplet over a
 * limited time, sampled at its own frame rate, with holes where it was not
 * marked.  Its statistics are compared not with the model's infinite-ensemble
 * values but with the same statistics of M simulated recordings made like
 * it: same duration, frame rate, missing frames and (optionally) tracking
 * noise, each from a random start after a transient.  Under the model the
 * observation is one more such recording, so its rank among them gives an
 * exact p whatever the statistics' shape and correlation.
 *
 * Statistics, computed by one function (dl_compare_recording_compute) on both:
 *   - velocities between consecutive marked frames, cm/s: mean, sd;
 *   - d(tau) = var(x(t + tau) - x(t)) / (2 tau) over all windows of lag tau,
 *     lambda_F^2/T_F, for lags up to a tenth of the recording, and D = mean
 *     of d over the upper half of the lags;
 *   - the Kolmogorov-Smirnov distance between the recording's velocities and
 *     a reference pool of velocities from separate simulated recordings
 *     (the same pool for the observation and every simulated recording, so
 *     all of them are exchangeable under the model).
 * Each is tested by its rank p = (k + 1)/(M + 1) (k simulated recordings at
 * least as far from their median, on the log for D; at least as large for
 * the KS distance).  The decision: Holm's rule over the statistics tested
 * at level alpha, per model.  M grows (doubling, up to max_sims) while
 * the decision is not settled by the Monte Carlo error of the p-values
 * (dl_holm_settled of dl_mctest.h).  A parametric p (Student-t predictive
 * of the simulated values, on the log for D and KS) is shown only where
 * the simulated values pass a normality check, never below 1/(M + 1), and
 * is not used in the decision.
 *
 * The interval of each observed value is the observation's own: a
 * circular block bootstrap of its velocity series (block length from the
 * series' autocorrelation, dl_block_length), each resample's statistics
 * recomputed by the same code (D from the resample's cumulative
 * positions), percentile interval; bounded statistics (sd, D >= 0, KS in
 * [0, 1]) stay inside their bounds because every resample does. */

#include <stddef.h>

#include <gsl/gsl_rng.h>

#include "dl_error.h"
#include "dl_model.h"
#include "dl_params.h"
#include "dl_stats.h"

#define DL_COMPARE_MAX_LAGS 20

/* Statistics of one recording on a uniform frame grid. */
typedef struct dl_compare_recording {
    size_t n_frames;           /* grid length, frames */
    size_t n_marked;           /* frames with a position */
    double frame_dt_s;         /* frame interval, s */
    double *v_cm_s;            /* velocities, cm/s, sorted ascending (owned) */
    size_t n_v;
    dl_summary vel;            /* of v_cm_s */
    double vel_tau;            /* integrated autocorrelation time of v, frames (>= 1) */
    size_t K;                  /* lags */
    double lag_s[DL_COMPARE_MAX_LAGS]; /* s */
    double d[DL_COMPARE_MAX_LAGS];     /* d(lag), lambda_F^2/T_F */
    double D;                  /* lambda_F^2/T_F; NaN if too few windows */
    size_t windows;            /* windows used for d */
} dl_compare_recording;

/* x_mm[i] at frame i of a grid with step frame_dt_s; marked[i] = 0 where the
 * frame has no position.  Holes of up to 3 frames are bridged linearly for
 * d(tau) (never for velocities).  Lags: K <= 20 whole-frame lags up to
 * n_frames / 10. */
dl_status dl_compare_recording_compute(const double *x_mm, const unsigned char *marked,
                                       size_t n_frames, double frame_dt_s, const dl_params *p,
                                       dl_compare_recording *s, dl_err *err);
void dl_compare_recording_free(dl_compare_recording *s);

/* Two-sample Kolmogorov-Smirnov distance sup |F_a - F_b| of sorted samples. */
double dl_compare_ks_distance(const double *a, size_t na, const double *b, size_t nb);
/* Asymptotic p-value of distance D for effective size ne = na nb / (na + nb),
 * with Stephens' small-sample correction; exact enough for ne >= 4. */
double dl_compare_ks_pvalue(double D, double ne);

/* Observed times to a frame grid (dl_frame_grid of dl_observe.h: the
 * period from the whole span and the frame numbers, or 1/fps when fps > 0;
 * t_round_s is the rounding of the written times).  Fails if a time is off
 * the grid by more than a quarter frame plus the rounding (irregular
 * sampling, or a wrong --fps). */
dl_status dl_compare_frames(const double *t_s, const double *x_mm, size_t n, double fps,
                            double t_round_s, double **x_grid, unsigned char **marked,
                            size_t *n_frames, double *dt_s, dl_err *err);

typedef enum dl_compare_verdict {
    DL_COMPARE_CONSISTENT = 0,
    DL_COMPARE_INCONSISTENT = 1,
    DL_COMPARE_TOO_LITTLE = 2
} dl_compare_verdict;

typedef struct dl_compare_config {
    size_t n_sims;         /* simulated recordings to start with; >= 20; default 100 */
    size_t max_sims;       /* at most this many when the decision is close; 0 = 4 n_sims
                              (at most 100000); n_sims = max_sims fixes M */
    size_t pool_sims;      /* recordings of the KS reference pool; 0 = 25 */
    long boot;             /* block-bootstrap resamples of the observation; 0 = 999 */
    double noise_mm;       /* tracking noise added to simulated positions, mm sd; 0 */
    double transient_s;    /* discarded after the start from rest, s; 2 */
    unsigned long seed;    /* starts and noise; 1 */
    double alpha;          /* family-wise level of Holm's rule over the statistics; 0.05 */
    int threads;           /* OpenMP threads; 0 = default */
    /* the model's contact search: NULL = paper mode at p's dt (as published);
     * the certified solver gives the converged model (dt -> 0) */
    const struct dl_solver *solver;
    /* The measured band of gamma/gamma_F (dl_gamma_band_ratio): the model's
     * velocity sd and D over the band divided by their values at the gamma
     * tested, lo <= 1 <= hi; 0 = no band.  A simulated recording's statistic
     * at a gamma of the band is taken as the tested gamma's times the ratio
     * (over a band of tenths of a percent the shape of a statistic's
     * distribution barely changes; its scale does), and the observation is
     * tested at the ratio nearest to it (obs / median clamped to the band),
     * its velocities scaled alike for the KS distance: a recording
     * consistent with some gamma of the band is no disagreement. */
    double band_sd_lo, band_sd_hi, band_D_lo, band_D_hi;
} dl_compare_config;

void dl_compare_config_default(dl_compare_config *c);

/* One statistic: observed, the simulated distribution, the test. */
typedef struct dl_compare_stat {
    const char *name;      /* "velocity sd" ... */
    const char *unit;      /* "cm/s" ... */
    double obs;
    double sim_median, sim_lo, sim_hi; /* 2.5 / 50 / 97.5 % of the simulated values */
    double obs_lo, obs_hi; /* 95 % block-bootstrap interval of the observed value, from the
                              observation alone (inside the statistic's bounds) */
    double lo_bound, hi_bound; /* the statistic's bounds (-inf, inf when none) */
    double z;              /* (obs - mean) / sd of the simulated (log for D, KS) */
    double p_emp;          /* rank p (beyond + 1) / (M + 1): exact, >= 1/(M + 1); NaN = not
                              tested (no observed or too few simulated values) */
    size_t beyond;         /* simulated recordings at least as far out */
    size_t M;              /* simulated recordings with a value */
    double normal_p;       /* Jarque-Bera p of the simulated (log) values: >= 0.05 is taken
                              as "the normal shape holds" */
    double p;              /* parametric p (Student t_{M-1} predictive) where the normal
                              shape holds, raised to 1/(M + 1) if below; else NaN */
    int reject;            /* rejected by Holm's rule at alpha */
    double band;           /* the band's ratio the observation was tested at (1: none) */
    double band_lo, band_hi; /* 95 % of the recordings over the band: sim_lo, sim_hi times
                                the band's ratios (= sim_lo, sim_hi without a band) */
} dl_compare_stat;

enum { DL_COMPARE_SD = 0, DL_COMPARE_MEAN, DL_COMPARE_D, DL_COMPARE_KS, DL_COMPARE_NSTATS };

typedef struct dl_compare_result {
    double gamma_ratio;
    double dt_TF;               /* the model's step (paper mode's numerics), T_F */
    dl_compare_recording obs;
    size_t M;                   /* simulated recordings used (after the sequential rule) */
    size_t M_start;             /* those the run began with */
    int settled;                /* 1 when the Monte Carlo error cannot change the decision */
    double alpha;
    size_t block_len;           /* block length of the observation's bootstrap, velocities */
    dl_compare_stat stat[DL_COMPARE_NSTATS];
    double ks_p_asymptotic;     /* classic KS p with n_eff = n_v / vel_tau (and the pool) */
    double d_sim_median[DL_COMPARE_MAX_LAGS], d_sim_lo[DL_COMPARE_MAX_LAGS],
        d_sim_hi[DL_COMPARE_MAX_LAGS];
    double *pool_v;             /* the KS reference pool's velocities, cm/s, sorted (owned) */
    size_t n_pool;
    double sd_cv;               /* relative scatter of the simulated velocity sd */
    int band;                   /* tested against a measured band of gamma (the config's) */
    dl_compare_verdict verdict;
    char verdict_text[1536];    /* for a student: the verdict and why */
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

const char *dl_compare_verdict_name(dl_compare_verdict v);

/* ---- the pieces of a comparison (also for --plan and the tests) ---------- */

/* The tested statistics of one recording. */
typedef struct dl_compare_rec {
    double val[DL_COMPARE_NSTATS];  /* sd, mean, D, KS (KS after dl_compare_rec_ks) */
    double d[DL_COMPARE_MAX_LAGS];
    double *v;                  /* velocities, cm/s, sorted (owned) */
    size_t n_v;
} dl_compare_rec;

/* Simulated recordings j0..j1 of model m like the grid (marked, n_frames,
 * dt_s) into out[0..j1-j0): recording j from its own random stream (c->seed,
 * j), so any subset is the same whatever the threads.  Pool recordings
 * use j >= DL_COMPARE_POOL_STREAM. */
#define DL_COMPARE_POOL_STREAM 500000u
dl_status dl_compare_simulate(const dl_model *m, const struct dl_solver *solver,
                              const unsigned char *marked, size_t n_frames, double dt_s,
                              const dl_compare_config *c, size_t j0, size_t j1, dl_compare_rec *out,
                              dl_err *err);
/* The KS distance of each recording to the sorted pool. */
void dl_compare_rec_ks(dl_compare_rec *r, size_t n, const double *pool, size_t n_pool);
/* The recordings' velocities merged and sorted (a pool); NULL when out of memory. */
double *dl_compare_pool(const dl_compare_rec *r, size_t n, size_t *n_pool);
void dl_compare_rec_free(dl_compare_rec *r, size_t n);

/* k[i]: simulated recordings sims[0..M) at least as far out as obs in
 * statistic i (two-sided about their median, on the log for D; one-sided
 * for KS), Mi[i] those with a value (0: statistic not tested); the rank
 * p's into p and Holm's decision at alpha into reject (any may be NULL).
 * Returns 1 when Holm rejects any. */
int dl_compare_test(const dl_compare_rec *obs, const dl_compare_rec *sims, size_t M, double alpha,
                    size_t k[DL_COMPARE_NSTATS], size_t Mi[DL_COMPARE_NSTATS],
                    double p[DL_COMPARE_NSTATS], int reject[DL_COMPARE_NSTATS]);

/* The observation's own 95 % intervals of sd, mean, D and KS (against the
 * sorted pool; NULL, 0: no KS interval): B circular block resamples of its
 * velocity series (block length from its autocorrelation, into
 * *block_len), each a new gapless track (positions the running sum of its
 * velocities) whose statistics come from dl_compare_recording_compute;
 * percentile intervals, NaN where under 20 resamples have a value. */
dl_status dl_compare_boot(const double *x_mm, const unsigned char *marked, size_t n_frames,
                          double dt_s, const dl_params *p, const double *pool, size_t n_pool,
                          long B, unsigned long seed, double lo[DL_COMPARE_NSTATS],
                          double hi[DL_COMPARE_NSTATS], size_t *block_len, dl_err *err);

/* 1 when the recording is too short for the tests to have power (fewer
 * than 60 velocities, or a simulated velocity spread scattering by more
 * than 10 %); *need_s (may be NULL): the length that would do, s. */
int dl_compare_short(const dl_compare_result *r, double *need_s);

/* ---- the conclusion over both answers of the model ------------------------ */

/* What the track says of its own geometry (NaN where unknown: a track of
 * positions along the channel has no radius). */
typedef struct dl_compare_geometry {
    double radius_median_mm;        /* the track's median radius about the centre */
    double radius_p05_mm, radius_p95_mm;
    double channel_radius_mm, channel_width_mm;
    /* the measured forcing as a band (gamma/gamma_F lo .. hi, dl_gamma_band.h
     * from a shaker --hold session log); NaN = only the stated gamma is known.
     * The conclusion names it (and says when the drive was not held). */
    double gamma_lo, gamma_hi;
    int gamma_held;  /* the band is of a held drive (1), the open-loop spread (0), unknown (-1) */
} dl_compare_geometry;

void dl_compare_geometry_unknown(dl_compare_geometry *g);

typedef enum dl_compare_cause {
    DL_COMPARE_CAUSE_NONE = 0,       /* consistent with both answers of the model */
    DL_COMPARE_CAUSE_GEOMETRY,       /* radius, width or scale wrong: named first */
    DL_COMPARE_CAUSE_NUMERICS,       /* matches paper mode (the published numerics), not the
                                converged model */
    DL_COMPARE_CAUSE_CONVERGED_ONLY, /* matches the converged model, not paper mode */
    DL_COMPARE_CAUSE_DYNAMICS,       /* inconsistent with both */
    DL_COMPARE_CAUSE_TOO_LITTLE      /* neither rejects and the recording is too short */
} dl_compare_cause;

/* The conclusion from paper (paper mode) and conv (the converged model;
 * may be NULL) and the geometry g (may be NULL), one paragraph into text. */
dl_compare_cause dl_compare_conclude(const dl_compare_result *paper, const dl_compare_result *conv,
                                     const dl_compare_geometry *g, char *text, size_t size);
const char *dl_compare_cause_name(dl_compare_cause c);

/* ---- how long to film (compare --plan) ------------------------------------ */

typedef struct dl_compare_plan_case {
    const char *name;          /* what is told apart */
    const dl_model *truth;     /* the droplet filmed */
    const struct dl_solver *truth_solver;
    const dl_model *hyp;       /* the model it is compared with */
    const struct dl_solver *hyp_solver;
} dl_compare_plan_case;

/* Power of the comparison (Holm at c->alpha, rank p's against M = c->n_sims
 * simulated recordings of the hypothesis, each film against its own draw
 * of M from 2 M made) against recordings of `truth`,
 * n_frames frames at fps, all marked: the share of `reps` truth recordings
 * rejected, with its binomial standard error.  Deterministic in c->seed. */
dl_status dl_compare_power(const dl_compare_plan_case *pc, double fps, size_t n_frames, size_t reps,
                           const dl_compare_config *c, double *power, double *se, dl_err *err);

/* The shortest film (seconds, on a doubling ladder from t_min_s to
 * t_max_s, then bisected to 10 %) whose power reaches `target`; NaN when
 * even t_max_s does not.  power_at gets the power found there. */
dl_status dl_compare_plan(const dl_compare_plan_case *pc, double fps, double t_min_s,
                          double t_max_s, double target, size_t reps, const dl_compare_config *c,
                          double *seconds, double *power_at, dl_err *err);

/* The experiment's parameters from what the shaker left behind, applied on
 * top of *p:
 *   - a drive recording (WAV or another sound file): its comment string's
 *     key=value pairs (gamma_ratio, frequency_hz, threshold_g);
 *   - a text file with droplab's '# section.key = value unit' header lines
 *     (a session log, or any droplab CSV); when it has the session log's
 *     rows (state, gamma_over_gammaF), gamma/gamma_F is the value while
 *     "running" (the last one if it changed: said in `note`); a shaker
 *     --hold log's measured mean instead (dl_gamma_band.h: the held
 *     readings, or the open-loop spread when not held, said in `note`).
 * Fails, naming the file (and line), when nothing usable is found. */
dl_status dl_compare_session(const char *path, dl_params *p, char *note, size_t note_size,
                             dl_err *err);

#endif
