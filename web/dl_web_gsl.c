/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The part of GSL the model's layers call, for the WebAssembly build only:
 * Debian ships GSL as x86 binaries, and nothing may be fetched to build it
 * for wasm.  Written here against GSL's own headers (so the signatures are
 * GSL's), with GSL's documented semantics:
 *   - histograms: uniform ranges, bins [range[i], range[i+1]), values
 *     outside are refused (GSL_EDOM) without calling the error handler;
 *   - MT19937 with GSL's seeding (seed 0 means 4357) and gsl_rng_uniform_int's
 *     rejection rule, so that a bootstrap draws the same starts as native;
 *   - quantiles from sorted data by linear interpolation, the sample
 *     standard deviation (n - 1);
 *   - the chi-squared upper tail through the regularised incomplete gamma;
 *   - polynomial roots.  GSL finds them as the eigenvalues of the companion
 *     matrix; here the Aberth-Ehrlich iteration does (the model uses degree
 *     4 at most, and polishes every root by Newton on its own function), so
 *     a root may differ from GSL's in its last bits: docs/web.md says where
 *     this shows.
 * The native build never compiles this file. */
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_histogram.h>
#include <gsl/gsl_poly.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <complex.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* ---- error handler ------------------------------------------------------ */

static gsl_error_handler_t *handler;

gsl_error_handler_t *gsl_set_error_handler(gsl_error_handler_t *new_handler)
{
    gsl_error_handler_t *old = handler;
    handler = new_handler;
    return old;
}

gsl_error_handler_t *gsl_set_error_handler_off(void)
{
    return gsl_set_error_handler(NULL);
}

/* ---- histograms ------------------------------------------------------------ */

gsl_histogram *gsl_histogram_alloc(size_t n)
{
    if (n == 0)
        return NULL;
    gsl_histogram *h = calloc(1, sizeof *h);
    if (!h)
        return NULL;
    h->n = n;
    h->range = calloc(n + 1, sizeof *h->range);
    h->bin = calloc(n, sizeof *h->bin);
    if (!h->range || !h->bin) {
        gsl_histogram_free(h);
        return NULL;
    }
    return h;
}

void gsl_histogram_free(gsl_histogram *h)
{
    if (!h)
        return;
    free(h->range);
    free(h->bin);
    free(h);
}

int gsl_histogram_set_ranges_uniform(gsl_histogram *h, double xmin, double xmax)
{
    if (!(xmin < xmax))
        return GSL_EINVAL;
    for (size_t i = 0; i <= h->n; i++)
        h->range[i] = xmin + ((double)i / (double)h->n) * (xmax - xmin);
    memset(h->bin, 0, h->n * sizeof *h->bin);
    return GSL_SUCCESS;
}

void gsl_histogram_reset(gsl_histogram *h)
{
    memset(h->bin, 0, h->n * sizeof *h->bin);
}

/* The bin with range[i] <= x < range[i + 1]: a guess from uniform spacing,
 * then bisection (the ranges are sorted, so both give the same bin). */
static int find_bin(const gsl_histogram *h, double x, size_t *i)
{
    const size_t n = h->n;
    if (!(x >= h->range[0] && x < h->range[n]))
        return GSL_EDOM;
    const double u = (x - h->range[0]) / (h->range[n] - h->range[0]);
    size_t g = (size_t)(u * (double)n);
    if (g < n && x >= h->range[g] && x < h->range[g + 1]) {
        *i = g;
        return GSL_SUCCESS;
    }
    size_t lo = 0, hi = n;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (x >= h->range[mid])
            lo = mid;
        else
            hi = mid;
    }
    *i = lo;
    return GSL_SUCCESS;
}

int gsl_histogram_accumulate(gsl_histogram *h, double x, double weight)
{
    size_t i;
    if (find_bin(h, x, &i) != GSL_SUCCESS)
        return GSL_EDOM;
    h->bin[i] += weight;
    return GSL_SUCCESS;
}

int gsl_histogram_increment(gsl_histogram *h, double x)
{
    return gsl_histogram_accumulate(h, x, 1.0);
}

double gsl_histogram_get(const gsl_histogram *h, size_t i)
{
    return i < h->n ? h->bin[i] : 0.0;
}

int gsl_histogram_get_range(const gsl_histogram *h, size_t i, double *lower, double *upper)
{
    if (i >= h->n)
        return GSL_EDOM;
    *lower = h->range[i];
    *upper = h->range[i + 1];
    return GSL_SUCCESS;
}

size_t gsl_histogram_bins(const gsl_histogram *h)
{
    return h->n;
}

/* ---- MT19937 ------------------------------------------------------------------ */

#define MT_N 624
#define MT_M 397

typedef struct mt_state {
    uint32_t mt[MT_N];
    int i;
} mt_state;

static void mt_set(void *vstate, unsigned long seed)
{
    mt_state *s = vstate;
    uint32_t x = seed == 0 ? 4357u : (uint32_t)seed;
    s->mt[0] = x;
    for (int i = 1; i < MT_N; i++)
        s->mt[i] = 1812433253u * (s->mt[i - 1] ^ (s->mt[i - 1] >> 30)) + (uint32_t)i;
    s->i = MT_N;
}

static unsigned long mt_get(void *vstate)
{
    mt_state *s = vstate;
    if (s->i >= MT_N) {
        for (int k = 0; k < MT_N; k++) {
            uint32_t y = (s->mt[k] & 0x80000000u) | (s->mt[(k + 1) % MT_N] & 0x7fffffffu);
            s->mt[k] = s->mt[(k + MT_M) % MT_N] ^ (y >> 1) ^ ((y & 1u) ? 0x9908b0dfu : 0u);
        }
        s->i = 0;
    }
    uint32_t y = s->mt[s->i++];
    y ^= y >> 11;
    y ^= (y << 7) & 0x9d2c5680u;
    y ^= (y << 15) & 0xefc60000u;
    y ^= y >> 18;
    return y;
}

static double mt_get_double(void *vstate)
{
    return (double)mt_get(vstate) / 4294967296.0;
}

static const gsl_rng_type mt_type = {"mt19937", 0xffffffffUL, 0, sizeof(mt_state), mt_set,
                                     mt_get, mt_get_double};
const gsl_rng_type *gsl_rng_mt19937 = &mt_type;

gsl_rng *gsl_rng_alloc(const gsl_rng_type *T)
{
    gsl_rng *r = malloc(sizeof *r);
    if (!r)
        return NULL;
    r->type = T;
    r->state = calloc(1, T->size);
    if (!r->state) {
        free(r);
        return NULL;
    }
    T->set(r->state, 0);
    return r;
}

void gsl_rng_free(gsl_rng *r)
{
    if (!r)
        return;
    free(r->state);
    free(r);
}

void gsl_rng_set(const gsl_rng *r, unsigned long seed)
{
    r->type->set(r->state, seed);
}

unsigned long gsl_rng_uniform_int(const gsl_rng *r, unsigned long n)
{
    const unsigned long offset = r->type->min, range = r->type->max - offset;
    if (n == 0 || n > range)
        return 0;
    const unsigned long scale = range / n;
    unsigned long k;
    do
        k = (r->type->get(r->state) - offset) / scale;
    while (k >= n);
    return k;
}

/* ---- sorting and sample statistics --------------------------------------------- */

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

void gsl_sort(double *data, size_t stride, size_t n)
{
    if (stride == 1) {
        qsort(data, n, sizeof *data, cmp_double);
        return;
    }
    /* strided: insertion sort (never used with a stride by the model's layers) */
    for (size_t i = 1; i < n; i++) {
        double v = data[i * stride];
        size_t j = i;
        for (; j > 0 && data[(j - 1) * stride] > v; j--)
            data[j * stride] = data[(j - 1) * stride];
        data[j * stride] = v;
    }
}

double gsl_stats_quantile_from_sorted_data(const double sorted_data[], size_t stride, size_t n,
                                           double f)
{
    if (n == 0)
        return 0.0;
    const double index = f * (double)(n - 1);
    const size_t lhs = (size_t)index;
    const double delta = index - (double)lhs;
    if (lhs >= n - 1)
        return sorted_data[(n - 1) * stride];
    return (1.0 - delta) * sorted_data[lhs * stride] + delta * sorted_data[(lhs + 1) * stride];
}

double gsl_stats_sd(const double data[], size_t stride, size_t n)
{
    if (n < 2)
        return NAN;
    double mean = 0.0;
    for (size_t i = 0; i < n; i++)
        mean += (data[i * stride] - mean) / (double)(i + 1);
    double var = 0.0;
    for (size_t i = 0; i < n; i++) {
        const double d = data[i * stride] - mean;
        var += (d * d - var) / (double)(i + 1);
    }
    return sqrt(var * ((double)n / (double)(n - 1)));
}

/* ---- the chi-squared upper tail: Q(nu/2, x/2) ------------------------------------- */

/* The regularised upper incomplete gamma Q(a, x): the series of P for
 * x < a + 1, the continued fraction (modified Lentz) otherwise; both to
 * 1e-15 relative. */
static double gamma_q(double a, double x)
{
    if (!(x > 0.0))
        return 1.0;
    const double lg = lgamma(a), pre = exp(-x + a * log(x) - lg);
    if (x < a + 1.0) {
        double term = 1.0 / a, sum = term;
        for (int n = 1; n < 10000 && fabs(term) > 1e-16 * fabs(sum); n++) {
            term *= x / (a + n);
            sum += term;
        }
        return 1.0 - pre * sum;
    }
    const double tiny = 1e-300;
    double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
    for (int i = 1; i < 10000; i++) {
        const double an = -i * (i - a);
        b += 2.0;
        d = an * d + b;
        if (fabs(d) < tiny)
            d = tiny;
        c = b + an / c;
        if (fabs(c) < tiny)
            c = tiny;
        d = 1.0 / d;
        const double del = d * c;
        h *= del;
        if (fabs(del - 1.0) < 1e-16)
            break;
    }
    return pre * h;
}

double gsl_cdf_chisq_Q(const double x, const double nu)
{
    if (nu == 2.0)
        return exp(-0.5 * x); /* exact for two degrees of freedom (Jarque-Bera) */
    return gamma_q(0.5 * nu, 0.5 * x);
}

/* ---- polynomial roots ------------------------------------------------------------- */

gsl_poly_complex_workspace *gsl_poly_complex_workspace_alloc(size_t n)
{
    if (n < 2)
        return NULL;
    gsl_poly_complex_workspace *w = malloc(sizeof *w);
    if (!w)
        return NULL;
    w->nc = n - 1;
    w->matrix = calloc((n - 1) * 2, sizeof *w->matrix); /* the roots' complex scratch */
    if (!w->matrix) {
        free(w);
        return NULL;
    }
    return w;
}

void gsl_poly_complex_workspace_free(gsl_poly_complex_workspace *w)
{
    if (!w)
        return;
    free(w->matrix);
    free(w);
}

/* p(z) and p'(z) by Horner, coefficients a[0] + a[1] z + ... */
static void horner(const double *a, size_t n, double complex z, double complex *p,
                   double complex *dp)
{
    double complex v = a[n - 1], d = 0.0;
    for (size_t i = n - 1; i-- > 0;) {
        d = d * z + v;
        v = v * z + a[i];
    }
    *p = v;
    *dp = d;
}

/* Aberth-Ehrlich: all roots at once from points on a circle that bounds
 * them (Cauchy's bound), with a small rotation so that no start sits on a
 * symmetry axis of a real polynomial. */
int gsl_poly_complex_solve(const double *a, size_t n, gsl_poly_complex_workspace *w,
                           gsl_complex_packed_ptr z)
{
    if (n < 2 || a[n - 1] == 0.0 || !w || w->nc != n - 1)
        return GSL_EINVAL;
    const size_t deg = n - 1;
    double bound = 0.0;
    for (size_t i = 0; i < deg; i++)
        bound = fmax(bound, fabs(a[i] / a[n - 1]));
    bound += 1.0;
    double complex *r = (double complex *)(void *)w->matrix;
    for (size_t k = 0; k < deg; k++) {
        const double t = 2.0 * M_PI * (double)k / (double)deg + 0.4;
        r[k] = bound * cos(t) + bound * sin(t) * (double complex)I;
    }
    int converged = 0;
    for (int it = 0; it < 500 && !converged; it++) {
        converged = 1;
        for (size_t k = 0; k < deg; k++) {
            double complex p, dp;
            horner(a, n, r[k], &p, &dp);
            if (p == 0.0)
                continue;
            const double complex ratio = p / dp;
            double complex sum = 0.0;
            for (size_t j = 0; j < deg; j++)
                if (j != k)
                    sum += 1.0 / (r[k] - r[j]);
            const double complex step = ratio / (1.0 - ratio * sum);
            r[k] -= step;
            if (cabs(step) > 1e-15 * (1.0 + cabs(r[k])))
                converged = 0;
        }
    }
    for (size_t k = 0; k < deg; k++) {
        z[2 * k] = creal(r[k]);
        z[2 * k + 1] = cimag(r[k]);
    }
    return converged ? GSL_SUCCESS : GSL_EFAILED;
}
