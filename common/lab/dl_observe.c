/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_observe.h"
#include "dl_params.h"
#include "dl_trk.h"

#include <ctype.h>
#include <gsl/gsl_fit.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void dl_obs_opts_default(dl_obs_opts *o)
{
    memset(o, 0, sizeof *o);
    /* the registry's channel and wavelength (callers with a lab file set
     * their own) */
    dl_params p;
    dl_params_default(&p);
    o->radius_mm = p.channel_radius_mm;
    o->wavelength_mm = p.wavelength_mm;
}

void dl_obs_free(dl_obs *obs)
{
    free(obs->t_s);
    free(obs->x_mm);
    memset(obs, 0, sizeof *obs);
}

const char *dl_obs_format_name(dl_obs_format f)
{
    switch (f) {
    case DL_OBS_TRACKER: return "Tracker";
    case DL_OBS_TRACKPY: return "trackpy";
    case DL_OBS_CSV: return "CSV";
    case DL_OBS_TRK: return "Tracker project";
    default: return "auto";
    }
}

/* ---- column names ------------------------------------------------------ */

/* Lower-cased name with Tracker's subscript braces removed: "θ_{r}" ->
 * "θ_r", "Time (s)" -> "time (s)". */
static void norm(char *dst, size_t size, const char *src)
{
    size_t j = 0;
    for (size_t i = 0; src[i] && j + 1 < size; i++) {
        if (src[i] == '{' || src[i] == '}')
            continue;
        dst[j++] = (char)tolower((unsigned char)src[i]);
    }
    dst[j] = '\0';
}

/* The name's base (before a unit suffix) equals `base`: "x", "x_mm",
 * "x (mm)", "x [px]", "x_lambda". */
static int base_is(const char *n, const char *base)
{
    size_t l = strlen(base);
    if (strncmp(n, base, l) != 0)
        return 0;
    char c = n[l];
    return c == '\0' || c == '_' || c == ' ' || c == '(' || c == '[' || c == '/';
}

static dl_length_unit length_unit_of(const char *n)
{
    const char *u = n;
    while (*u && *u != '_' && *u != ' ' && *u != '(' && *u != '[' && *u != '/')
        u++;
    if (!*u)
        return DL_LEN_AUTO;
    if (strstr(u, "lambda"))
        return DL_LEN_LAMBDA;
    if (strstr(u, "px") || strstr(u, "pix"))
        return DL_LEN_PX;
    if (strstr(u, "mm"))
        return DL_LEN_MM;
    if (strstr(u, "cm"))
        return DL_LEN_CM;
    if (strstr(u, "(m)") || strstr(u, "[m]") || strcmp(u, "_m") == 0 || strcmp(u, " m") == 0)
        return DL_LEN_M;
    return DL_LEN_AUTO;
}

static int is_theta(const char *n)
{
    /* θ_{r} is the position angle; θ_{v}, θ_{a}, θ_{p} are directions of
     * velocity, acceleration and momentum. */
    int theta = strncmp(n, "\xCE\xB8", 2) == 0 || strncmp(n, "theta", 5) == 0 ||
                base_is(n, "angle") || base_is(n, "phi");
    if (!theta)
        return 0;
    return !(strstr(n, "_v") || strstr(n, "_a") || strstr(n, "_p") || strstr(n, "_ω"));
}

/* A time column in a unit of time: "T_TF" (Faraday periods) and
 * "t_lambda" are dimensionless, so they are not read as seconds. */
static int is_dimensionless_time(const char *n)
{
    size_t l = base_is(n, "time") ? 4 : base_is(n, "t") ? 1 : 0;
    return l > 0 && (strstr(n + l, "tf") || strstr(n + l, "lambda") || strstr(n + l, "period"));
}

static int is_time(const char *n)
{
    return (base_is(n, "t") || base_is(n, "time")) && !is_dimensionless_time(n);
}

typedef struct cols {
    long t, frame, x, y, theta, particle;
} cols;

/* The column satisfying pred among those in `use` (the chosen track of a
 * multi-track export and the shared columns; NULL = all). */
static long find_col(const dl_table *tb, const unsigned char *use,
                     int (*pred)(const char *, const char *), const char *arg, int prefer_length)
{
    char n[128];
    long best = -1;
    for (size_t c = 0; c < tb->ncols; c++) {
        if (use && !use[c])
            continue;
        norm(n, sizeof n, tb->names[c]);
        if (!pred(n, arg))
            continue;
        /* "x_lambda" beside "x_mm" (droplab's own output): take the length. */
        if (prefer_length && length_unit_of(n) == DL_LEN_LAMBDA) {
            if (best < 0)
                best = (long)c;
            continue;
        }
        char bn[128];
        if (best >= 0) {
            norm(bn, sizeof bn, tb->names[best]);
            if (prefer_length && length_unit_of(bn) == DL_LEN_LAMBDA)
                best = (long)c;
            continue;
        }
        best = (long)c;
    }
    return best;
}

static int pred_base(const char *n, const char *base) { return base_is(n, base); }
static int pred_time(const char *n, const char *unused)
{
    (void)unused;
    return is_time(n);
}
static int pred_theta(const char *n, const char *unused)
{
    (void)unused;
    return is_theta(n);
}

/* ---- helpers ------------------------------------------------------------ */

static double median_of(double *v, size_t n)
{
    gsl_sort(v, 1, n);
    return gsl_stats_median_from_sorted_data(v, 1, n);
}

/* Unwraps angles (radians) by taking every frame-to-frame step the short
 * way; returns how many steps exceed a quarter turn, where that choice is a
 * guess (a droplet moves ~1e-3 turn a frame: such a step is a tracking
 * glitch or missing frames), and the first such index in *first. */
static size_t unwrap(double *th, size_t n, size_t *first)
{
    double shift = 0;
    size_t big = 0;
    for (size_t i = 1; i < n; i++) {
        double raw = th[i] + shift;
        double d = raw - th[i - 1];
        double k = round(d / (2 * M_PI));
        shift -= k * 2 * M_PI;
        th[i] = raw - k * 2 * M_PI;
        if (fabs(th[i] - th[i - 1]) > 0.5 * M_PI && big++ == 0)
            *first = i;
    }
    return big;
}

/* The caution for unwrap's guessed steps, naming the first one's line. */
static void caution_big_steps(dl_obs *obs, size_t big, int line)
{
    if (big)
        dl_appendf(obs->how, sizeof obs->how,
                   "CAUTION: %zu step(s) over a quarter turn between frames (first at line "
                   "%d), unwrapped the shorter way: check the tracking there. ",
                   big, line);
}

static double len_factor(dl_length_unit u, const dl_obs_opts *o)
{
    switch (u) {
    case DL_LEN_MM: return 1.0;
    case DL_LEN_CM: return 10.0;
    case DL_LEN_M: return 1000.0;
    case DL_LEN_PX: return o->px_per_mm > 0 ? 1.0 / o->px_per_mm : (double)NAN;
    case DL_LEN_LAMBDA: return o->wavelength_mm;
    default: return (double)NAN;
    }
}

/* Said to a Tracker export without units: where they are. */
#define TRACKER_UNITS                                                                      \
    " (Tracker's text export writes no units: give the unit of Tracker's calibration, or " \
    "read the project file (.trk), which has it)"

static const char *len_name(dl_length_unit u)
{
    static const char *names[] = {"?", "mm", "cm", "m", "px", "wavelengths"};
    return names[u];
}

/* ---- the reader --------------------------------------------------------- */

typedef struct raw {
    double *t, *x, *y, *th;
    long *line;
    size_t n;
} raw;

static void raw_free(raw *r)
{
    free(r->t);
    free(r->x);
    free(r->y);
    free(r->th);
    free(r->line);
}

/* Track names match as Tracker writes them: "mass A" in the table,
 * "mass_A" in older exports; case does not matter. */
static int same_track(const char *a, const char *b)
{
    for (; *a && *b; a++, b++) {
        char x = *a == '_' ? ' ' : (char)tolower((unsigned char)*a);
        char y = *b == '_' ? ' ' : (char)tolower((unsigned char)*b);
        if (x != y)
            return 0;
    }
    return *a == *b;
}

/* The columns' names (those in use), for messages saying what a file has. */
static void list_columns(const dl_table *tb, const unsigned char *use, char *buf, size_t size)
{
    buf[0] = '\0';
    for (size_t c = 0; c < tb->ncols; c++)
        if ((!use || use[c]) && tb->names[c][0])
            dl_appendf(buf, size, "%s'%s'", buf[0] ? ", " : "", tb->names[c]);
}

/* Two columns of the same name among those in use: taking the first would
 * silently mix or drop a track. */
static dl_status unique_in(const dl_table *tb, const unsigned char *use, long col, dl_err *err)
{
    if (!use)
        return dl_table_unique(tb, col, err);
    if (col < 0)
        return DL_OK;
    for (size_t c = 0; c < tb->ncols; c++)
        if (use[c] && c != (size_t)col && strcmp(tb->names[c], tb->names[col]) == 0)
            return dl_fail(err, DL_EINVAL, "%s:%ld: columns %ld and %zu are both '%s' within "
                           "one track", tb->name, tb->header_line, col + 1, c + 1,
                           tb->names[col]);
    return DL_OK;
}

typedef struct pcount {
    double id;
    size_t n;
} pcount;

static int by_count_desc(const void *a, const void *b)
{
    const pcount *x = a, *y = b;
    if (x->n != y->n)
        return x->n < y->n ? 1 : -1;
    return (x->id > y->id) - (x->id < y->id);
}

/* trackpy's particles and their rows: sorted longest first. */
static dl_status count_particles(const dl_table *tb, long col, pcount **out, size_t *count,
                                 dl_err *err)
{
    double *ids = malloc((tb->nrows + 1) * sizeof *ids);
    pcount *pc = malloc((tb->nrows + 1) * sizeof *pc);
    if (!ids || !pc) {
        free(ids);
        free(pc);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", tb->name);
    }
    size_t m = 0;
    for (size_t i = 0; i < tb->nrows; i++) {
        double v;
        dl_status st = dl_table_number(tb, i, (size_t)col, &v, err);
        if (st != DL_OK) {
            free(ids);
            free(pc);
            return st;
        }
        if (!isnan(v))
            ids[m++] = v;
    }
    gsl_sort(ids, 1, m);
    size_t k = 0;
    for (size_t i = 0; i < m; i++) {
        if (k > 0 && pc[k - 1].id == ids[i])
            pc[k - 1].n++;
        else
            pc[k++] = (pcount){ids[i], 1};
    }
    free(ids);
    qsort(pc, k, sizeof *pc, by_count_desc);
    *out = pc;
    *count = k;
    return DL_OK;
}

/* "412 particles, longest first: 1 (5 rows), 3 (5 rows), ... and 400 more"
 * (the first `show`) */
static void list_particles(const pcount *pc, size_t k, size_t show, char *buf, size_t size)
{
    buf[0] = '\0';
    dl_appendf(buf, size, "%zu particle%s, longest first: ", k, k == 1 ? "" : "s");
    if (show > k)
        show = k;
    for (size_t i = 0; i < show; i++)
        dl_appendf(buf, size, "%s%.15g (%zu rows)", i ? ", " : "", pc[i].id, pc[i].n);
    if (k > show)
        dl_appendf(buf, size, " and %zu more", k - show);
}

/* ---- one track's columns to a dl_obs ------------------------------------- */

/* Options a file needs and was not given, gathered so that one message names
 * them all (trackpy's frames want --fps, --particle, --centre and --px-per-mm
 * at once).  One alone keeps its own full message. */
typedef struct missing {
    int n;
    dl_err alone; /* the first one's message, as if it were the only one */
    char list[700];
} missing;

static void need(missing *m, const char *option, const char *reason, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

static void need(missing *m, const char *option, const char *reason, const char *fmt, ...)
{
    if (m->n++ == 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(m->alone.msg, sizeof m->alone.msg, fmt, ap);
        va_end(ap);
    }
    dl_appendf(m->list, sizeof m->list, "%s%s (%s)", m->list[0] ? "; " : "", option, reason);
}

enum { FROM_XY, FROM_THETA, FROM_X };

/* What convert_cols knows of the track as it goes. */
typedef struct conv {
    const dl_table *tb;
    const unsigned char *use;
    const dl_obs_opts *o;
    dl_obs *obs;
    const char *name;
    cols c;
    int use_frames;
    double tfac;
    int src;
    int filter_particle;
    double want;
    raw r;
    double t_round;
    size_t unmarked;
    missing miss;
} conv;

/* The columns, each found once among those in use. */
static dl_status find_cols(conv *v, dl_err *err)
{
    const dl_table *tb = v->tb;
    const unsigned char *use = v->use;
    cols *c = &v->c;
    c->t = find_col(tb, use, pred_time, NULL, 0);
    c->frame = find_col(tb, use, pred_base, "frame", 0);
    c->x = find_col(tb, use, pred_base, "x", 1);
    c->y = find_col(tb, use, pred_base, "y", 1);
    /* y pairs with x only in the same unit: droplab track writes x_mm (the
     * position along the channel) beside the image's x_px, y_px */
    if (c->x >= 0 && c->y >= 0) {
        char nx[128], ny[128];
        norm(nx, sizeof nx, tb->names[c->x]);
        norm(ny, sizeof ny, tb->names[c->y]);
        if (strcmp(nx + 1, ny + 1) != 0) {
            c->y = -1;
            for (size_t k = 0; k < tb->ncols && c->y < 0; k++) {
                if (use && !use[k])
                    continue;
                norm(ny, sizeof ny, tb->names[k]);
                if (ny[0] == 'y' && strcmp(nx + 1, ny + 1) == 0)
                    c->y = (long)k;
            }
        }
    }
    c->theta = find_col(tb, use, pred_theta, NULL, 0);
    c->particle = find_col(tb, use, pred_base, "particle", 0);
    const long used[] = {c->t, c->frame, c->x, c->y, c->theta, c->particle};
    for (size_t k = 0; k < sizeof used / sizeof used[0]; k++) {
        dl_status su = unique_in(tb, use, used[k], err);
        if (su != DL_OK)
            return su;
    }
    return DL_OK;
}

/* The format (trackpy, Tracker, CSV), said in obs->how. */
static void pick_format(conv *v, const char *title)
{
    const dl_table *tb = v->tb;
    const cols *c = &v->c;
    dl_obs_format fmt = v->o->format;
    if (fmt == DL_OBS_AUTO) {
        int trackpy_cols = find_col(tb, v->use, pred_base, "mass", 0) >= 0 ||
                           find_col(tb, v->use, pred_base, "size", 0) >= 0 || c->particle >= 0 ||
                           find_col(tb, v->use, pred_base, "ecc", 0) >= 0;
        if (c->frame >= 0 && c->x >= 0 && c->y >= 0 && c->t < 0 && trackpy_cols)
            fmt = DL_OBS_TRACKPY;
        else if (title[0])
            fmt = DL_OBS_TRACKER;
        else
            fmt = DL_OBS_CSV;
    }
    dl_obs *obs = v->obs;
    obs->format = fmt;
    snprintf(obs->title, sizeof obs->title, "%s", title);
    dl_appendf(obs->how, sizeof obs->how, "%s file (%s delimited%s)", dl_obs_format_name(fmt), dl_delim_name(tb->delim),
        tb->decimal_comma ? ", decimal comma" : "");
    if (title[0])
        dl_appendf(obs->how, sizeof obs->how, ", track '%s'", title);
    dl_appendf(obs->how, sizeof obs->how, ". ");
}

/* The time: a column in s or ms, or frames at --fps (missing: noted). */
static dl_status time_source(conv *v, dl_err *err)
{
    const dl_table *tb = v->tb;
    const cols *c = &v->c;
    const char *name = v->name;
    if (c->t < 0 && c->frame < 0) {
        long dimless = -1;
        char n[128];
        for (size_t k = 0; k < tb->ncols && dimless < 0; k++) {
            norm(n, sizeof n, tb->names[k]);
            if (is_dimensionless_time(n))
                dimless = (long)k;
        }
        if (dimless >= 0)
            return dl_fail(err, DL_EINVAL,
                           "%s:%ld: no time column in seconds: column %ld ('%s') is dimensionless "
                           "(Faraday periods or wavelengths); add a t_s column",
                           name, tb->header_line, dimless + 1, tb->names[dimless]);
        char have[400];
        list_columns(tb, v->use, have, sizeof have);
        return dl_fail(err, DL_EINVAL,
                       "%s:%ld: no time column: expected one named t, time, t_s, 'time (s)', or a "
                       "frame column with --fps; this file has %s (not a track over time? "
                       "export t with the positions)",
                       name, tb->header_line, have);
    }
    v->use_frames = c->t < 0;
    v->tfac = 1.0;
    dl_obs *obs = v->obs;
    const dl_obs_opts *o = v->o;
    if (v->use_frames && !(o->fps > 0)) {
        char why[200];
        snprintf(why, sizeof why, "column %ld ('%s') counts frames and there is no time column",
                 c->frame + 1, tb->names[c->frame]);
        need(&v->miss, "--fps F", why, "%s:%ld: %s: give the frame rate with --fps", name,
             tb->header_line, why);
        return DL_OK; /* frames stand for the times until all is said */
    }
    if (!v->use_frames) {
        char n[128];
        norm(n, sizeof n, tb->names[c->t]);
        if (strstr(n, "(ms)") || strstr(n, "[ms]") || strstr(n, "_ms"))
            v->tfac = 1e-3;
        dl_appendf(obs->how, sizeof obs->how, "Time from column '%s'%s%s. ", tb->names[c->t],
                   v->tfac != 1.0 ? " (ms)" : " (s)",
                   o->fps > 0 ? "; --fps is the frame rate compare puts the times on" : "");
    } else {
        v->tfac = 1.0 / o->fps;
        dl_appendf(obs->how, sizeof obs->how, "Time from column '%s' at %.6g frames/s. ", tb->names[c->frame], o->fps);
    }
    return DL_OK;
}

/* The position: x and y, an angle, or x alone. */
static dl_status position_source(conv *v, dl_err *err)
{
    const cols *c = &v->c;
    if (c->x >= 0 && c->y >= 0 && (v->o->have_centre || c->theta < 0))
        v->src = FROM_XY;
    else if (c->theta >= 0)
        v->src = FROM_THETA;
    else if (c->x >= 0)
        v->src = FROM_X;
    else {
        char have[400];
        list_columns(v->tb, v->use, have, sizeof have);
        int velocities = find_col(v->tb, v->use, pred_base, "vx", 0) >= 0 ||
                         find_col(v->tb, v->use, pred_base, "v", 0) >= 0 ||
                         find_col(v->tb, v->use, pred_base, "v_x", 0) >= 0;
        return dl_fail(err, DL_EINVAL,
                       "%s:%ld: no position column: expected x and y, an angle (θ_{r}, theta) or "
                       "x alone; this file has %s%s",
                       v->name, v->tb->header_line, have,
                       velocities ? " (velocities only: in Tracker, show x and y in the data "
                                    "table and export again)" : "");
    }
    return DL_OK;
}

/* trackpy's particle: the one given, or the only one (several: noted, the
 * longest stands in until all is said). */
static dl_status choose_particle(conv *v, dl_err *err)
{
    const dl_table *tb = v->tb;
    const cols *c = &v->c;
    const dl_obs_opts *o = v->o;
    v->want = o->particle;
    if (c->particle < 0)
        return DL_OK;
    pcount *pc = NULL;
    size_t np = 0;
    dl_status st = count_particles(tb, c->particle, &pc, &np, err);
    if (st != DL_OK)
        return st;
    char list[600];
    list_particles(pc, np, 12, list, sizeof list);
    size_t found = np;
    for (size_t k = 0; k < np; k++)
        if (o->have_particle && pc[k].id == v->want)
            found = k;
    if (o->have_particle && found == np) {
        st = dl_fail(err, DL_EINVAL, "%s:%ld: column %ld ('%s'): no particle %.15g; %s",
                     v->name, tb->header_line, c->particle + 1, tb->names[c->particle], v->want,
                     list);
    } else if (!o->have_particle && np > 1) {
        char why[300], few[200];
        list_particles(pc, np, 5, few, sizeof few);
        snprintf(why, sizeof why, "column %ld ('%s') holds several tracks: %s", c->particle + 1,
                 tb->names[c->particle], few);
        need(&v->miss, "--particle N", why,
             "%s:%ld: column %ld ('%s') holds several tracks: %s; choose one with --particle N",
             v->name, tb->header_line, c->particle + 1, tb->names[c->particle], list);
        v->want = pc[0].id;
        v->filter_particle = 1;
    } else if (np >= 1) {
        v->want = pc[o->have_particle ? found : 0].id;
        v->filter_particle = 1;
        dl_appendf(v->obs->how, sizeof v->obs->how, "Particle %.15g (column '%s'%s). ", v->want,
                   tb->names[c->particle], np > 1 ? ", one of several" : "");
    }
    free(pc);
    return st;
}

/* The marked rows (of the particle), in time order. */
static dl_status read_rows(conv *v, dl_err *err)
{
    const dl_table *tb = v->tb;
    const cols *c = &v->c;
    raw *r = &v->r;
    size_t cap = tb->nrows + 1;
    r->t = malloc(cap * sizeof *r->t);
    r->x = malloc(cap * sizeof *r->x);
    r->y = malloc(cap * sizeof *r->y);
    r->th = malloc(cap * sizeof *r->th);
    r->line = malloc(cap * sizeof *r->line);
    if (!r->t || !r->x || !r->y || !r->th || !r->line)
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", v->name);
    long tcol = v->use_frames ? c->frame : c->t;
    dl_status st;
    for (size_t i = 0; i < tb->nrows; i++) {
        double t, x = NAN, y = NAN, th = NAN, pid = NAN;
        if ((st = dl_table_number(tb, i, (size_t)tcol, &t, err)) != DL_OK)
            return st;
        if (v->filter_particle) {
            if ((st = dl_table_number(tb, i, (size_t)c->particle, &pid, err)) != DL_OK)
                return st;
            if (!(pid == v->want))
                continue; /* another particle's row */
        }
        if (v->src == FROM_XY || v->src == FROM_X) {
            if ((st = dl_table_number(tb, i, (size_t)c->x, &x, err)) != DL_OK)
                return st;
        }
        if (v->src == FROM_XY && (st = dl_table_number(tb, i, (size_t)c->y, &y, err)) != DL_OK)
            return st;
        if (v->src == FROM_THETA &&
            (st = dl_table_number(tb, i, (size_t)c->theta, &th, err)) != DL_OK)
            return st;
        int miss = isnan(x) && isnan(th);
        if (v->src == FROM_XY)
            miss = isnan(x) || isnan(y);
        if (isnan(t) || miss) {
            v->unmarked++;
            continue;
        }
        if (!v->use_frames && t != 0) {
            double q = dl_number_rounding(dl_table_cell(tb, i, (size_t)tcol), tb->decimal_comma);
            v->t_round = q > v->t_round ? q : v->t_round;
        }
        t *= v->tfac;
        if (r->n > 0 && !(t > r->t[r->n - 1]))
            return dl_fail(err, DL_EINVAL,
                           "%s:%ld: column %ld ('%s'): time %.9g s does not increase (line %ld "
                           "has %.9g s)",
                           v->name, tb->line[i], tcol + 1, tb->names[tcol], t, r->line[r->n - 1],
                           r->t[r->n - 1]);
        r->t[r->n] = t;
        r->x[r->n] = x;
        r->y[r->n] = y;
        r->th[r->n] = th;
        r->line[r->n] = tb->line[i];
        r->n++;
    }
    v->obs->unmarked = v->unmarked;
    v->obs->t_round_s = v->t_round * v->tfac;
    if (r->n == 0)
        return dl_fail(err, DL_EINVAL,
                       "%s: 0 marked frames of %zu rows after the header (line %ld): every "
                       "position cell is empty or NaN",
                       v->name, tb->nrows, tb->header_line);
    if (r->n == 1)
        return dl_fail(err, DL_EINVAL,
                       "%s: 1 marked frame (line %ld) of %zu rows after the header (line %ld): "
                       "at least 2 needed",
                       v->name, r->line[0], tb->nrows, tb->header_line);
    return DL_OK;
}

/* The length unit of x (and y): given, from the header, trackpy's pixels,
 * or read off the track's radius about the centre (within 10 % of R_c).
 * DL_LEN_AUTO with DL_OK: missing (noted). */
static dl_status length_unit(conv *v, double cx, double cy, dl_length_unit *out,
                             const char **why_out, double rq_out[3], dl_err *err)
{
    const dl_table *tb = v->tb;
    const cols *c = &v->c;
    const dl_obs_opts *o = v->o;
    dl_obs *obs = v->obs;
    const raw *r = &v->r;
    double R = o->radius_mm;
    char n[128];
    norm(n, sizeof n, tb->names[c->x]);
    dl_length_unit u = o->length;
    const char *why = "given";
    if (u == DL_LEN_AUTO) {
        u = length_unit_of(n);
        why = "from the header";
    }
    if (u == DL_LEN_AUTO && obs->format == DL_OBS_TRACKPY) {
        u = DL_LEN_PX;
        why = "trackpy works in pixels";
    }
    double rmed = NAN;
    rq_out[0] = rq_out[1] = rq_out[2] = NAN;
    if (v->src == FROM_XY) {
        double *rad = malloc(r->n * sizeof *rad);
        if (!rad)
            return dl_fail(err, DL_ENOMEM, "%s: out of memory", v->name);
        for (size_t i = 0; i < r->n; i++)
            rad[i] = hypot(r->x[i] - cx, r->y[i] - cy);
        rmed = median_of(rad, r->n); /* sorts rad */
        rq_out[1] = gsl_stats_quantile_from_sorted_data(rad, 1, r->n, 0.05);
        rq_out[2] = gsl_stats_quantile_from_sorted_data(rad, 1, r->n, 0.95);
        free(rad);
    }
    rq_out[0] = rmed;
    if (u == DL_LEN_AUTO && v->src == FROM_XY && rmed > 0) {
        /* The track runs along the centreline: its radius in the file's
         * unit against R_c in mm tells the unit (within a factor 2). */
        static const dl_length_unit cand[] = {DL_LEN_MM, DL_LEN_CM, DL_LEN_M};
        double q = NAN;
        for (size_t k = 0; k < 3 && u == DL_LEN_AUTO; k++) {
            q = rmed * len_factor(cand[k], o) / R;
            if (q > 0.5 && q < 2.0)
                u = cand[k];
        }
        /* Pixels at ~1 px/mm look like mm: a unit read off the radius
         * is taken only when it fits R_c within 10 % (a centreline
         * track, a good centre); otherwise it must be given. */
        if (u != DL_LEN_AUTO && fabs(q - 1) > 0.10) {
            char why2[300];
            snprintf(why2, sizeof why2, "column %ld ('%s') names no length unit, and the "
                     "track's radius (%.4g %s if the unit is %s) is %.0f %% off the channel's "
                     "%.4g mm: pixels or a wrong centre cannot be ruled out",
                     c->x + 1, tb->names[c->x], rmed, len_name(u), len_name(u),
                     100 * fabs(q - 1), R);
            need(&v->miss, "--length-unit mm|cm|m|px", why2, "%s:%ld: %s; give --length-unit "
                 "mm|cm|m|px%s", v->name, tb->header_line, why2,
                 obs->format == DL_OBS_TRACKER ? TRACKER_UNITS : "");
            *out = DL_LEN_AUTO;
            return DL_OK;
        }
        if (u != DL_LEN_AUTO)
            dl_appendf(obs->how, sizeof obs->how, "CAUTION: the length unit was only inferred from the track's radius "
                "(%.4g %s against the channel's %.4g mm); pixels cannot be told from mm this "
                "way: give --length-unit to be sure. ", rmed, len_name(u), R);
        why = "inferred from the track's radius against the channel's";
    }
    if (u == DL_LEN_AUTO) {
        char why2[300];
        snprintf(why2, sizeof why2, "column %ld ('%s') names no length unit%s", c->x + 1,
                 tb->names[c->x],
                 v->src == FROM_XY ? " and the track's radius does not suggest one" : "");
        need(&v->miss, "--length-unit mm|cm|m|px", why2, "%s:%ld: %s: give --length-unit "
             "mm|cm|m|px%s", v->name, tb->header_line, why2,
             obs->format == DL_OBS_TRACKER ? TRACKER_UNITS : "");
    }
    *out = u;
    *why_out = why;
    return DL_OK;
}

/* Pixels (named in the header, given, or trackpy's) need a scale, and x, y
 * in pixels a centre: known before any row is read. */
static void pixel_needs(conv *v)
{
    const dl_table *tb = v->tb;
    const dl_obs_opts *o = v->o;
    if (v->src == FROM_THETA)
        return;
    char n[128];
    norm(n, sizeof n, tb->names[v->c.x]);
    dl_length_unit given = o->length == DL_LEN_AUTO ? length_unit_of(n) : o->length;
    if (given == DL_LEN_AUTO && v->obs->format == DL_OBS_TRACKPY)
        given = DL_LEN_PX;
    if (given != DL_LEN_PX)
        return;
    if (v->src == FROM_XY && !o->have_centre) {
        char why[200];
        snprintf(why, sizeof why, "positions in pixels (column '%s') are about the image "
                 "corner", tb->names[v->c.x]);
        need(&v->miss, "--centre X,Y", why, "%s: %s: give the channel's centre with --centre "
             "X,Y (pixels)", v->name, why);
    }
    if (!(o->px_per_mm > 0))
        need(&v->miss, "--px-per-mm S", "positions are in pixels",
             "%s: positions are in pixels: give the scale with --px-per-mm S (pixels per mm, "
             "e.g. from the dish's known diameter)", v->name);
}

/* Positions from x (along the channel) or from x, y (R_c times the angle
 * about the centre). */
static dl_status positions_xy(conv *v, dl_err *err)
{
    const dl_table *tb = v->tb;
    const cols *c = &v->c;
    const dl_obs_opts *o = v->o;
    dl_obs *obs = v->obs;
    const raw *r = &v->r;
    double R = o->radius_mm;
    double cx = o->have_centre ? o->centre_x : 0, cy = o->have_centre ? o->centre_y : 0;
    dl_length_unit u = DL_LEN_AUTO;
    const char *why = "";
    double rq[3];
    dl_status st = length_unit(v, cx, cy, &u, &why, rq, err);
    double rmed = rq[0];
    if (st != DL_OK || u == DL_LEN_AUTO)
        return st;
    if (v->miss.n)
        return DL_OK;
    double fac = len_factor(u, o);
    dl_appendf(obs->how, sizeof obs->how, "Lengths in %s (%s). ", len_name(u), why);
    if (v->src == FROM_X) {
        for (size_t i = 0; i < r->n; i++)
            obs->x_mm[i] = r->x[i] * fac;
        dl_appendf(obs->how, sizeof obs->how, "Position = column '%s' (taken as the distance along the channel). ",
            tb->names[c->x]);
        return DL_OK;
    }
    for (size_t i = 0; i < r->n; i++)
        obs->x_mm[i] = atan2(r->y[i] - cy, r->x[i] - cx);
    size_t first = 0;
    const size_t big = unwrap(obs->x_mm, r->n, &first);
    for (size_t i = 0; i < r->n; i++)
        obs->x_mm[i] *= R;
    dl_appendf(obs->how, sizeof obs->how, "Position = R_c * angle of (%s, %s) about (%g, %g), unwrapped, R_c = %g mm. ",
        tb->names[c->x], tb->names[c->y], cx, cy, R);
    caution_big_steps(obs, big, big ? r->line[first] : 0);
    double rmm = rmed * fac;
    obs->have_radius = 1;
    obs->radius_median_mm = rmm;
    obs->radius_p05_mm = rq[1] * fac;
    obs->radius_p95_mm = rq[2] * fac;
    if (fabs(rmm / R - 1) > 0.25)
        dl_appendf(obs->how, sizeof obs->how, "CAUTION: the track's median radius is %.4g mm, the channel's "
            "centreline %.4g mm: check the centre and the scale. ", rmm, R);
    return DL_OK;
}

/* The angle's unit: given, from the header, or detected from the steps (a
 * wrap by 360 or 2 pi, a step above pi) or from the angle of (x, y).
 * DL_ANGLE_AUTO: it cannot be told. */
static dl_angle_unit angle_unit(const conv *v, const char **why, double *maxabs_out)
{
    const dl_table *tb = v->tb;
    const cols *c = &v->c;
    const raw *r = &v->r;
    char n[128];
    norm(n, sizeof n, tb->names[c->theta]);
    dl_angle_unit au = v->o->angle;
    *why = "given";
    double maxabs = 0;
    for (size_t i = 0; i < r->n; i++)
        maxabs = fmax(maxabs, fabs(r->th[i]));
    *maxabs_out = maxabs;
    if (au == DL_ANGLE_AUTO) {
        if (strstr(n, "deg") || strstr(n, "\xC2\xB0")) {
            au = DL_ANGLE_DEG;
            *why = "from the header";
        } else if (strstr(n, "rad")) {
            au = DL_ANGLE_RAD;
            *why = "from the header";
        }
    }
    if (au != DL_ANGLE_AUTO)
        return au;
    /* A value above pi alone proves nothing: an unwrapped radian
     * angle grows without bound.  Only the frame-to-frame steps
     * tell: a wrap by ~360 means degrees, a wrap by ~2 pi (values
     * within +-2 pi) radians, and a step above pi that is no wrap is
     * impossible for a tracked angle in radians (it could not be
     * unwrapped).  The windows (+-60 degrees, +-1 rad) leave room
     * for the droplet's own motion between the two frames. */
    size_t wrap_deg = 0, wrap_rad = 0, big = 0;
    for (size_t i = 1; i < r->n; i++) {
        double d = fabs(r->th[i] - r->th[i - 1]);
        if (fabs(d - 360) < 60)
            wrap_deg++;
        else if (fabs(d - 2 * M_PI) < 1.0)
            wrap_rad++;
        else if (d > M_PI)
            big++;
    }
    if (wrap_deg > 0 && wrap_rad == 0) {
        *why = "detected: it wraps by 360";
        return DL_ANGLE_DEG;
    }
    if (wrap_rad > 0 && wrap_deg == 0 && big == 0 && maxabs <= 2 * M_PI + 1e-6) {
        *why = "detected: it wraps by 2 pi";
        return DL_ANGLE_RAD;
    }
    if (big > 0 && wrap_rad == 0) {
        *why = "detected: frame-to-frame steps exceed pi";
        return DL_ANGLE_DEG;
    }
    if (c->x >= 0 && c->y >= 0) {
        /* compare with the angle of (x, y) about the origin */
        double sdeg = 0, srad = 0;
        size_t m = 0;
        dl_err ignored;
        for (size_t i = 0; i < tb->nrows && m < 200; i++) {
            double x, y, th;
            if (dl_table_number(tb, i, (size_t)c->x, &x, &ignored) != DL_OK ||
                dl_table_number(tb, i, (size_t)c->y, &y, &ignored) != DL_OK ||
                dl_table_number(tb, i, (size_t)c->theta, &th, &ignored) != DL_OK)
                continue;
            if (isnan(x) || isnan(y) || isnan(th))
                continue;
            double a = atan2(y, x);
            srad += fabs(remainder(th - a, 2 * M_PI));
            sdeg += fabs(remainder(th * M_PI / 180 - a, 2 * M_PI));
            m++;
        }
        if (m > 0 && srad < sdeg) {
            *why = "detected: it matches the angle of (x, y) in radians";
            return DL_ANGLE_RAD;
        }
        if (m > 0) {
            *why = "detected: it matches the angle of (x, y) in degrees";
            return DL_ANGLE_DEG;
        }
    }
    return DL_ANGLE_AUTO;
}

/* Positions from an angle column: R_c times the unwrapped angle. */
static dl_status positions_theta(conv *v, dl_err *err)
{
    const dl_table *tb = v->tb;
    const cols *c = &v->c;
    dl_obs *obs = v->obs;
    const raw *r = &v->r;
    double R = v->o->radius_mm;
    const char *why;
    double maxabs;
    dl_angle_unit au = angle_unit(v, &why, &maxabs);
    if (au == DL_ANGLE_AUTO) {
        char why2[300];
        snprintf(why2, sizeof why2, "column %ld ('%s'): the angles (|angle| up to %.4g) may be "
                 "radians or degrees: no wrap by 360 or 2 pi and no step above pi tells",
                 c->theta + 1, tb->names[c->theta], maxabs);
        need(&v->miss, "--angle-unit deg|rad", why2, "%s:%ld: %s; give --angle-unit deg|rad",
             v->name, tb->header_line, why2);
        return DL_OK;
    }
    if (v->miss.n)
        return DL_OK;
    double k = au == DL_ANGLE_DEG ? M_PI / 180 : 1.0;
    for (size_t i = 0; i < r->n; i++) {
        /* beyond a million turns an angle has lost the digits that place
         * the droplet (1e308 degrees read as x = 0): a corrupt cell */
        if (!(fabs(r->th[i] * k) <= 2e6 * M_PI))
            return dl_fail(err, DL_EINVAL,
                           "%s:%ld: column %ld ('%s'): angle %g %s: allowed up to a million "
                           "turns",
                           v->name, r->line[i], c->theta + 1, tb->names[c->theta], r->th[i],
                           au == DL_ANGLE_DEG ? "degrees" : "radians");
        obs->x_mm[i] = r->th[i] * k;
    }
    size_t first = 0;
    const size_t big = unwrap(obs->x_mm, r->n, &first);
    for (size_t i = 0; i < r->n; i++)
        obs->x_mm[i] *= R;
    dl_appendf(obs->how, sizeof obs->how, "Position = R_c * column '%s' in %s (%s), unwrapped, R_c = %g mm. ",
        tb->names[c->theta], au == DL_ANGLE_DEG ? "degrees" : "radians", why, R);
    caution_big_steps(obs, big, big ? r->line[first] : 0);
    return DL_OK;
}

/* The notes on skipped rows and cells, and the frame rate. */
static dl_status finish_obs(conv *v, dl_err *err)
{
    const dl_table *tb = v->tb;
    dl_obs *obs = v->obs;
    const raw *r = &v->r;
    if (v->unmarked)
        dl_appendf(obs->how, sizeof obs->how, "%zu unmarked row(s) skipped. ", v->unmarked);
    if (tb->overfull_text)
        dl_appendf(obs->how, sizeof obs->how,
                   "CAUTION: %zu row(s) hold more cells than the header names (first at line "
                   "%ld); the cells past the last column were dropped: check those rows. ",
                   tb->overfull, tb->overfull_line);
    else if (tb->overfull)
        dl_appendf(obs->how, sizeof obs->how,
                   "%zu row(s) end with an extra empty cell (first at line %ld): ignored. ",
                   tb->overfull, tb->overfull_line);
    /* the frame rate from the whole span and the frame numbers; a track off
     * any fixed rate (observe does not need one) falls back on the median
     * step */
    long *fr = malloc(r->n * sizeof *fr);
    double dt;
    dl_err ge;
    if (!fr)
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", v->name);
    dl_status st = DL_OK;
    if (dl_frame_grid(r->t, r->n, v->use_frames ? v->o->fps : 0, obs->t_round_s, fr, &dt, &ge) ==
        DL_OK) {
        obs->frame_rate_hz = 1.0 / dt;
    } else {
        double step;
        st = dl_median_step(r->t, r->n, &step, err);
        obs->frame_rate_hz = 1.0 / step;
        if (st == DL_OK)
            dl_appendf(obs->how, sizeof obs->how,
                       "The times are not on a fixed frame rate (%s). ", ge.msg);
    }
    free(fr);
    if (st != DL_OK)
        return st;
    obs->delim = tb->delim;
    obs->decimal_comma = tb->decimal_comma;
    return DL_OK;
}

/* Every option still missing, in one message (one alone: its own). */
static dl_status report_missing(const conv *v, dl_err *err)
{
    if (v->miss.n == 1) {
        *err = v->miss.alone;
        return DL_EINVAL;
    }
    return dl_fail(err, DL_EINVAL, "%s:%ld: %d options are needed for this file: %s", v->name,
                   v->tb->header_line, v->miss.n, v->miss.list);
}

static dl_status convert_cols(const dl_table *tb, const unsigned char *use, const char *title,
                              const dl_obs_opts *o, dl_obs *obs, dl_err *err)
{
    conv v = {.tb = tb, .use = use, .o = o, .obs = obs, .name = tb->name};
    dl_status st = find_cols(&v, err);
    if (st != DL_OK)
        return st;
    pick_format(&v, title);
    if ((st = time_source(&v, err)) != DL_OK || (st = position_source(&v, err)) != DL_OK)
        return st;
    if ((st = choose_particle(&v, err)) != DL_OK)
        goto out;
    pixel_needs(&v);
    if ((st = read_rows(&v, err)) != DL_OK) {
        /* the stand-ins for what is missing (frames for times, the longest
         * particle) may cause what failed: the missing options first */
        if (st == DL_EINVAL && v.miss.n)
            st = report_missing(&v, err);
        goto out;
    }
    obs->t_s = malloc(v.r.n * sizeof *obs->t_s);
    obs->x_mm = malloc(v.r.n * sizeof *obs->x_mm);
    if (!obs->t_s || !obs->x_mm) {
        st = dl_fail(err, DL_ENOMEM, "%s: out of memory", v.name);
        goto out;
    }
    obs->n = v.r.n;
    memcpy(obs->t_s, v.r.t, v.r.n * sizeof *v.r.t);
    st = v.src == FROM_THETA ? positions_theta(&v, err) : positions_xy(&v, err);
    if (st == DL_OK && v.miss.n)
        st = report_missing(&v, err);
    if (st == DL_OK)
        st = finish_obs(&v, err);
out:
    raw_free(&v.r);
    return st;
}

/* Chooses the track of a multi-track Tracker export (its name above its
 * columns) and converts it. */
static dl_status convert(const dl_table *tb, const dl_obs_opts *o, dl_obs *obs,
                         dl_err *err)
{
    const char *names[64];
    size_t nt = 0;
    for (size_t c = 0; c < tb->ncols; c++) {
        const char *g = tb->group[c];
        int seen = 0;
        for (size_t k = 0; k < nt && g; k++)
            seen |= strcmp(names[k], g) == 0;
        if (g && !seen && nt < 64)
            names[nt++] = g;
    }
    char list[400] = "";
    for (size_t k = 0; k < nt; k++)
        dl_appendf(list, sizeof list, "%s'%s'", k ? ", " : "", names[k]);
    if (nt < 2) {
        if (o->track[0] && nt == 1 && !same_track(names[0], o->track))
            return dl_fail(err, DL_EINVAL, "%s:%ld: --track '%s': this export holds one track, "
                           "'%s'", tb->name, tb->header_line - 1, o->track, names[0]);
        if (o->track[0] && nt == 0)
            return dl_fail(err, DL_EINVAL, "%s: --track '%s': this file names no track (Tracker "
                           "writes the track's name above the column names)", tb->name,
                           o->track);
        return convert_cols(tb, NULL, tb->title, o, obs, err);
    }
    if (!o->track[0])
        return dl_fail(err, DL_EINVAL, "%s:%ld: %zu tracks in this Tracker export (%s): choose "
                       "one with --track NAME", tb->name, tb->header_line - 1, nt, list);
    const char *pick = NULL;
    for (size_t k = 0; k < nt && !pick; k++)
        if (same_track(names[k], o->track))
            pick = names[k];
    if (!pick)
        return dl_fail(err, DL_EINVAL, "%s:%ld: --track '%s': no such track; the tracks are %s",
                       tb->name, tb->header_line - 1, o->track, list);
    unsigned char *use = malloc(tb->ncols);
    if (!use)
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", tb->name);
    for (size_t c = 0; c < tb->ncols; c++)
        use[c] = !tb->group[c] || strcmp(tb->group[c], pick) == 0;
    dl_status st = convert_cols(tb, use, pick, o, obs, err);
    free(use);
    return st;
}

dl_status dl_frame_grid(const double *t, size_t n, double fps, double t_round_s, long *frame,
                        double *dt_s, dl_err *err)
{
    if (n < 2)
        return dl_fail(err, DL_EINVAL, "%zu time(s): at least 2 needed for a frame rate", n);
    double dt;
    if (fps > 0) {
        dt = 1.0 / fps;
    } else {
        dl_status st = dl_median_step(t, n, &dt, err);
        if (st != DL_OK)
            return st;
    }
    if (!(dt > 0) || !isfinite(dt))
        return dl_fail(err, DL_EINVAL, "the times do not increase");
    if ((t[n - 1] - t[0]) / dt > 5e7)
        return dl_fail(err, DL_EINVAL, "%.3g frames: too long a recording",
                       (t[n - 1] - t[0]) / dt);
    /* Frame numbers step by step from the first estimate (each step is a
     * few frames at most, so its rounding is safe even where the estimate
     * is off by a few per cent), then the period from all of them. */
    frame[0] = 0;
    for (size_t i = 1; i < n; i++) {
        double k = round((t[i] - t[i - 1]) / dt);
        frame[i] = frame[i - 1] + (k < 1 ? 1 : (long)k);
    }
    double a = t[0];
    double *kk = malloc(n * sizeof *kk);
    if (!kk)
        return dl_fail(err, DL_ENOMEM, "out of memory for %zu frames", n);
    for (int pass = 0; pass < 3; pass++) {
        for (size_t i = 0; i < n; i++)
            kk[i] = (double)frame[i];
        if (fps > 0) {
            double s = 0;
            for (size_t i = 0; i < n; i++)
                s += t[i] - kk[i] * dt;
            a = s / (double)n;
        } else {
            double c0, c1, v00, v01, v11, ss;
            if (frame[n - 1] <= 0 ||
                gsl_fit_linear(kk, 1, t, 1, n, &c0, &c1, &v00, &v01, &v11, &ss) != 0 ||
                !(c1 > 0)) {
                free(kk);
                return dl_fail(err, DL_EINVAL, "the times give no frame period");
            }
            a = c0;
            dt = c1;
            /* absurd times (a fit to garbage) must not overflow lround */
            if ((t[n - 1] - t[0]) / dt > 5e7 || fabs(t[0] - a) / dt > 5e7) {
                free(kk);
                return dl_fail(err, DL_EINVAL, "the times give no frame period");
            }
        }
        /* renumber on the refined grid (a long gap is counted right) */
        for (size_t i = 0; i < n; i++)
            frame[i] = lround((t[i] - a) / dt);
        long k0 = frame[0];
        for (size_t i = 0; i < n; i++)
            frame[i] -= k0;
        a += (double)k0 * dt;
    }
    free(kk);
    /* a quarter frame (irregular sampling) plus what the written times'
     * rounding can move them (both the time and the fitted grid) */
    double tol = 0.25 * dt + 2 * t_round_s;
    for (size_t i = 0; i < n; i++) {
        double off = t[i] - (a + (double)frame[i] * dt);
        if (fabs(off) > tol || (i > 0 && frame[i] <= frame[i - 1]))
            return dl_fail(err, DL_EINVAL,
                           "time %zu (%.9g s) is %.2f frames off the grid of %.6g s (%.6g "
                           "frames/s, %s)",
                           i + 1, t[i], off / dt, dt, 1 / dt,
                           fps > 0 ? "from --fps" : "from the whole span");
    }
    *dt_s = dt;
    return DL_OK;
}

/* A Tracker project: its chosen point-mass track, in world coordinates,
 * through the same column mapping as a text export (a table "frame, t,
 * x (unit), y (unit)" titled with the track's name). */
static dl_status observe_trk(const char *data, size_t len, const char *name,
                             const dl_obs_opts *o, dl_obs *obs, dl_err *err)
{
    dl_trk trk;
    dl_status st = dl_trk_parse(data, len, name, &trk, err);
    if (st != DL_OK)
        return st;
    char list[400] = "";
    for (size_t k = 0; k < trk.ntracks; k++)
        dl_appendf(list, sizeof list, "%s'%s' (%zu frames)", k ? ", " : "", trk.tracks[k].name,
                   trk.tracks[k].n);
    const dl_trk_track *tr = NULL;
    if (trk.ntracks == 0) {
        char what[300] = "";
        if (trk.version[0])
            dl_appendf(what, sizeof what, " (Tracker %s)", trk.version);
        if (trk.models[0])
            dl_appendf(what, sizeof what, ": only the model track(s) %s, which Tracker "
                       "computes, not measurements", trk.models);
        st = dl_fail(err, DL_EINVAL,
                     "%s: a Tracker project with no point-mass track%s; nothing was marked on "
                     "the video: in Tracker add a Point Mass, mark the droplet in each frame "
                     "and save the project (or export its data: File > Export > Data)",
                     name, what);
        goto out;
    }
    if (o->track[0]) {
        for (size_t k = 0; k < trk.ntracks && !tr; k++)
            if (same_track(trk.tracks[k].name, o->track))
                tr = &trk.tracks[k];
        if (!tr) {
            st = dl_fail(err, DL_EINVAL, "%s: --track '%s': no such point-mass track; the "
                         "project has %s", name, o->track, list);
            goto out;
        }
    } else if (trk.ntracks > 1) {
        st = dl_fail(err, DL_EINVAL, "%s: a Tracker project with %zu point-mass tracks, %s: "
                     "choose one with --track NAME", name, trk.ntracks, list);
        goto out;
    } else {
        tr = &trk.tracks[0];
    }
    const char *unit = trk.length_unit;
    if (strcmp(unit, "m") && strcmp(unit, "cm") && strcmp(unit, "mm") && strcmp(unit, "px")) {
        st = dl_fail(err, DL_EINVAL, "%s: the project's length unit is '%s': droplab reads mm, "
                     "cm, m or (uncalibrated) pixels; change it in Tracker (the coordinate "
                     "system's unit) and save again", name, unit[0] ? unit : "(none)");
        goto out;
    }
    dl_strbuf b = {0};
    dl_strbuf_printf(&b, "%s\nframe\tt (s)\tx (%s)\ty (%s)\n", tr->name, unit, unit);
    for (size_t i = 0; i < tr->n; i++)
        dl_strbuf_printf(&b, "%ld\t%.17g\t%.17g\t%.17g\n", tr->frame[i], tr->t_s[i], tr->x[i], tr->y[i]);
    if (b.oom) {
        free(b.s);
        st = dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
        goto out;
    }
    char tname[400];
    snprintf(tname, sizeof tname, "%s (track '%s', as a table)", name, tr->name);
    dl_obs_opts oo = *o;
    oo.track[0] = '\0';
    oo.format = DL_OBS_TRACKER;
    oo.delimiter = '\t';
    dl_table tb;
    dl_table_opts to = {'\t', 0};
    st = dl_table_parse(b.s, b.n, tname, &to, &tb, err);
    free(b.s);
    if (st != DL_OK)
        goto out;
    st = convert(&tb, &oo, obs, err);
    dl_table_free(&tb);
    if (st == DL_OK) {
        char how[sizeof obs->how];
        snprintf(how, sizeof how,
                 "Tracker project (.trk%s%s): track '%s', %zu marked frames, %.6g ms a frame "
                 "(%.6g frames/s) from the clip; positions converted from pixels with the "
                 "project's coordinate system (origin %.5g, %.5g px, x axis at %.4g deg, "
                 "%.6g px per %s). ",
                 trk.version[0] ? ", Tracker " : "", trk.version, tr->name, tr->n,
                 1e3 * trk.frame_dt_s, 1.0 / trk.frame_dt_s, trk.xorigin, trk.yorigin,
                 trk.angle_rad * 180 / M_PI, trk.xscale, unit);
        dl_appendf(how, sizeof how, "%s", obs->how);
        snprintf(obs->how, sizeof obs->how, "%s", how);
        obs->format = DL_OBS_TRK;
    }
out:
    dl_trk_free(&trk);
    return st;
}

dl_status dl_obs_parse(const char *text, size_t len, const char *name,
                           const dl_obs_opts *o, dl_obs *obs, dl_err *err)
{
    memset(obs, 0, sizeof *obs);
    if (!(o->radius_mm > 0) || !(o->wavelength_mm > 0))
        return dl_fail(err, DL_EINVAL, "channel radius and wavelength must be positive");
    dl_file_kind kind = dl_file_sniff(text, len);
    if (kind == DL_FILE_XML) {
        dl_status st = observe_trk(text, len, name, o, obs, err);
        if (st != DL_OK)
            dl_obs_free(obs);
        return st;
    }
    if (kind == DL_FILE_ZIP || kind == DL_FILE_OLE2 || kind == DL_FILE_SOUND ||
        kind == DL_FILE_IMAGE)
        return dl_fail(err, DL_EINVAL,
                       "%s: %s, not a track: droplab observe reads Tracker's text export (File "
                       "> Export > Data) or .trk project, trackpy's CSV, or a CSV of t and x, y",
                       name,
                       kind == DL_FILE_ZIP    ? "a zip archive (a phyphox export or a workbook)"
                       : kind == DL_FILE_OLE2 ? "an Excel 97-2003 workbook (.xls)"
                       : kind == DL_FILE_IMAGE
                           ? "an image (a video frame?): track the droplet first (Tracker, "
                             "trackpy)"
                           : "a sound file");
    dl_table tb;
    dl_table_opts to = {o->delimiter, -1};
    dl_status st = dl_table_parse(text, len, name, &to, &tb, err);
    if (st != DL_OK)
        return st;
    st = convert(&tb, o, obs, err);
    dl_table_free(&tb);
    if (st != DL_OK)
        dl_obs_free(obs);
    return st;
}

dl_status dl_obs_read(const char *path, const dl_obs_opts *o, dl_obs *obs, dl_err *err)
{
    memset(obs, 0, sizeof *obs);
    char *text;
    size_t len;
    dl_status st = dl_read_file(path, &text, &len, err);
    if (st != DL_OK)
        return st;
    st = dl_obs_parse(text, len, path, o, obs, err);
    free(text);
    return st;
}
