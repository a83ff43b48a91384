/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The conclusion over both answers of the model: the first cause named
 * (geometry before dynamics, numerics before forcing). */
#include "dl_compare.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dl_table.h"

void dl_compare_geometry_unknown(dl_compare_geometry *g)
{
    g->radius_median_mm = g->radius_p05_mm = g->radius_p95_mm = NAN;
    g->channel_radius_mm = g->channel_width_mm = NAN;
    g->gamma_lo = g->gamma_hi = NAN;
    g->gamma_held = -1;
}

const char *dl_compare_cause_name(dl_compare_cause c)
{
    switch (c) {
    case DL_COMPARE_CAUSE_NONE: return "consistent";
    case DL_COMPARE_CAUSE_GEOMETRY: return "geometry";
    case DL_COMPARE_CAUSE_NUMERICS: return "published numerics only";
    case DL_COMPARE_CAUSE_CONVERGED_ONLY: return "converged model only";
    case DL_COMPARE_CAUSE_DYNAMICS: return "dynamics";
    default: return "too little data";
    }
}

/* A radius off the centreline by more than a quarter (the reader's own
 * caution), or a radial spread (5 to 95 %) wider than twice the channel:
 * the track is not a droplet in this channel, or the centre, scale or
 * length unit is wrong. */
#define RADIUS_OFF 0.25
#define WIDTH_FACTOR 2.0
/* Velocities spread thirty times wider than the model allows at this
 * forcing and faster than half a metre a second: no forcing error does that
 * (between gamma/gamma_F 1.02 and 1.047 the model's spread changes by
 * ~20 x, and its droplets never pass ~20 cm/s); a length scale does.
 * Slower is not flagged: below the walking threshold a droplet only
 * bounces, which is dynamics. */
#define SCALE_FACTOR 30.0
#define SCALE_MIN_CM_S 50.0

static int geometry_wrong(const dl_compare_result *r, const dl_compare_geometry *g, char *t,
                          size_t ts)
{
    int bad = 0;
    if (g && isfinite(g->radius_median_mm) && g->channel_radius_mm > 0 &&
        fabs(g->radius_median_mm / g->channel_radius_mm - 1) > RADIUS_OFF) {
        dl_appendf(t, ts, " the track's median radius is %.4g mm where the channel's centreline "
                          "is at %.4g mm;",
                   g->radius_median_mm, g->channel_radius_mm);
        bad = 1;
    }
    if (g && isfinite(g->radius_p05_mm) && isfinite(g->radius_p95_mm) && g->channel_width_mm > 0 &&
        g->radius_p95_mm - g->radius_p05_mm > WIDTH_FACTOR * g->channel_width_mm) {
        dl_appendf(
            t, ts,
            " the track's radius spreads over %.4g mm (5 to 95 %%) in a channel %.4g mm wide;",
            g->radius_p95_mm - g->radius_p05_mm, g->channel_width_mm);
        bad = 1;
    }
    const dl_compare_stat *sd = &r->stat[DL_COMPARE_SD];
    if (isfinite(sd->obs) && sd->sim_hi > 0 && sd->obs > SCALE_FACTOR * sd->sim_hi &&
        sd->obs > SCALE_MIN_CM_S) {
        dl_appendf(t, ts,
                   " the track's velocity spread, %.4g cm/s, is %.0f times the model's (%.3g to "
                   "%.3g cm/s): a length scale or unit is wrong, or this is no droplet;",
                   sd->obs, sd->obs / sd->sim_median, sd->sim_lo, sd->sim_hi);
        bad = 1;
    }
    return bad;
}

static void too_short_note(const dl_compare_result *r, char *t, size_t ts)
{
    double need, secs = (double)r->obs.n_frames * r->obs.frame_dt_s;
    if (dl_compare_short(r, &need) && isfinite(need) && need > secs)
        dl_appendf(t, ts, " The recording (%.3g s) is short: film about %.0f s (%.0f s longer) "
                          "for the tests to have power.",
                   secs, 1.2 * need, 1.2 * need - secs);
}

dl_compare_cause dl_compare_conclude(const dl_compare_result *paper, const dl_compare_result *conv,
                                     const dl_compare_geometry *g, char *t, size_t ts)
{
    t[0] = '\0';
    char geo[768] = "";
    if (geometry_wrong(paper, g, geo, sizeof geo)) {
        size_t n = strlen(geo);
        if (n && geo[n - 1] == ';')
            geo[n - 1] = '\0';
        dl_appendf(t, ts, "Wrong geometry first:%s. Check the channel's centre, the length unit "
                          "and the scale (pixels per mm) before reading anything of the droplet's "
                          "motion: the statistics compare a track that is not in the model's "
                          "channel.",
                   geo);
        return DL_COMPARE_CAUSE_GEOMETRY;
    }
    dl_compare_verdict vp = paper->verdict, vc = conv ? conv->verdict : vp;
    double gm = paper->gamma_ratio;
    char band[160] = "";
    if (g && isfinite(g->gamma_lo) && isfinite(g->gamma_hi))
        snprintf(band, sizeof band, " (measured %.5g to %.5g%s)", g->gamma_lo, g->gamma_hi,
                 g->gamma_held == 0 ? ", the drive NOT held: the open-loop spread" : "");
    if (vp == DL_COMPARE_INCONSISTENT && vc == DL_COMPARE_INCONSISTENT) {
        const dl_compare_stat *sd = &paper->stat[DL_COMPARE_SD];
        dl_appendf(t, ts, "NOT consistent with the model at gamma/gamma_F = %.4g%s, in paper mode "
                          "or converged: the droplet's motion differs (see the statistics "
                          "rejected above)",
                   gm, band);
        if (sd->reject)
            dl_appendf(t, ts, "; it moves %s than the model at this forcing, as a %s forcing "
                              "than stated would make it",
                       sd->obs > sd->sim_median ? "faster" : "slower",
                       sd->obs > sd->sim_median ? "stronger" : "weaker");
        dl_appendf(t, ts, ".");
        too_short_note(paper, t, ts);
        return DL_COMPARE_CAUSE_DYNAMICS;
    }
    if (conv && vp != DL_COMPARE_INCONSISTENT && vc == DL_COMPARE_INCONSISTENT) {
        dl_appendf(t, ts, "Matches the published numerics, not the model's converged answer: the "
                          "track is consistent with paper mode (fixed steps dt = %g T_F) at "
                          "gamma/gamma_F = %.4g%s but not with the model's dt -> 0 limit. "
                          "The paper's own numbers, and a film of paper mode, do the same: this "
                          "says nothing against the forcing or the parameters.",
                   paper->dt_TF, gm, band);
        if (vp == DL_COMPARE_TOO_LITTLE)
            too_short_note(paper, t, ts);
        return DL_COMPARE_CAUSE_NUMERICS;
    }
    if (conv && vp == DL_COMPARE_INCONSISTENT && vc != DL_COMPARE_INCONSISTENT) {
        dl_appendf(t, ts, "Matches the model's converged answer (dt -> 0), not the published "
                          "numerics: consistent with the converged model at gamma/gamma_F = "
                          "%.4g%s, not with paper mode at dt = %g T_F, whose fixed steps move its "
                          "statistics.",
                   gm, band, paper->dt_TF);
        if (vc == DL_COMPARE_TOO_LITTLE)
            too_short_note(conv, t, ts);
        return DL_COMPARE_CAUSE_CONVERGED_ONLY;
    }
    if (vp == DL_COMPARE_TOO_LITTLE || vc == DL_COMPARE_TOO_LITTLE) {
        double need, secs = (double)paper->obs.n_frames * paper->obs.frame_dt_s;
        dl_compare_short(paper, &need);
        dl_appendf(t, ts, "Too little data to tell: nothing rejects, but %.3g s of this droplet "
                          "cannot pin the model down at gamma/gamma_F = %.4g%s.",
                   secs, gm, band);
        if (isfinite(need) && need > secs)
            dl_appendf(t, ts, " Film about %.0f s (%.0f s longer).", 1.2 * need,
                       1.2 * need - secs);
        return DL_COMPARE_CAUSE_TOO_LITTLE;
    }
    dl_appendf(t, ts, "Consistent with the model at gamma/gamma_F = %.4g%s%s: no statistic is "
                      "rejected by Holm's rule at %.3g.",
               gm, band, conv ? ", both in paper mode and converged" : "", paper->alpha);
    return DL_COMPARE_CAUSE_NONE;
}
