/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_scene.h"
#include "dl_sim.h"

#include "dl_hardware.h"
#include "dl_ini.h"
#include "dl_lab.h"
#include "dl_params.h"

#include <math.h>
#include <stddef.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

typedef struct named {
    const char *name;
    int value;
} named;

static const named law_names[] = {{"paper", DL_LAW_PAPER}, {"classic", DL_LAW_CLASSIC}, {0, 0}};
static const named offset_names[] = {
    {"vertical", DL_OFFSET_VERTICAL}, {"normal", DL_OFFSET_NORMAL}, {0, 0}};
static const named geometry_names[] = {
    {"line", DL_GEOMETRY_LINE}, {"ring", DL_GEOMETRY_RING}, {0, 0}};
static const named preset_names[] = {{"none", DL_PRESET_NONE},   {"fast", DL_PRESET_FAST},
                                     {"paper", DL_PRESET_PAPER}, {"exact", DL_PRESET_EXACT},
                                     {0, 0}};
static const named starts_names[] = {{"grid", DL_STARTS_GRID},
                                      {"histogram", DL_STARTS_HISTOGRAM},
                                      {"diffusion", DL_STARTS_DIFFUSION},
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
const char *dl_scene_preset_name(dl_preset_kind k) { return name_of(preset_names, (int)k); }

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
    sc->T_max = DL_PAPER_T_MAX;
    sc->x0_first = 0.0;
    sc->x0_step = 0.0;
    sc->seed = 1;
    sc->velocity_rate_hz = 30.0;
}

/* ---- parsing ---------------------------------------------------------- */

/* One layer being applied: a file's lines, or one command-line value. */
typedef struct scene_ctx {
    dl_scene sc;
    const char *file;
    const char *where; /* the message prefix of a value not from a file (line 0) */
    int line;          /* line being parsed; 0 for a value not from a file */
    int failed;
    int unchecked;     /* dl_scene_open: the checks wait for the last layer */
    dl_err err;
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
    if (c->line > 0)
        dl_fail(&c->err, DL_EINVAL, "%s:%d: %s", c->file, c->line, msg);
    else
        dl_fail(&c->err, DL_EINVAL, "%s%s", c->where ? c->where : "", msg);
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
        return fail_at(c, "%s = '%s' %s (allowed %s)", where, value, dl_number_problem(value),
                       range);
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
    const dl_field *g = dl_field_find("bath", "gamma_ratio");
    double v[3];
    char buf[128];
    int ok = strlen(value) < sizeof buf;
    if (ok) {
        /* each part a number of its own (the C locale, finite, no trailing text) */
        strcpy(buf, value);
        char *part = buf;
        for (int i = 0; i < 3 && ok; i++) {
            char *colon = strchr(part, ':');
            if ((i < 2) != (colon != NULL)) {
                ok = 0;
                break;
            }
            if (colon)
                *colon = '\0';
            ok = dl_parse_double(part, &v[i]) == DL_OK;
            part = colon ? colon + 1 : part;
        }
    }
    const double a = v[0], b = v[1], s = v[2];
    if (ok && b < a)
        return fail_at(c, "%s'%s': the range is empty (TO %g below FROM %g); expected "
                          "FROM:TO:STEP, e.g. " DL_PAPER_SWEEP,
                       c->line > 0 ? "[ensemble] sweep = " : "", value, b, a);
    if (!ok || a < g->min || b > g->max || dl_gamma_count(a, b, s) == 0)
        return fail_at(c, "%s'%s': expected FROM:TO:STEP with %g <= FROM <= TO "
                          "<= %g, STEP > 0 and at most %d values (e.g. " DL_PAPER_SWEEP ")",
                       c->line > 0 ? "[ensemble] sweep = " : "", value, g->min, g->max,
                       DL_GAMMA_MAX_VALUES);
    c->sc.sweep_from = a;
    c->sc.sweep_to = b;
    c->sc.sweep_step = s;
    return 1;
}

/* The scene's own keys: one table drives parsing, messages and the list of
 * allowed keys. */
typedef enum key_kind {
    K_TEXT,    /* char[] of `size` */
    K_ENUM,    /* int, one of `names` */
    K_NUMBER,  /* double in [lo, hi] */
    K_LONG,    /* long, a whole number in [lo, hi] */
    K_ULONG,   /* unsigned long, a whole number in [lo, hi] */
    K_OUTPUTS, /* the statistics list */
    K_FIGURES, /* yes/no, the DL_OUT_FIGURES bit */
    K_SWEEP,   /* FROM:TO:STEP */
    K_SHADOW   /* int, a dl_shadow_kind by the model's own names (dl_shadow_name) */
} key_kind;

#define NO_LINE ((size_t)-1)
#define AT(field) offsetof(dl_scene, field)
#define LINE(field) offsetof(dl_scene, lines.field)

typedef struct scene_key {
    const char *section;
    const char *key;
    key_kind kind;
    size_t offset;        /* into dl_scene */
    const named *names;   /* K_ENUM */
    double lo, hi;        /* K_NUMBER, K_LONG, K_ULONG */
    size_t size;          /* K_TEXT */
    size_t line;          /* into dl_scene: where contradictions point, or NO_LINE */
} scene_key;

static const scene_key scene_keys[] = {
    {"scene", "name", K_TEXT, AT(name), NULL, 0, 0, sizeof(((dl_scene *)0)->name), NO_LINE},
    {"scene", "description", K_TEXT, AT(description), NULL, 0, 0,
     sizeof(((dl_scene *)0)->description), NO_LINE},
    {"physics", "wave", K_ENUM, AT(wave), onoff_names, 0, 0, 0, NO_LINE},
    {"physics", "law", K_ENUM, AT(law), law_names, 0, 0, 0, LINE(law)},
    {"physics", "restitution_normal", K_NUMBER, AT(restitution_normal), NULL, 0.0, 1.0, 0,
     LINE(restitution)},
    {"physics", "restitution_tangential", K_NUMBER, AT(restitution_tangential), NULL, 0.0, 1.0,
     0, LINE(restitution)},
    {"physics", "shadowing", K_SHADOW, AT(shadowing), NULL, 0, 0, 0, LINE(shadowing)},
    {"physics", "drag", K_ENUM, AT(drag), onoff_names, 0, 0, 0, LINE(drag)},
    {"physics", "radius_offset", K_ENUM, AT(radius_offset), offset_names, 0, 0, 0,
     LINE(offset)},
    {"physics", "geometry", K_ENUM, AT(geometry), geometry_names, 0, 0, 0, LINE(geometry)},
    {"physics", "ring_wavelengths", K_NUMBER, AT(ring_wavelengths), NULL, 1.0, 1e5, 0,
     LINE(ring)},
    {"numerics", "preset", K_ENUM, AT(preset), preset_names, 0, 0, 0, LINE(preset)},
    {"numerics", "solver", K_TEXT, AT(solver), NULL, 0, 0, sizeof(((dl_scene *)0)->solver),
     LINE(solver)},
    {"ensemble", "starts", K_LONG, AT(starts), NULL, 1.0, 1e6, 0, LINE(starts)},
    {"ensemble", "T_max", K_NUMBER, AT(T_max), NULL, 1e-6, 1e9, 0, NO_LINE},
    {"ensemble", "starts_rule", K_ENUM, AT(starts_rule), starts_names, 0, 0, 0, NO_LINE},
    {"ensemble", "x0_first", K_NUMBER, AT(x0_first), NULL, -1e6, 1e6, 0, NO_LINE},
    {"ensemble", "x0_step", K_NUMBER, AT(x0_step), NULL, -1e3, 1e3, 0, LINE(x0_step)},
    {"ensemble", "seed", K_ULONG, AT(seed), NULL, 0.0, 4294967295.0, 0, NO_LINE},
    {"ensemble", "sweep", K_SWEEP, 0, NULL, 0, 0, 0, LINE(sweep)},
    {"outputs", "statistics", K_OUTPUTS, 0, NULL, 0, 0, 0, LINE(statistics)},
    {"outputs", "figures", K_FIGURES, 0, onoff_names, 0, 0, 0, NO_LINE},
    {"outputs", "velocity_rate_hz", K_NUMBER, AT(velocity_rate_hz), NULL, 0.0, 1e4, 0,
     LINE(rate)},
};

/* Sections wholly the scene's: an unknown key there is an error here, not
 * a lab-file key ([numerics] is shared with the lab file). */
static int scene_section(const char *section)
{
    return strcmp(section, "scene") == 0 || strcmp(section, "physics") == 0 ||
           strcmp(section, "ensemble") == 0 || strcmp(section, "outputs") == 0;
}

static int set_key(scene_ctx *c, const scene_key *k, const char *value)
{
    char *base = (char *)&c->sc + k->offset;
    double v;
    int e;
    if (k->line != NO_LINE)
        *(int *)(void *)((char *)&c->sc + k->line) = c->line;
    switch (k->kind) {
    case K_TEXT:
        snprintf(base, k->size, "%s", value);
        return 1;
    case K_ENUM:
        if (!pick(c, k->names, k->section, k->key, value, &e))
            return 0;
        memcpy(base, &e, sizeof e);
        return 1;
    case K_NUMBER:
        return number(c, k->section, k->key, value, k->lo, k->hi, (double *)(void *)base);
    case K_LONG:
    case K_ULONG:
        if (!number(c, k->section, k->key, value, k->lo, k->hi, &v))
            return 0;
        if (v != floor(v))
            return fail_at(c, "[%s] %s = %s must be a whole number", k->section, k->key, value);
        if (k->kind == K_LONG)
            *(long *)(void *)base = (long)v;
        else
            *(unsigned long *)(void *)base = (unsigned long)v;
        return 1;
    case K_OUTPUTS:
        return parse_outputs(c, value);
    case K_FIGURES:
        if (!pick(c, k->names, k->section, k->key, value, &e))
            return 0;
        c->sc.outputs = e ? (c->sc.outputs | DL_OUT_FIGURES) : (c->sc.outputs & ~DL_OUT_FIGURES);
        return 1;
    case K_SWEEP:
        return parse_sweep(c, value);
    case K_SHADOW: {
        /* the model's table of names, so that no second one can drift */
        const named kinds[] = {{dl_shadow_name(DL_SHADOW_PAPER), DL_SHADOW_PAPER},
                               {dl_shadow_name(DL_SHADOW_MOVING), DL_SHADOW_MOVING},
                               {dl_shadow_name(DL_SHADOW_STICK), DL_SHADOW_STICK},
                               {0, 0}};
        if (!pick(c, kinds, k->section, k->key, value, &e))
            return 0;
        memcpy(base, &e, sizeof e);
        return 1;
    }
    }
    return 0;
}

/* One key of any layer: the scene's table, else the parameter registry.
 * Returns 1 when set, 0 (c->err filled) when refused. */
static int apply_key(scene_ctx *c, const char *section, const char *key, const char *value)
{
    for (size_t i = 0; i < sizeof scene_keys / sizeof scene_keys[0]; i++)
        if (strcmp(scene_keys[i].section, section) == 0 && strcmp(scene_keys[i].key, key) == 0)
            return set_key(c, &scene_keys[i], value);
    if (scene_section(section)) {
        char allowed[400] = "";
        size_t used = 0;
        for (size_t i = 0; i < sizeof scene_keys / sizeof scene_keys[0] && used < sizeof allowed;
             i++)
            if (strcmp(scene_keys[i].section, section) == 0)
                used += (size_t)snprintf(allowed + used, sizeof allowed - used, "%s%s",
                                         used ? ", " : "", scene_keys[i].key);
        return fail_at(c, "unknown key '%s' in [%s] (allowed: %s)", key, section, allowed);
    }
    /* Every other section is a lab-file section: the same registry. */
    if (strcmp(section, "numerics") == 0 && strcmp(key, "solver_tolerance") == 0)
        c->sc.lines.tol = c->line;
    char where[300];
    if (c->line > 0)
        snprintf(where, sizeof where, "%s:%d: ", c->file, c->line);
    else
        snprintf(where, sizeof where, "%s", c->where ? c->where : "");
    if (dl_params_set(&c->sc.params, section, key, value, where, &c->err) != DL_OK) {
        c->failed = 1;
        return 0;
    }
    return 1;
}

static int on_key(void *user, int line, int indented, const char *section, const char *key,
                  const char *value)
{
    scene_ctx *c = user;
    if (c->failed)
        return 0;
    c->line = line;
    if (indented)
        return fail_at(c, "the line is indented, so INI reads it as a continuation of [%s] %s: "
                          "remove the indentation",
                       section, key);
    if (section[0] == '\0')
        return fail_at(c, "key '%s' is outside any [section]", key);
    return apply_key(c, section, key, value);
}

static dl_status contradiction(scene_ctx *c, int line, const char *msg)
{
    if (line > 0)
        return dl_fail(&c->err, DL_EINVAL, "%s:%d: %s", c->file, line, msg);
    return dl_fail(&c->err, DL_EINVAL, "%s: %s", c->file, msg);
}

/* A [numerics] preset's solver and tolerance, checked against the same
 * file's own solver and tolerance lines.  Applied by the layer that sets it,
 * so that a later layer (the lab file's tolerance, --solver) overrides it;
 * idempotent. */
static dl_status apply_preset(scene_ctx *c)
{
    dl_scene *sc = &c->sc;
    const dl_scene_lines *L = &sc->lines;
    char msg[512];
    if (L->tol && (sc->preset == DL_PRESET_FAST || sc->preset == DL_PRESET_EXACT) &&
        sc->params.solver_tolerance != (sc->preset == DL_PRESET_FAST ? 1e-6 : DL_CONVERGED_TOL)) {
        snprintf(msg, sizeof msg,
                 "[numerics] solver_tolerance = %g contradicts preset = %s (which means %g); "
                 "drop one of them",
                 sc->params.solver_tolerance, dl_scene_preset_name((dl_preset_kind)sc->preset),
                 sc->preset == DL_PRESET_FAST ? 1e-6 : DL_CONVERGED_TOL);
        return contradiction(c, L->tol, msg);
    }
    switch (sc->preset) {
    case DL_PRESET_PAPER:
    case DL_PRESET_FAST:
    case DL_PRESET_EXACT: {
        const char *want = sc->preset == DL_PRESET_PAPER ? "paper" : "certified";
        if (L->solver && strcmp(sc->solver, want) != 0) {
            snprintf(msg, sizeof msg,
                     "[numerics] solver = %s contradicts preset = %s (which means solver = %s)",
                     sc->solver, dl_scene_preset_name(sc->preset), want);
            return contradiction(c, L->solver, msg);
        }
        snprintf(sc->solver, sizeof sc->solver, "%s", want);
        if (sc->preset != DL_PRESET_PAPER)
            sc->params.solver_tolerance = sc->preset == DL_PRESET_FAST ? 1e-6 : DL_CONVERGED_TOL;
        break;
    }
    case DL_PRESET_NONE: break;
    }
    return DL_OK;
}

/* Cross-key checks once the whole file is read. */
static dl_status check_scene(scene_ctx *c)
{
    dl_scene *sc = &c->sc;
    const dl_scene_lines *L = &sc->lines;
    char msg[512];
    if (sc->geometry == DL_GEOMETRY_RING) {
        double N = sc->ring_wavelengths;
        if (N == 0.0) {
            /* droplab hardware's own test, so that the radius its --adjust
             * prints is accepted here */
            dl_ring ring;
            dl_hardware_ring(&sc->params, &ring);
            if (!ring.whole) {
                snprintf(msg, sizeof msg,
                         "geometry = ring: the channel (radius %.10g mm) holds %.4f wavelengths "
                         "of %.10g mm, not a whole number; set [physics] ring_wavelengths = %ld "
                         "(wavelength %.7f mm) or adjust [channel] channel_radius_mm to %.8f mm",
                         sc->params.channel_radius_mm, ring.wavelengths, sc->params.wavelength_mm,
                         ring.n, ring.wavelength_for_n_mm, ring.radius_for_n_mm);
                return contradiction(c, L->geometry, msg);
            }
            sc->ring_wavelengths = (double)ring.n;
        } else if (N != floor(N)) {
            snprintf(msg, sizeof msg,
                     "[physics] ring_wavelengths = %g: a ring must hold a whole number of "
                     "wavelengths",
                     N);
            return contradiction(c, L->ring, msg);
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
                return contradiction(c, L->ring, msg);
            }
        }
    } else if (sc->ring_wavelengths != 0.0) {
        return contradiction(c, L->ring,
                             "[physics] ring_wavelengths needs geometry = ring");
    }
    if ((sc->restitution_normal >= 0.0 || sc->restitution_tangential >= 0.0) &&
        sc->law != DL_LAW_CLASSIC)
        return contradiction(c, L->restitution,
                             "[physics] constant restitution coefficients need law = classic "
                             "(the paper law uses the Weber-number fits)");
    if ((sc->restitution_normal >= 0.0) != (sc->restitution_tangential >= 0.0))
        return contradiction(c, L->restitution,
                             "[physics] give both restitution_normal and restitution_tangential, "
                             "or neither");
    if (sc->drag && !(sc->params.air_viscosity_kg_mm_s > 0.0))
        return contradiction(c, L->drag,
                             "[physics] drag = on needs [air] air_viscosity_kg_mm_s > 0");
    if (sc->starts > 1 && sc->x0_step == 0.0 && sc->starts_rule == DL_STARTS_GRID) {
        snprintf(msg, sizeof msg,
                 "[ensemble] starts = %ld with x0_step = 0: every start would be the same "
                 "trajectory; set x0_step (e.g. %.10g for x0 = k/%ld)",
                 sc->starts, 1.0 / (double)sc->starts, sc->starts);
        return contradiction(c, L->x0_step ? L->x0_step : L->starts, msg);
    }
    dl_status ps = apply_preset(c);
    if (ps != DL_OK)
        return ps;
    if (strcmp(sc->solver, "paper") != 0 && strcmp(sc->solver, "certified") != 0) {
        snprintf(msg, sizeof msg, "[numerics] solver = '%s': allowed paper, certified", sc->solver);
        return contradiction(c, L->solver, msg);
    }
    /* The solver is numerics, the contact regime physics: never switched
     * behind the user's back (the rule set is dl_solver_refusal's). */
    const dl_refusal r = dl_solver_refusal(
        dl_solver_find(sc->solver)->caps, (dl_shadow_kind)sc->shadowing, sc->law == DL_LAW_PAPER,
        (sc->drag ? DL_VARIANT_DRAG : 0u) |
            (sc->radius_offset == DL_OFFSET_NORMAL ? DL_VARIANT_OFFSET : 0u));
    if (r != DL_COMPUTES) {
        snprintf(msg, sizeof msg, "[physics] %s: %s", dl_refusal_reason(r),
                 r == DL_REFUSE_CONVERGED_LAW ? "set shadowing = stick or [numerics] preset = paper"
                 : dl_refusal_wants_stepped(r) ? "set [numerics] preset = paper"
                                               : "set [numerics] preset = exact or fast");
        int line = r == DL_REFUSE_CONVERGED_LAW ? L->law : L->shadowing;
        if (r == DL_REFUSE_DRAG || r == DL_REFUSE_OFFSET)
            line = r == DL_REFUSE_DRAG ? L->drag : L->offset;
        return contradiction(c, line, msg);
    }
    if ((sc->outputs & (DL_OUT_HISTOGRAM | DL_OUT_VELOCITY)) && !(sc->velocity_rate_hz > 0.0))
        return contradiction(c, L->rate ? L->rate : L->statistics,
                             "[outputs] a velocity histogram or velocity statistics need "
                             "velocity sampling: velocity_rate_hz must be > 0");
    if ((sc->outputs & DL_OUT_SWEEP) && !(sc->sweep_step > 0.0))
        return contradiction(c, L->statistics,
                             "[outputs] statistics = sweep needs [ensemble] sweep = FROM:TO:STEP");
    if (!(sc->outputs & DL_OUT_SWEEP) && sc->sweep_step > 0.0)
        return contradiction(c, L->sweep,
                             "[ensemble] sweep is given but [outputs] statistics has no sweep");
    if ((sc->outputs & DL_OUT_DIFFUSION) && sc->starts < 2)
        return contradiction(c, L->statistics,
                             "[outputs] diffusion needs an ensemble: [ensemble] starts >= 2");
    if ((sc->outputs & DL_OUT_IMPACTS) && sc->starts != 1)
        return contradiction(c, L->statistics,
                             "[outputs] impacts lists one trajectory: [ensemble] starts = 1");
    if (!sc->wave)
        sc->params.wave_coupling_mm = 0.0; /* no Faraday wave whatever the forcing */
    dl_err verr;
    if (dl_params_validate(&sc->params, &verr) != DL_OK)
        return dl_fail(&c->err, DL_EINVAL, "%s: %s", c->file, verr.msg);
    return DL_OK;
}

static dl_status finish(scene_ctx *c, int rc, const dl_ini_status *st, dl_scene *out,
                        dl_err *err)
{
    dl_status s;
    if (rc < 0 || (rc > 0 && !c->failed)) {
        char msg[512];
        dl_ini_describe(rc, st, c->file, "scene file", msg, sizeof msg);
        s = dl_fail(&c->err, rc == -1 || rc == DL_INI_READ_ERROR ? DL_EIO
                             : rc == -2                          ? DL_ENOMEM
                                                                 : DL_EINVAL,
                    "%s", msg);
    } else if (rc > 0)
        s = DL_EINVAL;
    else
        s = c->unchecked ? apply_preset(c) : check_scene(c);
    if (s != DL_OK) {
        if (err)
            *err = c->err;
        return s;
    }
    *out = c->sc;
    return DL_OK;
}

/* One file or text (path NULL) parsed on top of `below` (NULL: the
 * defaults, with `base` for the parameters when given); checked unless the
 * caller adds layers after it (dl_scene_open). */
static dl_status load_layer(const dl_scene *below, const dl_params *base, const char *path,
                            const char *text, const char *name, int check, dl_scene *sc,
                            dl_err *err)
{
    scene_ctx *c = malloc(sizeof *c);
    if (!c)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    memset(c, 0, sizeof *c);
    if (below) {
        c->sc = *below;
    } else {
        dl_scene_default(&c->sc);
        if (base)
            c->sc.params = *base;
    }
    c->file = name;
    c->unchecked = !check;
    snprintf(c->sc.source, sizeof c->sc.source, "%s", name);
    dl_ini_status st;
    int rc = path ? dl_ini_parse_file(path, on_key, c, &st) : dl_ini_parse_string(text, on_key, c, &st);
    dl_status s = finish(c, rc, &st, sc, err);
    free(c);
    return s;
}

dl_status dl_scene_load(const char *path, dl_scene *sc, dl_err *err)
{
    return load_layer(NULL, NULL, path, NULL, path, 1, sc, err);
}

dl_status dl_scene_load_string(const char *text, const char *name, dl_scene *sc, dl_err *err)
{
    return load_layer(NULL, NULL, NULL, text, name, 1, sc, err);
}

/* ---- built-in scenes -------------------------------------------------- */

/* The paper's numbers come from dl_params.h, DL_PAPER_* (x0_step is 1/DL_PAPER_STARTS
 * to 17 digits), as text: */
#define P_GAMMA DL_STR(DL_PAPER_GAMMA_RATIO)
#define P_STARTS DL_STR(DL_PAPER_STARTS)
#define P_VEL_STARTS DL_STR(DL_PAPER_VEL_STARTS)
#define P_T_MAX DL_STR(DL_PAPER_T_MAX)
static const dl_builtin_scene builtins[] = {
    {"erratic", "the paper's erratic regime, gamma/gamma_F = " P_GAMMA ": Gaussian velocities, "
     "diffusion",
     "[scene]\nname = erratic\ndescription = erratic motion at gamma/gamma_F = " P_GAMMA
     " (paper mode)\n"
     "[bath]\ngamma_ratio = " P_GAMMA "\n[numerics]\npreset = paper\n"
     "[ensemble]\nstarts = " P_STARTS "\nx0_step = 0.0033333333333333335\nT_max = " P_T_MAX "\n"
     "[outputs]\nstatistics = velocity, histogram, diffusion, regimes\nfigures = yes\n"},
    {"converged", "the erratic regime solved exactly (dt -> 0): the model's own statistics",
     "[scene]\nname = converged\ndescription = erratic motion at gamma/gamma_F = " P_GAMMA ", the "
     "converged model (the exact dt -> 0 limit of paper mode)\n"
     "[bath]\ngamma_ratio = " P_GAMMA "\n[physics]\nshadowing = paper\n[numerics]\npreset = exact\n"
     "[ensemble]\nstarts = " P_STARTS "\nx0_step = 0.0033333333333333335\nT_max = " P_T_MAX "\n"
     "[outputs]\nstatistics = velocity, histogram, diffusion, regimes\nfigures = yes\n"},
    /* The paper quotes 1.005 for this regime; in paper mode the droplet is
     * trapped there (99 % of starts at one site for 80 T_F) and transient
     * confinement shows at 1.012-1.026 (droplab regimes --gamma ...). */
    {"confinement", "transient confinement, gamma/gamma_F = 1.012: lingering near sites, jumps",
     "[scene]\nname = confinement\ndescription = transient confinement at gamma/gamma_F = 1.012 "
     "(the paper quotes 1.005, where paper mode traps the droplet)\n"
     "[bath]\ngamma_ratio = 1.012\n[numerics]\npreset = paper\n"
     "[ensemble]\nstarts = 30\nx0_first = 0.0166666666666666667\nx0_step = 0.0333333333333333333\n"
     "T_max = 400\n[outputs]\nstatistics = trajectories, regimes\nfigures = yes\n"},
    {"histogram", "the paper's velocity histogram: " P_VEL_STARTS " starts x0 = k/" P_STARTS
     ", T = " P_T_MAX,
     "[scene]\nname = histogram\ndescription = velocity histogram with its normal fit\n"
     "[bath]\ngamma_ratio = " P_GAMMA "\n[numerics]\npreset = paper\n"
     "[ensemble]\nstarts = " P_VEL_STARTS "\nstarts_rule = histogram\nT_max = " P_T_MAX "\n"
     "[outputs]\nstatistics = velocity, histogram\nvelocity_rate_hz = 30\nfigures = yes\n"},
    {"diffusion", "the paper's diffusion run: " P_STARTS " starts x0 = k/" P_STARTS ", d(t) and D",
     "[scene]\nname = diffusion\ndescription = d(t) and D from " P_STARTS " starts\n"
     "[bath]\ngamma_ratio = " P_GAMMA "\n[numerics]\npreset = paper\n"
     "[ensemble]\nstarts = " P_STARTS "\nstarts_rule = diffusion\nT_max = " P_T_MAX "\n"
     "[outputs]\nstatistics = diffusion\nfigures = yes\n"},
    {"sweep", "the paper's sweep: D against gamma/gamma_F = 1.000 ... " P_GAMMA " (48 values)",
     "[scene]\nname = sweep\ndescription = D against forcing, 48 values x " P_STARTS " starts\n"
     "[numerics]\npreset = paper\n"
     "[ensemble]\nstarts = " P_STARTS "\nstarts_rule = diffusion\nT_max = " P_T_MAX "\n"
     "sweep = " DL_PAPER_SWEEP "\n[outputs]\nstatistics = sweep\nfigures = yes\n"},
    {"bouncing-ball", "first lesson: a flat bath (no wave), a ball bouncing with constant restitution",
     "[scene]\nname = bouncing-ball\ndescription = flat bath below threshold, classic law, "
     "constant restitution\n[bath]\ngamma_ratio = 0.9\n"
     "[physics]\nwave = off\nlaw = classic\nrestitution_normal = 0.8\n"
     "restitution_tangential = 1\nshadowing = stick\n[numerics]\npreset = exact\n"
     "[ensemble]\nstarts = 1\nx0_first = 0.25\nT_max = 40\n"
     "[outputs]\nstatistics = impacts, trajectories\nfigures = yes\n"},
    {"ring", "the paper's channel as a ring of 88 wavelengths (lambda = 4.7338 mm)",
     "[scene]\nname = ring\ndescription = the annular channel of radius 66.3 mm as a periodic "
     "ring\n[bath]\ngamma_ratio = " P_GAMMA "\nwavelength_mm = 4.7338089"
     "\n[physics]\ngeometry = ring\nring_wavelengths = 88\n[numerics]\npreset = paper\n"
     "[ensemble]\nstarts = " P_STARTS "\nx0_step = 0.0033333333333333335\nT_max = " P_T_MAX "\n"
     "[outputs]\nstatistics = velocity, diffusion, regimes, trajectories\nfigures = yes\n"},
};
#undef P_GAMMA
#undef P_STARTS
#undef P_VEL_STARTS
#undef P_T_MAX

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

dl_status dl_scene_load_on(const dl_params *base, const char *path, const char *text,
                           const char *name, dl_scene *sc, dl_err *err)
{
    return load_layer(NULL, base, text ? NULL : path, text, name, 1, sc, err);
}

/* ---- one scene from its layers ------------------------------------------ */

const char *dl_scene_pick(const char *arg)
{
    const dl_builtin_scene *b = arg ? dl_scene_builtin(arg) : NULL;
    return b && access(arg, F_OK) != 0 ? b->name : NULL;
}

dl_status dl_scene_open(const char *builtin, const char *file, const char *lab, dl_scene *sc,
                        dl_err *err)
{
    dl_status s = DL_OK;
    dl_scene below;
    if (builtin) {
        const dl_builtin_scene *b = dl_scene_builtin(builtin);
        if (!b)
            return dl_fail(err, DL_EINVAL, "no built-in scene '%s' (droplab scenes lists them)",
                           builtin);
        s = load_layer(NULL, NULL, NULL, b->text, "built-in", 0, &below, err);
        memset(&below.lines, 0, sizeof below.lines); /* a file's lines are its own */
    } else {
        dl_scene_default(&below);
        snprintf(below.source, sizeof below.source, "built-in");
    }
    if (s == DL_OK)
        *sc = below;
    if (s == DL_OK && file)
        s = load_layer(&below, NULL, file, NULL, file, 0, sc, err);
    if (s == DL_OK && lab)
        s = dl_scene_lab(sc, lab, err);
    return s;
}

dl_status dl_scene_lab(dl_scene *sc, const char *lab, dl_err *err)
{
    dl_params p = sc->params;
    dl_status s = dl_lab_load(lab, &p, err);
    if (s != DL_OK)
        return s;
    if (p.solver_tolerance != sc->params.solver_tolerance) {
        sc->preset = DL_PRESET_NONE; /* the lab file's tolerance outranks the scene's preset */
        sc->lines.tol = 0;
    }
    sc->params = p;
    return DL_OK;
}

dl_status dl_scene_set(dl_scene *sc, const char *section, const char *key, const char *value,
                       const char *where, dl_err *err)
{
    scene_ctx *c = malloc(sizeof *c);
    if (!c)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    memset(c, 0, sizeof *c);
    c->sc = *sc;
    c->file = sc->source;
    c->where = where;
    if (!apply_key(c, section, key, value ? value : "")) {
        if (err)
            *err = c->err;
        free(c);
        return DL_EINVAL;
    }
    if (strcmp(section, "numerics") == 0 &&
        (strcmp(key, "solver") == 0 || strcmp(key, "solver_tolerance") == 0))
        c->sc.preset = DL_PRESET_NONE;
    *sc = c->sc;
    free(c);
    return DL_OK;
}

dl_status dl_scene_check(dl_scene *sc, dl_err *err)
{
    scene_ctx *c = malloc(sizeof *c);
    if (!c)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    memset(c, 0, sizeof *c);
    c->sc = *sc;
    c->file = sc->source;
    dl_status s = check_scene(c);
    if (s == DL_OK)
        *sc = c->sc;
    else if (err)
        *err = c->err;
    free(c);
    return s;
}

size_t dl_scene_gammas(const dl_scene *sc, double **out)
{
    const int sweep = sc->sweep_step > 0.0;
    const size_t n = sweep ? dl_gamma_count(sc->sweep_from, sc->sweep_to, sc->sweep_step) : 1;
    double *g = n ? malloc(n * sizeof *g) : NULL;
    *out = g;
    if (!g)
        return 0;
    for (size_t i = 0; i < n; i++)
        g[i] = sweep ? sc->sweep_from + (double)i * sc->sweep_step : sc->params.gamma_ratio;
    return n;
}
