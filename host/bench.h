/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_BENCH_H
#define DROPLAB_HOST_BENCH_H

/* Benchmark suites of `droplab bench`: each lives in its own host/bench_*.c
 * and is listed in cmd_bench.c.  Benchmarks measure; they never fail on a
 * time (tests never assert timings). */

#include <stdio.h>

typedef struct bench_opts {
    int json;         /* one JSON object per suite on stdout instead of a table */
    int quick;        /* smaller sizes, for a smoke run */
    const char *out;  /* folder for CSV and figures, or NULL */
} bench_opts;

typedef struct bench_suite {
    const char *name;
    const char *summary;
    int (*run)(const bench_opts *o);
} bench_suite;

extern const bench_suite bench_core;
extern const bench_suite bench_scenes;
extern const bench_suite bench_solver;
extern const bench_suite bench_ensemble;
extern const bench_suite bench_converge;
extern const bench_suite bench_track;

double bench_now_s(void);
/* CPU time of the whole process (all threads), s: unlike wall time it does
 * not count what other programs on a shared machine take. */
double bench_cpu_s(void);

struct dl_model;
/* The model of the default parameters; 1 (after an error message) if it
 * cannot be built. */
int bench_default_model(struct dl_model *m);

#endif
