/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "plant.h"

#include <complex.h>
#include <math.h>
#include <string.h>

#define PI 3.14159265358979323846

static const char *const names[] = {"ok", "silent", "stall", "noise", "gain", "clip"};

const char *plant_fault_name(plant_fault f)
{
    return (unsigned)f < sizeof names / sizeof names[0] ? names[f] : NULL;
}

int plant_fault_parse(const char *name)
{
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (strcmp(name, names[i]) == 0)
            return (int)i;
    return -1;
}

void plant_default(plant_cfg *c)
{
    c->rate_hz = 48000.0;
    c->f0_hz = 110.0;
    c->q = 3.0;
    c->f_ref_hz = 80.0;
    c->gain_g = 20.8;
    c->drift = -0.05;
    c->drift_s = 60.0;
    c->cubic = 0.05;
    c->noise_g = 0.02;
    c->latency_s = 0.002;
    c->g_per_fs = 10.0;
    c->fault = PLANT_OK;
    c->fault_at_s = 0.0;
    c->seed = 1;
}

/* xorshift64* and Box-Muller: reproducible noise, no library state */
static double uniform01(plant *p)
{
    p->rng ^= p->rng >> 12;
    p->rng ^= p->rng << 25;
    p->rng ^= p->rng >> 27;
    return ((double)((p->rng * 2685821657736338717ull) >> 11) + 0.5) / 9007199254740992.0;
}

static double gauss(plant *p)
{
    double u = uniform01(p), v = uniform01(p);
    return sqrt(-2.0 * log(u)) * cos(2 * PI * v);
}

int plant_init(plant *p, const plant_cfg *c)
{
    memset(p, 0, sizeof *p);
    p->cfg = *c;
    double fs = c->rate_hz;
    if (!(fs > 0) || !(c->f0_hz > 0 && c->f0_hz < fs / 2) || !(c->q > 0) ||
        !(c->f_ref_hz > 0 && c->f_ref_hz < fs / 2) || !(c->g_per_fs > 0) ||
        !(c->latency_s >= 0 && c->latency_s * fs < PLANT_MAX_DELAY) || !(c->drift_s > 0))
        return -1;
    /* H(s) = s^2 / (s^2 + (w0/q) s + w0^2), bilinear with prewarping at f0 */
    double w0 = 2 * PI * c->f0_hz, K = w0 / tan(w0 / (2 * fs));
    double a0 = K * K + K * w0 / c->q + w0 * w0;
    p->b0 = K * K / a0;
    p->b1 = -2 * K * K / a0;
    p->b2 = K * K / a0;
    p->a1 = (2 * w0 * w0 - 2 * K * K) / a0;
    p->a2 = (K * K - K * w0 / c->q + w0 * w0) / a0;
    double om = 2 * PI * c->f_ref_hz / fs;
    double complex z = CMPLX(cos(om), -sin(om));
    double complex h = (p->b0 + p->b1 * z + p->b2 * z * z) / (1 + p->a1 * z + p->a2 * z * z);
    p->scale = c->gain_g / cabs(h);
    p->nd = (int)llround(c->latency_s * fs);
    p->rng = c->seed ? c->seed : 1;
    return 0;
}

double plant_time_s(const plant *p) { return (double)p->n / p->cfg.rate_hz; }

void plant_process(plant *p, const float *drive, float *sensor, size_t n)
{
    const plant_cfg *c = &p->cfg;
    for (size_t i = 0; i < n; i++) {
        double x = (double)drive[i];
        if (!p->started && x != 0.0)
            p->started = 1;
        double t = plant_time_s(p);
        int faulty = p->started && c->fault != PLANT_OK && t >= c->fault_at_s;
        double u = x + c->cubic * x * x * x;
        double y = p->b0 * u + p->b1 * p->x1 + p->b2 * p->x2 - p->a1 * p->y1 - p->a2 * p->y2;
        p->x2 = p->x1;
        p->x1 = u;
        p->y2 = p->y1;
        p->y1 = y;
        double a = y * p->scale * (1.0 + c->drift * fmin(t, c->drift_s) / c->drift_s);
        p->accel_g = a;
        if (faulty && c->fault == PLANT_GAIN)
            a *= 1.8;
        a += c->noise_g * gauss(p) * (faulty && c->fault == PLANT_NOISE ? 50.0 : 1.0);
        /* the delay line: the sensor reads what the dish did nd samples ago */
        double d = a;
        if (p->nd > 0) {
            d = p->delay[p->kd];
            p->delay[p->kd] = a;
            p->kd = (p->kd + 1) % p->nd;
        }
        double s = d / c->g_per_fs * (faulty && c->fault == PLANT_CLIP ? 4.0 : 1.0);
        if (s > 1.0)
            s = 1.0;
        if (s < -1.0)
            s = -1.0;
        float out = (float)s;
        if (faulty && c->fault == PLANT_SILENT)
            out = 0.0f;
        if (faulty && c->fault == PLANT_STALL)
            out = p->last_out;
        p->last_out = out;
        sensor[i] = out;
        if (p->started)
            p->n++;
    }
}
