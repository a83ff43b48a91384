/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_SCENE_H
#define DROPLAB_DL_SCENE_H

/* Scenes: what a demo, an exercise or a sweep needs, stated in one INI file
 * (the lab file's parser and sections, plus [scene], [physics], [numerics],
 * [ensemble] and [outputs]):
 *
 *     [scene]
 *     name = erratic
 *     description = the paper's erratic regime
 *     [bath]
 *     gamma_ratio = 1.047
 *     [physics]
 *     law = paper
 *     [numerics]
 *     preset = paper
 *     [ensemble]
 *     starts = 300
 *     T_max = 80
 *     [outputs]
 *     statistics = velocity, diffusion, regimes
 *
 * Built-in scenes are compiled in (dl_scene_builtin()).  Every key is
 * checked, and so are contradictions (a ring with a non-integer wavelength
 * count, a histogram with no velocity sampling), with the line named. */

#include "dl_model.h"
#include "dl_params.h"

typedef enum dl_law_kind { DL_LAW_PAPER, DL_LAW_CLASSIC } dl_law_kind;
typedef enum dl_offset_kind { DL_OFFSET_VERTICAL, DL_OFFSET_NORMAL } dl_offset_kind;
typedef enum dl_geometry_kind { DL_GEOMETRY_LINE, DL_GEOMETRY_RING } dl_geometry_kind;
/* How an ensemble's starts are placed: x0_first + k x0_step (grid), or the
 * paper's own rules, exactly as it computes them: k/(N+1), k = 1..N
 * (histogram), k/N, k = 0..N-1 (diffusion). */
typedef enum dl_starts_kind { DL_STARTS_GRID, DL_STARTS_HISTOGRAM, DL_STARTS_DIFFUSION } dl_starts_kind;
typedef enum dl_preset_kind {
    DL_PRESET_NONE,  /* solver and tolerance as given */
    DL_PRESET_FAST,  /* certified, tolerance 1e-6 */
    DL_PRESET_PAPER, /* the author's fixed step and bisection */
    DL_PRESET_EXACT  /* certified, tolerance 1e-12 */
} dl_preset_kind;

/* Outputs, as a bit set. */
enum {
    DL_OUT_TRAJECTORIES = 1u << 0, /* x(t) paths (needs full paths) */
    DL_OUT_VELOCITY = 1u << 1,     /* velocity samples and their moments */
    DL_OUT_HISTOGRAM = 1u << 2,    /* velocity histogram and fit (needs velocity) */
    DL_OUT_DIFFUSION = 1u << 3,    /* d(t) and D (needs displacements) */
    DL_OUT_REGIMES = 1u << 4,      /* residence times and the regime */
    DL_OUT_SWEEP = 1u << 5,        /* D against gamma (needs a gamma range) */
    DL_OUT_IMPACTS = 1u << 6,      /* every impact (one trajectory) */
    DL_OUT_FIGURES = 1u << 7       /* PNG/SVG of the statistics asked for */
};

/* Where a scene file set the keys that contradictions are reported
 * against (0: not from the file: a default, the lab file or the command
 * line). */
typedef struct dl_scene_lines {
    int starts, x0_step, tol;
    int law, restitution, shadowing, drag, offset, geometry, ring, solver, preset, statistics,
        rate, sweep;
} dl_scene_lines;

typedef struct dl_scene {
    char name[64];
    char description[256];
    char source[256];        /* the file name, or "built-in" */
    dl_params params;        /* every physical and numerical parameter */
    /* [physics] */
    int wave;                /* 0: no Faraday wave (A* = 0 whatever gamma) */
    int law;                 /* dl_law_kind */
    double restitution_normal;     /* constant e_N; < 0: the Weber-number fits */
    double restitution_tangential; /* constant e_T; < 0: the fits */
    int shadowing;           /* dl_shadow_kind */
    int drag;                /* Stokes drag in flight */
    int radius_offset;       /* dl_offset_kind */
    int geometry;            /* dl_geometry_kind */
    double ring_wavelengths; /* N, for a ring: a whole number */
    /* [numerics] */
    int preset;              /* dl_preset_kind */
    char solver[16];
    /* [ensemble] */
    long starts;
    double T_max;            /* Faraday periods */
    int starts_rule;         /* dl_starts_kind */
    double x0_first, x0_step;/* grid: x0 = x0_first + k x0_step, k = 0..starts-1, wavelengths */
    unsigned long seed;
    double sweep_from, sweep_to, sweep_step; /* gamma/gamma_F range for DL_OUT_SWEEP */
    /* [outputs] */
    unsigned outputs;
    double velocity_rate_hz; /* velocity sampling, 0 = none */
    dl_scene_lines lines;    /* for the messages of dl_scene_check */
} dl_scene;

/* Defaults: the paper's physics, paper numerics, one start, no outputs. */
void dl_scene_default(dl_scene *sc);

dl_status dl_scene_load(const char *path, dl_scene *sc, dl_err *err);
dl_status dl_scene_load_string(const char *text, const char *name, dl_scene *sc, dl_err *err);

/* The same on top of given parameters (a lab file's) instead of the
 * defaults: the scene's own lab sections still override them.  From a file
 * when text is NULL, else from text (named `name`).  Not thread-safe. */
dl_status dl_scene_load_on(const dl_params *base, const char *path, const char *text,
                           const char *name, dl_scene *sc, dl_err *err);

/* ---- one scene from its layers ------------------------------------------
 * The one precedence every front end takes (docs/scenes.md), each layer
 * overriding the ones before it:
 *
 *     built-in scene (or the defaults) < scene file < lab file < command line
 *
 * dl_scene_open reads the first three: `builtin` is a built-in scene's name
 * or NULL (the defaults), `file` a scene file or NULL, `lab` a lab file or
 * NULL.  dl_scene_set then applies one command-line value, and
 * dl_scene_check checks the whole (every key and contradiction, as a scene
 * file's own checks do, with the file's lines where the file set the key).
 * Nothing is checked across keys before dl_scene_check: a scene file may
 * need the lab file's channel to be a whole ring. */
dl_status dl_scene_open(const char *builtin, const char *file, const char *lab, dl_scene *sc,
                        dl_err *err);

/* For an argument that is a built-in scene's name or a file (droplab run
 * NAME|FILE): the built-in's name when it names one and no file of that name
 * exists, else NULL (a file). */
const char *dl_scene_pick(const char *arg);

/* One key of the scene's key table ([physics], [numerics] solver and
 * preset, [ensemble], [outputs]) or of the parameter registry (every lab
 * section), as the text a file would hold.  `where` starts each message
 * (e.g. "--gamma: ").  Naming the solver or its tolerance drops a [numerics]
 * preset: the later layer wins.  Not thread-safe. */
dl_status dl_scene_set(dl_scene *sc, const char *section, const char *key, const char *value,
                       const char *where, dl_err *err);

/* The lab file on top of the scene (dl_lab_load's parser and messages). */
dl_status dl_scene_lab(dl_scene *sc, const char *lab, dl_err *err);

/* The cross-key checks and the preset's settings, once every layer is on. */
dl_status dl_scene_check(dl_scene *sc, dl_err *err);

/* The scene's gammas: its sweep when one is given, else gamma_ratio alone.
 * Returns the count (0 when out of memory); *out is malloc'ed. */
size_t dl_scene_gammas(const dl_scene *sc, double **out);

/* The built-in scenes: count, and the INI text and one-line summary of each. */
typedef struct dl_builtin_scene {
    const char *name;
    const char *summary;
    const char *text;
} dl_builtin_scene;

const dl_builtin_scene *dl_scene_builtins(size_t *count);
const dl_builtin_scene *dl_scene_builtin(const char *name);
/* The scene `droplab run` runs without an argument. */
#define DL_SCENE_DEFAULT "erratic"

const char *dl_scene_law_name(dl_law_kind k);
const char *dl_scene_preset_name(dl_preset_kind k);

#endif
