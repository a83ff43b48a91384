/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_track.h"

#include "dl_params.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cairo.h>
#include <gsl/gsl_blas.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#include "dl_out.h"
#include "dl_table.h"
#include "dl_text.h"
#include "dl_video.h"

#define MAX_BG 32
#define MAX_CANDS 8
#define MAX_BLOBS 256

void dl_track_opts_default(dl_track_opts *o)
{
    memset(o, 0, sizeof *o);
    dl_params p; /* the registry's dish, wavelength and droplet, not copies */
    dl_params_default(&p);
    o->bath = DL_BATH_ANNULUS;
    o->channel_radius_mm = p.channel_radius_mm;
    o->channel_width_mm = p.channel_width_mm;
    o->wavelength_mm = p.wavelength_mm;
    o->droplet_radius_mm = p.radius_mm;
    o->background_frames = 31;
    o->threshold_sigma = 6;
}

const char *dl_frame_status_name(dl_frame_status s)
{
    switch (s) {
    case DL_FRAME_OK: return "ok";
    case DL_FRAME_UNSURE: return "unsure";
    case DL_FRAME_LOST: return "lost";
    case DL_FRAME_GLARE: return "glare";
    case DL_FRAME_AMBIGUOUS: return "ambiguous";
    }
    return "?";
}

void dl_track_notes(unsigned notes, char *buf, size_t size)
{
    static const char *const names[] = {"reflection", "continuity", "blur", "weak", "edge",
                                        "no-time-stamp", "fixed-spot", "size", "glare", "jump"};
    buf[0] = '\0';
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++)
        if (notes & (1u << k))
            dl_appendf(buf, size, "%s%s", buf[0] ? "+" : "", names[k]);
}

void dl_track_free(dl_track_result *r)
{
    free(r->rows);
    free(r->first);
    memset(r, 0, sizeof *r);
}

/* ---- background ---------------------------------------------------------- */

static unsigned char median_bytes(unsigned char *a, int n)
{
    /* quickselect of the middle element */
    int lo = 0, hi = n - 1, k = n / 2;
    while (lo < hi) {
        unsigned char piv = a[(lo + hi) / 2];
        int i = lo, j = hi;
        while (i <= j) {
            while (a[i] < piv)
                i++;
            while (a[j] > piv)
                j--;
            if (i <= j) {
                unsigned char t = a[i];
                a[i] = a[j];
                a[j] = t;
                i++;
                j--;
            }
        }
        if (k <= j)
            hi = j;
        else if (k >= i)
            lo = i;
        else
            break;
    }
    return a[k];
}

static void median_image(unsigned char *const *frames, int K, size_t npix, unsigned char *out)
{
#pragma omp parallel for schedule(static)
    for (long i = 0; i < (long)npix; i++) {
        unsigned char v[MAX_BG];
        for (int k = 0; k < K; k++)
            v[k] = frames[k][i];
        out[i] = median_bytes(v, K);
    }
}

/* ---- circles --------------------------------------------------------------- */

typedef struct edge_pt {
    double x, y, gx, gy, m;
} edge_pt;

typedef struct edges {
    edge_pt *p;
    size_t n;
} edges;

/* Sobel edges of the background stronger than the 97th percentile. */
static dl_status find_edges(const unsigned char *b, int W, int H, edges *e, dl_err *err)
{
    size_t hist[1024] = {0};
    float *mag = malloc((size_t)W * (size_t)H * sizeof *mag);
    if (!mag)
        return dl_fail(err, DL_ENOMEM, "out of memory for edges");
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            size_t i = (size_t)y * (size_t)W + (size_t)x;
            if (x == 0 || y == 0 || x == W - 1 || y == H - 1) {
                mag[i] = 0;
                continue;
            }
            const unsigned char *r0 = b + i - (size_t)W, *r1 = b + i, *r2 = b + i + (size_t)W;
            int gx = (r0[1] + 2 * r1[1] + r2[1]) - (r0[-1] + 2 * r1[-1] + r2[-1]);
            int gy = (r2[-1] + 2 * r2[0] + r2[1]) - (r0[-1] + 2 * r0[0] + r0[1]);
            float m = sqrtf((float)(gx * gx + gy * gy));
            mag[i] = m;
            int bin = (int)m;
            hist[bin > 1023 ? 1023 : bin]++;
        }
    size_t total = (size_t)(W - 2) * (size_t)(H - 2), acc = 0;
    int thr = 1023;
    for (int k = 1023; k >= 0; k--) {
        acc += hist[k];
        if (acc >= total * 3 / 100) {
            thr = k;
            break;
        }
    }
    if (thr < 12)
        thr = 12; /* under ~3 grey levels per pixel a step is noise, not a wall */
    size_t n = 0;
    for (size_t i = 0; i < (size_t)W * (size_t)H; i++)
        n += mag[i] >= (float)thr;
    e->p = malloc((n + 1) * sizeof *e->p);
    if (!e->p) {
        free(mag);
        return dl_fail(err, DL_ENOMEM, "out of memory for edges");
    }
    e->n = 0;
    for (int y = 1; y < H - 1; y++)
        for (int x = 1; x < W - 1; x++) {
            size_t i = (size_t)y * (size_t)W + (size_t)x;
            if (mag[i] < (float)thr)
                continue;
            const unsigned char *r0 = b + i - (size_t)W, *r1 = b + i, *r2 = b + i + (size_t)W;
            int gx = (r0[1] + 2 * r1[1] + r2[1]) - (r0[-1] + 2 * r1[-1] + r2[-1]);
            int gy = (r2[-1] + 2 * r2[0] + r2[1]) - (r0[-1] + 2 * r0[0] + r0[1]);
            e->p[e->n++] = (edge_pt){x, y, gx, gy, (double)mag[i]};
        }
    free(mag);
    return DL_OK;
}

/* Every edge pixel votes for the points along its gradient line (both
 * ways): concentric circles all vote for their common centre. */
static void vote_centre(const edges *e, int W, int H, double *cx, double *cy)
{
    int w2 = (W + 1) / 2, h2 = (H + 1) / 2;
    float *acc = calloc((size_t)w2 * (size_t)h2, sizeof *acc);
    *cx = W / 2.0;
    *cy = H / 2.0;
    if (!acc)
        return;
    size_t stride = e->n / 30000 + 1;
    double rmin = 0.05 * (W < H ? W : H), rmax = 0.75 * (W > H ? W : H);
    for (size_t k = 0; k < e->n; k += stride) {
        const edge_pt *p = &e->p[k];
        double nx = p->gx / p->m, ny = p->gy / p->m;
        for (int sgn = -1; sgn <= 1; sgn += 2)
            for (double t = rmin; t < rmax; t += 1.5) {
                double x = p->x + sgn * t * nx, y = p->y + sgn * t * ny;
                if (x < 0 || y < 0 || x >= W || y >= H)
                    break;
                acc[(size_t)(y / 2) * (size_t)w2 + (size_t)(x / 2)] += 1.0f;
            }
    }
    double best = -1;
    int bx = w2 / 2, by = h2 / 2;
    for (int y = 1; y < h2 - 1; y++)
        for (int x = 1; x < w2 - 1; x++) {
            double s = 0;
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++)
                    s += (double)acc[(size_t)(y + dy) * (size_t)w2 + (size_t)(x + dx)];
            if (s > best) {
                best = s;
                bx = x;
                by = y;
            }
        }
    double sw = 0, sx = 0, sy = 0;
    for (int dy = -2; dy <= 2; dy++)
        for (int dx = -2; dx <= 2; dx++) {
            int x = bx + dx, y = by + dy;
            if (x < 0 || y < 0 || x >= w2 || y >= h2)
                continue;
            double v = acc[(size_t)y * (size_t)w2 + (size_t)x];
            sw += v;
            sx += v * x;
            sy += v * y;
        }
    if (sw > 0) {
        *cx = 2 * sx / sw + 0.5;
        *cy = 2 * sy / sw + 0.5;
    }
    free(acc);
}

#define RBIN 0.5
#define MAX_PEAKS 16

typedef struct rpeak {
    double r, h;
} rpeak;

/* Radii of the circles about (cx, cy): peaks of the radial profile of
 * radially oriented edge strength. */
static size_t radial_peaks(const edges *e, double cx, double cy, double rmax, rpeak *pk)
{
    size_t nb = (size_t)(rmax / RBIN) + 8;
    double *h = calloc(nb, sizeof *h), *s = calloc(nb, sizeof *s);
    size_t np = 0;
    if (!h || !s)
        goto out;
    for (size_t k = 0; k < e->n; k++) {
        const edge_pt *p = &e->p[k];
        double dx = p->x - cx, dy = p->y - cy, d = hypot(dx, dy);
        if (d < 3 || d >= rmax)
            continue;
        double radial = fabs(p->gx * dx + p->gy * dy) / (p->m * d);
        if (radial < 0.8)
            continue;
        h[(size_t)(d / RBIN)] += p->m;
    }
    /* smoothed over +-2 px: a slightly tilted ring or a blurred wall still
     * makes one peak */
    for (size_t i = 0; i < nb; i++) {
        double a = 0, wsum = 0;
        for (int j = -6; j <= 6; j++) {
            long k = (long)i + j;
            if (k < 0 || k >= (long)nb)
                continue;
            double w = exp(-0.5 * (j / 2.0) * (j / 2.0));
            a += w * h[k];
            wsum += w;
        }
        s[i] = a / wsum;
    }
    double top = 0;
    for (size_t i = 0; i < nb; i++)
        if (s[i] > top)
            top = s[i];
    for (size_t i = 1; i + 1 < nb && np < MAX_PEAKS; i++) {
        if (s[i] < 0.12 * top)
            continue;
        int ismax = 1;
        for (int j = -8; j <= 8 && ismax; j++) {
            long k = (long)i + j;
            if (j == 0 || k < 0 || k >= (long)nb)
                continue;
            if (s[k] > s[i] || (s[k] == s[i] && j < 0))
                ismax = 0;
        }
        if (!ismax)
            continue;
        /* parabolic refinement */
        double a = s[i - 1], b = s[i], c = s[i + 1], den = a - 2 * b + c;
        double off = den < 0 ? 0.5 * (a - c) / den : 0;
        pk[np].r = ((double)i + 0.5 + off) * RBIN;
        pk[np].h = s[i] / top;
        np++;
    }
out:
    free(h);
    free(s);
    return np;
}

typedef struct fit_data {
    const double *x, *y;
    const int *k;
    size_t n;
} fit_data;

static int circ_f(const gsl_vector *p, void *data, gsl_vector *f)
{
    const fit_data *d = data;
    double cx = gsl_vector_get(p, 0), cy = gsl_vector_get(p, 1);
    for (size_t i = 0; i < d->n; i++)
        gsl_vector_set(f, i, hypot(d->x[i] - cx, d->y[i] - cy) - gsl_vector_get(p, 2 + (size_t)d->k[i]));
    return GSL_SUCCESS;
}

static int circ_df(const gsl_vector *p, void *data, gsl_matrix *J)
{
    const fit_data *d = data;
    double cx = gsl_vector_get(p, 0), cy = gsl_vector_get(p, 1);
    gsl_matrix_set_zero(J);
    for (size_t i = 0; i < d->n; i++) {
        double dx = d->x[i] - cx, dy = d->y[i] - cy, r = hypot(dx, dy);
        if (r < 1e-9)
            r = 1e-9;
        gsl_matrix_set(J, i, 0, -dx / r);
        gsl_matrix_set(J, i, 1, -dy / r);
        gsl_matrix_set(J, i, 2 + (size_t)d->k[i], -1.0);
    }
    return GSL_SUCCESS;
}

/* Least-squares fit of nr concentric circles (radii r[0..nr-1]) to the
 * radially oriented edge pixels within 3 px of each, twice (the second
 * time without the pixels beyond 3 rms). */
static int fit_circles(const edges *e, double *cx, double *cy, double *r, int nr, double *rms,
                       size_t *used)
{
    size_t cap = e->n;
    double *x = malloc(cap * sizeof *x), *y = malloc(cap * sizeof *y);
    int *k = malloc(cap * sizeof *k);
    int ok = 0;
    double band = 3.0;
    if (!x || !y || !k)
        goto out;
    for (int round = 0; round < 3; round++) {
        size_t n = 0;
        for (size_t i = 0; i < e->n; i++) {
            const edge_pt *p = &e->p[i];
            double dx = p->x - *cx, dy = p->y - *cy, d = hypot(dx, dy);
            if (d < 1 || fabs(p->gx * dx + p->gy * dy) / (p->m * d) < 0.7)
                continue;
            for (int j = 0; j < nr; j++)
                if (fabs(d - r[j]) < band) {
                    x[n] = p->x;
                    y[n] = p->y;
                    k[n] = j;
                    n++;
                    break;
                }
        }
        if (n < (size_t)(8 * nr))
            goto out;
        fit_data fd = {x, y, k, n};
        gsl_multifit_nlinear_fdf fdf;
        fdf.f = circ_f;
        fdf.df = circ_df;
        fdf.fvv = NULL;
        fdf.n = n;
        fdf.p = (size_t)(2 + nr);
        fdf.params = &fd;
        gsl_multifit_nlinear_parameters prm = gsl_multifit_nlinear_default_parameters();
        gsl_multifit_nlinear_workspace *w =
            gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &prm, n, fdf.p);
        if (!w)
            goto out;
        double p0[6] = {*cx, *cy, 0, 0, 0, 0};
        for (int j = 0; j < nr && j < 4; j++)
            p0[2 + j] = r[j];
        gsl_vector_view pv = gsl_vector_view_array(p0, fdf.p);
        gsl_multifit_nlinear_init(&pv.vector, &fdf, w);
        int info;
        int status = gsl_multifit_nlinear_driver(100, 1e-8, 1e-8, 1e-8, NULL, NULL, &info, w);
        if (status == GSL_SUCCESS || status == GSL_EMAXITER) {
            const gsl_vector *sol = gsl_multifit_nlinear_position(w);
            *cx = gsl_vector_get(sol, 0);
            *cy = gsl_vector_get(sol, 1);
            for (int j = 0; j < nr; j++)
                r[j] = gsl_vector_get(sol, 2 + (size_t)j);
            double ss;
            gsl_blas_ddot(gsl_multifit_nlinear_residual(w), gsl_multifit_nlinear_residual(w), &ss);
            *rms = sqrt(ss / (double)n);
            *used = n;
            ok = 1;
        }
        gsl_multifit_nlinear_free(w);
        if (!ok)
            goto out;
        band = 3 * *rms < 3.0 ? (3 * *rms > 1.0 ? 3 * *rms : 1.0) : 3.0;
    }
out:
    free(x);
    free(y);
    free(k);
    return ok;
}

/* Mean grey level of the background in rings of RBIN about (cx, cy). */
static double *radial_profile(const unsigned char *bg, int W, int H, double cx, double cy,
                              double rmax, size_t *nb)
{
    *nb = (size_t)(rmax / RBIN) + 2;
    double *sum = calloc(*nb, sizeof *sum), *cnt = calloc(*nb, sizeof *cnt);
    if (!sum || !cnt) {
        free(sum);
        free(cnt);
        return NULL;
    }
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double d = hypot(x - cx, y - cy);
            if (d >= rmax)
                continue;
            size_t b = (size_t)(d / RBIN);
            sum[b] += bg[(size_t)y * (size_t)W + (size_t)x];
            cnt[b] += 1;
        }
    for (size_t b = 0; b < *nb; b++)
        sum[b] = cnt[b] > 0 ? sum[b] / cnt[b] : (double)NAN;
    free(cnt);
    return sum;
}

/* The profile's mean over radii [a, b] px. */
static double prof_mean(const double *pr, size_t nb, double a, double b)
{
    double s = 0;
    int n = 0;
    for (long k = (long)(a / RBIN); k <= (long)(b / RBIN); k++)
        if (k >= 0 && k < (long)nb && !isnan(pr[k])) {
            s += pr[k];
            n++;
        }
    return n ? s / n : (double)NAN;
}

/* A channel between radii a < b: its floor is plain oil, so the grey
 * level inside is flat compared with the steps at its two walls.  0 = no,
 * else the flatness (1 = perfectly flat). */
static double channel_like(const double *pr, size_t nb, double a, double b)
{
    double in_lo = INFINITY, in_hi = -INFINITY;
    for (long k = (long)((a + 2.5) / RBIN); k <= (long)((b - 2.5) / RBIN); k++)
        if (k >= 0 && k < (long)nb && !isnan(pr[k])) {
            in_lo = fmin(in_lo, pr[k]);
            in_hi = fmax(in_hi, pr[k]);
        }
    if (!(in_hi >= in_lo))
        return 0;
    double inside = prof_mean(pr, nb, a + 2.5, b - 2.5);
    double step_a = fabs(inside - prof_mean(pr, nb, a - 4, a - 2.5));
    double step_b = fabs(inside - prof_mean(pr, nb, b + 2.5, b + 4));
    double step = fmin(step_a, step_b);
    if (!(step > 0) || in_hi - in_lo > 0.3 * step)
        return 0;
    return 1 - (in_hi - in_lo) / step;
}

static dl_status find_bath(const unsigned char *bg, int W, int H, const dl_track_opts *o,
                           dl_track_geometry *g, dl_err *err)
{
    edges e = {0};
    dl_status st = find_edges(bg, W, H, &e, err);
    if (st != DL_OK)
        return st;
    double cx, cy;
    vote_centre(&e, W, H, &cx, &cy);
    double rmax = 0.75 * (W > H ? W : H);
    rpeak pk[MAX_PEAKS];
    size_t np = radial_peaks(&e, cx, cy, rmax, pk);
    /* the vote's centre is good to a few pixels (blurred or noisy walls);
     * a concentric fit to the strongest circles moves it onto their common
     * centre, and the radial profile about that is sharp */
    for (int round = 0; round < 2 && np > 0; round++) {
        double rr[4];
        int nr = 0;
        for (int want = 0; want < 4; want++) {
            int best = -1;
            for (size_t i = 0; i < np; i++) {
                int taken = 0;
                for (int q = 0; q < nr; q++)
                    taken |= fabs(rr[q] - pk[i].r) < 0.01;
                if (!taken && pk[i].r > 4 && (best < 0 || pk[i].h > pk[best].h))
                    best = (int)i;
            }
            if (best < 0)
                break;
            rr[nr++] = pk[best].r;
        }
        double fx = cx, fy = cy, rms;
        size_t used;
        if (nr == 0 || !fit_circles(&e, &fx, &fy, rr, nr, &rms, &used) ||
            hypot(fx - cx, fy - cy) > 0.05 * rmax)
            break;
        cx = fx;
        cy = fy;
        np = radial_peaks(&e, cx, cy, rmax, pk);
    }
    char found[512] = "";
    for (size_t i = 0; i < np; i++)
        dl_appendf(found, sizeof found, "%s%.1f", i ? ", " : "", pk[i].r);
    if (o->bath == DL_BATH_DISK) {
        /* the rim: the strongest circle that is not small */
        int best = -1;
        for (size_t i = 0; i < np; i++)
            if (pk[i].r > 0.2 * (W < H ? W : H) && (best < 0 || pk[i].h > pk[best].h))
                best = (int)i;
        if (best < 0) {
            free(e.p);
            return dl_fail(err, DL_EINVAL,
                           "bath not found: no circle about (%.1f, %.1f) px on the background "
                           "(circles at radii: %s); give --centre X,Y --radius PX",
                           cx, cy, np ? found : "none");
        }
        double r[1] = {pk[best].r};
        if (!fit_circles(&e, &cx, &cy, r, 1, &g->fit_rms_px, &g->fit_points)) {
            free(e.p);
            return dl_fail(err, DL_EINVAL, "bath not found: the rim at %.1f px does not fit a circle",
                           pk[best].r);
        }
        g->r_out = r[0];
        g->r_in = 0;
    } else {
        double rc = o->channel_radius_mm, hw = o->channel_width_mm / 2;
        double rho = (rc - hw) / (rc + hw);
        int bi = -1, bj = -1;
        double bs = 0;
        size_t nprof = 0;
        double *prof = radial_profile(bg, W, H, cx, cy, rmax, &nprof);
        if (!prof) {
            free(e.p);
            return dl_fail(err, DL_ENOMEM, "out of memory");
        }
        for (size_t i = 0; i < np; i++)
            for (size_t j = 0; j < np; j++) {
                if (pk[i].r >= pk[j].r || pk[j].r - pk[i].r < 2)
                    continue;
                /* the ratio to 1.5 %: radii to a pixel or two, a camera tilted
                 * by a few degrees */
                double dr = (pk[i].r / pk[j].r - rho) / 0.015;
                if (fabs(dr) > 1)
                    continue;
                /* the channel's floor is plain oil: no wall between its
                 * walls and a flat grey level (this is what tells the
                 * channel from a shelf and the dish's rim that happen to be
                 * in the same ratio) */
                int inside = 0;
                for (size_t q = 0; q < np; q++)
                    if (pk[q].r > pk[i].r + 1 && pk[q].r < pk[j].r - 1 &&
                        pk[q].h > 0.3 * fmin(pk[i].h, pk[j].h))
                        inside = 1;
                double flat = channel_like(prof, nprof, pk[i].r, pk[j].r);
                if (inside || flat <= 0)
                    continue;
                double score = (pk[i].h + pk[j].h) * (1 - 0.5 * dr * dr) * flat;
                if (score > bs) {
                    bs = score;
                    bi = (int)i;
                    bj = (int)j;
                }
            }
        free(prof);
        if (bi < 0) {
            free(e.p);
            return dl_fail(err, DL_EINVAL,
                           "ring not found: the background's circles about (%.1f, %.1f) px (radii "
                           "%s px) have no pair in the channel's width ratio with a flat floor between %.4f ((R_c - w/2) / "
                           "(R_c + w/2), R_c = %g mm, w = %g mm); give --centre X,Y --radius PX, "
                           "or --bath disk for a bath without a channel",
                           cx, cy, np ? found : "none", rho, rc, o->channel_width_mm);
        }
        double r[2] = {pk[bi].r, pk[bj].r};
        if (!fit_circles(&e, &cx, &cy, r, 2, &g->fit_rms_px, &g->fit_points)) {
            free(e.p);
            return dl_fail(err, DL_EINVAL,
                           "ring not found: the channel's edges at %.1f and %.1f px do not fit "
                           "two concentric circles",
                           pk[bi].r, pk[bj].r);
        }
        g->r_in = r[0];
        g->r_out = r[1];
        g->r_centre = 0.5 * (r[0] + r[1]);
    }
    free(e.p);
    g->cx = cx;
    g->cy = cy;
    g->fitted = 1;
    return DL_OK;
}

/* ---- the mask --------------------------------------------------------------- */

typedef struct span {
    int y, x0, x1; /* inclusive */
} span;

typedef struct mask {
    unsigned char *in; /* W x H: 1 inside */
    span *s;
    size_t ns;
    size_t area;
} mask;

static dl_status make_mask(const dl_track_geometry *g, int W, int H, mask *m, dl_err *err)
{
    double a, b;
    if (g->bath == DL_BATH_DISK) {
        a = -1;
        b = g->r_out - (0.02 * g->r_out > 2 ? 0.02 * g->r_out : 2);
    } else {
        a = g->r_in + 1.0;
        b = g->r_out - 1.0;
    }
    m->in = calloc((size_t)W * (size_t)H, 1);
    m->s = malloc((size_t)(2 * H + 2) * sizeof *m->s);
    m->ns = 0;
    m->area = 0;
    if (!m->in || !m->s)
        return dl_fail(err, DL_ENOMEM, "out of memory for the mask");
    for (int y = 0; y < H; y++) {
        double dy = y - g->cy;
        if (fabs(dy) > b)
            continue;
        double xo = sqrt(b * b - dy * dy);
        double xi = fabs(dy) < a ? sqrt(a * a - dy * dy) : -1;
        double lo[2], hi[2];
        int n = 0;
        if (xi < 0) {
            lo[0] = g->cx - xo;
            hi[0] = g->cx + xo;
            n = 1;
        } else {
            lo[0] = g->cx - xo;
            hi[0] = g->cx - xi;
            lo[1] = g->cx + xi;
            hi[1] = g->cx + xo;
            n = 2;
        }
        for (int k = 0; k < n; k++) {
            int x0 = (int)ceil(lo[k]), x1 = (int)floor(hi[k]);
            if (x0 < 1)
                x0 = 1;
            if (x1 > W - 2)
                x1 = W - 2;
            if (y < 1 || y > H - 2 || x1 < x0)
                continue;
            m->s[m->ns++] = (span){y, x0, x1};
            memset(m->in + (size_t)y * (size_t)W + (size_t)x0, 1, (size_t)(x1 - x0 + 1));
            m->area += (size_t)(x1 - x0 + 1);
        }
    }
    if (m->area < 50)
        return dl_fail(err, DL_EINVAL,
                       "the %s (centre %.1f, %.1f px, radius %.1f px) covers only %zu pixels of "
                       "the %dx%d frame: check --centre and --radius",
                       g->bath == DL_BATH_DISK ? "bath" : "channel", g->cx, g->cy,
                       g->bath == DL_BATH_DISK ? g->r_out : g->r_centre, m->area, W, H);
    return DL_OK;
}

static void mask_free(mask *m)
{
    free(m->in);
    free(m->s);
}

/* ---- blobs ------------------------------------------------------------------ */

typedef struct blob {
    double S;          /* sum of |difference| */
    double x, y;       /* weighted centroid */
    double peak;
    double elong;      /* major / minor axis */
    size_t area;
    int edge;
} blob;

typedef struct detector {
    int W, H;
    const unsigned char *bg;
    const mask *m;
    uint32_t *seen;    /* frame stamp per pixel */
    uint32_t stamp;
    int *stack;
    int *pix;          /* the pixels of the blob being measured */
    double T, Tlow;
    size_t min_area, max_area; /* droplet-like blobs: area in [min, max] px, elongation <= 4 */
} detector;

/* By peak contrast: the droplet is the most contrasted compact thing; a
 * wide faint patch (a moving reflection of the room) sums more but peaks
 * lower. */
static int cmp_blob(const void *a, const void *b)
{
    const blob *p = a, *q = b;
    if (p->peak != q->peak)
        return (p->peak < q->peak) - (p->peak > q->peak);
    return (p->S < q->S) - (p->S > q->S);
}

/* Offset of the frame against the background (exposure drift): the median
 * signed difference over a sample of the mask. */
static int frame_offset(const detector *d, const unsigned char *f)
{
    size_t hist[511] = {0}, n = 0;
    for (size_t k = 0; k < d->m->ns; k += 3) {
        const span *s = &d->m->s[k];
        size_t row = (size_t)s->y * (size_t)d->W;
        for (int x = s->x0; x <= s->x1; x += 5) {
            hist[255 + (int)f[row + (size_t)x] - (int)d->bg[row + (size_t)x]]++;
            n++;
        }
    }
    size_t acc = 0;
    for (int i = 0; i < 511; i++) {
        acc += hist[i];
        if (2 * acc >= n)
            return i - 255;
    }
    return 0;
}

static size_t detect(detector *d, const unsigned char *f, blob *out, size_t max_out)
{
    int W = d->W;
    int off = frame_offset(d, f);
    d->stamp++;
    size_t nb = 0;
    blob tmp[MAX_BLOBS];
    for (size_t k = 0; k < d->m->ns; k++) {
        const span *s = &d->m->s[k];
        size_t row = (size_t)s->y * (size_t)W;
        for (int x = s->x0; x <= s->x1; x++) {
            size_t i = row + (size_t)x;
            int sd = (int)f[i] - (int)d->bg[i] - off, a = abs(sd);
            if (a <= d->T || d->seen[i] == d->stamp)
                continue;
            /* flood fill over pixels of the same sign above the low
             * threshold: a droplet's bright highlight and its dark shadow
             * are two blobs (the shadow is then set aside as a reflection),
             * so the shadow does not pull the centroid */
            int sign = sd > 0 ? 1 : -1;
            double S = 0, peak = 0;
            size_t area = 0;
            int edge = 0, top = 0;
            d->stack[top++] = (int)i;
            d->seen[i] = d->stamp;
            while (top > 0) {
                int j = d->stack[--top];
                double v = sign * ((int)f[j] - (int)d->bg[j] - off);
                if (v > peak)
                    peak = v;
                S += v - d->Tlow;
                d->pix[area++] = j;
                for (int dy = -1; dy <= 1; dy++)
                    for (int dx = -1; dx <= 1; dx++) {
                        if (!dx && !dy)
                            continue;
                        int q = j + dy * W + dx;
                        if (!d->m->in[q]) {
                            edge = 1;
                            continue;
                        }
                        if (d->seen[q] == d->stamp)
                            continue;
                        if (sign * ((int)f[q] - (int)d->bg[q] - off) <= d->Tlow)
                            continue;
                        d->seen[q] = d->stamp;
                        d->stack[top++] = q;
                    }
            }
            if (area < d->min_area || area > d->max_area)
                continue;
            /* the threshold-subtracted centroid: each pixel weighted by its
             * excess over the low threshold, so that the skirt's noise
             * weighs little */
            double cut = d->Tlow;
            double cs = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
            for (size_t q = 0; q < area; q++) {
                int j = d->pix[q];
                double v = sign * ((int)f[j] - (int)d->bg[j] - off) - cut;
                if (v <= 0)
                    continue;
                int jx = j % W, jy = j / W;
                cs += v;
                sx += v * jx;
                sy += v * jy;
                sxx += v * jx * jx;
                syy += v * jy * jy;
                sxy += v * jx * jy;
            }
            if (!(cs > 0))
                continue;
            blob b;
            b.S = S;
            b.x = sx / cs;
            b.y = sy / cs;
            double vxx = sxx / cs - b.x * b.x, vyy = syy / cs - b.y * b.y,
                   vxy = sxy / cs - b.x * b.y;
            double tr = vxx + vyy, det = vxx * vyy - vxy * vxy;
            double disc = sqrt(fmax(0, tr * tr / 4 - det));
            double l1 = tr / 2 + disc, l2 = tr / 2 - disc;
            b.elong = l2 > 1e-3 ? sqrt(l1 / l2) : (l1 > 0.5 ? 10 : 1);
            b.peak = peak;
            b.area = area;
            b.edge = edge;
            if (b.elong > 4)
                continue; /* a streak or a wall's edge, not a droplet */
            if (nb < MAX_BLOBS)
                tmp[nb++] = b;
            else {
                /* keep the strongest MAX_BLOBS */
                size_t wmin = 0;
                for (size_t q = 1; q < nb; q++)
                    if (tmp[q].S < tmp[wmin].S)
                        wmin = q;
                if (b.S > tmp[wmin].S)
                    tmp[wmin] = b;
            }
        }
    }
    qsort(tmp, nb, sizeof *tmp, cmp_blob);
    size_t n = nb < max_out ? nb : max_out;
    memcpy(out, tmp, n * sizeof *out);
    return nb;
}

/* ---- the whole clip ------------------------------------------------------------ */

static double dist(double ax, double ay, double bx, double by) { return hypot(ax - bx, ay - by); }

/* The next frame, which must have the first one's size. */
static dl_status read_frame(dl_video *v, const char *path, int W, int H, dl_video_frame *fr,
                            int *done, dl_err *err)
{
    dl_status st = dl_video_read(v, fr, done, err);
    if (st == DL_OK && !*done && (fr->width != W || fr->height != H))
        st = dl_fail(err, DL_EINVAL, "%s: frame %ld is %dx%d, the first is %dx%d", path, fr->number,
                     fr->width, fr->height, W, H);
    return st;
}

/* Saturated background (>= 250) within rad px of (x, y). */
static int saturated_near(const unsigned char *bg, int W, int H, double x, double y, int rad)
{
    int gx = (int)lround(x), gy = (int)lround(y);
    for (int yy = gy - rad; yy <= gy + rad; yy++)
        for (int xx = gx - rad; xx <= gx + rad; xx++)
            if (xx >= 0 && yy >= 0 && xx < W && yy < H && bg[(size_t)yy * (size_t)W + (size_t)xx] >= 250)
                return 1;
    return 0;
}

/* One run's state, shared by its passes. */
typedef struct run {
    const char *path;
    const dl_track_opts *o;
    dl_track_result *r;
    dl_video *v;
    dl_video_info info;        /* a copy: v is reopened for each pass */
    int W, H;
    size_t npix;
    long total;                /* frames expected (0 = unknown) */
    unsigned char *bgf[MAX_BG];
    int K, kept;
    unsigned char *bg;
    mask m;
    detector d;
    double rpx;                /* the droplet's expected radius, px (0 = unknown) */
    double a_exp;              /* its expected blob area, px */
    dl_track_row *rows;
    size_t nrows;
    blob *cands;               /* MAX_CANDS a frame, strongest first */
    unsigned char *ncand;
} run;

/* Pass 1: frames for the background (the file checked to its end), and
 * their median. */
static dl_status background_pass(run *u, dl_err *err)
{
    const dl_track_opts *o = u->o;
    const dl_video_info *info = &u->info;
    dl_track_result *r = u->r;
    const int K = u->K;
    dl_video_frame fr;
    int done;
    dl_status st;
    if (info->is_sequence) {
        long n = dl_video_sequence_length(u->v);
        u->kept = n < K ? (int)n : K;
        for (int k = 0; k < u->kept; k++) {
            long idx = u->kept > 1 ? lround((double)k * (double)(n - 1) / (u->kept - 1)) : 0;
            if ((st = dl_video_read_image(u->v, idx, &fr, err)) != DL_OK)
                return st;
            memcpy(u->bgf[k], fr.gray, u->npix);
            if (k == 0)
                memcpy(r->first, fr.gray, u->npix);
        }
    } else {
        /* a long clip: its key frames are enough for the median (and
         * quick); a short one (under K/2 key frames) is decoded in full */
        int keys = u->total > 4 * K;
        for (int attempt = 0; attempt < 2; attempt++) {
            if (keys)
                dl_video_keyframes_only(u->v);
            u->kept = 0;
            /* every frame until K are kept, then every other one of those and
             * every second frame, and so on: K/2 to K frames spread evenly
             * over a clip of any length, whatever its container declares */
            long stride = 1, i = 0;
            for (;; i++) {
                if ((st = read_frame(u->v, u->path, u->W, u->H, &fr, &done, err)) != DL_OK)
                    return st;
                if (done)
                    break;
                if (i == 0)
                    memcpy(r->first, fr.gray, u->npix);
                if (i % stride == 0) {
                    if (u->kept == K) {
                        /* full: keep every other one and take half as many from now on */
                        for (int k = 0; k < K / 2; k++) {
                            unsigned char *t = u->bgf[k];
                            u->bgf[k] = u->bgf[2 * k];
                            u->bgf[2 * k] = t;
                        }
                        u->kept = K / 2;
                        stride *= 2;
                        if (i % stride != 0)
                            continue;
                    }
                    memcpy(u->bgf[u->kept++], fr.gray, u->npix);
                }
                if (o->progress && (i & 31) == 0 && !keys)
                    o->progress(o->progress_user, i / 2, u->total);
            }
            if (!keys || u->kept >= K / 2)
                break;
            /* too few key frames: every frame after all */
            dl_video_close(u->v);
            u->v = NULL;
            if ((st = dl_video_open(&u->v, u->path, o->fps, err)) != DL_OK)
                return st;
            keys = 0;
        }
        if (u->total <= 0)
            u->total = dl_video_frames_read(u->v);
    }
    if (u->kept < 3)
        return dl_fail(err, DL_EINVAL,
                       "%s: %d frame(s): at least 3 are needed for a background (the droplet is "
                       "found by what changes)",
                       u->path, u->kept);
    median_image(u->bgf, u->kept, u->npix, u->bg);
    r->background_used = (size_t)u->kept;
    return DL_OK;
}

/* The bath (given or found on the background), its scale and its mask. */
static dl_status setup_bath(run *u, dl_err *err)
{
    const dl_track_opts *o = u->o;
    dl_track_geometry *g = &u->r->geo;
    g->bath = o->bath;
    if (o->have_ring) {
        g->cx = o->cx;
        g->cy = o->cy;
        if (o->bath == DL_BATH_DISK) {
            g->r_out = o->radius_px;
        } else {
            double hw = o->channel_width_mm / (2 * o->channel_radius_mm);
            g->r_centre = o->radius_px;
            g->r_in = o->radius_px * (1 - hw);
            g->r_out = o->radius_px * (1 + hw);
        }
    } else {
        dl_status sb = find_bath(u->bg, u->W, u->H, o, g, err);
        if (sb != DL_OK) {
            dl_err_prefix(err, "%s: ", u->path);
            return sb;
        }
    }
    if (o->bath == DL_BATH_ANNULUS)
        g->px_per_mm = g->r_centre / o->channel_radius_mm;
    else if (o->disk_diameter_mm > 0)
        g->px_per_mm = 2 * g->r_out / o->disk_diameter_mm;
    dl_status st = make_mask(g, u->W, u->H, &u->m, err);
    if (st != DL_OK) {
        dl_err_prefix(err, "%s: ", u->path);
        return st;
    }
    size_t sat = 0;
    for (size_t k = 0; k < u->m.ns; k++)
        for (int x = u->m.s[k].x0; x <= u->m.s[k].x1; x++)
            sat += u->bg[(size_t)u->m.s[k].y * (size_t)u->W + (size_t)x] >= 250;
    u->r->glare_fraction = (double)sat / (double)u->m.area;
    return DL_OK;
}

/* The noise: the MAD of frame - background over the mask, pooled over the
 * frames kept; the threshold from it. */
static void estimate_noise(run *u)
{
    const mask *m = &u->m;
    size_t hist[511] = {0}, n = 0;
    for (int k = 0; k < u->kept; k++)
        for (size_t q = 0; q < m->ns; q += 2) {
            size_t row = (size_t)m->s[q].y * (size_t)u->W;
            for (int x = m->s[q].x0; x <= m->s[q].x1; x += 3) {
                hist[255 + (int)u->bgf[k][row + (size_t)x] - (int)u->bg[row + (size_t)x]]++;
                n++;
            }
        }
    size_t acc = 0;
    int med = 0;
    for (int i = 0; i < 511; i++) {
        acc += hist[i];
        if (2 * acc >= n) {
            med = i;
            break;
        }
    }
    size_t ah[256] = {0};
    for (int i = 0; i < 511; i++)
        ah[abs(i - med) > 255 ? 255 : abs(i - med)] += hist[i];
    /* the median of |d - median|, interpolated inside its integer bin
     * (bin 0 holds [0, 0.5), bin k [k - 0.5, k + 0.5)): integer grey
     * levels alone would make a sd of 1.6 and one of 2.2 the same */
    acc = 0;
    double mad = 0.5;
    for (int i = 0; i < 256; i++) {
        if (2 * (acc + ah[i]) >= n && ah[i] > 0) {
            double lo = i == 0 ? 0 : i - 0.5, width = i == 0 ? 0.5 : 1;
            mad = lo + width * (0.5 * (double)n - (double)acc) / (double)ah[i];
            break;
        }
        acc += ah[i];
    }
    if (mad < 0.3)
        mad = 0.3;
    double sigma = 1.4826 * mad;
    u->r->noise_sigma = sigma;
    u->r->threshold = u->o->threshold_sigma * sigma;
    if (u->r->threshold < 6)
        u->r->threshold = 6; /* under 6 grey levels, compression ringing alone makes blobs */
}

/* The detector's thresholds and the droplet's expected size. */
static dl_status setup_detector(run *u, dl_err *err)
{
    detector *d = &u->d;
    const dl_track_geometry *g = &u->r->geo;
    const dl_track_opts *o = u->o;
    d->W = u->W;
    d->H = u->H;
    d->bg = u->bg;
    d->m = &u->m;
    d->T = u->r->threshold;
    d->Tlow = u->r->threshold / 2;
    double rpx = o->droplet_px > 0 ? o->droplet_px / 2
                 : g->px_per_mm > 0 ? o->droplet_radius_mm * g->px_per_mm : 0;
    u->rpx = rpx;
    /* the droplet's expected blob area (it shows at least ~1 px wide) */
    u->a_exp = rpx > 0 ? M_PI * fmax(rpx, 1.0) * fmax(rpx, 1.0) : 0;
    /* a lone pixel over the threshold is noise: a droplet covers more */
    d->min_area = rpx > 2 ? (size_t)(0.3 * M_PI * rpx * rpx) : 2;
    /* the largest droplet-like blob: four droplet radii (its bright spot,
     * blur and motion over one exposure), else 5 % of the bath's radius
     * when there is no scale */
    double rmax_blob = rpx > 0 ? fmax(4 * rpx, 6) : fmax(0.05 * g->r_out, 6);
    d->max_area = (size_t)(M_PI * rmax_blob * rmax_blob);
    d->seen = calloc(u->npix, sizeof *d->seen);
    d->stack = malloc((u->m.area + 8) * sizeof *d->stack);
    d->pix = malloc((u->m.area + 8) * sizeof *d->pix);
    if (!d->seen || !d->stack || !d->pix)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    return DL_OK;
}

/* Pass 2a: the candidates of every frame (a few blobs per frame: memory
 * grows by ~600 bytes a frame, never by frames). */
static dl_status detect_all(run *u, dl_err *err)
{
    dl_video_close(u->v);
    u->v = NULL;
    dl_status st = dl_video_open(&u->v, u->path, u->o->fps, err);
    if (st != DL_OK)
        return st;
    size_t caprows = 0;
    dl_video_frame fr;
    int done;
    for (long i = 0;; i++) {
        if ((st = read_frame(u->v, u->path, u->W, u->H, &fr, &done, err)) != DL_OK)
            return st;
        if (done)
            break;
        if (u->nrows == caprows) {
            caprows = caprows ? 2 * caprows : 1024;
            dl_track_row *p = realloc(u->rows, caprows * sizeof *p);
            blob *pc = realloc(u->cands, caprows * MAX_CANDS * sizeof *pc);
            unsigned char *pn = realloc(u->ncand, caprows);
            if (p)
                u->rows = p;
            if (pc)
                u->cands = pc;
            if (pn)
                u->ncand = pn;
            if (!p || !pc || !pn)
                return dl_fail(err, DL_ENOMEM, "out of memory for %zu frames", caprows);
        }
        dl_track_row *row = &u->rows[u->nrows];
        memset(row, 0, sizeof *row);
        row->frame = fr.number;
        row->t_s = fr.t_s;
        row->x_px = row->y_px = row->s_mm = row->xd_mm = row->yd_mm = NAN;
        if (fr.stamp_missing)
            row->notes |= DL_NOTE_NO_STAMP;
        size_t nall = detect(&u->d, fr.gray, u->cands + u->nrows * MAX_CANDS, MAX_CANDS);
        u->ncand[u->nrows] = (unsigned char)(nall < MAX_CANDS ? nall : MAX_CANDS);
        row->candidates = (int)nall;
        u->nrows++;
        if (u->o->progress && (i & 15) == 0)
            u->o->progress(u->o->progress_user,
                           u->info.is_sequence ? i : u->total / 2 + i / 2, u->total);
    }
    return DL_OK;
}

/* Pass 2b's state: what is known of the clip and of the track so far. */
typedef struct spot_cell {
    unsigned short n;          /* candidates in this 4 x 4 px cell over the clip */
    double sx, sy, sxx, syy;   /* their positions' sums, for the spread */
    size_t first, last;        /* the first and last row they show in */
} spot_cell;

typedef struct chooser {
    run *u;
    spot_cell *spot;
    int cw, chh;
    size_t spot_min;           /* a fixed spot: in this many frames */
    size_t still_min;          /* or in this many at one place (spread under 1 px) */
    double spacing;            /* the usual step between frame numbers (44: every 44th) */
    double near_refl;          /* a reflection or shadow sits within this of the droplet, px */
    double gate0;              /* the droplet's largest step over one spacing, px */
    double last_x, last_y, theta_prev;
    long last_i;
    long last_frame;
} chooser;

/* Frames between row i and the last position, in spacings (a sequence of
 * every 44th frame with one file missing: 2). */
static double gap_of(const chooser *ch, long i)
{
    return (double)(ch->u->rows[i].frame - ch->last_frame) / ch->spacing;
}

/* The step the droplet may make over `gap` spacings: the gate grows with
 * the gap (linearly: a bound, since a walk spreads slower than that). */
static double gate_for(const chooser *ch, double gap)
{
    return ch->gate0 * (gap < 1 ? 1 : gap);
}

/* Fixed spots (a flickering fixture, a hot pixel, a lamp's reflection on
 * the bath): the candidates of the whole clip counted by place (see
 * is_fixed).  A droplet that walks is not in one place that often (one that
 * never moves is in the background and not seen at all); a fixed spot is
 * ranked after any other candidate, and chosen when it is alone. */
static dl_status spot_grid(chooser *ch, dl_err *err)
{
    const run *u = ch->u;
    ch->cw = (u->W + 3) / 4;
    ch->chh = (u->H + 3) / 4;
    ch->spot = calloc((size_t)ch->cw * (size_t)ch->chh, sizeof *ch->spot);
    if (!ch->spot)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    for (size_t i = 0; i < u->nrows; i++)
        for (size_t k = 0; k < u->ncand[i]; k++) {
            const blob *b = &u->cands[i * MAX_CANDS + k];
            int gx = (int)(b->x / 4), gy = (int)(b->y / 4);
            if (gx < 0 || gy < 0 || gx >= ch->cw || gy >= ch->chh)
                continue;
            spot_cell *sc = &ch->spot[gy * ch->cw + gx];
            if (sc->n == 65535)
                continue;
            if (sc->n == 0)
                sc->first = i;
            sc->last = i;
            sc->n++;
            sc->sx += b->x;
            sc->sy += b->y;
            sc->sxx += b->x * b->x;
            sc->syy += b->y * b->y;
        }
    ch->spot_min = u->nrows / 2 > 5 ? u->nrows / 2 : 5;
    ch->still_min = u->nrows / 10 > 4 ? u->nrows / 10 : 4;
    return DL_OK;
}

/* 1 if the blob sits at a fixed spot: its 3 x 3 cells (12 px) hold
 * candidates in over half of the frames, or hold a spot that comes and goes
 * (missing from a fifth of the frames between its first and its last: a
 * droplet that lingers is there all along) over half of the clip, at one
 * place (spread under 1 px) and in a tenth of the frames at least. */
static int is_fixed(const chooser *ch, const blob *b)
{
    int gx = (int)(b->x / 4), gy = (int)(b->y / 4);
    size_t cnt = 0, n = 0, first = (size_t)-1, last = 0;
    double sx = 0, sy = 0, sxx = 0, syy = 0;
    for (int yy = gy - 1; yy <= gy + 1; yy++)
        for (int xx = gx - 1; xx <= gx + 1; xx++) {
            if (xx < 0 || yy < 0 || xx >= ch->cw || yy >= ch->chh)
                continue;
            const spot_cell *sc = &ch->spot[yy * ch->cw + xx];
            if (sc->n > cnt)
                cnt = sc->n;
            if (sc->n == 0)
                continue;
            n += sc->n;
            sx += sc->sx;
            sy += sc->sy;
            sxx += sc->sxx;
            syy += sc->syy;
            first = sc->first < first ? sc->first : first;
            last = sc->last > last ? sc->last : last;
        }
    if (cnt >= ch->spot_min)
        return 1;
    if (n < ch->still_min)
        return 0;
    size_t nr = ch->u->nrows, seen_over = last - first + 1;
    double mx = sx / (double)n, my = sy / (double)n;
    double var = sxx / (double)n - mx * mx + syy / (double)n - my * my;
    return 2 * seen_over >= nr && 5 * n <= 4 * seen_over && var < 1.0 &&
           dist(b->x, b->y, mx, my) < 1.5;
}

/* The strongest candidate of row i not at a fixed spot, if no other such
 * candidate (its reflection aside) comes within 70 % of its peak; else
 * NULL. */
static const blob *clear_free(const chooser *ch, size_t i)
{
    const run *u = ch->u;
    const blob *one = NULL;
    for (size_t k = 0; k < u->ncand[i]; k++) { /* strongest first */
        const blob *b = &u->cands[i * MAX_CANDS + k];
        if (is_fixed(ch, b))
            continue;
        if (!one)
            one = b;
        else if (b->peak >= 0.7 * one->peak)
            return NULL;
    }
    return one;
}

/* The typical step between frames with one clear candidate (fixed spots
 * aside), per spacing of the frame numbers, sets the continuity gate
 * (whatever the frame rate or the sequence's spacing): three times the
 * median step (for Gaussian steps, exceeded once in 500). */
static double step_gate(const chooser *ch, double scale)
{
    const run *u = ch->u;
    size_t ns = 0;
    double *steps = malloc((u->nrows + 1) * sizeof *steps);
    const blob *prev = u->nrows ? clear_free(ch, 0) : NULL;
    for (size_t i = 1; steps && i < u->nrows; i++) {
        const blob *a = clear_free(ch, i);
        double gap = (double)(u->rows[i].frame - u->rows[i - 1].frame) / ch->spacing;
        if (a && prev && gap > 0)
            steps[ns++] = dist(a->x, a->y, prev->x, prev->y) / gap;
        prev = a;
    }
    double med = 0;
    if (ns > 0) {
        for (size_t a = 1; a < ns; a++) /* insertion sort: ns is frames, once */
            for (size_t b = a; b > 0 && steps[b] < steps[b - 1]; b--) {
                double t = steps[b];
                steps[b] = steps[b - 1];
                steps[b - 1] = t;
            }
        med = steps[ns / 2];
    }
    free(steps);
    if (ns == 0)
        return 0.04 * scale + 3 * u->rpx;
    return 3 * med + 3 * u->rpx + 2;
}

/* The usual step between the frame numbers of consecutive rows: 1 for a
 * video, 44 for every 44th frame. */
static double frame_spacing(const run *u)
{
    size_t n = 0;
    long *d = malloc((u->nrows + 1) * sizeof *d);
    for (size_t i = 1; d && i < u->nrows; i++)
        if (u->rows[i].frame > u->rows[i - 1].frame)
            d[n++] = u->rows[i].frame - u->rows[i - 1].frame;
    long med = 1;
    if (n > 0) {
        for (size_t a = 1; a < n; a++)
            for (size_t b = a; b > 0 && d[b] < d[b - 1]; b--) {
                long t = d[b];
                d[b] = d[b - 1];
                d[b - 1] = t;
            }
        med = d[n / 2];
    }
    free(d);
    return (double)med;
}

/* Marks the frame's candidates at fixed spots and moves them after the
 * others (when there are others). */
static void rank_fixed(const chooser *ch, blob *c, size_t nc, int *fixed, dl_track_row *row)
{
    for (size_t k = 0; k < nc; k++)
        fixed[k] = is_fixed(ch, &c[k]);
    int any_free = 0;
    for (size_t k = 0; k < nc; k++)
        any_free |= !fixed[k];
    if (!any_free)
        return;
    size_t j = 0;
    blob t2[MAX_CANDS];
    int nf = 0;
    for (size_t k = 0; k < nc; k++)
        if (!fixed[k])
            t2[j++] = c[k];
    for (size_t k = 0; k < nc; k++)
        if (fixed[k]) {
            t2[j++] = c[k];
            nf++;
        }
    memcpy(c, t2, nc * sizeof *c);
    for (size_t k = 0; k < nc; k++)
        fixed[k] = k >= nc - (size_t)nf;
    if (nf)
        row->notes |= DL_NOTE_FIXED;
}

/* Among rivals (candidates within 70 % of the strongest's peak): the one of
 * the droplet's size, else the one near the track; -1 = ambiguous. */
static int pick_rival(const chooser *ch, const blob *c, size_t nc, const int *fixed, long i,
                      dl_track_row *row)
{
    const run *u = ch->u;
    double gap = ch->last_i >= 0 ? gap_of(ch, i) : 0;
    int chosen = -1;
    /* the comparable candidates: the strongest and its rivals */
    int comp[MAX_CANDS], ncomp = 0;
    for (size_t k = 0; k < nc; k++)
        if (k == 0 || (c[k].peak >= 0.7 * c[0].peak && !(fixed[k] && !fixed[0]) &&
                       !(dist(c[k].x, c[k].y, c[0].x, c[0].y) < ch->near_refl &&
                         c[k].peak < 0.7 * c[0].peak)))
            comp[ncomp++] = (int)k;
    row->comparable = ncomp;
    /* the droplet's size, when known, tells it from larger reflections: one
     * candidate within a factor 2 of the expected area, every other beyond
     * a factor 3 */
    if (u->a_exp > 0) {
        int best = -1, others_far = 1;
        for (int q = 0; q < ncomp; q++) {
            double lq = fabs(log((double)c[comp[q]].area / u->a_exp));
            if (lq < log(2.0) && best < 0)
                best = comp[q];
            else if (lq < log(3.0))
                others_far = 0;
        }
        if (best >= 0 && others_far) {
            row->notes |= DL_NOTE_SIZE;
            row->status = DL_FRAME_UNSURE;
            return best;
        }
    }
    if (ch->last_i >= 0 && gap <= 10) {
        double gate = gate_for(ch, gap);
        /* the nearest of the comparable candidates, and the next nearest */
        int best = -1;
        double bd = INFINITY, second = INFINITY;
        for (int q = 0; q < ncomp; q++) {
            double dk = dist(c[comp[q]].x, c[comp[q]].y, ch->last_x, ch->last_y);
            if (dk < bd) {
                second = bd;
                bd = dk;
                best = comp[q];
            } else if (dk < second)
                second = dk;
        }
        if (bd < gate && second > 3 * bd && second > gate) {
            chosen = best;
            row->notes |= DL_NOTE_CONTINUITY;
            row->status = DL_FRAME_UNSURE;
        }
    }
    if (chosen < 0)
        row->status = DL_FRAME_AMBIGUOUS;
    return chosen;
}

/* The chosen blob's position, notes and place along the channel. */
static void place(chooser *ch, const blob *b, dl_track_row *row, long i)
{
    const run *u = ch->u;
    const dl_track_geometry *g = &u->r->geo;
    row->x_px = b->x;
    row->y_px = b->y;
    row->contrast = b->peak / u->r->noise_sigma;
    if (b->elong > 2.5)
        row->notes |= DL_NOTE_BLUR;
    if (b->edge)
        row->notes |= DL_NOTE_EDGE;
    if (b->peak < 1.5 * u->d.T) {
        row->notes |= DL_NOTE_WEAK;
        row->status = DL_FRAME_UNSURE;
    }
    /* beside saturated background: part of the droplet may be lost in the
     * glare, which pulls the centroid */
    if (saturated_near(u->bg, u->W, u->H, b->x, b->y, (int)(3 * u->rpx + 3))) {
        row->notes |= DL_NOTE_GLARE;
        row->status = DL_FRAME_UNSURE;
    }
    if (g->bath == DL_BATH_ANNULUS) {
        double th = atan2(-(b->y - g->cy), b->x - g->cx);
        if (!isnan(ch->theta_prev)) {
            double dth = th - ch->theta_prev;
            dth -= 2 * M_PI * floor(dth / (2 * M_PI) + 0.5);
            th = ch->theta_prev + dth;
        }
        ch->theta_prev = th;
        row->s_mm = u->o->channel_radius_mm * th;
    } else if (g->px_per_mm > 0) {
        row->xd_mm = (b->x - g->cx) / g->px_per_mm;
        row->yd_mm = -(b->y - g->cy) / g->px_per_mm;
    }
    ch->last_x = b->x;
    ch->last_y = b->y;
    ch->last_i = i;
    ch->last_frame = row->frame;
}

/* The choice in frame ii: its status, notes and position. */
static void choose_one(chooser *ch, size_t ii)
{
    run *u = ch->u;
    long i = (long)ii;
    dl_track_row *row = &u->rows[ii];
    blob *c = u->cands + ii * MAX_CANDS;
    size_t nc = u->ncand[ii];
    int fixed[MAX_CANDS];
    rank_fixed(ch, c, nc, fixed, row);
    int chosen = -1;
    if (nc == 0) {
        row->status = DL_FRAME_LOST;
        /* under glare: saturated background near where it was last seen */
        if (!isnan(ch->last_x) &&
            saturated_near(u->bg, u->W, u->H, ch->last_x, ch->last_y, (int)(ch->gate0 + 2)))
            row->status = DL_FRAME_GLARE;
    } else {
        chosen = 0;
        int rivals = 0;
        for (size_t k = 1; k < nc; k++) {
            if (fixed[k] && !fixed[0])
                continue;
            double dk = dist(c[k].x, c[k].y, c[0].x, c[0].y);
            if (dk < ch->near_refl && c[k].peak < 0.7 * c[0].peak) {
                row->notes |= DL_NOTE_REFLECTION;
                continue;
            }
            if (c[k].peak >= 0.7 * c[0].peak)
                rivals++;
        }
        row->status = DL_FRAME_OK;
        if (rivals > 0)
            chosen = pick_rival(ch, c, nc, fixed, i, row);
    }
    double gap = ch->last_i >= 0 ? gap_of(ch, i) : 0;
    if (chosen >= 0 && fixed[chosen]) {
        /* only fixed spots in the frame: perhaps the droplet sits on one,
         * perhaps it is gone and this is the fixture; farther from where it
         * was than it goes, it is the fixture: no position */
        row->notes |= DL_NOTE_FIXED;
        row->status = DL_FRAME_UNSURE;
        if (ch->last_i >= 0 && gap <= 10 &&
            dist(c[chosen].x, c[chosen].y, ch->last_x, ch->last_y) > gate_for(ch, gap)) {
            row->status = DL_FRAME_LOST;
            chosen = -1;
        }
    }
    if (chosen >= 0 && ch->last_i >= 0 && gap <= 10 &&
        dist(c[chosen].x, c[chosen].y, ch->last_x, ch->last_y) > gate_for(ch, gap)) {
        /* farther from the last position than the droplet goes: the
         * droplet, or something else while it is hidden */
        row->notes |= DL_NOTE_JUMP;
        row->status = DL_FRAME_UNSURE;
    }
    if (chosen >= 0)
        place(ch, &c[chosen], row, i);
    u->r->count[row->status]++;
}

/* Pass 2b: the choice in each frame. */
static dl_status choose_all(run *u, dl_err *err)
{
    chooser ch = {.u = u, .last_x = NAN, .last_y = NAN, .theta_prev = NAN, .last_i = -1};
    double scale = u->r->geo.r_out;
    ch.near_refl = 0.06 * scale;
    dl_status st = spot_grid(&ch, err);
    if (st != DL_OK)
        return st;
    ch.spacing = frame_spacing(u);
    ch.gate0 = step_gate(&ch, scale);
    for (size_t ii = 0; ii < u->nrows; ii++)
        choose_one(&ch, ii);
    free(ch.spot);
    return DL_OK;
}

/* What the whole track says: no droplet at all, or two droplets. */
static dl_status check_track(const run *u, dl_err *err)
{
    const dl_track_result *r = u->r;
    const dl_track_geometry *g = &r->geo;
    size_t with = r->count[DL_FRAME_OK] + r->count[DL_FRAME_UNSURE];
    if (r->n > 0 && with == 0 && r->count[DL_FRAME_AMBIGUOUS] == 0)
        return dl_fail(err, DL_EINVAL,
                       "%s: no droplet: in none of the %zu frames does anything inside the %s "
                       "(centre %.1f, %.1f px, radius %.1f px) differ from the background by more than %.3g grey levels (%.3g times the "
                       "noise sd of %.3g); a droplet that never moves is part of the background",
                       u->path, r->n, g->bath == DL_BATH_DISK ? "bath" : "channel", g->cx, g->cy,
                       g->bath == DL_BATH_DISK ? g->r_out : g->r_centre, r->threshold,
                       r->threshold / r->noise_sigma, r->noise_sigma);
    /* two droplets: most frames ambiguous between exactly two (many
     * comparable blobs are reflections on a wavy bath: said per frame) */
    size_t pairs = 0;
    for (size_t i = 0; i < r->n; i++)
        pairs += r->rows[i].status == DL_FRAME_AMBIGUOUS && r->rows[i].comparable == 2;
    if (2 * pairs > r->n) {
        char list[200] = "";
        int shown = 0;
        for (size_t i = 0; i < r->n && shown < 8; i++)
            if (r->rows[i].status == DL_FRAME_AMBIGUOUS) {
                dl_appendf(list, sizeof list, "%s%ld", shown ? ", " : "", r->rows[i].frame);
                shown++;
            }
        return dl_fail(err, DL_EINVAL,
                       "%s: two or more droplets: %zu of %zu frames (frames %s%s) have several "
                       "droplet-like blobs of similar strength; droplab track follows one droplet",
                       u->path, r->count[DL_FRAME_AMBIGUOUS], r->n, list,
                       r->count[DL_FRAME_AMBIGUOUS] > 8 ? ", ..." : "");
    }
    return DL_OK;
}

dl_status dl_track_run(const char *path, const dl_track_opts *o, dl_track_result *r, dl_err *err)
{
    memset(r, 0, sizeof *r);
    r->channel_radius_mm = o->channel_radius_mm;
    r->wavelength_mm = o->wavelength_mm;
    run u = {.path = path, .o = o, .r = r};
    dl_status st = dl_video_open(&u.v, path, o->fps, err);
    if (st != DL_OK)
        return st;
    u.info = *dl_video_get_info(u.v);
    const dl_video_info *info = &u.info;
    u.W = info->width;
    u.H = info->height;
    u.npix = (size_t)u.W * (size_t)u.H;
    r->width = u.W;
    r->height = u.H;
    snprintf(r->source, sizeof r->source, "%s: %s%s%s, %dx%d, %.6g frames/s nominal%s",
             path, info->container, info->codec[0] ? ", " : "", info->codec, u.W, u.H, info->fps,
             info->is_sequence ? " (--fps)" : "");
    if (info->rotation_deg)
        dl_appendf(r->source, sizeof r->source, ", rotated %d degrees clockwise (metadata)",
                   info->rotation_deg);
    u.K = o->background_frames < 5 ? 5 : o->background_frames > MAX_BG ? MAX_BG : o->background_frames;
    u.total = info->frames_declared > 0 ? info->frames_declared
              : info->duration_s > 0 && info->fps > 0 ? lround(info->duration_s * info->fps)
                                                       : 0;
    for (int k = 0; k < u.K; k++)
        if (!(u.bgf[k] = malloc(u.npix))) {
            st = dl_fail(err, DL_ENOMEM, "out of memory for %d background frames of %dx%d", u.K,
                         u.W, u.H);
            goto out;
        }
    r->first = malloc(u.npix);
    u.bg = malloc(u.npix);
    if (!r->first || !u.bg) {
        st = dl_fail(err, DL_ENOMEM, "out of memory");
        goto out;
    }
    if ((st = background_pass(&u, err)) != DL_OK || (st = setup_bath(&u, err)) != DL_OK)
        goto out;
    estimate_noise(&u);
    for (int k = 0; k < MAX_BG; k++) {
        free(u.bgf[k]);
        u.bgf[k] = NULL;
    }
    if ((st = setup_detector(&u, err)) != DL_OK || (st = detect_all(&u, err)) != DL_OK ||
        (st = choose_all(&u, err)) != DL_OK)
        goto out;
    r->rows = u.rows;
    r->n = u.nrows;
    u.rows = NULL;
    st = check_track(&u, err);
out:
    for (int k = 0; k < MAX_BG; k++)
        free(u.bgf[k]);
    free(u.bg);
    free(u.rows);
    free(u.cands);
    free(u.ncand);
    free(u.d.seen);
    free(u.d.stack);
    free(u.d.pix);
    mask_free(&u.m);
    dl_video_close(u.v);
    if (st != DL_OK)
        dl_track_free(r);
    return st;
}

/* ---- outputs ------------------------------------------------------------------ */

static void cell(FILE *fp, double v)
{
    char b[32];
    if (!isnan(v))
        fputs(dl_format_double(b, sizeof b, v), fp);
}

void dl_track_write_csv(FILE *fp, const dl_track_result *r)
{
    int disk = r->geo.bath == DL_BATH_DISK;
    /* the note (often empty) before two columns that never are: no row
     * ends in a delimiter */
    fprintf(fp, "%s\n", disk ? "t_s,x_mm,y_mm,frame,x_px,y_px,status,note,candidates,contrast"
                             : "t_s,x_mm,x_lambda,frame,x_px,y_px,status,note,candidates,contrast");
    char b[32], notes[128];
    for (size_t i = 0; i < r->n; i++) {
        const dl_track_row *w = &r->rows[i];
        cell(fp, w->t_s);
        fputc(',', fp);
        if (disk) {
            cell(fp, w->xd_mm);
            fputc(',', fp);
            cell(fp, w->yd_mm);
        } else {
            cell(fp, w->s_mm);
            fputc(',', fp);
            cell(fp, isnan(w->s_mm) ? (double)NAN : w->s_mm / r->wavelength_mm);
        }
        /* positions rounded to 1e-4 px: far below what a centroid resolves */
        fprintf(fp, ",%ld,", w->frame);
        cell(fp, isnan(w->x_px) ? (double)NAN : round(w->x_px * 1e4) / 1e4);
        fputc(',', fp);
        cell(fp, isnan(w->y_px) ? (double)NAN : round(w->y_px * 1e4) / 1e4);
        dl_track_notes(w->notes, notes, sizeof notes);
        fprintf(fp, ",%s,%s,%d,%s\n", dl_frame_status_name(w->status), notes, w->candidates,
                dl_format_double(b, sizeof b, round(w->contrast * 10) / 10));
    }
}

/* Grey pixels (row stride gw) into an RGB24 surface of W x H. */
static void fill_surface(cairo_surface_t *s, const unsigned char *g, int gw, int W, int H)
{
    cairo_surface_flush(s);
    unsigned char *px = cairo_image_surface_get_data(s);
    int stride = cairo_image_surface_get_stride(s);
    for (int y = 0; y < H; y++) {
        uint32_t *row = (uint32_t *)(void *)(px + (size_t)y * (size_t)stride);
        for (int x = 0; x < W; x++) {
            uint32_t v = g[(size_t)y * (size_t)gw + (size_t)x];
            row[x] = 0xff000000u | (v << 16) | (v << 8) | v;
        }
    }
    cairo_surface_mark_dirty(s);
}

static cairo_surface_t *gray_surface(const unsigned char *g, int W, int H)
{
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS)
        fill_surface(s, g, W, W, H);
    return s;
}

static void draw_ring(cairo_t *cr, const dl_track_geometry *g, double lw)
{
    cairo_set_line_width(cr, lw);
    cairo_set_source_rgb(cr, 0.1, 0.9, 0.2);
    if (g->r_in > 0) {
        cairo_new_path(cr);
        cairo_arc(cr, g->cx, g->cy, g->r_in, 0, 2 * M_PI);
        cairo_stroke(cr);
    }
    cairo_new_path(cr);
    cairo_arc(cr, g->cx, g->cy, g->r_out, 0, 2 * M_PI);
    cairo_stroke(cr);
    if (g->r_centre > 0) {
        double dash[2] = {6 * lw, 6 * lw};
        cairo_set_dash(cr, dash, 2, 0);
        cairo_set_source_rgb(cr, 1.0, 0.85, 0.1);
        cairo_new_path(cr);
        cairo_arc(cr, g->cx, g->cy, g->r_centre, 0, 2 * M_PI);
        cairo_stroke(cr);
        cairo_set_dash(cr, NULL, 0, 0);
    }
    cairo_set_source_rgb(cr, 0.1, 0.9, 0.2);
    cairo_move_to(cr, g->cx - 8 * lw, g->cy);
    cairo_line_to(cr, g->cx + 8 * lw, g->cy);
    cairo_move_to(cr, g->cx, g->cy - 8 * lw);
    cairo_line_to(cr, g->cx, g->cy + 8 * lw);
    cairo_stroke(cr);
}

static cairo_status_t png_write(void *closure, const unsigned char *data, unsigned int len)
{
    return fwrite(data, 1, len, closure) == len ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

dl_status dl_track_ring_png(const dl_track_result *r, const char *path, dl_err *err)
{
    int W = r->width, H = r->height;
    cairo_surface_t *s = gray_surface(r->first, W, H);
    if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(s);
        return dl_fail(err, DL_ENOMEM, "%s: cannot draw a %dx%d image", path, W, H);
    }
    cairo_t *cr = cairo_create(s);
    double lw = (W > H ? W : H) / 600.0;
    if (lw < 1)
        lw = 1;
    draw_ring(cr, &r->geo, lw);
    const dl_track_geometry *g = &r->geo;
    char text[256];
    double fs = 12 * lw;
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr, fs);
    double x0 = 10 * lw, y0 = H - 12 * lw;
    if (g->px_per_mm > 0) {
        double len = 10 * g->px_per_mm;
        cairo_set_source_rgb(cr, 1, 1, 1);
        cairo_set_line_width(cr, 3 * lw);
        cairo_move_to(cr, x0, y0);
        cairo_line_to(cr, x0 + len, y0);
        cairo_stroke(cr);
        snprintf(text, sizeof text, "10 mm = %.1f px (%.3f px/mm)", len, g->px_per_mm);
    } else
        snprintf(text, sizeof text, "no scale (pixels only)");
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_move_to(cr, x0, y0 - 6 * lw);
    cairo_show_text(cr, text);
    if (g->bath == DL_BATH_DISK)
        snprintf(text, sizeof text, "%s bath: centre (%.1f, %.1f) px, radius %.1f px",
                 g->fitted ? "fitted" : "given", g->cx, g->cy, g->r_out);
    else
        snprintf(text, sizeof text, "%s channel: centre (%.1f, %.1f) px, edges %.1f / %.1f px",
                 g->fitted ? "fitted" : "given", g->cx, g->cy, g->r_in, g->r_out);
    cairo_move_to(cr, x0, fs + 6 * lw);
    cairo_show_text(cr, text);
    cairo_destroy(cr);
    dl_out out;
    if (dl_out_open(&out, path, err) != DL_OK) {
        cairo_surface_destroy(s);
        return DL_EIO;
    }
    cairo_status_t cs = cairo_surface_write_to_png_stream(s, png_write, out.fp);
    cairo_surface_destroy(s);
    if (cs != CAIRO_STATUS_SUCCESS) {
        dl_out_abort(&out);
        return dl_fail(err, DL_EIO, "%s: %s", path, cairo_status_to_string(cs));
    }
    return dl_out_commit(&out, err);
}

dl_status dl_track_preview(const char *video, double fps, const dl_track_result *r,
                           const char *out, dl_err *err)
{
    dl_video *v;
    dl_status st = dl_video_open(&v, video, fps, err);
    if (st != DL_OK)
        return st;
    int W = r->width & ~1, H = r->height & ~1;
    dl_video_write_opts wo;
    dl_video_write_opts_default(&wo);
    wo.width = W;
    wo.height = H;
    wo.tb_num = 1;
    wo.tb_den = 90000;
    wo.fps = dl_video_get_info(v)->fps > 0 ? dl_video_get_info(v)->fps : 30;
    dl_video_writer *w = NULL;
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
        st = dl_fail(err, DL_ENOMEM, "out of memory for the preview");
        goto out;
    }
    if ((st = dl_video_create(&w, out, &wo, err)) != DL_OK)
        goto out;
    double lw = (W > H ? W : H) / 800.0;
    if (lw < 1)
        lw = 1;
    int64_t last = -1;
    for (size_t i = 0;; i++) {
        dl_video_frame f;
        int done;
        if ((st = dl_video_read(v, &f, &done, err)) != DL_OK)
            goto out;
        if (done || i >= r->n)
            break;
        fill_surface(s, f.gray, f.width, W, H);
        unsigned char *px = cairo_image_surface_get_data(s);
        int stride = cairo_image_surface_get_stride(s);
        cairo_t *cr = cairo_create(s);
        draw_ring(cr, &r->geo, lw);
        /* the trail: the last 30 positions */
        cairo_set_source_rgba(cr, 0.2, 0.6, 1.0, 0.8);
        cairo_set_line_width(cr, lw);
        int pen = 0;
        for (size_t k = i >= 30 ? i - 30 : 0; k <= i; k++) {
            const dl_track_row *q = &r->rows[k];
            if (isnan(q->x_px)) {
                pen = 0;
                continue;
            }
            if (pen)
                cairo_line_to(cr, q->x_px, q->y_px);
            else
                cairo_move_to(cr, q->x_px, q->y_px);
            pen = 1;
        }
        cairo_stroke(cr);
        const dl_track_row *q = &r->rows[i];
        if (!isnan(q->x_px)) {
            if (q->status == DL_FRAME_OK)
                cairo_set_source_rgb(cr, 0.1, 1.0, 0.2);
            else
                cairo_set_source_rgb(cr, 1.0, 0.8, 0.0);
            cairo_arc(cr, q->x_px, q->y_px, 6 * lw, 0, 2 * M_PI);
            cairo_stroke(cr);
        }
        char text[96];
        snprintf(text, sizeof text, "frame %ld  t = %.3f s  %s", q->frame, q->t_s,
                 dl_frame_status_name(q->status));
        cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
        cairo_set_font_size(cr, 12 * lw);
        cairo_set_source_rgb(cr, q->status <= DL_FRAME_UNSURE ? 1.0 : 1.0,
                             q->status <= DL_FRAME_UNSURE ? 1.0 : 0.3,
                             q->status <= DL_FRAME_UNSURE ? 1.0 : 0.3);
        cairo_move_to(cr, 8 * lw, 16 * lw);
        cairo_show_text(cr, text);
        cairo_destroy(cr);
        cairo_surface_flush(s);
        int64_t pts = llround(q->t_s * 90000.0);
        if (pts <= last)
            pts = last + 1;
        last = pts;
        if ((st = dl_video_write(w, px, (size_t)stride, DL_PIX_BGRA, pts, err)) != DL_OK)
            goto out;
    }
    st = dl_video_finish(w, err);
    w = NULL;
out:
    dl_video_abort(w);
    cairo_surface_destroy(s);
    dl_video_close(v);
    return st;
}
