/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_STATS_CLI_H
#define DROPLAB_HOST_STATS_CLI_H

/* What the statistics commands (histogram, diffusion, sweep, regimes,
 * figures, demo) share: their options, the gamma list, the output folder
 * (everything written into a hidden temporary folder inside it and renamed
 * into place only when all succeeded), the ensemble run with a progress
 * bar, the CSV + figure writers and a tiny JSON printer. */

#include <stdio.h>

#include "cli.h"
#include "dl_out.h"
#include "dl_ensemble.h"
#include "dl_scene.h"

typedef struct st_opts {
    const char *cmd;
    const char *lab, *gamma, *solver, *tol, *dt, *out;
    const char *shadowing; /* contact physics (NULL: paper) */
    long starts;          /* 0 = the command's default */
    double T_max;         /* T_F; 0 = the command's default */
    double disp_dT;       /* d(T) sample interval, T_F */
    int json;
    long threads;         /* 0 = OpenMP default */
    long boot;            /* bootstrap resamples */
    unsigned long seed;
    double level;         /* confidence level */
    int conv;             /* dl_dconv shown */
    double tau_c;         /* regime threshold, T_F */
    const char *sweep;    /* figures: gamma range of D(gamma) */
    long sweep_starts;    /* figures: starts per gamma there */
    int no_figures;       /* write the CSV only (droplab run, [outputs] figures = no) */
    const char *checkpoint; /* resumable: finished jobs kept in this folder (NULL: none) */
} st_opts;

/* Parses the shared options (the usage text lists them). Returns 0 to go
 * on, 1 after --help (exit 0), 2 on bad input (message printed). */
int st_parse(st_opts *o, const char *cmd, const char *usage, int argc, char **argv);
/* mkdir -p: 0, or -1 with errno. */
int st_mkdir_p(const char *path);



extern const char st_help_common[];

/* --gamma (or --sweep) into the scene: R sets [bath] gamma_ratio (and a
 * one-value sweep on a sweep scene), A:B:STEP the scene's [ensemble] sweep,
 * through the scene's own parser.  Prints the message and returns 2 on bad
 * input. */
int st_gamma_option(const char *cmd, const char *opt, const char *text, dl_scene *sc);

/* The scene a statistics command runs, in the one precedence (docs/scenes.md):
 * its built-in scene (histogram, diffusion, sweep; the defaults for the
 * others) < the lab file < the command's options (gamma, solver, tolerance,
 * dt, shadowing, starts, T-max), checked. */
int st_scene(const st_opts *o, dl_scene *sc);
/* The command line's layer alone: each option given (gamma, solver, tol,
 * dt, shadowing, starts, T-max) as a scene override (dl_scene_set). */
int st_overrides(const st_opts *o, dl_scene *sc);
/* The models of a scene at the given gammas (the plan sees the largest
 * gamma); *models is malloc'ed. */
int st_scene_models(const st_opts *o, dl_scene *sc, const double *gammas, size_t n,
                    dl_model **models);

/* ---- output folder ------------------------------------------------------- */
/* The staging folder of common/base/dl_out.h, with the command's messages. */
typedef dl_stage outdir;

int outdir_open(outdir *d, const char *cmd, const char *path);
/* The temporary path of `name` (valid until the next call). */
const char *outdir_file(outdir *d, const char *name);
int outdir_commit(outdir *d, const char *cmd);
void outdir_abort(outdir *d);

/* What every single-figure statistics command does first: parse the options,
 * refuse the figures-only ones, fill the command's defaults, read the gamma
 * list (exactly one value when `single_gamma`) and build one model per
 * gamma.  Returns -1 to go on, else the exit status (0 after --help); the
 * caller frees *g and *m when going on. */
typedef struct st_setup_spec {
    const char *cmd, *usage;
    long starts;               /* default --starts */
    double T_max;              /* default --T-max, T_F */
    int single_gamma;          /* --gamma takes one value */
    const char *gamma_default; /* used when --gamma is absent (NULL: the lab file's) */
    int check_dT;              /* --dT must not exceed --T-max */
    int histogram_starts;      /* x0 = k/(N+1), k = 1..N; else k/N, k = 0..N-1 */
} st_setup_spec;

/* Everything a command needs before it runs the ensemble. */
typedef struct st_job {
    st_opts o;
    double *g;           /* gamma/gamma_F values (ng) */
    size_t ng;
    dl_params p;         /* the parameters of the first model */
    dl_model *m;         /* one model per gamma */
    double *x0;          /* o.starts start positions, lambda_F */
    outdir d;            /* the output folder when o.out */
    dl_ens_config c;     /* defaults for p, with the solver and T_max set */
} st_job;

/* Also allocates the starts, opens the output folder and fills the ensemble
 * configuration; st_job_free releases what it holds. */
int st_setup(const st_setup_spec *spec, int argc, char **argv, st_job *j);
void st_job_free(st_job *j);

/* ---- ensemble with progress ---------------------------------------------- */
int st_run(const st_opts *o, const char *label, dl_ens_config *c, const dl_model *models,
           size_t n_models, const double *x0, size_t n_starts, dl_ens_result *res);

/* ---- writers: CSV (via dl_write_header) + PNG + SVG (host/stats_write.c) -- */
/* A CSV in the output folder with the parameter lines; st_csv_close reports
 * a write error.  st_figure writes STEM.png and STEM.svg there. */
struct plot;
FILE *st_csv_open(const st_opts *o, outdir *d, const char *name, const char *what,
                  const dl_params *p, size_t starts, double T_max);
int st_csv_close(const st_opts *o, outdir *d, FILE *fp, const char *name);
int st_figure(const st_opts *o, outdir *d, const struct plot *pl, const char *stem);
typedef struct st_velocity {
    dl_summary s;          /* cm/s */
    dl_interval sd_ci;     /* bootstrap, cm/s */
    dl_interval mean_ci;
} st_velocity;

int st_velocity_stats(const st_opts *o, const dl_ens_result *r, st_velocity *v);
int st_write_velocity(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                      const st_velocity *v);
/* The same with the converged model's histogram beside paper mode's (rc, cv
 * and its parameters pc; rc NULL: paper mode's alone): its CSV
 * velocity_histogram_converged.csv, both in one figure. */
int st_write_velocity_pair(const st_opts *o, outdir *d, const dl_params *p,
                           const dl_ens_result *r, const st_velocity *v, const dl_params *pc,
                           const dl_ens_result *rc, const st_velocity *cv);

typedef struct st_diff {
    double D[2];           /* paper, code; lambda_F^2/T_F */
    dl_interval ci[2];
} st_diff;

/* "paper" or "code": the name of a dl_dconv. */
const char *st_conv_name(int conv);
int st_diffusion_stats(const st_opts *o, const dl_ens_result *r, st_diff *out);
int st_write_diffusion(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                       const st_diff *df);
int st_write_dispersion(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r);
/* dfc: the converged model's D at the same gammas and starts (a second
 * curve), or NULL. */
int st_write_sweep(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                   const st_diff *df, size_t n, const st_diff *dfc);
int st_write_regimes(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                     size_t n);
/* The pooled distribution of stay lengths (CSV and a log-log figure). */
int st_write_residence(const st_opts *o, outdir *d, const dl_params *p, const dl_ens_result *r,
                       size_t n);
/* x(t) of one start at each of n gammas (the paper's two regimes). */
int st_write_trajectories(const st_opts *o, outdir *d, const dl_params *p0, const double *gammas,
                          size_t n, double x0, double T_max);

/* The paper's figures (figures and demo commands): histogram and log
 * density at o->gamma, d(T) and the dispersion, x(t) at 1.047 and 1.005,
 * D against forcing over o->sweep.  `demo` selects the teacher's summary. */
int st_figures(st_opts *o, int demo);

/* Common summary lines on stdout (text mode). */
void st_print_velocity(const dl_ens_result *r, const st_velocity *v, double level);
/* One line: whether the statistics above depend on dt (paper mode) or are
 * the converged model's. */
void st_print_dt_note(const st_opts *o, const dl_params *p);
/* The same as JSON keys (numerics, dt_TF). */
void st_json_numerics(const st_opts *o, const dl_params *p);
void st_print_diffusion(const st_opts *o, const dl_params *p, const dl_ens_result *r,
                        const st_diff *df);

/* ---- JSON ---------------------------------------------------------------- */
void st_json_begin(void);
void st_json_begin_file(FILE *fp); /* the same object written to fp */
/* arrays of values or objects (a NULL key inside an array) */
void st_json_array_begin(const char *key);
void st_json_array_end(void);
void st_json_object_begin(void);
void st_json_object_end(void);
void st_json_num(const char *key, double v);   /* 10 significant digits */
void st_json_int(const char *key, long v);
void st_json_str(const char *key, const char *v);
void st_json_end(void);

/* The velocity and diffusion keys every statistics command prints the same
 * way (units in the names). */
void st_json_velocity(const st_velocity *v);
void st_json_diffusion(const st_diff *df, int conv);

#endif
