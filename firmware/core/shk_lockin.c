/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "shk_lockin.h"

#include <math.h>
#include <string.h>

#include "dl_time.h"

#define NT SHK_LOCKIN_TERMS
#define TRI(i, j) ((i) * NT - (i) * ((i) - 1) / 2 + ((j) - (i))) /* i <= j */
#define TWO_PI 6.283185307179586476925

void shk_lockin_cfg_default(shk_lockin_cfg *c)
{
    c->f_hz = 80.0;
    c->rate_hz = 0.0;
    c->window_s = 0.5;
    c->chunks = 10;
    c->axes = 1;
    c->vertical = 0;
    c->clip = 0.0;
}

dl_status shk_lockin_cfg_validate(const shk_lockin_cfg *c, dl_err *err)
{
    if (!(c->f_hz > 0) || !isfinite(c->f_hz))
        return dl_fail(err, DL_EINVAL, "lock-in: f_hz %g must be a frequency above 0", c->f_hz);
    if (!(c->rate_hz >= 0) || !isfinite(c->rate_hz))
        return dl_fail(err, DL_EINVAL, "lock-in: rate_hz %g must be >= 0 (0 = unaliased)",
                       c->rate_hz);
    if (!(c->window_s > 0 && c->window_s <= 3600))
        return dl_fail(err, DL_EINVAL, "lock-in: window_s %g must be in (0, 3600] s",
                       c->window_s);
    if (c->chunks < 2 || c->chunks > SHK_LOCKIN_MAX_CHUNKS)
        return dl_fail(err, DL_EINVAL, "lock-in: chunks %d must be in 2..%d", c->chunks,
                       SHK_LOCKIN_MAX_CHUNKS);
    if (c->axes != 1 && c->axes != 3)
        return dl_fail(err, DL_EINVAL, "lock-in: axes %d must be 1 or 3", c->axes);
    if (c->vertical < 0 || c->vertical >= c->axes)
        return dl_fail(err, DL_EINVAL, "lock-in: vertical %d must be in 0..%d", c->vertical,
                       c->axes - 1);
    if (!(c->clip >= 0) || !isfinite(c->clip))
        return dl_fail(err, DL_EINVAL, "lock-in: clip %g must be >= 0 (0 = no check)", c->clip);
    return DL_OK;
}

void shk_lockin_clear(shk_lockin *w)
{
    memset(w->ring, 0, sizeof w->ring);
    for (int i = 0; i < SHK_LOCKIN_MAX_CHUNKS; i++)
        w->ring[i].index = -1;
    w->head = 0;
    w->t_last = -INFINITY;
    w->accepted = 0;
    w->rejected = 0;
}

dl_status shk_lockin_init(shk_lockin *w, const shk_lockin_cfg *c, dl_err *err)
{
    dl_status st = shk_lockin_cfg_validate(c, err);
    if (st != DL_OK)
        return st;
    w->cfg = *c;
    w->chunk_s = c->window_s / c->chunks;
    shk_lockin_clear(w);
    return DL_OK;
}

int shk_lockin_retune(shk_lockin *w, double f_hz)
{
    if (!(f_hz > 0) || !isfinite(f_hz))
        return 0;
    w->cfg.f_hz = f_hz;
    shk_lockin_clear(w);
    return 1;
}

/* The basis at phase fraction u = frac(f t): 1, sin, cos of 1, 2, 3 times
 * the angle; the multiples by the angle-addition formulas (one sincos). */
static void basis(double u, double *x)
{
    double th = TWO_PI * u;
    double s1 = sin(th), c1 = cos(th);
    double s2 = 2 * s1 * c1, c2 = c1 * c1 - s1 * s1;
    x[0] = 1.0;
    x[1] = s1;
    x[2] = c1;
    x[3] = s2;
    x[4] = c2;
    x[5] = s2 * c1 + c2 * s1;
    x[6] = c2 * c1 - s2 * s1;
}

/* The chunk that time t belongs to: the head, or a new head (slots of
 * chunks skipped by a gap are emptied). */
static shk_lockin_chunk *chunk_for(shk_lockin *w, double t)
{
    double q = floor(t / w->chunk_s);
    if (!(fabs(q) < 9.0e15))
        return NULL;
    int64_t idx = (int64_t)q;
    shk_lockin_chunk *h = &w->ring[w->head];
    if (h->index == idx)
        return h;
    int64_t steps = h->index < 0 ? 1 : idx - h->index;
    if (steps > SHK_LOCKIN_MAX_CHUNKS)
        steps = SHK_LOCKIN_MAX_CHUNKS;
    for (int64_t k = 0; k < steps; k++) {
        w->head = (w->head + 1) % SHK_LOCKIN_MAX_CHUNKS;
        memset(&w->ring[w->head], 0, sizeof w->ring[w->head]);
        w->ring[w->head].index = -1;
    }
    h = &w->ring[w->head];
    h->index = idx;
    h->t_first = t;
    return h;
}

static void add(shk_lockin *w, shk_lockin_chunk *ch, double u, const double *a, int clipped)
{
    double x[NT];
    basis(u, x);
    for (int i = 0; i < NT; i++)
        for (int j = i; j < NT; j++)
            ch->xtx[TRI(i, j)] += x[i] * x[j];
    for (int ax = 0; ax < w->cfg.axes; ax++) {
        for (int i = 0; i < NT; i++)
            ch->xta[ax][i] += x[i] * a[ax];
        ch->aa[ax] += a[ax] * a[ax];
    }
    ch->n++;
    ch->clipped += (uint32_t)clipped;
}

int shk_lockin_push(shk_lockin *w, double t_s, const double *a)
{
    int clipped = 0;
    if (!isfinite(t_s) || !(t_s > w->t_last)) {
        w->rejected++;
        return 0;
    }
    for (int ax = 0; ax < w->cfg.axes; ax++) {
        if (!isfinite(a[ax]) || fabs(a[ax]) > 1e30) {
            w->rejected++;
            return 0;
        }
        if (w->cfg.clip > 0 && fabs(a[ax]) >= w->cfg.clip)
            clipped = 1;
    }
    shk_lockin_chunk *ch = chunk_for(w, t_s);
    if (!ch) {
        w->rejected++;
        return 0;
    }
    double ft = w->cfg.f_hz * t_s;
    add(w, ch, ft - floor(ft), a, clipped);
    ch->t_last = t_s;
    w->t_last = t_s;
    w->accepted++;
    return 1;
}

size_t shk_lockin_push_uniform(shk_lockin *w, const float *x, size_t frames, size_t stride,
                               uint64_t first_frame)
{
    double rate = w->cfg.rate_hz;
    size_t taken = 0;
    if (!(rate > 0) || !x || stride == 0)
        return 0;
    for (size_t i = 0; i < frames; i++) {
        /* t = k / rate exactly rounded; f t keeps ~1e-16 relative digits,
         * 1e-9 cycle after a day at 80 Hz */
        double t = (double)(first_frame + i) / rate;
        double a[SHK_LOCKIN_AXES] = {0}; /* uniform input carries the vertical axis only */
        a[w->cfg.vertical] = (double)x[i * stride];
        taken += (size_t)shk_lockin_push(w, t, a);
    }
    return taken;
}

/* Sums the window's chunks (the head and the chunks - 1 before it). */
typedef struct sums {
    double xtx[NT * (NT + 1) / 2];
    double xta[SHK_LOCKIN_AXES][NT];
    double aa[SHK_LOCKIN_AXES];
    double n;
    uint32_t clipped;
    double t_first, t_last;
} sums;

static void window_sums(const shk_lockin *w, sums *s)
{
    memset(s, 0, sizeof *s);
    s->t_first = (double)INFINITY;
    s->t_last = -(double)INFINITY;
    const shk_lockin_chunk *h = &w->ring[w->head];
    if (h->index < 0)
        return;
    for (int k = 0; k < w->cfg.chunks; k++) {
        const shk_lockin_chunk *c =
            &w->ring[(w->head - k + SHK_LOCKIN_MAX_CHUNKS) % SHK_LOCKIN_MAX_CHUNKS];
        if (c->index < 0 || c->index <= h->index - w->cfg.chunks || c->n == 0)
            continue;
        for (int i = 0; i < NT * (NT + 1) / 2; i++)
            s->xtx[i] += c->xtx[i];
        for (int ax = 0; ax < w->cfg.axes; ax++) {
            for (int i = 0; i < NT; i++)
                s->xta[ax][i] += c->xta[ax][i];
            s->aa[ax] += c->aa[ax];
        }
        s->n += c->n;
        s->clipped += c->clipped;
        if (c->t_first < s->t_first)
            s->t_first = c->t_first;
        if (c->t_last > s->t_last)
            s->t_last = c->t_last;
    }
}

/* Solves the normal equations restricted to the terms in use[] by
 * Cholesky; fills beta (all NT, 0 where unused) and the inverse's entries
 * for the used terms.  Returns 0 when the restricted matrix is not
 * positive definite to a relative 1e-10 (the terms are collinear at these
 * sample times). */
static int solve(const double *xtx, const double *rhs_axes, int naxes, const int *use,
                 double beta[][NT], double inv[NT][NT])
{
    int idx[NT], m = 0;
    for (int i = 0; i < NT; i++)
        if (use[i])
            idx[m++] = i;
    double L[NT][NT] = {{0}};
    for (int i = 0; i < m; i++)
        for (int j = 0; j <= i; j++) {
            int a = idx[j], b = idx[i];
            double v = xtx[TRI(a, b)];
            for (int k = 0; k < j; k++)
                v -= L[i][k] * L[j][k];
            if (i == j) {
                double d = xtx[TRI(a, a)];
                if (!(v > 1e-10 * d) || !(d > 0))
                    return 0;
                L[i][i] = sqrt(v);
            } else {
                L[i][j] = v / L[j][j];
            }
        }
    /* inverse, column by column */
    for (int c = 0; c < m; c++) {
        double y[NT], z[NT];
        for (int i = 0; i < m; i++) {
            double v = (i == c) ? 1.0 : 0.0;
            for (int k = 0; k < i; k++)
                v -= L[i][k] * y[k];
            y[i] = v / L[i][i];
        }
        for (int i = m - 1; i >= 0; i--) {
            double v = y[i];
            for (int k = i + 1; k < m; k++)
                v -= L[k][i] * z[k];
            z[i] = v / L[i][i];
        }
        for (int i = 0; i < m; i++)
            inv[idx[i]][idx[c]] = z[i];
    }
    for (int ax = 0; ax < naxes; ax++) {
        const double *rhs = rhs_axes + ax * NT;
        for (int i = 0; i < NT; i++)
            beta[ax][i] = 0;
        for (int i = 0; i < m; i++) {
            double v = 0;
            for (int j = 0; j < m; j++)
                v += inv[idx[i]][idx[j]] * rhs[idx[j]];
            beta[ax][idx[i]] = v;
        }
    }
    return 1;
}

static void nan_result(shk_lockin_result *r)
{
    r->offset = r->amp = r->amp_se = r->phase_rad = r->phase_se_rad = NAN;
    r->harm_pct[0] = r->harm_pct[1] = r->harm_se_pct[0] = r->harm_se_pct[1] = NAN;
    r->resid_rms = r->h_to_v = r->h_to_v_se = NAN;
}

/* Amplitude, phase and their errors from the (sine, cosine) coefficients
 * at terms i, i+1 and the residual variance. */
static void amp_of(const double *beta, double inv[NT][NT], int i, double var, double *amp,
                   double *amp_se, double *ph, double *ph_se)
{
    double s = beta[i], c = beta[i + 1];
    double vs = var * inv[i][i], vc = var * inv[i + 1][i + 1], cv = var * inv[i][i + 1];
    double A = hypot(s, c);
    *amp = A;
    if (A > 0) {
        *amp_se = sqrt(fmax(0, (s * s * vs + c * c * vc + 2 * s * c * cv)) / (A * A));
        if (ph_se)
            *ph_se = sqrt(fmax(0, (c * c * vs + s * s * vc - 2 * s * c * cv)) / (A * A * A * A));
    } else {
        *amp_se = sqrt(0.5 * (vs + vc));
        if (ph_se)
            *ph_se = NAN;
    }
    if (ph)
        *ph = atan2(c, s);
}

dl_status shk_lockin_measure(const shk_lockin *w, shk_lockin_result *r, dl_err *err)
{
    memset(r, 0, sizeof *r);
    nan_result(r);
    sums s;
    window_sums(w, &s);
    r->n = (size_t)s.n;
    r->f_hz = w->cfg.f_hz;
    r->clipped = s.clipped;
    r->span_s = s.n > 0 ? s.t_last - s.t_first : 0;
    r->t_end_s = s.n > 0 ? s.t_last : (double)NAN;
    double fs = w->cfg.rate_hz;
    if (s.n < 5 || r->span_s < 2 * w->chunk_s * 0.999)
        return dl_fail(err, DL_ENUMERIC,
                       "lock-in: %.0f samples over %.3g s: too few to measure (need two "
                       "chunks, %.3g s)",
                       s.n, r->span_s, 2 * w->chunk_s);
    double res = 1.0 / r->span_s;
    int use[NT] = {1, 0, 0, 0, 0, 0, 0};
    for (int k = 0; k < 3; k++) {
        double al = fs > 0 ? dl_alias_hz((k + 1) * w->cfg.f_hz, fs) : (k + 1) * w->cfg.f_hz;
        r->alias_hz[k] = al;
        int ok = al >= res && !(fs > 0 && fabs(al - fs / 2) < res);
        for (int j = 0; j < k && ok; j++)
            if (r->fitted[j] && fabs(al - r->alias_hz[j]) < res)
                ok = 0;
        r->fitted[k] = ok;
        if (k == 0 && !ok)
            return dl_fail(err, DL_ENUMERIC,
                           "lock-in: the drive at %.6g Hz sampled at %.6g Hz shows at %.4g Hz, "
                           "on 0 Hz or fs/2 within 1/window: its amplitude cannot be measured",
                           w->cfg.f_hz, fs, al);
        use[1 + 2 * k] = use[2 + 2 * k] = ok;
    }
    int m = 1 + 2 * (r->fitted[0] + r->fitted[1] + r->fitted[2]);
    if (s.n < m + 2)
        return dl_fail(err, DL_ENUMERIC,
                       "lock-in: %.0f samples: too few to measure (need %d)", s.n, m + 2);
    double beta[SHK_LOCKIN_AXES][NT], inv[NT][NT];
    /* A harmonic collinear with the rest at these sample times (irregular
     * timestamps) is dropped, highest first. */
    while (!solve(s.xtx, &s.xta[0][0], w->cfg.axes, use, beta, inv)) {
        int k = 2;
        while (k > 0 && !use[1 + 2 * k])
            k--;
        if (k == 0)
            return dl_fail(err, DL_ENUMERIC,
                           "lock-in: the fit at %.6g Hz is singular at these sample times",
                           w->cfg.f_hz);
        use[1 + 2 * k] = use[2 + 2 * k] = 0;
        r->fitted[k] = 0;
        m -= 2;
    }
    double var[SHK_LOCKIN_AXES];
    for (int ax = 0; ax < w->cfg.axes; ax++) {
        double rss = s.aa[ax];
        for (int i = 0; i < NT; i++)
            rss -= beta[ax][i] * s.xta[ax][i];
        var[ax] = fmax(0, rss) / (s.n - m);
    }
    int v = w->cfg.vertical;
    r->offset = beta[v][0];
    r->resid_rms = sqrt(var[v]);
    amp_of(beta[v], inv, 1, var[v], &r->amp, &r->amp_se, &r->phase_rad, &r->phase_se_rad);
    for (int k = 1; k < 3; k++) {
        if (!r->fitted[k])
            continue;
        double A, se;
        amp_of(beta[v], inv, 1 + 2 * k, var[v], &A, &se, NULL, NULL);
        double rel = r->amp > 0 ? r->amp_se / r->amp : (double)NAN;
        r->harm_pct[k - 1] = 100 * A / r->amp;
        r->harm_se_pct[k - 1] = 100 / r->amp * sqrt(se * se + A * A * rel * rel);
    }
    if (w->cfg.axes == 3) {
        double h2 = 0, vh = 0;
        for (int ax = 0; ax < 3; ax++) {
            if (ax == v)
                continue;
            double A, se;
            amp_of(beta[ax], inv, 1, var[ax], &A, &se, NULL, NULL);
            h2 += A * A;
            vh += A * A * se * se;
        }
        double H = sqrt(h2);
        double seH = H > 0 ? sqrt(vh) / H : sqrt(vh);
        r->h_to_v = H / r->amp;
        double relv = r->amp_se / r->amp;
        r->h_to_v_se = r->h_to_v * sqrt((H > 0 ? (seH / H) * (seH / H) : 0) + relv * relv);
        if (!(H > 0))
            r->h_to_v_se = seH / r->amp;
    }
    return DL_OK;
}

/* One chunk's fundamental (offset, sine, cosine of the vertical axis: the
 * principal 3x3 block of its sums). */
static int chunk_phase(const shk_lockin *w, const shk_lockin_chunk *c, double *ph, double *se)
{
    if (c->index < 0 || c->n < 6)
        return 0;
    int use[NT] = {1, 1, 1, 0, 0, 0, 0};
    double beta[SHK_LOCKIN_AXES][NT], inv[NT][NT];
    if (!solve(c->xtx, &c->xta[0][0], w->cfg.axes, use, beta, inv))
        return 0;
    int v = w->cfg.vertical;
    double rss = c->aa[v];
    for (int i = 0; i < 3; i++)
        rss -= beta[v][i] * c->xta[v][i];
    double var = fmax(0, rss) / (c->n - 3);
    double A, Ase;
    amp_of(beta[v], inv, 1, var, &A, &Ase, ph, se);
    /* a chunk where the drive is lost in noise has no phase to speak of;
     * the floor keeps an exact sine's weight finite */
    if (!(A > 3 * Ase) || !isfinite(*se))
        return 0;
    if (*se < 1e-9)
        *se = 1e-9;
    return 1;
}

dl_status shk_lockin_frequency(const shk_lockin *w, double *f_hz, double *se_hz, dl_err *err)
{
    const shk_lockin_chunk *h = &w->ring[w->head];
    double tt[SHK_LOCKIN_MAX_CHUNKS], pp[SHK_LOCKIN_MAX_CHUNKS], ww[SHK_LOCKIN_MAX_CHUNKS];
    int n = 0;
    *f_hz = *se_hz = NAN;
    if (h->index >= 0)
        for (int k = w->cfg.chunks - 1; k >= 0; k--) {
            const shk_lockin_chunk *c =
                &w->ring[(w->head - k + SHK_LOCKIN_MAX_CHUNKS) % SHK_LOCKIN_MAX_CHUNKS];
            double ph, se;
            if (c->index <= h->index - w->cfg.chunks || !chunk_phase(w, c, &ph, &se))
                continue;
            /* unwrap against the previous chunk (chronological order) */
            if (n > 0) {
                double d = ph - pp[n - 1];
                d -= TWO_PI * floor(d / TWO_PI + 0.5);
                ph = pp[n - 1] + d;
            }
            tt[n] = 0.5 * (c->t_first + c->t_last);
            pp[n] = ph;
            ww[n] = 1.0 / (se * se);
            n++;
        }
    if (n < 3)
        return dl_fail(err, DL_ENUMERIC,
                       "lock-in: only %d chunks with a measurable drive at %.6g Hz: cannot "
                       "fit its frequency",
                       n, w->cfg.f_hz);
    double sw = 0, st = 0, sp = 0;
    for (int i = 0; i < n; i++) {
        sw += ww[i];
        st += ww[i] * tt[i];
        sp += ww[i] * pp[i];
    }
    double tm = st / sw, pm = sp / sw, stt = 0, stp = 0;
    for (int i = 0; i < n; i++) {
        stt += ww[i] * (tt[i] - tm) * (tt[i] - tm);
        stp += ww[i] * (tt[i] - tm) * (pp[i] - pm);
    }
    if (!(stt > 0))
        return dl_fail(err, DL_ENUMERIC, "lock-in: the chunks span no time");
    /* phase of sin(2 pi f0 t + phi(t)) drifting at 2 pi (f - f0) */
    *f_hz = w->cfg.f_hz + stp / stt / TWO_PI;
    *se_hz = 1.0 / sqrt(stt) / TWO_PI;
    return DL_OK;
}

dl_status shk_lockin_fit_frequency(shk_lockin *scratch, const shk_lockin_cfg *c,
                                   const double *t, const double *a, size_t n, double *f_hz,
                                   double *se_hz, dl_err *err)
{
    if (n < 2 || !(t[n - 1] > t[0]))
        return dl_fail(err, DL_EINVAL, "lock-in: the recording spans no time");
    shk_lockin_cfg cc = *c;
    cc.axes = 1;
    cc.vertical = 0;
    /* the window covers the record: chunk numbers are floor(t / chunk) */
    double span = t[n - 1] - t[0];
    cc.window_s = span * (1.0 + 1.0 / cc.chunks) * 1.0001;
    double f = cc.f_hz, se = NAN;
    for (int it = 0; it < 5; it++) {
        cc.f_hz = f;
        dl_status st = shk_lockin_init(scratch, &cc, err);
        if (st != DL_OK)
            return st;
        for (size_t i = 0; i < n; i++)
            shk_lockin_push(scratch, t[i], &a[i]);
        double fn;
        if ((st = shk_lockin_frequency(scratch, &fn, &se, err)) != DL_OK)
            return st;
        double d = fn - f;
        f = fn;
        if (fabs(d) <= se)
            break;
    }
    *f_hz = f;
    *se_hz = se;
    return DL_OK;
}
