/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_plan.h"

#include <string.h>

dl_status dl_plan_compile(const dl_scene *sc, dl_plan *plan, dl_err *err)
{
    memset(plan, 0, sizeof *plan);
    /* the wave is evaluated where any model of the run has one: at the
     * scene's gamma or, for a sweep, at the largest gamma it reaches (a
     * model below threshold has A* = 0 from its own parameters anyway) */
    dl_params hi = sc->params;
    if ((sc->outputs & DL_OUT_SWEEP) && sc->sweep_step > 0.0) {
        const double top = sc->sweep_from > sc->sweep_to ? sc->sweep_from : sc->sweep_to;
        if (top > hi.gamma_ratio)
            hi.gamma_ratio = top;
    }
    dl_derived d;
    dl_params_derive(&hi, &d);
    plan->wave = sc->wave && d.A_star > 0.0;
    /* On a flat bath the surface has no slope: the paper law's tangential
     * kick is then below its 1e-15 cut and the classic law's is zero, so a
     * droplet started at rest never moves sideways. */
    plan->horizontal = plan->wave;
    plan->drag = sc->drag;
    plan->drag_rate = sc->drag ? dl_drag_rate(&sc->params) : 0.0;
    plan->normal_offset = sc->radius_offset == DL_OFFSET_NORMAL;
    plan->shadowing = (dl_shadow_kind)sc->shadowing;
    unsigned o = sc->outputs;
    plan->paths = (o & (DL_OUT_TRAJECTORIES | DL_OUT_IMPACTS)) != 0;
    plan->samples = (o & (DL_OUT_VELOCITY | DL_OUT_HISTOGRAM)) != 0;
    plan->displacements = (o & (DL_OUT_DIFFUSION | DL_OUT_SWEEP)) != 0;
    plan->residence = (o & DL_OUT_REGIMES) != 0;
    plan->sample_rate_hz = sc->velocity_rate_hz;
    plan->ring_wavelengths = sc->geometry == DL_GEOMETRY_RING ? sc->ring_wavelengths : 0.0;
    if (!o)
        return dl_fail(err, DL_EINVAL,
                       "%s: the scene asks for no output ([outputs] statistics = ...)", sc->source);
    return DL_OK;
}

void dl_plan_apply(const dl_plan *plan, dl_model *m)
{
    m->shadowing = plan->shadowing;
    m->drag = plan->drag ? dl_drag_rate(&m->params) : 0.0; /* the model's own params (a sweep) */
    m->normal_offset = plan->normal_offset;
    if (!plan->wave)
        m->A = 0.0; /* dl_surface then skips the wave term */
}

static void line(FILE *fp, const char *what, const char *detail)
{
    fprintf(fp, "    %-26s %s\n", what, detail);
}

void dl_plan_explain(const dl_scene *sc, const dl_plan *plan, FILE *fp)
{
    dl_derived d;
    dl_params_derive(&sc->params, &d);
    char buf[256];
    fprintf(fp, "scene %s (%s)%s%s\n", sc->name, sc->source, sc->description[0] ? ": " : "",
            sc->description);
    fprintf(fp, "  modelled:\n");
    snprintf(buf, sizeof buf, "gamma/gamma_F = %g, gamma* = %.6g, f = %g Hz",
             sc->params.gamma_ratio, d.gamma_star, sc->params.frequency_hz);
    line(fp, "vibrating bath", buf);
    if (plan->wave) {
        snprintf(buf, sizeof buf, "A* = %.6g (A = %.4g mm), lambda_F = %g mm", d.A_star, d.A_mm,
                 sc->params.wavelength_mm);
        line(fp, "Faraday wave", buf);
        line(fp, "horizontal motion", "x, v_x from the wave's slope at each impact");
    }
    snprintf(buf, sizeof buf, "%s%s", dl_scene_law_name(sc->law),
             sc->restitution_normal >= 0.0 ? " with constant restitution" : " with We fits");
    line(fp, "collision law", buf);
    line(fp, "shadowing", dl_shadow_name((dl_shadow_kind)sc->shadowing));
    if (plan->drag) {
        snprintf(buf, sizeof buf,
                 "closed-form Stokes drag, nu* = 9 mu_a T_F / (2 rho R^2) = %.4g "
                 "(velocity decays as e^(-nu* t))",
                 plan->drag_rate);
        line(fp, "flight", buf);
    } else {
        line(fp, "flight", "parabola (no drag)");
    }
    if (plan->normal_offset)
        line(fp, "radius offset",
             "R* along the surface normal: contact at Psi + R* sqrt(1 + slope^2) (tangent-plane "
             "approximation)");
    if (plan->ring_wavelengths > 0.0) {
        snprintf(buf, sizeof buf,
                 "ring of %g wavelengths (%.4g mm round): the line's dynamics (the bath has a "
                 "period of one wavelength), positions in trajectories and impacts reported "
                 "modulo the ring",
                 plan->ring_wavelengths, plan->ring_wavelengths * sc->params.wavelength_mm);
        line(fp, "geometry", buf);
    } else {
        line(fp, "geometry", "the unbounded line");
    }
    if (strcmp(sc->solver, "paper") == 0)
        snprintf(buf, sizeof buf, "paper: steps of %g T_F, bisection to %g Y%s", sc->params.dt_TF,
                 sc->params.tolerance_Y, sc->preset != DL_PRESET_NONE ? " (preset)" : "");
    else
        snprintf(buf, sizeof buf, "%s, tolerance %g T_F%s", sc->solver,
                 sc->params.solver_tolerance, sc->preset != DL_PRESET_NONE ? " (preset)" : "");
    line(fp, "contact solver", buf);
    snprintf(buf, sizeof buf, "%ld start(s), T = %g T_F (%.4g s)", sc->starts, sc->T_max,
             dl_T_to_s(&sc->params, sc->T_max));
    line(fp, "ensemble", buf);
    fprintf(fp, "  recorded:\n");
    if (plan->paths)
        line(fp, "paths", "every event (trajectory figures, impact list)");
    if (plan->samples) {
        snprintf(buf, sizeof buf, "positions at %g Hz (velocity statistics)", plan->sample_rate_hz);
        line(fp, "samples", buf);
    }
    if (plan->displacements)
        line(fp, "displacements", "x(T) - x0 at the sample times, streamed (d(t), D)");
    if (plan->residence)
        line(fp, "residence times", "near the lambda/2-spaced sites (regimes)");
    fprintf(fp, "  left out:\n");
    if (!plan->wave)
        line(fp, "Faraday wave", sc->wave ? "A* = 0 at or below threshold: no wave evaluations"
                                          : "wave = off: no wave evaluations");
    if (!plan->horizontal)
        line(fp, "horizontal motion", "a flat bath gives no sideways kick: x stays x0 and no "
                                      "x-dependent surface term is evaluated");
    if (!plan->drag) {
        snprintf(buf, sizeof buf, "dropped, as in the paper (here nu* = %.3g)",
                 dl_drag_rate(&sc->params));
        line(fp, "air drag", buf);
    }
    if (!plan->paths)
        line(fp, "paths", plan->displacements
                              ? "kept only with --out, for the dispersion figure; otherwise "
                                "memory does not grow with T"
                              : "no figure or list needs them: memory does not grow with T");
    if (!plan->samples)
        line(fp, "velocity samples", "no velocity output");
    if (!plan->displacements)
        line(fp, "displacements", "no diffusion output");
    if (!plan->residence)
        line(fp, "residence times", "no regime output");
    if (!plan->normal_offset)
        line(fp, "radius along the normal", "vertical offset R* (a pure gauge in paper mode)");
}
