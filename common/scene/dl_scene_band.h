/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_SCENE_BAND_H
#define DROPLAB_DL_SCENE_BAND_H

/* The model over a measured band of gamma/gamma_F (dl_gamma_band.h),
 * through the one scene -> models path: the scene's models at the band's
 * gammas (dl_scene_models_at), its starts and ensemble configuration, so
 * the band is computed with the numerics of everything else the scene
 * runs (compare, live). */

#include "dl_gamma_band.h"
#include "dl_scene.h"

/* sc: checked (dl_scene_check), with velocity sampling; `boot` bootstrap
 * resamples of each interval; threads: OpenMP threads (0 = default). */
dl_status dl_scene_band(const dl_scene *sc, dl_gamma_band *b, long boot, int threads,
                        dl_err *err);

#endif
