/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_PAPER_H
#define DROPLAB_DL_PAPER_H

/* The paper's numbers that are droplab's defaults, written once: the
 * parameter registry (dl_params.c), the built-in scenes (dl_scene.c, whose
 * text is built from these), the ensemble and convergence configurations
 * and every command's defaults and --help use them.  Plain literals, so that
 * DL_STR puts them into text (a scene, a help line) as written here. */

#define DL_PAPER_GAMMA_RATIO 1.047 /* gamma/gamma_F of the erratic regime */
#define DL_PAPER_STARTS 300        /* diffusion: x0 = k/300, k = 0..299 */
#define DL_PAPER_VEL_STARTS 299    /* velocity histogram: x0 = k/300, k = 1..299 */
#define DL_PAPER_T_MAX 80          /* length of each run, T_F */
#define DL_PAPER_SWEEP "1.000:1.047:0.001" /* the sweep of D against gamma/gamma_F */
#define DL_DEFAULT_BOOTSTRAP 1000  /* bootstrap resamples of the starts */
#define DL_DEFAULT_LEVEL 0.95      /* confidence level of the intervals */

/* A macro's value as a string literal: DL_STR(DL_PAPER_STARTS) is "300". */
#define DL_STR_(x) #x
#define DL_STR(x) DL_STR_(x)

#endif
