/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Collision laws: the table, and the classic bouncing-ball law in the frame
 * of the moving surface. */
#include "dl_model.h"
#include "dl_turns.h"

#include "dl_named.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

const dl_law dl_law_paper = {"paper", dl_impact_paper_sc};

static dl_status impact_classic(const dl_model *m, const dl_launch *L, double t_star,
                                int first, const double *known, dl_impact *out, dl_err *err)
{
    (void)first; /* the law is the same in every frame: no special first impact */
    dl_launch in;
    dl_surf s;
    const double tau = dl_contact_point(m, L, t_star, known, &in, &s, out->sc);
    const double xi = in.x;
    const double vy_in = in.vy;
    /* physical units, mm/s: droplet velocity V, surface-point velocity
     * (0, Uy), slope k of the surface in mm/mm */
    const double Vx = in.vx * m->vx_unit;
    const double Vy = vy_in * m->vy_unit;
    /* the contact surface (Psi + offset, a parallel plane) moves vertically
     * at psi_T plus the offset's rate at fixed x */
    const double off_T = m->normal_offset ? dl_offset_rate(m, tau, xi, 0.0) : 0.0;
    const double Uy = (s.psi_T + off_T) * m->vy_unit;
    const double k = s.psi_x * m->Y_over_lambda;
    const double q = sqrt(1.0 + k * k);
    const double wx = Vx, wy = Vy - Uy;
    /* normal (-k, 1)/q, tangent (1, k)/q */
    const double w_n = (wy - k * wx) / q;
    const double w_t = (wx + k * wy) / q;
    const double We = m->weber_per_u2 * w_n * w_n;
    double e_n = m->e_normal, e_t = m->e_tangential;
    if (e_n < 0.0 || e_t < 0.0) {
        if (!(We > 0.0) || !isfinite(We))
            return dl_fail(err, DL_ENUMERIC,
                           "classic law: Weber number %g (relative normal speed %g mm/s) at the "
                           "impact t = %.17g after T = %.17g, x = %.17g: the restitution fits "
                           "need We > 0 (give constant coefficients instead)",
                           We, w_n, t_star, dl_time_to_double(L->T), L->x);
        if (e_n < 0.0)
            e_n = dl_restitution_normal(We);
        if (e_t < 0.0)
            e_t = dl_restitution_tangential(We);
    }
    /* a droplet already separating (w_n >= 0, a numerically grazing contact)
     * keeps its normal velocity: the law only reverses an approach */
    const double wn2 = w_n < 0.0 ? -e_n * w_n : w_n;
    const double wt2 = e_t * w_t;
    const double Vx2 = (wt2 - k * wn2) / q;
    const double Vy2 = Uy + (wn2 + k * wt2) / q;
    out->out.T = dl_time_add(L->T, t_star);
    out->out.x = xi;
    out->out.y = s.psi + dl_radius_offset(m, s.psi_x);
    out->out.vx = Vx2 / m->vx_unit;
    out->out.vy = Vy2 / m->vy_unit;
    out->We = We;
    out->C_N = e_n;
    out->C_T = e_t;
    out->u_n = w_n;
    out->u_t = w_t;
    out->psidot = s.psi_T + s.psi_x * in.vx;
    double rate_out = s.psi_T + s.psi_x * out->out.vx;
    if (m->normal_offset) {
        out->psidot += dl_offset_rate(m, tau, xi, in.vx);
        rate_out += dl_offset_rate(m, tau, xi, out->out.vx);
    }
    out->shadow = out->out.vy < rate_out;
    if (!isfinite(out->out.vx) || !isfinite(out->out.vy) || !isfinite(out->out.y) ||
        !isfinite(xi))
        return dl_fail(err, DL_ENUMERIC,
                       "classic law: non-finite launch state at the impact t = %.17g after "
                       "T = %.17g, x = %.17g (vx = %.17g, vy = %.17g)",
                       t_star, dl_time_to_double(L->T), L->x, L->vx, L->vy);
    return DL_OK;
}

const dl_law dl_law_classic = {"classic", impact_classic};

static const dl_law *const laws[] = {&dl_law_paper, &dl_law_classic};

int dl_model_paper_physics(const dl_model *m)
{
    return (!m->law || m->law == &dl_law_paper) && m->shadowing == DL_SHADOW_PAPER &&
           m->drag == 0.0 && !m->normal_offset;
}

const dl_law *dl_law_find(const char *name)
{
    return dl_named_find((const void *const *)laws, sizeof laws / sizeof laws[0], name);
}

void dl_law_list(char *buf, size_t size)
{
    dl_named_list((const void *const *)laws, sizeof laws / sizeof laws[0], buf, size);
}

dl_status dl_model_impact(const dl_model *m, const dl_launch *L, double t_star, int first,
                          dl_impact *out, dl_err *err)
{
    return dl_model_impact_sc(m, L, t_star, first, NULL, out, err);
}

dl_status dl_model_impact_sc(const dl_model *m, const dl_launch *L, double t_star, int first,
                             const double *known, dl_impact *out, dl_err *err)
{
    const dl_law *law = m->law ? m->law : &dl_law_paper;
    return law->impact(m, L, t_star, first, known, out, err);
}
