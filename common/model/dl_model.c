/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_model.h"
#include "dl_turns.h"

#include <float.h>
#include <math.h>
#include <string.h>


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
    dl_sincos_turns(m->phi, &m->sin_phi, &m->cos_phi);
    m->vx_unit = d->vx_mm_s;
    m->vy_unit = d->vy_mm_s;
    m->Y_over_lambda = d->Y_over_lambda;
    m->weber_per_u2 = d->weber_per_u2;
    m->tol = p->tolerance_Y;
    m->max_flight = p->max_flight_TF;
    m->max_halvings = (long)p->max_halvings;
    m->solver_tol = p->solver_tolerance;
    /* The recurrences lose at most a few ulps of each sin/cos per step
     * between resynchronisations; the gap's error is that times the
     * amplitudes (the parabola terms are exact to rounding in both paths).
     * 64 ulps a step is a wide margin over the ~1e-13 measured at A* = 13. */
    m->stepper_trust = (1.0 + m->A + m->gamma) * DL_STEPPER_SYNC * 64.0 * DBL_EPSILON;
    m->law = &dl_law_paper;
    m->e_normal = -1.0;
    m->e_tangential = -1.0;
    return DL_OK;
}

static const char *const shadow_names[] = {"paper", "moving", "stick"};

int dl_shadow_parse(const char *name, dl_shadow_kind *out)
{
    for (int k = 0; k < 3; k++)
        if (name && strcmp(name, shadow_names[k]) == 0) {
            *out = (dl_shadow_kind)k;
            return 0;
        }
    return -1;
}

const char *dl_shadow_name(dl_shadow_kind k)
{
    return (unsigned)k < 3 ? shadow_names[k] : "?";
}

/* The surface from sin/cos of 2 pi tau and of 2 pi x.  The second harmonic
 * 2 pi (2 tau - phi) comes from the double angle and the precomputed phase
 * rotation: two sincos per evaluation instead of three. */
static inline void surface_core(const dl_model *m, double s1, double c1, double sx, double cx,
                                dl_surf *out)
{
    double c4 = c1 * c1 - s1 * s1, s4 = 2.0 * s1 * c1;
    double c2 = c4 * m->cos_phi + s4 * m->sin_phi;
    double s2 = s4 * m->cos_phi - c4 * m->sin_phi;
    if (m->A == 0.0) { /* flat bath: the wave terms are exactly zero */
        out->psi = m->gamma * c2;
        out->psi_x = 0.0;
        out->psi_T = -2.0 * DL_TWO_PI * m->gamma * s2;
        return;
    }
    out->psi = m->A * c1 * cx + m->gamma * c2;
    out->psi_x = -DL_TWO_PI * m->A * c1 * sx;
    out->psi_T = -DL_TWO_PI * m->A * s1 * cx - 2.0 * DL_TWO_PI * m->gamma * s2;
}

void dl_surface_sc(const dl_model *m, double tau, double x, dl_surf *out, double sc[4])
{
    double c1, s1, cx = 1.0, sx = 0.0;
    dl_sincos_turns(tau, &s1, &c1);
    if (m->A != 0.0)
        dl_sincos_turns(x, &sx, &cx);
    surface_core(m, s1, c1, sx, cx, out);
    sc[0] = s1;
    sc[1] = c1;
    sc[2] = sx;
    sc[3] = cx;
}

void dl_surface(const dl_model *m, double tau, double x, dl_surf *out)
{
    double sc[4];
    dl_surface_sc(m, tau, x, out, sc);
}

void dl_surface_at_x(const dl_model *m, double tau, double sx, double cx, dl_surf *out)
{
    double c1, s1;
    dl_sincos_turns(tau, &s1, &c1);
    surface_core(m, s1, c1, sx, cx, out);
}

double dl_drag_rate(const dl_params *p)
{
    const double nu = 9.0 * p->air_viscosity_kg_mm_s /
                      (2.0 * p->density_kg_mm3 * p->radius_mm * p->radius_mm); /* 1/s */
    return nu * dl_T_to_s(p, 1.0); /* nu T_F */
}

void dl_drag_phi(double s, double *phi1, double *phi2)
{
    if (s == 0.0) {
        *phi1 = 1.0;
        *phi2 = 0.5;
        return;
    }
    *phi1 = -expm1(-s) / s;
    if (s < 0.5) {
        /* phi2 = sum_k (-s)^k / (k+2)!: e^-s - 1 + s loses up to all its
         * digits to cancellation for small s.  The terms fall by s/(k+2) <
         * 1/4 each; 18 of them leave a remainder below 0.5^18/20! ~ 2e-24. */
        double term = 0.5, sum = 0.5;
        for (int k = 1; k < 18; k++) {
            term *= -s / (double)(k + 2);
            sum += term;
        }
        *phi2 = sum;
    } else {
        *phi2 = (expm1(-s) + s) / (s * s); /* cancels at most a factor 5 here */
    }
}

void dl_flight_drag(const dl_model *m, const dl_launch *L, double t, dl_launch *at)
{
    double s = m->drag * t, p1, p2;
    dl_drag_phi(s, &p1, &p2);
    double e = exp(-s);
    at->x = L->x + L->vx * t * p1;
    at->y = L->y + L->vy * t * p1 - m->G * t * t * p2;
    at->vx = L->vx * e;
    at->vy = L->vy * e - m->G * t * p1;
}

double dl_gap_surface(const dl_model *m, const dl_launch *L, double t, dl_surf *surf)
{
    dl_surf s;
    double x, eta;
    if (m->drag != 0.0) {
        dl_launch a;
        dl_flight_drag(m, L, t, &a);
        x = a.x;
        eta = a.y;
    } else {
        x = L->x + L->vx * t;
        eta = dl_eta(m, L, t);
    }
    dl_surface(m, L->T.frac + t, x, &s);
    if (surf)
        *surf = s;
    return eta - s.psi - dl_radius_offset(m, s.psi_x);
}

double dl_offset_rate(const dl_model *m, double tau, double x, double vx)
{
    if (!m->normal_offset || m->A == 0.0)
        return 0.0;
    double s1, c1, sx, cx;
    dl_sincos_turns(tau, &s1, &c1);
    dl_sincos_turns(x, &sx, &cx);
    const double w2 = DL_TWO_PI * DL_TWO_PI * m->A;
    const double psi_x = -DL_TWO_PI * m->A * c1 * sx;
    const double psi_xT = w2 * s1 * sx;
    const double psi_xx = -w2 * c1 * cx;
    const double k = psi_x * m->Y_over_lambda;
    const double kdot = (psi_xT + psi_xx * vx) * m->Y_over_lambda;
    return m->R * k * kdot / sqrt(1.0 + k * k);
}

double dl_gap(const dl_model *m, const dl_launch *L, double t)
{
    return dl_gap_surface(m, L, t, NULL);
}

static void stepper_sync(dl_stepper *st)
{
    const dl_model *m = st->m;
    double t = (double)st->k * st->dt;
    dl_sincos_turns(st->L->T.frac + t, &st->s1, &st->c1);
    double c4 = st->c1 * st->c1 - st->s1 * st->s1, s4 = 2.0 * st->s1 * st->c1;
    st->c2 = c4 * m->cos_phi + s4 * m->sin_phi;
    st->s2 = s4 * m->cos_phi - c4 * m->sin_phi;
    dl_sincos_turns(dl_xi(m, st->L, t), &st->sx, &st->cx);
}

void dl_stepper_init(dl_stepper *st, const dl_model *m, const dl_launch *L, double dt, long k)
{
    st->m = m;
    st->L = L;
    st->dt = dt;
    st->k = k;
    dl_sincos_turns(dt, &st->r1s, &st->r1c);
    dl_sincos_turns(2.0 * dt, &st->r2s, &st->r2c);
    dl_sincos_turns(L->vx * dt, &st->rxs, &st->rxc);
    stepper_sync(st);
}

double dl_stepper_gap(const dl_stepper *st)
{
    const dl_model *m = st->m;
    double t = (double)st->k * st->dt;
    double eta = dl_eta(m, st->L, t);
    /* The normal offset's recurrence error is R* |k| dk with dk = 2 pi A*
     * (Y/lambda) times that of c1 sx: 2 pi R* |k| Y/lambda ~ 0.25 of the A*
     * term's at the defaults, inside the trust bound's margin. */
    const double off = m->normal_offset
                           ? dl_radius_offset(m, -2.0 * M_PI * m->A * st->c1 * st->sx)
                           : m->R;
    return eta - (m->A * st->c1 * st->cx + m->gamma * st->c2) - off;
}

void dl_stepper_advance(dl_stepper *st)
{
    st->k++;
    if (st->k % DL_STEPPER_SYNC == 0) {
        stepper_sync(st);
        return;
    }
    double c, s;
    c = st->c1 * st->r1c - st->s1 * st->r1s;
    s = st->s1 * st->r1c + st->c1 * st->r1s;
    st->c1 = c;
    st->s1 = s;
    c = st->c2 * st->r2c - st->s2 * st->r2s;
    s = st->s2 * st->r2c + st->c2 * st->r2s;
    st->c2 = c;
    st->s2 = s;
    if (st->m->drag != 0.0) {
        /* x(t) is no longer linear in t: no fixed rotation, evaluate it */
        dl_sincos_turns(dl_xi(st->m, st->L, (double)st->k * st->dt), &st->sx, &st->cx);
        return;
    }
    c = st->cx * st->rxc - st->sx * st->rxs;
    s = st->sx * st->rxc + st->cx * st->rxs;
    st->cx = c;
    st->sx = s;
}

static double clamp(double v, double lo, double hi)
{
    if (isnan(v))
        return v;
    return v < lo ? lo : (v > hi ? hi : v);
}

/* The fits in L = log10(We), clamped; We > 0 finite is checked by callers. */
static double cn_of_log(double L)
{
    return clamp(-0.077877342024652 * L + 0.219769978437467, DL_CN_MIN, DL_CN_MAX);
}

static double ct_of_log(double L)
{
    const double c = (((-0.004433030858978 * L - 0.045354932949122) * L - 0.190613483794666) * L
                      - 0.394841202070383) * L + 0.620909597750850;
    return clamp(c, DL_CT_MIN, DL_CT_MAX);
}

double dl_restitution_normal(double We)
{
    if (!(We > 0.0) || !isfinite(We))
        return NAN;
    return cn_of_log(log10(We));
}

double dl_restitution_tangential(double We)
{
    if (!(We > 0.0) || !isfinite(We))
        return NAN;
    return ct_of_log(log10(We));
}

static dl_status nonfinite(dl_err *err, const char *what, const dl_launch *L, double t)
{
    return dl_fail(err, DL_ENUMERIC,
                   "non-finite %s at the impact t = %.17g after the launch at T = %.17g, "
                   "x = %.17g (vx = %.17g, vy = %.17g)",
                   what, t, dl_time_to_double(L->T), L->x, L->vx, L->vy);
}

double dl_contact_point(const dl_model *m, const dl_launch *L, double t_star,
                        const double *known, dl_launch *in, dl_surf *s, double sc[4])
{
    const double tau = L->T.frac + t_star;
    dl_flight(m, L, t_star, in);
    if (known) {
        memcpy(sc, known, 4 * sizeof *sc);
        if (m->A == 0.0) { /* as dl_surface_sc: no x phase on a flat bath */
            sc[2] = 0.0;
            sc[3] = 1.0;
        }
        surface_core(m, sc[0], sc[1], sc[2], sc[3], s);
    } else {
        dl_surface_sc(m, tau, in->x, s, sc);
    }
    return tau;
}

dl_status dl_impact_paper(const dl_model *m, const dl_launch *L, double t_star,
                          int first, dl_impact *out, dl_err *err)
{
    return dl_impact_paper_sc(m, L, t_star, first, NULL, out, err);
}

dl_status dl_impact_paper_sc(const dl_model *m, const dl_launch *L, double t_star, int first,
                             const double *known, dl_impact *out, dl_err *err)
{
    dl_launch in;
    dl_surf s;
    const double tau = dl_contact_point(m, L, t_star, known, &in, &s, out->sc);
    const double xi = in.x;
    const double vy_in = in.vy;                   /* dimensionless */
    const double Vx = in.vx * m->vx_unit;         /* mm/s */
    const double Vy = vy_in * m->vy_unit;
    /* the contact surface's rate: the offset's adds with the normal offset */
    const double psidot = s.psi_T + s.psi_x * in.vx +
                          (m->normal_offset ? dl_offset_rate(m, tau, xi, in.vx) : 0.0);
    /* The author's law works with angles: phi_s = atan(slope), theta_in =
     * atan2(Vy, Vx), alpha_in = theta_in + pi - phi_s, u_t = -u_in cos
     * alpha_in, u_n = u_in sin alpha_in, alpha_out = atan2(C_N u_n, C_T u_t),
     * theta_out = alpha_out + phi_s, v = u_out (cos, sin) theta_out.  Only
     * sines and cosines of those angles are ever used, so they are formed
     * directly (the angle-sum identities), which is the same map without
     * the inverse-trigonometric round trips (and agrees with them to
     * rounding). */
    const double k = s.psi_x * m->Y_over_lambda;       /* slope, 1 */
    const double cphi = 1.0 / sqrt(1.0 + k * k), sphi = k * cphi; /* of phi_s */

    double u_in, u_t, u_n;
    if (first) {
        /* theta_in = -pi/2: u_t = -u_in sin phi_s, u_n = u_in cos phi_s (a
         * flat spot, phi_s = 0 at nodes and antinodes, gives u_t = 0
         * exactly) */
        u_in = fabs(vy_in - s.psi_T -
                    (m->normal_offset ? dl_offset_rate(m, tau, xi, 0.0) : 0.0)) *
               m->vy_unit;
        u_t = -u_in * sphi;
        u_n = u_in * cphi;
    } else {
        if (Vx == 0.0 && Vy == 0.0) /* atan2(0, 0): no incoming direction */
            return dl_fail(err, DL_ENUMERIC,
                           "zero incoming velocity (atan2(0, 0)) at the impact t = %.17g after "
                           "T = %.17g, x = %.17g",
                           t_star, dl_time_to_double(L->T), L->x);
        const double rel = (vy_in - psidot) * m->vy_unit;
        u_in = sqrt(Vx * Vx + rel * rel);
        const double V = hypot(Vx, Vy), cth = Vx / V, sth = Vy / V; /* of theta_in */
        /* cos alpha_in = -cos(theta_in - phi_s), sin alpha_in = -sin(theta_in - phi_s) */
        u_t = u_in * (cth * cphi + sth * sphi);
        u_n = -u_in * (sth * cphi - cth * sphi);
    }
    const double We = m->weber_per_u2 * u_n * u_n;
    if (!(We > 0.0) || !isfinite(We))
        return dl_fail(err, DL_ENUMERIC,
                       "Weber number %g (normal speed %g mm/s) at the impact t = %.17g after "
                       "T = %.17g, x = %.17g: the restitution fit needs We > 0",
                       We, u_n, t_star, dl_time_to_double(L->T), L->x);
    const double lwe = log10(We);
    const double C_N = cn_of_log(lwe);
    const double C_T = ct_of_log(lwe);
    const double un2 = C_N * u_n, ut2 = C_T * u_t;
    /* u_out (cos, sin) theta_out = (ut2, un2) rotated by phi_s */
    double vx = (ut2 * cphi - un2 * sphi) / m->vx_unit;
    if (fabs(vx) < 1e-15)
        vx = 0.0;
    const double vy = (ut2 * sphi + un2 * cphi) / m->vy_unit;

    out->out.T = dl_time_add(L->T, t_star);
    out->out.x = xi;
    out->out.y = s.psi + dl_radius_offset(m, s.psi_x);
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
