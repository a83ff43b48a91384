/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The WebAssembly build runs one thread (a page's main thread or one
 * worker): OpenMP's runtime calls the stats layer makes, serially.  Built
 * without -fopenmp, the parallel pragmas are ignored, so the jobs run in
 * job order: the results the native build gives for any thread count. */
#ifndef DROPLAB_WEB_SHIM_OMP_H
#define DROPLAB_WEB_SHIM_OMP_H
static inline int omp_get_max_threads(void) { return 1; }
static inline int omp_get_thread_num(void) { return 0; }
static inline int omp_get_num_threads(void) { return 1; }
#endif
