/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_ENSEMBLE_H
#define DROPLAB_DL_ENSEMBLE_H

/* Many starts times many parameter sets (one dl_model per gamma, read-only
 * and shared by the threads), run in parallel with OpenMP.
 *
 * Reproducibility: every (model, start) job writes into its own
 * preallocated slot; the slots are reduced by the calling thread in job
 * order, so results are bitwise the same for any number of threads.
 *
 * Memory: jobs run in blocks of `chunk`; per job it is O(histogram bins +
 * diffusion sample times), per start of the result O(1) (its velocity
 * moments, residence summary and `tail` displacements), per model
 * O(sample times) for d(T).  Nothing grows with the number of impacts; full
 * paths (N x K displacements) only when keep_paths is set. */

#include <stddef.h>

#include "dl_sim.h"
#include "dl_stats.h"

typedef struct dl_ens_config {
    const dl_solver *solver;  /* contact search (NULL = paper) */
    double T_max;             /* run length, T_F; > 0 */

    /* velocities (cm/s) from positions sampled every vel_dT */
    int velocities;           /* collect them */
    double vel_dT;            /* sample interval, T_F (1/30 s = dl_s_to_T(p, 1/30.)) */
    int paper_sampling;       /* numerics of a stepped solver: each sample at the first
                                 in-flight search step (multiples of dt since launch)
                                 at or after the boundary; 0: exactly on it (the
                                 dt -> 0 limit) */
    int drop_zeros;           /* the paper's statistic: exact zero velocities dropped
                                 (kept for the sticking physics) */
    double hist_lo, hist_hi;  /* fine histogram range, cm/s */
    size_t hist_bins;         /* fine histogram bins */

    /* diffusion: displacements at T_k = (k + 1) disp_dT, k = 0..K-1 */
    double disp_dT;           /* T_F; 0 = no d(T) */
    size_t tail;              /* D over the last `tail` sample times; 20 */
    int keep_paths;           /* keep every start's displacement at every T_k */

    /* residence near the lambda/2 sites */
    int residence;            /* measure it */
    double site_radius;       /* lambda_F; 0.5 */

    int threads;              /* OpenMP threads; 0 = its default */
    size_t chunk;             /* jobs per reduction block; 0 = 256, fewer when the
                                 block's scratch would pass ~64 MB */
    /* Called as jobs finish (never concurrently); the first call gives the
     * jobs already done (a resumed checkpoint), then done rises to total. */
    void (*progress)(void *user, size_t done, size_t total);
    void *progress_user;

    /* Resumable runs (dl_ckpt.h): finished jobs are kept in this folder and
     * a run with the same command and configuration redoes only the others;
     * a folder from another command or configuration is refused, naming
     * the first difference.  NULL = none. */
    const char *checkpoint;
    const char *command;      /* named in the checkpoint's manifest */
    size_t *ckpt_resumed;     /* out (may be NULL): jobs found in the checkpoint */
} dl_ens_config;

/* The paper's settings for the given parameters: paper sampling at 30 Hz,
 * a fine histogram over +-60 cm/s in 0.01 cm/s bins, d(T) every T_F with
 * a tail of 20, residence radius 1/2.  Nothing is switched on. */
void dl_ens_config_default(dl_ens_config *c, const dl_params *p);

/* Sampling as the solver and the physics ask: the search grid for a stepped
 * solver (numerics), zeros dropped on the paper's shadowing (its statistic),
 * so the converged model samples as the limit of paper mode. */
void dl_ens_config_sampling(dl_ens_config *c, const dl_solver *solver, const dl_model *m);

typedef struct dl_ens_result {
    double gamma_ratio;       /* gamma/gamma_F of the model */
    size_t n_starts;
    double T_max;             /* run length, T_F */
    double *x0;               /* start positions, lambda_F (n_starts) */
    long impacts, snaps, unconverged; /* totals over the starts */
    long work;                /* gap evaluations over the starts: the exact solvers' count,
                                 a stepped one's steps (T_max / dt per start).  A cost
                                 that does not depend on the machine's load */

    /* velocities, cm/s */
    dl_moments vel;           /* all starts merged in start order */
    dl_moments *vel_start;    /* per start (for the bootstrap) */
    long vel_zeros;           /* exact zeros dropped (paper sampling) */
    gsl_histogram *hist;       /* fine histogram of the velocities (counts) */
    long hist_outside;        /* velocities outside [hist_lo, hist_hi) */

    /* diffusion */
    dl_diffusion diff;        /* d(T_k), both conventions */
    size_t tail;              /* columns of tail_disp */
    double *tail_disp;        /* n_starts x tail: x(T) - x0 at the last tail times */
    double *tail_disp_code;   /* the same at the last impact before T */
    double *paths;            /* n_starts x K displacements (keep_paths) or NULL */

    /* residence */
    dl_residence *res;        /* per start */
    long regime_count[3];     /* starts in each dl_regime (default rule) */
} dl_ens_result;

/* Runs n_models x n_starts trajectories; fills results[0..n_models-1]
 * (free each with dl_ens_result_free, also after a failure).  DL_EINVAL
 * for no models or starts or a bad configuration (naming the field and its
 * range); DL_ENUMERIC from a trajectory (naming gamma and x0: the first
 * failing job in job order, whatever the thread count). */
dl_status dl_ens_run(const dl_ens_config *c, const dl_model *models, size_t n_models,
                          const double *x0, size_t n_starts, dl_ens_result *results,
                          dl_err *err);

void dl_ens_result_free(dl_ens_result *r);

/* A worker rank's side (dl_cluster_serve): the jobs of an ensemble rebuilt
 * from the specification rank 0 sent (dl_jobs.spec); they only run (no
 * take).  dl_ens_spec_close frees the state; NULL is fine. */
struct dl_jobs;
typedef struct dl_ens_spec_state dl_ens_spec_state;
dl_status dl_ens_spec_open(const void *spec, size_t len, struct dl_jobs *js,
                           dl_ens_spec_state **state, dl_err *err);
void dl_ens_spec_close(dl_ens_spec_state *state);

/* Sample times of d(T): K = floor(T_max / disp_dT) (with a 1e-9 relative
 * slack so that 80 / 1 gives 80). */
size_t dl_ens_disp_count(const dl_ens_config *c);

/* The paper's starts: velocity histogram x0 = k/(N+1), k = 1..N (N = 299
 * gives k/300); diffusion x0 = k/N, k = 0..N-1. */
void dl_starts_histogram(double *x0, size_t n);
void dl_starts_diffusion(double *x0, size_t n);

/* Bootstrap intervals over the starts of one result (these and the
 * statistics and regime below: dl_ens_stats.c). */
dl_status dl_ens_boot_velocity_sd(const dl_ens_result *r, long reps, double level,
                                  unsigned long seed, dl_interval *out, dl_err *err);
dl_status dl_ens_boot_velocity_mean(const dl_ens_result *r, long reps, double level,
                                    unsigned long seed, dl_interval *out, dl_err *err);
dl_status dl_ens_boot_D(const dl_ens_result *r, dl_dconv c, long reps, double level,
                        unsigned long seed, dl_interval *out, dl_err *err);

/* The ensemble's regime: trapped if most starts are trapped, otherwise by
 * the pooled time-weighted stay over all starts against rule->tau_c. */
/* The statistics a convergence study compares (dl_ens_stat). */
typedef enum dl_ens_stat_kind {
    DL_STAT_VEL_SD,   /* velocity standard deviation, cm/s */
    DL_STAT_VEL_KURT, /* velocity excess kurtosis, 1 */
    DL_STAT_D,        /* diffusivity D (paper convention), lambda_F^2/T_F */
    DL_STAT_COUNT
} dl_ens_stat_kind;

const char *dl_ens_stat_name(dl_ens_stat_kind k);
/* The statistic of the starts idx[0..n-1] (repeats allowed), NaN when it
 * was not collected. */
double dl_ens_stat(const dl_ens_result *r, dl_ens_stat_kind k, const size_t *idx, size_t n);
dl_status dl_ens_boot_stat(const dl_ens_result *r, dl_ens_stat_kind k, long reps, double level,
                           unsigned long seed, dl_interval *out, dl_err *err);
/* The relative difference (a - b) / b of a statistic of two ensembles over
 * the same starts, with a paired bootstrap (the same resampled starts in
 * both): the error of a against the reference b with its interval. */
dl_status dl_ens_boot_reldiff(const dl_ens_result *a, const dl_ens_result *b,
                              dl_ens_stat_kind k, long reps, double level, unsigned long seed,
                              dl_interval *out, dl_err *err);

dl_regime dl_ens_regime(const dl_ens_result *r, const dl_regime_rule *rule, double *tau_w);

#endif
