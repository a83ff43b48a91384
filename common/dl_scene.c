/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_scene.h"

#include "dl_ini.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

typedef struct named {
    const char *name;
    int value;
} named;

static const named law_names[] = {{"paper", DL_LAW_PAPER}, {"classic", DL_LAW_CLASSIC}, {0, 0}};
static const named shadow_names[] = {
    {"paper", DL_SHADOW_PAPER}, {"moving", DL_SHADOW_MOVING}, {"stick", DL_SHADOW_STICK}, {0, 0}};
static const named offset_names[] = {
    {"vertical", DL_OFFSET_VERTICAL}, {"normal", DL_OFFSET_NORMAL}, {0, 0}};
static const named geometry_names[] = {
    {"line", DL_GEOMETRY_LINE}, {"ring", DL_GEOMETRY_RING}, {0, 0}};
static const named preset_names[] = {{"none", DL_PRESET_NONE},   {"fast", DL_PRESET_FAST},
                                     {"paper", DL_PRESET_PAPER}, {"exact", DL_PRESET_EXACT},
                                     {0, 0}};
static const named onoff_names[] = {{"off", 0}, {"on", 1}, {"no", 0}, {"yes", 1}, {0, 0}};
static const named output_names[] = {
    {"trajectories", DL_OUT_TRAJECTORIES}, {"velocity", DL_OUT_VELOCITY},
    {"histogram", DL_OUT_HISTOGRAM},       {"diffusion", DL_OUT_DIFFUSION},
    {"regimes", DL_OUT_REGIMES},           {"sweep", DL_OUT_SWEEP},
    {"impacts", DL_OUT_IMPACTS},           {0, 0}};

static const char *name_of(const named *t, int v)
{
    for (; t->name; t++)
        if (t->value == v)
            return t->name;
    return "?";
}

const char *dl_scene_law_name(dl_law_kind k) { return name_of(law_names, (int)k); }
const char *dl_scene_shadow_name(dl_shadow_kind k) { return name_of(shadow_names, (int)k); }
const char *dl_scene_preset_name(dl_preset_kind k) { return name_of(preset_names, (int)k); }
const char *dl_scene_output_name(unsigned bit)
{
    return bit == DL_OUT_FIGURES ? "figures" : name_of(output_names, (int)bit);
}

void dl_scene_default(dl_scene *sc)
{
    memset(sc, 0, sizeof *sc);
    snprintf(sc->name, sizeof sc->name, "unnamed");
    dl_params_default(&sc->params);
    sc->wave = 1;
    sc->law = DL_LAW_PAPER;
    sc->restitution_normal = -1.0;
    sc->restitution_tangential = -1.0;
    sc->shadowing = DL_SHADOW_PAPER;
    sc->radius_offset = DL_OFFSET_VERTICAL;
    sc->geometry = DL_GEOMETRY_LINE;
    sc->ring_wavelengths = 0.0;
    sc->preset = DL_PRESET_NONE;
    snprintf(sc->solver, sizeof sc->solver, "paper");
    sc->starts = 1;
    sc->T_max = 80.0;
    sc->x0_first = 0.0;
    sc->x0_step = 0.0;
    sc->seed = 1;
    sc->velocity_rate_hz = 30.0;
}

/* ---- parsing ---------------------------------------------------------- */

/* Lines of the keys that contradictions are reported against. */
typedef struct scene_ctx {
    dl_scene sc;
    const char *file;
    int line;          /* line being parsed */
    int failed;
    dl_err err;
    int line_law, line_restitution, line_shadowing, line_drag, line_geometry, line_ring,
        line_solver, line_preset, line_statistics, line_rate, line_sweep;
} scene_ctx;

static int fail_at(scene_ctx *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Records the message for the line being parsed; returns 0 for inih. */
static int fail_at(scene_ctx *c, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    dl_fail(&c->err, DL_EINVAL, "%s:%d: %s", c->file, c->line, msg);
    c->failed = 1;
    return 0;
}

static int pick(scene_ctx *c, const named *t, const char *section, const char *key,
                const char *value, int *out)
{
    for (const named *n = t; n->name; n++)
        if (strcasecmp(n->name, value) == 0) {
            *out = n->value;
            return 1;
        }
    char allowed[160] = "";
    size_t used = 0;
    for (const named *n = t; n->name && used < sizeof allowed; n++)
        used += (size_t)snprintf(allowed + used, sizeof allowed - used, "%s%s",
                                 n == t ? "" : ", ", n->name);
    char where[96];
    snprintf(where, sizeof where, "[%s] %s", section, key);
    return fail_at(c, "%s = '%s': allowed %s", where, value, allowed);
}

static int number(scene_ctx *c, const char *section, const char *key, const char *value,
                  double lo, double hi, double *out)
{
    double v;
    char where[96], range[96];
    snprintf(where, sizeof where, "[%s] %s", section, key);
    snprintf(range, sizeof range, "%g to %g", lo, hi);
    if (dl_parse_double(value, &v) != DL_OK)
        return fail_at(c, "%s = '%s' is not a number (allowed %s)", where, value, range);
    if (v < lo || v > hi)
        return fail_at(c, "%s = %s is out of range: allowed %s", where, value, range);
    *out = v;
    return 1;
}

static int parse_outputs(scene_ctx *c, const char *value)
{
    char buf[256];
    snprintf(buf, sizeof buf, "%s", value);
    c->sc.outputs &= DL_OUT_FIGURES;
    for (char *save = NULL, *tok = strtok_r(buf, ", \t", &save); tok;
         tok = strtok_r(NULL, ", \t", &save)) {
        int bit;
        if (!pick(c, output_names, "outputs", "statistics", tok, &bit))
            return 0;
        c->sc.outputs |= (unsigned)bit;
    }
    return 1;
}

static int parse_sweep(scene_ctx *c, const char *value)
{
    double a, b, s;
    char tail;
    if (sscanf(value, "%lf:%lf:%lf%c", &a, &b, &s, &tail) != 3 || !(s > 0.0) || b < a ||
        a < 0.0 || b > 2.0)
        return fail_at(c, "[ensemble] sweep = '%s': expected FROM:TO:STEP with 0 <= FROM <= TO "
                          "<= 2 and STEP > 0 (e.g. 1.000:1.047:0.001)", value);
    c->sc.sweep_from = a;
    c->sc.sweep_to = b;
    c->sc.sweep_step = s;
    return 1;
}

static int on_key(void *user, int line, int indented, const char *section, const char *key,
                  const char *value)
{
    scene_ctx *c = user;
    dl_scene *sc = &c->sc;
    if (c->failed)
        return 0;
    c->line = line;
    if (indented)
        return fail_at(c, "the line is indented, so INI reads it as a continuation of [%s] %s: "
                          "remove the indentation",
                       section, key);
    double v;
    int k;
    if (section[0] == '\0')
        return fail_at(c, "key '%s' is outside any [section]", key);
    if (strcmp(section, "scene") == 0) {
        if (strcmp(key, "name") == 0)
            snprintf(sc->name, sizeof sc->name, "%s", value);
        else if (strcmp(key, "description") == 0)
            snprintf(sc->description, sizeof sc->description, "%s", value);
        else
            return fail_at(c, "unknown key '%s' in [scene] (allowed: name, description)", key);
        return 1;
    }
    if (strcmp(section, "physics") == 0) {
        if (strcmp(key, "wave") == 0)
            return pick(c, onoff_names, section, key, value, &sc->wave);
        if (strcmp(key, "law") == 0) {
            c->line_law = c->line;
            if (!pick(c, law_names, section, key, value, &k))
                return 0;
            sc->law = (dl_law_kind)k;
            return 1;
        }
        if (strcmp(key, "restitution_normal") == 0 || strcmp(key, "restitution_tangential") == 0) {
            c->line_restitution = c->line;
            if (!number(c, section, key, value, 0.0, 1.0, &v))
                return 0;
            *(key[12] == 'n' ? &sc->restitution_normal : &sc->restitution_tangential) = v;
            return 1;
        }
        if (strcmp(key, "shadowing") == 0) {
            c->line_shadowing = c->line;
            if (!pick(c, shadow_names, section, key, value, &k))
                return 0;
            sc->shadowing = (dl_shadow_kind)k;
            return 1;
        }
        if (strcmp(key, "drag") == 0) {
            c->line_drag = c->line;
            return pick(c, onoff_names, section, key, value, &sc->drag);
        }
        if (strcmp(key, "radius_offset") == 0) {
            if (!pick(c, offset_names, section, key, value, &k))
                return 0;
            sc->radius_offset = (dl_offset_kind)k;
            return 1;
        }
        if (strcmp(key, "geometry") == 0) {
            c->line_geometry = c->line;
            if (!pick(c, geometry_names, section, key, value, &k))
                return 0;
            sc->geometry = (dl_geometry_kind)k;
            return 1;
        }
        if (strcmp(key, "ring_wavelengths") == 0) {
            c->line_ring = c->line;
            return number(c, section, key, value, 1.0, 1e5, &sc->ring_wavelengths);
        }
        return fail_at(c, "unknown key '%s' in [physics] (allowed: wave, law, restitution_normal, "
                          "restitution_tangential, shadowing, drag, radius_offset, geometry, "
                          "ring_wavelengths)", key);
    }
    if (strcmp(section, "numerics") == 0 && strcmp(key, "preset") == 0) {
        c->line_preset = c->line;
        if (!pick(c, preset_names, section, key, value, &k))
            return 0;
        sc->preset = (dl_preset_kind)k;
        return 1;
    }
    if (strcmp(section, "numerics") == 0 && strcmp(key, "solver") == 0) {
        c->line_solver = c->line;
        snprintf(sc->solver, sizeof sc->solver, "%s", value);
        return 1;
    }
    if (strcmp(section, "ensemble") == 0) {
        if (strcmp(key, "starts") == 0) {
            if (!number(c, section, key, value, 1.0, 1e6, &v))
                return 0;
            if (v != floor(v))
                return fail_at(c, "[ensemble] starts = %s must be a whole number", value);
            sc->starts = (long)v;
            return 1;
        }
        if (strcmp(key, "T_max") == 0)
            return number(c, section, key, value, 1e-6, 1e9, &sc->T_max);
        if (strcmp(key, "x0_first") == 0)
            return number(c, section, key, value, -1e6, 1e6, &sc->x0_first);
        if (strcmp(key, "x0_step") == 0)
            return number(c, section, key, value, -1e3, 1e3, &sc->x0_step);
        if (strcmp(key, "seed") == 0) {
            if (!number(c, section, key, value, 0.0, 4294967295.0, &v))
                return 0;
            sc->seed = (unsigned long)v;
            return 1;
        }
        if (strcmp(key, "sweep") == 0) {
            c->line_sweep = c->line;
            return parse_sweep(c, value);
        }
        return fail_at(c, "unknown key '%s' in [ensemble] (allowed: starts, T_max, x0_first, "
                          "x0_step, seed, sweep)", key);
    }
    if (strcmp(section, "outputs") == 0) {
        if (strcmp(key, "statistics") == 0) {
            c->line_statistics = c->line;
            return parse_outputs(c, value);
        }
        if (strcmp(key, "figures") == 0) {
            if (!pick(c, onoff_names, section, key, value, &k))
                return 0;
            sc->outputs = k ? (sc->outputs | DL_OUT_FIGURES) : (sc->outputs & ~DL_OUT_FIGURES);
            return 1;
        }
        if (strcmp(key, "velocity_rate_hz") == 0) {
            c->line_rate = c->line;
            return number(c, section, key, value, 0.0, 1e4, &sc->velocity_rate_hz);
        }
        return fail_at(c, "unknown key '%s' in [outputs] (allowed: statistics, figures, "
                          "velocity_rate_hz)", key);
    }
    /* Every other section is a lab-file section: the same registry. */
    char where[300];
    snprintf(where, sizeof where, "%s:%d: ", c->file, c->line);
    if (dl_params_set(&sc->params, section, key, value, where, &c->err) != DL_OK) {
        c->failed = 1;
        return 0;
    }
    return 1;
}

static dl_status contradiction(scene_ctx *c, int line, const char *msg)
{
    if (line > 0)
        return dl_fail(&c->err, DL_EINVAL, "%s:%d: %s", c->file, line, msg);
    return dl_fail(&c->err, DL_EINVAL, "%s: %s", c->file, msg);
}

/* Cross-key checks once the whole file is read. */
static dl_status check_scene(scene_ctx *c)
{
    dl_scene *sc = &c->sc;
    char msg[512];
    if (sc->geometry == DL_GEOMETRY_RING) {
        double N = sc->ring_wavelengths;
        if (N == 0.0) {
            N = 2.0 * M_PI * sc->params.channel_radius_mm / sc->params.wavelength_mm;
            if (fabs(N - nearbyint(N)) > 1e-9) {
                double Nr = fmax(1.0, nearbyint(N));
                snprintf(msg, sizeof msg,
                         "geometry = ring: the channel (radius %g mm) holds %.4f wavelengths of "
                         "%g mm, not a whole number; set [physics] ring_wavelengths = %.0f "
                         "(wavelength %.4f mm) or adjust [channel] channel_radius_mm to %.4f mm",
                         sc->params.channel_radius_mm, N, sc->params.wavelength_mm, Nr,
                         2.0 * M_PI * sc->params.channel_radius_mm / Nr,
                         Nr * sc->params.wavelength_mm / (2.0 * M_PI));
                return contradiction(c, c->line_geometry, msg);
            }
            sc->ring_wavelengths = nearbyint(N);
        } else if (N != floor(N)) {
            snprintf(msg, sizeof msg,
                     "[physics] ring_wavelengths = %g: a ring must hold a whole number of "
                     "wavelengths",
                     N);
            return contradiction(c, c->line_ring, msg);
        } else {
            /* The ring is the printed channel: N wavelengths must go round
             * its centreline (to 0.01 mm, a tenth of a print layer). */
            double circ = 2.0 * M_PI * sc->params.channel_radius_mm;
            if (fabs(N * sc->params.wavelength_mm - circ) > 0.01) {
                snprintf(msg, sizeof msg,
                         "[physics] ring_wavelengths = %g of wavelength_mm = %g make %.3f mm, "
                         "but the channel centreline (radius %g mm) is %.3f mm: set [bath] "
                         "wavelength_mm = %.7f or [channel] channel_radius_mm = %.4f",
                         N, sc->params.wavelength_mm, N * sc->params.wavelength_mm,
                         sc->params.channel_radius_mm, circ, circ / N,
                         N * sc->params.wavelength_mm / (2.0 * M_PI));
                return contradiction(c, c->line_ring, msg);
            }
        }
    } else if (sc->ring_wavelengths != 0.0) {
        return contradiction(c, c->line_ring,
                             "[physics] ring_wavelengths needs geometry = ring");
    }
    if ((sc->restitution_normal >= 0.0 || sc->restitution_tangential >= 0.0) &&
        sc->law != DL_LAW_CLASSIC)
        return contradiction(c, c->line_restitution,
                             "[physics] constant restitution coefficients need law = classic "
                             "(the paper law uses the Weber-number fits)");
    if ((sc->restitution_normal >= 0.0) != (sc->restitution_tangential >= 0.0))
        return contradiction(c, c->line_restitution,
                             "[physics] give both restitution_normal and restitution_tangential, "
                             "or neither");
    if (sc->drag && !(sc->params.air_viscosity_kg_mm_s > 0.0))
        return contradiction(c, c->line_drag,
                             "[physics] drag = on needs [air] air_viscosity_kg_mm_s > 0");
    switch (sc->preset) {
    case DL_PRESET_PAPER:
    case DL_PRESET_FAST:
    case DL_PRESET_EXACT: {
        const char *want = sc->preset == DL_PRESET_PAPER ? "paper" : "certified";
        if (c->line_solver && strcmp(sc->solver, want) != 0) {
            snprintf(msg, sizeof msg,
                     "[numerics] solver = %s contradicts preset = %s (which means solver = %s)",
                     sc->solver, dl_scene_preset_name(sc->preset), want);
            return contradiction(c, c->line_solver, msg);
        }
        snprintf(sc->solver, sizeof sc->solver, "%s", want);
        if (sc->preset != DL_PRESET_PAPER)
            sc->params.solver_tolerance = sc->preset == DL_PRESET_FAST ? 1e-6 : 1e-12;
        break;
    }
    case DL_PRESET_NONE: break;
    }
    if (strcmp(sc->solver, "paper") != 0 && strcmp(sc->solver, "certified") != 0) {
        snprintf(msg, sizeof msg, "[numerics] solver = '%s': allowed paper, certified", sc->solver);
        return contradiction(c, c->line_solver, msg);
    }
    if (sc->shadowing == DL_SHADOW_STICK && strcmp(sc->solver, "certified") != 0)
        return contradiction(c, c->line_shadowing,
                             "[physics] shadowing = stick (analytic sticking) needs the certified "
                             "solver: set [numerics] preset = exact or fast");
    if ((sc->outputs & (DL_OUT_HISTOGRAM | DL_OUT_VELOCITY)) && !(sc->velocity_rate_hz > 0.0))
        return contradiction(c, c->line_rate ? c->line_rate : c->line_statistics,
                             "[outputs] a velocity histogram or velocity statistics need "
                             "velocity sampling: velocity_rate_hz must be > 0");
    if ((sc->outputs & DL_OUT_SWEEP) && !(sc->sweep_step > 0.0))
        return contradiction(c, c->line_statistics,
                             "[outputs] statistics = sweep needs [ensemble] sweep = FROM:TO:STEP");
    if (!(sc->outputs & DL_OUT_SWEEP) && sc->sweep_step > 0.0)
        return contradiction(c, c->line_sweep,
                             "[ensemble] sweep is given but [outputs] statistics has no sweep");
    if ((sc->outputs & DL_OUT_DIFFUSION) && sc->starts < 2)
        return contradiction(c, c->line_statistics,
                             "[outputs] diffusion needs an ensemble: [ensemble] starts >= 2");
    if ((sc->outputs & DL_OUT_IMPACTS) && sc->starts != 1)
        return contradiction(c, c->line_statistics,
                             "[outputs] impacts lists one trajectory: [ensemble] starts = 1");
    if (!sc->wave)
        sc->params.wave_coupling_mm = 0.0; /* no Faraday wave whatever the forcing */
    dl_err verr;
    if (dl_params_validate(&sc->params, &verr) != DL_OK)
        return dl_fail(&c->err, DL_EINVAL, "%s: %s", c->file, verr.msg);
    return DL_OK;
}

static dl_status finish(scene_ctx *c, int rc, dl_scene *out, dl_err *err)
{
    dl_status s;
    if (rc == -1)
        s = dl_fail(&c->err, DL_EIO, "%s: cannot open the scene file", c->file);
    else if (rc == -2)
        s = dl_fail(&c->err, DL_ENOMEM, "%s: out of memory", c->file);
    else if (rc > 0 && !c->failed)
        s = dl_fail(&c->err, DL_EINVAL,
                    "%s:%d: not an INI line (expected '[section]' or 'key = value')", c->file, rc);
    else if (rc > 0)
        s = DL_EINVAL;
    else
        s = check_scene(c);
    if (s != DL_OK) {
        if (err)
            *err = c->err;
        return s;
    }
    *out = c->sc;
    return DL_OK;
}

static void ctx_init(scene_ctx *c, const char *file)
{
    memset(c, 0, sizeof *c);
    dl_scene_default(&c->sc);
    c->file = file;
    snprintf(c->sc.source, sizeof c->sc.source, "%s", file);
}

dl_status dl_scene_load(const char *path, dl_scene *sc, dl_err *err)
{
    scene_ctx *c = malloc(sizeof *c);
    if (!c)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    ctx_init(c, path);
    int rc = dl_ini_parse_file(path, on_key, c);
    dl_status s = finish(c, rc, sc, err);
    free(c);
    return s;
}

dl_status dl_scene_load_string(const char *text, const char *name, dl_scene *sc, dl_err *err)
{
    scene_ctx *c = malloc(sizeof *c);
    if (!c)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    ctx_init(c, name);
    int rc = dl_ini_parse_string(text, on_key, c);
    dl_status s = finish(c, rc, sc, err);
    free(c);
    return s;
}

/* ---- built-in scenes -------------------------------------------------- */

static const dl_builtin_scene builtins[] = {
    {"erratic", "the paper's erratic regime, gamma/gamma_F = 1.047: Gaussian velocities, diffusion",
     "[scene]\nname = erratic\ndescription = erratic motion at gamma/gamma_F = 1.047 (paper mode)\n"
     "[bath]\ngamma_ratio = 1.047\n[numerics]\npreset = paper\n"
     "[ensemble]\nstarts = 300\nx0_step = 0.0033333333333333335\nT_max = 80\n"
     "[outputs]\nstatistics = velocity, histogram, diffusion, regimes\nfigures = yes\n"},
    {"confinement", "transient confinement, gamma/gamma_F = 1.005: lingering near sites, jumps",
     "[scene]\nname = confinement\ndescription = transient confinement at gamma/gamma_F = 1.005\n"
     "[bath]\ngamma_ratio = 1.005\n[numerics]\npreset = paper\n"
     "[ensemble]\nstarts = 30\nx0_step = 0.0333333333333333333\nT_max = 400\n"
     "[outputs]\nstatistics = trajectories, regimes\nfigures = yes\n"},
    {"histogram", "the paper's velocity histogram: 299 starts x0 = k/300, T = 80",
     "[scene]\nname = histogram\ndescription = velocity histogram with its normal fit\n"
     "[bath]\ngamma_ratio = 1.047\n[numerics]\npreset = paper\n"
     "[ensemble]\nstarts = 299\nx0_first = 0.0033333333333333335\n"
     "x0_step = 0.0033333333333333335\nT_max = 80\n"
     "[outputs]\nstatistics = velocity, histogram\nvelocity_rate_hz = 30\nfigures = yes\n"},
    {"diffusion", "the paper's diffusion run: 300 starts x0 = k/300, d(t) and D",
     "[scene]\nname = diffusion\ndescription = d(t) and D from 300 starts\n"
     "[bath]\ngamma_ratio = 1.047\n[numerics]\npreset = paper\n"
     "[ensemble]\nstarts = 300\nx0_step = 0.0033333333333333335\nT_max = 80\n"
     "[outputs]\nstatistics = diffusion\nfigures = yes\n"},
    {"sweep", "the paper's sweep: D against gamma/gamma_F = 1.000 ... 1.047 (48 values)",
     "[scene]\nname = sweep\ndescription = D against forcing, 48 values x 300 starts\n"
     "[numerics]\npreset = paper\n"
     "[ensemble]\nstarts = 300\nx0_step = 0.0033333333333333335\nT_max = 80\n"
     "sweep = 1.000:1.047:0.001\n[outputs]\nstatistics = sweep\nfigures = yes\n"},
    {"bouncing-ball", "first lesson: a flat bath (no wave), a ball bouncing with constant restitution",
     "[scene]\nname = bouncing-ball\ndescription = flat bath below threshold, classic law, "
     "constant restitution\n[bath]\ngamma_ratio = 0.9\n"
     "[physics]\nwave = off\nlaw = classic\nrestitution_normal = 0.8\n"
     "restitution_tangential = 1\n[numerics]\npreset = exact\n"
     "[ensemble]\nstarts = 1\nx0_first = 0.25\nT_max = 40\n"
     "[outputs]\nstatistics = impacts, trajectories\nfigures = yes\n"},
    {"ring", "the paper's channel as a ring of 88 wavelengths (lambda = 4.7338 mm)",
     "[scene]\nname = ring\ndescription = the annular channel of radius 66.3 mm as a periodic "
     "ring\n[bath]\ngamma_ratio = 1.047\nwavelength_mm = 4.7338089"
     "\n[physics]\ngeometry = ring\nring_wavelengths = 88\n[numerics]\npreset = paper\n"
     "[ensemble]\nstarts = 300\nx0_step = 0.0033333333333333335\nT_max = 80\n"
     "[outputs]\nstatistics = velocity, diffusion, regimes\nfigures = yes\n"},
};

const dl_builtin_scene *dl_scene_builtins(size_t *count)
{
    *count = sizeof builtins / sizeof builtins[0];
    return builtins;
}

const dl_builtin_scene *dl_scene_builtin(const char *name)
{
    for (size_t i = 0; i < sizeof builtins / sizeof builtins[0]; i++)
        if (strcmp(builtins[i].name, name) == 0)
            return &builtins[i];
    return NULL;
}
