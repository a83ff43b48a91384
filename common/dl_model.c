/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_model.h"

#include <math.h>
#include <string.h>

#define TWO_PI (2.0 * M_PI)

dl_status dl_model_init(dl_model *m, const dl_params *p, dl_err *err)
{
    dl_status s = dl_params_validate(p, err);
    if (s != DL_OK)
        return s;
    memset(m, 0, sizeof *m);
    m->params = *p;
    dl_params_derive(p, &m->derived);
    const dl_derived *d = &m->derived;
    m->A = d->A_star;
    m->gamma = d->gamma_star;
    m->R = d->R_star;
    m->G = d->G;
    m->phi = d->phi_star_frac;
    m->vx_unit = d->vx_mm_s;
    m->vy_unit = d->vy_mm_s;
    m->Y_over_lambda = d->Y_over_lambda;
    m->weber_per_u2 = d->weber_per_u2;
    m->dt = p->dt_TF;
    m->tol = p->tolerance_Y;
    m->max_flight = p->max_flight_TF;
    m->max_halvings = (long)p->max_halvings;
    m->solver_tol = p->solver_tolerance;
    m->law = &dl_law_paper;
    m->e_normal = -1.0;
    m->e_tangential = -1.0;
    return DL_OK;
}

void dl_surface(const dl_model *m, double tau, double x, dl_surf *out)
{
    /* Reduce every argument to [0, 1) turns before scaling by 2 pi. */
    double a1 = tau - floor(tau);
    double a2 = 2.0 * a1 - m->phi;
    a2 -= floor(a2);
    double xr = x - floor(x);
    double c1 = cos(TWO_PI * a1), s1 = sin(TWO_PI * a1);
    double c2 = cos(TWO_PI * a2), s2 = sin(TWO_PI * a2);
    double cx = cos(TWO_PI * xr), sx = sin(TWO_PI * xr);
    out->psi = m->A * c1 * cx + m->gamma * c2;
    out->psi_x = -TWO_PI * m->A * c1 * sx;
    out->psi_T = -TWO_PI * m->A * s1 * cx - 2.0 * TWO_PI * m->gamma * s2;
}

double dl_gap(const dl_model *m, const dl_launch *L, double t)
{
    dl_surf s;
    dl_surface(m, L->T.frac + t, L->x + L->vx * t, &s);
    double eta = L->y + L->vy * t - 0.5 * m->G * t * t;
    return eta - s.psi - m->R;
}

static double clamp(double v, double lo, double hi)
{
    if (isnan(v))
        return v;
    return v < lo ? lo : (v > hi ? hi : v);
}

double dl_restitution_normal(double We)
{
    if (!(We > 0.0) || !isfinite(We))
        return NAN;
    double L = log10(We);
    return clamp(-0.077877342024652 * L + 0.219769978437467, 0.2, 0.35);
}

double dl_restitution_tangential(double We)
{
    if (!(We > 0.0) || !isfinite(We))
        return NAN;
    double L = log10(We);
    double c = (((-0.004433030858978 * L - 0.045354932949122) * L - 0.190613483794666) * L
                - 0.394841202070383) * L + 0.620909597750850;
    return clamp(c, 0.26, 0.8);
}

static dl_status nonfinite(dl_err *err, const char *what, const dl_launch *L, double t)
{
    return dl_fail(err, DL_ENUMERIC,
                   "non-finite %s at the impact t = %.17g after the launch at T = %.17g, "
                   "x = %.17g (vx = %.17g, vy = %.17g)",
                   what, t, dl_time_to_double(L->T), L->x, L->vx, L->vy);
}

dl_status dl_impact_paper(const dl_model *m, const dl_launch *L, double t_star,
                          int first, dl_impact *out, dl_err *err)
{
    const double tau = L->T.frac + t_star;
    const double xi = L->x + L->vx * t_star;
    dl_surf s;
    dl_surface(m, tau, xi, &s);
    const double vy_in = L->vy - m->G * t_star;   /* dimensionless */
    const double Vx = L->vx * m->vx_unit;         /* mm/s */
    const double Vy = vy_in * m->vy_unit;
    const double psidot = s.psi_T + s.psi_x * L->vx;
    const double phi_s = atan(s.psi_x * m->Y_over_lambda);

    double theta_in, u_in;
    if (first) {
        theta_in = -M_PI / 2.0;
        u_in = fabs(vy_in - s.psi_T) * m->vy_unit;
    } else {
        theta_in = atan2(Vy, Vx);
        double rel = (vy_in - psidot) * m->vy_unit;
        u_in = sqrt(Vx * Vx + rel * rel);
    }
    const double alpha_in = theta_in + M_PI - phi_s;
    const double u_t = -u_in * cos(alpha_in);
    const double u_n = u_in * sin(alpha_in);
    const double We = m->weber_per_u2 * u_n * u_n;
    if (!(We > 0.0) || !isfinite(We))
        return dl_fail(err, DL_ENUMERIC,
                       "Weber number %g (normal speed %g mm/s) at the impact t = %.17g after "
                       "T = %.17g, x = %.17g: the restitution fit needs We > 0",
                       We, u_n, t_star, dl_time_to_double(L->T), L->x);
    const double C_N = dl_restitution_normal(We);
    const double C_T = dl_restitution_tangential(We);
    double alpha_out;
    if (first && u_t == 0.0)
        alpha_out = M_PI / 2.0;
    else
        alpha_out = atan2(C_N * u_n, C_T * u_t);
    const double theta_out = alpha_out + phi_s;
    const double un2 = C_N * u_n, ut2 = C_T * u_t;
    const double u_out = sqrt(un2 * un2 + ut2 * ut2);

    double vx = u_out * cos(theta_out) / m->vx_unit;
    if (fabs(vx) < 1e-15)
        vx = 0.0;
    const double vy = u_out * sin(theta_out) / m->vy_unit;

    out->out.T = dl_time_add(L->T, t_star);
    out->out.x = xi;
    out->out.y = s.psi + m->R;
    out->out.vx = vx;
    out->out.vy = vy;
    out->We = We;
    out->C_N = C_N;
    out->C_T = C_T;
    out->u_n = u_n;
    out->u_t = u_t;
    out->psidot = psidot;
    out->shadow = !first && vy < psidot;
    if (!isfinite(vx) || !isfinite(vy) || !isfinite(out->out.y) || !isfinite(xi))
        return nonfinite(err, "launch state", L, t_star);
    return DL_OK;
}

dl_launch dl_initial_launch(const dl_model *m, double x0, dl_time T0)
{
    dl_launch L;
    L.T = T0;
    L.x = x0;
    L.y = 1.1 * (m->A + 1.0);
    L.vx = 0.0;
    L.vy = 0.0;
    return L;
}
