/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_render.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cairo.h>

#include "dl_params.h"

void dl_render_opts_default(dl_render_opts *o)
{
    memset(o, 0, sizeof *o);
    dl_params p; /* the dish and droplet of the parameter registry, not copies */
    dl_params_default(&p);
    o->width = 1280;
    o->height = 720;
    o->channel_radius_mm = p.channel_radius_mm;
    o->channel_width_mm = p.channel_width_mm;
    o->dish_diameter_mm = p.dish_diameter_mm;
    o->shelf_width_mm = p.shelf_width_mm;
    o->droplet_radius_mm = p.radius_mm;
    o->droplet_min_px = 1.5;
    o->droplets = 1;
    o->seed = 1;
}

void dl_render_map(const dl_render *r, double X, double Y, double *x, double *y)
{
    *x = r->cx + r->a11 * X + r->a12 * Y;
    *y = r->cy + r->a21 * X + r->a22 * Y;
}

/* Separable Gaussian blur of a float image, sd s px (kernel to 3 sd). */
static int blur(float *img, int W, int H, double s)
{
    if (!(s > 0.05))
        return 0;
    int rad = (int)ceil(3 * s);
    double *k = malloc((size_t)(2 * rad + 1) * sizeof *k);
    float *tmp = malloc((size_t)(W > H ? W : H) * sizeof *tmp);
    if (!k || !tmp) {
        free(k);
        free(tmp);
        return -1;
    }
    double sum = 0;
    for (int i = -rad; i <= rad; i++)
        sum += k[i + rad] = exp(-0.5 * i * i / (s * s));
    for (int i = 0; i <= 2 * rad; i++)
        k[i] /= sum;
    for (int y = 0; y < H; y++) {
        float *row = img + (size_t)y * (size_t)W;
        for (int x = 0; x < W; x++) {
            double a = 0;
            for (int i = -rad; i <= rad; i++) {
                int xx = x + i < 0 ? 0 : x + i >= W ? W - 1 : x + i;
                a += k[i + rad] * (double)row[xx];
            }
            tmp[x] = (float)a;
        }
        memcpy(row, tmp, (size_t)W * sizeof *tmp);
    }
    for (int x = 0; x < W; x++) {
        for (int y = 0; y < H; y++) {
            double a = 0;
            for (int i = -rad; i <= rad; i++) {
                int yy = y + i < 0 ? 0 : y + i >= H ? H - 1 : y + i;
                a += k[i + rad] * (double)img[(size_t)yy * (size_t)W + (size_t)x];
            }
            tmp[y] = (float)a;
        }
        for (int y = 0; y < H; y++)
            img[(size_t)y * (size_t)W + (size_t)x] = tmp[y];
    }
    free(k);
    free(tmp);
    return 0;
}

dl_status dl_render_init(dl_render *r, const dl_render_opts *o, dl_err *err)
{
    memset(r, 0, sizeof *r);
    r->o = *o;
    int W = o->width, H = o->height;
    if (W < 16 || H < 16 || W > 8192 || H > 8192)
        return dl_fail(err, DL_EINVAL, "frame size %dx%d: 16 to 8192 px each way", W, H);
    if (!(o->dish_diameter_mm > 2 * (o->channel_radius_mm + o->channel_width_mm / 2)))
        return dl_fail(err, DL_EINVAL,
                       "the channel (radius %g mm, width %g mm) does not fit in the dish (%g mm)",
                       o->channel_radius_mm, o->channel_width_mm, o->dish_diameter_mm);
    if (fabs(o->tilt_deg) > 30)
        return dl_fail(err, DL_EINVAL, "tilt %g degrees: at most 30", o->tilt_deg);
    r->k = 0.92 * (W < H ? W : H) / o->dish_diameter_mm;
    r->cx = (W - 1) / 2.0;
    r->cy = (H - 1) / 2.0;
    /* image = k * R(az) diag(1, cos t) R(-az) (X, -Y) */
    double az = o->tilt_azimuth_deg * M_PI / 180, c = cos(az), s = sin(az);
    double ct = cos(o->tilt_deg * M_PI / 180);
    double m11 = c * c + ct * s * s, m12 = c * s - ct * s * c, m22 = s * s + ct * c * c;
    r->a11 = r->k * m11;
    r->a12 = -r->k * m12;
    r->a21 = r->k * m12;
    r->a22 = -r->k * m22;
    r->rng = 0x9E3779B97F4A7C15ull ^ (unsigned long long)o->seed;
    size_t n = (size_t)W * (size_t)H;
    r->bg = malloc(n * sizeof *r->bg);
    r->shade = malloc(n * sizeof *r->shade);
    r->work = malloc(n * sizeof *r->work);
    if (!r->bg || !r->shade || !r->work) {
        dl_render_free(r);
        return dl_fail(err, DL_ENOMEM, "out of memory for a %dx%d frame", W, H);
    }
    /* the static scene through cairo, in world mm */
    cairo_surface_t *sf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    if (cairo_surface_status(sf) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(sf);
        dl_render_free(r);
        return dl_fail(err, DL_ENOMEM, "out of memory for a %dx%d frame", W, H);
    }
    cairo_t *cr = cairo_create(sf);
    cairo_set_source_rgb(cr, 40 / 255.0, 40 / 255.0, 40 / 255.0); /* the table */
    cairo_paint(cr);
    /* pixel centres at integers: cairo's pixel (i, j) is centred at i + 0.5 */
    cairo_matrix_t mt;
    cairo_matrix_init(&mt, r->a11, r->a21, r->a12, r->a22, r->cx + 0.5, r->cy + 0.5);
    cairo_set_matrix(cr, &mt);
    double Rc = o->channel_radius_mm, hw = o->channel_width_mm / 2, sh = o->shelf_width_mm;
    struct {
        double radius, grey;
    } discs[] = {{o->dish_diameter_mm / 2, 150}, {Rc + hw + sh, 118}, {Rc + hw, 70},
                 {Rc - hw, 118}, {Rc - hw - sh, 150}};
    for (size_t i = 0; i < sizeof discs / sizeof discs[0]; i++) {
        if (discs[i].radius <= 0)
            continue;
        cairo_new_path(cr);
        cairo_arc(cr, 0, 0, discs[i].radius, 0, 2 * M_PI);
        double g = discs[i].grey / 255.0;
        cairo_set_source_rgb(cr, g, g, g);
        cairo_fill(cr);
    }
    cairo_destroy(cr);
    cairo_surface_flush(sf);
    const unsigned char *px = cairo_image_surface_get_data(sf);
    int stride = cairo_image_surface_get_stride(sf);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            r->bg[(size_t)y * (size_t)W + (size_t)x] =
                (float)px[(size_t)y * (size_t)stride + 4 * (size_t)x + 1];
    cairo_surface_destroy(sf);
    /* the lid's glare: a bright oval over the channel at 40 degrees */
    if (o->glare > 0) {
        double gx, gy;
        dl_render_map(r, Rc * cos(0.7), Rc * sin(0.7), &gx, &gy);
        double sg = 0.06 * Rc * r->k;
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++) {
                double dx = (x - gx) / sg, dy = (y - gy) / (0.6 * sg);
                r->bg[(size_t)y * (size_t)W + (size_t)x] +=
                    (float)(o->glare * 400 * exp(-0.5 * (dx * dx + dy * dy)));
            }
    }
    if (blur(r->bg, W, H, o->blur_px)) {
        dl_render_free(r);
        return dl_fail(err, DL_ENOMEM, "out of memory");
    }
    double rmax = hypot(W / 2.0, H / 2.0);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double q = hypot(x - r->cx, y - r->cy) / rmax;
            r->shade[(size_t)y * (size_t)W + (size_t)x] = (float)(1 - o->vignette * q * q);
        }
    return DL_OK;
}

void dl_render_free(dl_render *r)
{
    free(r->bg);
    free(r->shade);
    free(r->work);
    r->bg = r->shade = r->work = NULL;
}

static double uniform(unsigned long long *s)
{
    /* xorshift64*: test noise, not statistics */
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return (double)((*s * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
}

/* Adds a soft disc (radius R px, edge softened by sd e) of height A at
 * (x0, y0), weight wgt, into img. */
static void splat(float *img, int W, int H, double x0, double y0, double R, double e, double A)
{
    int rad = (int)ceil(R + 4 * e + 1);
    for (int y = (int)floor(y0) - rad; y <= (int)ceil(y0) + rad; y++) {
        if (y < 0 || y >= H)
            continue;
        for (int x = (int)floor(x0) - rad; x <= (int)ceil(x0) + rad; x++) {
            if (x < 0 || x >= W)
                continue;
            double d = hypot(x - x0, y - y0);
            img[(size_t)y * (size_t)W + (size_t)x] +=
                (float)(A * 0.5 * erfc((d - R) / (M_SQRT2 * e)));
        }
    }
}

void dl_render_frame(dl_render *r, const double *s_mm, int n, unsigned char *gray, double *x_px,
                     double *y_px)
{
    const dl_render_opts *o = &r->o;
    int W = o->width, H = o->height;
    size_t np = (size_t)W * (size_t)H;
    float *img = r->work;
    double Rpx = o->droplet_radius_mm * r->k;
    if (Rpx < o->droplet_min_px)
        Rpx = o->droplet_min_px;
    /* edge: anti-aliasing (a pixel's sd, 0.3) with the optical blur */
    double e = sqrt(0.09 + o->blur_px * o->blur_px);
    double mx = o->droplets ? 0 : NAN, my = o->droplets ? 0 : NAN;
    if (img) {
        memcpy(img, r->bg, np * sizeof *img);
        for (int d = 0; d < o->droplets; d++)
            for (int i = 0; i < n; i++) {
                double s = s_mm[i] + d * M_PI * o->channel_radius_mm;
                double th = s / o->channel_radius_mm, x, y;
                dl_render_map(r, o->channel_radius_mm * cos(th), o->channel_radius_mm * sin(th), &x, &y);
                splat(img, W, H, x, y, Rpx, e, 120.0 / n);
                if (o->reflection > 0)
                    /* its image in the lid, displaced off-axis by a few
                     * droplet sizes */
                    splat(img, W, H, x + 6 * Rpx + 4, y + 4 * Rpx + 3, Rpx, e, o->reflection * 120.0 / n);
                if (d == 0) {
                    mx += x / n;
                    my += y / n;
                }
            }
        for (size_t i = 0; i < np; i++) {
            double v = img[i] * r->shade[i];
            if (o->noise_sd > 0) /* Irwin-Hall of 4 uniforms: near-Gaussian, sd 1/sqrt(3) */
                v += o->noise_sd * 1.7320508075688772 *
                     (uniform(&r->rng) + uniform(&r->rng) + uniform(&r->rng) + uniform(&r->rng) - 2);
            v = v < 0 ? 0 : v > 255 ? 255 : v;
            gray[i] = (unsigned char)(v + 0.5);
        }
    } else
        memset(gray, 0, np);
    *x_px = mx;
    *y_px = my;
}
