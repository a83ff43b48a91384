/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_CONVERGE_H
#define DROPLAB_DL_CONVERGE_H

/* The speed/accuracy trade measured on the statistics users read: the same
 * ensembles (the paper's velocity histogram and diffusion runs) at several
 * numerical settings, each statistic with its bootstrap interval, its error
 * against the converged model (the certified solver on the paper's
 * shadowing at the tightest tolerance) from a paired bootstrap over the
 * starts, and the cost of each run.  droplab converge and the bench suite
 * of the same name print it. */

#include "dl_ensemble.h"

typedef struct dl_conv_setting {
    const dl_solver *solver; /* stepped (paper) or exact (certified) */
    double value;            /* dt for a stepped solver, the tolerance otherwise; T_F */
} dl_conv_setting;

typedef struct dl_conv_config {
    size_t vel_starts;  /* velocity ensemble, x0 = k/(N+1), k = 1..N (paper: 299) */
    size_t diff_starts; /* diffusion ensemble, x0 = k/N, k = 0..N-1 (paper: 300) */
    double T_max;       /* T_F (paper: 80) */
    int threads;        /* 0 = OpenMP's default */
    long boot;          /* bootstrap resamples */
    double level;       /* confidence level */
    unsigned long seed;
    /* called before each setting's run (may be NULL) */
    void (*progress)(void *user, size_t setting, size_t n_settings);
    void *progress_user;
} dl_conv_config;

void dl_conv_config_default(dl_conv_config *c);

/* What one gap evaluation of the certified solver (a bound over a search
 * window) costs in steps of paper mode's recurrence: measured 0.7 us
 * against 14 ns on one core (40 + 39 starts x 80 T_F at 1.047,
 * docs/benchmarks.md).  A fixed weight: the choice is the same on a
 * loaded machine. */
#define DL_CONV_EXACT_WEIGHT 50.0

typedef struct dl_conv_row {
    dl_conv_setting set;
    double wall_s, cpu_s;             /* both ensembles, measured side by side */
    long impacts, snaps;              /* totals over both ensembles */
    long work;                        /* gap evaluations over both ensembles */
    double cost;                      /* work in paper-mode steps: an exact solver's
                                         evaluation weighs DL_CONV_EXACT_WEIGHT steps.  The
                                         cheapest setting is chosen by it: it does not
                                         vary with load as times do (shown beside) */
    dl_interval stat[DL_STAT_COUNT];  /* value with its bootstrap interval */
    dl_interval err[DL_STAT_COUNT];   /* (value - converged) / converged, paired bootstrap */
    double regime_frac[3];            /* starts per dl_regime, diffusion ensemble */
    int within_1pc;                   /* within 1 % of the converged velocity sd and D:
                                         both error intervals lie wholly inside
                                         [-1 %, +1 %] (an interval that only overlaps it
                                         cannot rule out a larger error) */
} dl_conv_row;

/* Runs every setting on the model m (its physics: the paper's shadowing;
 * each setting's dt or tolerance replaces m's); the reference is setting
 * `ref` (its err fields are 0).  rows has n entries. */
dl_status dl_converge_run(const dl_model *m, const dl_conv_setting *set, size_t n, size_t ref,
                          const dl_conv_config *c, dl_conv_row *rows, dl_err *err);

/* The cheapest row (the least `cost`; CPU time breaks a tie)
 * other than the reference `ref` with within_1pc set, or -1. */
long dl_converge_fastest(const dl_conv_row *rows, size_t n, size_t ref);

#endif
