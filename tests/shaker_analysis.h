/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_TESTS_SHAKER_ANALYSIS_H
#define DROPLAB_TESTS_SHAKER_ANALYSIS_H

/* Signal analysis shared by the shaker tests (header-only, static): a
 * least-squares sine fit at a known frequency (GSL multifit) and a
 * harmonic-distortion measurement (GSL mixed-radix FFT).  Included by
 * tests/test_shaker_*.c only. */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_fft_real.h>
#include <gsl/gsl_multifit.h>

/* Fits x[i*stride] = a sin(w t_i) + b cos(w t_i) + c, t_i = t0 + i/fs, and
 * returns amplitude hypot(a, b) and phase atan2(b, a) (of sin(w t + phase)). */
static inline int fit_sine(const float *x, size_t n, size_t stride, double f, double fs, double t0,
                    double *amp, double *phase)
{
    *amp = NAN;
    *phase = NAN;
    gsl_matrix *X = gsl_matrix_alloc(n, 3);
    gsl_vector *y = gsl_vector_alloc(n), *c = gsl_vector_alloc(3);
    gsl_matrix *cov = gsl_matrix_alloc(3, 3);
    gsl_multifit_linear_workspace *w = gsl_multifit_linear_alloc(n, 3);
    if (!X || !y || !c || !cov || !w)
        return -1;
    for (size_t i = 0; i < n; i++) {
        double t = t0 + (double)i / fs;
        double arg = 2.0 * M_PI * f * t;
        gsl_matrix_set(X, i, 0, sin(arg));
        gsl_matrix_set(X, i, 1, cos(arg));
        gsl_matrix_set(X, i, 2, 1.0);
        gsl_vector_set(y, i, (double)x[i * stride]);
    }
    double chisq;
    int rc = gsl_multifit_linear(X, y, c, cov, &chisq, w);
    double a = gsl_vector_get(c, 0), b = gsl_vector_get(c, 1);
    *amp = hypot(a, b);
    *phase = atan2(b, a);
    gsl_multifit_linear_free(w);
    gsl_matrix_free(cov);
    gsl_vector_free(c);
    gsl_vector_free(y);
    gsl_matrix_free(X);
    return rc;
}

/* THD in dB of n samples holding a whole number `cycles` of the
 * fundamental: harmonics 2..kmax against the fundamental, read at the exact
 * bins of an FFT (no window needed: whole periods).  n should have only
 * small prime factors (GSL's mixed radix is O(n p)). */
static inline double thd_db(const float *x, size_t n, size_t stride, size_t cycles, size_t kmax)
{
    double *d = malloc(n * sizeof *d);
    gsl_fft_real_wavetable *wt = gsl_fft_real_wavetable_alloc(n);
    gsl_fft_real_workspace *ws = gsl_fft_real_workspace_alloc(n);
    if (!d || !wt || !ws)
        return NAN;
    for (size_t i = 0; i < n; i++)
        d[i] = (double)x[i * stride];
    gsl_fft_real_transform(d, 1, n, wt, ws);
    /* halfcomplex: bin m (0 < m < n/2) is d[2m-1] + i d[2m] */
    double fund = 0.0, harm = 0.0;
    for (size_t k = 1; k <= kmax; k++) {
        size_t m = k * cycles;
        if (2 * m >= n)
            break;
        double p = d[2 * m - 1] * d[2 * m - 1] + d[2 * m] * d[2 * m];
        if (k == 1)
            fund = p;
        else
            harm += p;
    }
    gsl_fft_real_workspace_free(ws);
    gsl_fft_real_wavetable_free(wt);
    free(d);
    return 10.0 * log10(harm / fund);
}

#endif
