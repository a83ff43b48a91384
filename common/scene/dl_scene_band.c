/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_scene_band.h"

#include <stdlib.h>

#include "dl_scene_run.h"

dl_status dl_scene_band(const dl_scene *sc, dl_gamma_band *b, long boot, int threads,
                        dl_err *err)
{
    double g[DL_BAND_SAMPLES];
    size_t n = dl_gamma_band_gammas(b, g);
    if (n == 0)
        return dl_fail(err, DL_EINVAL, "%s: no measured gamma/gamma_F: no band to run", b->path);
    if (sc->starts < 2)
        return dl_fail(err, DL_EINVAL, "%s: the band's model needs 2 starts or more (has %ld)",
                       sc->source, sc->starts);
    dl_scene s = *sc;
    s.outputs |= DL_OUT_VELOCITY | DL_OUT_DIFFUSION;
    if (!(s.velocity_rate_hz > 0))
        s.velocity_rate_hz = 30.0;
    dl_plan plan;
    dl_model m[DL_BAND_SAMPLES];
    dl_ens_config c;
    dl_status st = dl_plan_compile(&s, &plan, err);
    if (st == DL_OK)
        st = dl_scene_models_at(&s, &plan, g, n, m, err);
    if (st == DL_OK)
        st = dl_scene_ens_config(&s, &plan, &m[0], &c, err);
    if (st != DL_OK)
        return st;
    c.threads = threads;
    double *x0 = malloc((size_t)s.starts * sizeof *x0);
    if (!x0)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    dl_scene_starts(&s, x0);
    st = dl_gamma_band_model(b, m, n, &c, x0, (size_t)s.starts, boot, err);
    free(x0);
    return st;
}
