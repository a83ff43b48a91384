/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_accel.h"
#include "dl_params.h"
#include "dl_time.h"

#include <ctype.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_fit.h>
#include <gsl/gsl_multifit.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <sndfile.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zip.h>

#include "dl_sheet.h"
#include "dl_table.h"

void dl_accel_free(dl_accel_series *s)
{
    free(s->t);
    for (int k = 0; k < 3; k++)
        free(s->a[k]);
    memset(s, 0, sizeof *s);
}

/* ---- column names ------------------------------------------------------ */

static void lower(char *dst, size_t size, const char *src)
{
    size_t i = 0;
    for (; src[i] && i + 1 < size; i++)
        dst[i] = (char)tolower((unsigned char)src[i]);
    dst[i] = '\0';
}

/* A letter standing alone as a word: "acceleration x (m/s^2)", "a_z", "az". */
static int axis_letter(const char *lname)
{
    size_t n = strlen(lname);
    for (size_t i = 0; i < n; i++) {
        char c = lname[i];
        if (c != 'x' && c != 'y' && c != 'z')
            continue;
        int before = i == 0 || !isalpha((unsigned char)lname[i - 1]) ||
                     (i == 1 && lname[0] == 'a') ||
                     (i >= 3 && strncmp(lname + i - 3, "acc", 3) == 0);
        int after = i + 1 == n || !isalpha((unsigned char)lname[i + 1]);
        if (before && after)
            return c - 'x';
    }
    return -1;
}

static int is_time_name(const char *l)
{
    return strstr(l, "time") || strcmp(l, "t") == 0 || strncmp(l, "t_", 2) == 0 ||
           strncmp(l, "t (", 3) == 0 || strncmp(l, "t[", 2) == 0 || strncmp(l, "t [", 3) == 0 ||
           strcmp(l, "seconds_elapsed") == 0;
}

/* Unit factor to SI from a header's text; 0 if none found. */
static double time_unit(const char *l)
{
    if (strstr(l, "(ns)") || strstr(l, "[ns]") || strstr(l, "_ns"))
        return 1e-9;
    if (strstr(l, "(ms)") || strstr(l, "[ms]") || strstr(l, "_ms"))
        return 1e-3;
    if (strstr(l, "(us)") || strstr(l, "[us]") || strstr(l, "_us") || strstr(l, "(µs)"))
        return 1e-6;
    if (strstr(l, "(s)") || strstr(l, "[s]") || strstr(l, "_s") || strcmp(l, "t") == 0 ||
        strcmp(l, "seconds_elapsed") == 0)
        return 1.0;
    return 0.0;
}

/* A unit of acceleration: its factor to m/s^2 (g for "g"); 0 if u is not
 * one.  u is the whole unit text, so "m" (altitude), "m/s" (speed) and
 * "rad/s" never pass. */
static double accel_unit(const char *u, double g)
{
    static const struct {
        const char *prefix;
        double factor;
    } pre[] = {{"mm", 1e-3}, {"cm", 1e-2}, {"m", 1.0}};
    static const char *const forms[] = {"/s^2", "/s\xc2\xb2", "/s2", "/s/s", " s^-2",
                                        "_per_s2", "_s2", "_per_s^2", "/s**2"};
    for (size_t k = 0; k < sizeof pre / sizeof pre[0]; k++) {
        size_t pl = strlen(pre[k].prefix);
        if (strncmp(u, pre[k].prefix, pl) != 0)
            continue;
        for (size_t f = 0; f < sizeof forms / sizeof forms[0]; f++)
            if (strcmp(u + pl, forms[f]) == 0)
                return pre[k].factor;
    }
    if (strcmp(u, "g") == 0 || strcmp(u, "g0") == 0 || strcmp(u, "gee") == 0)
        return g;
    return 0.0;
}

/* Units written as a suffix after '_' that are not accelerations: such a
 * column is never read as one ("alt_m", "gyro_x_rad_s"). */
static int other_suffix_unit(const char *u)
{
    static const char *const units[] = {"m", "s", "ms", "us", "ns", "rad_s", "rad_per_s",
                                        "deg_s", "deg_per_s", "dps", "ut", "hpa", "pa", "lx",
                                        "deg", "rad", "m_s", "m_per_s", "mps", "km", "km_h"};
    for (size_t k = 0; k < sizeof units / sizeof units[0]; k++)
        if (strcmp(u, units[k]) == 0)
            return 1;
    return 0;
}

/* A header split into its name and its unit: the unit is the text in the
 * last (...) or [...], else a recognised unit after a '_' ("az_m_per_s2",
 * "a_g", "alt_m"); "" if none.  The name is what comes before. */
static void split_unit(const char *l, double g, char *base, size_t bsize, char *u, size_t usize)
{
    u[0] = '\0';
    const char *o = strrchr(l, '('), *c = o ? strchr(o, ')') : NULL;
    if (!o || !c) {
        o = strrchr(l, '[');
        c = o ? strchr(o, ']') : NULL;
    }
    if (o && c && c > o + 1) {
        size_t n = (size_t)(c - o - 1);
        snprintf(u, usize, "%.*s", (int)(n < usize ? n : usize - 1), o + 1);
        size_t k = (size_t)(o - l);
        while (k > 0 && l[k - 1] == ' ')
            k--;
        snprintf(base, bsize, "%.*s", (int)(k < bsize ? k : bsize - 1), l);
        return;
    }
    for (const char *us = strchr(l, '_'); us; us = strchr(us + 1, '_'))
        if (accel_unit(us + 1, g) > 0 || other_suffix_unit(us + 1)) {
            snprintf(u, usize, "%s", us + 1);
            size_t k = (size_t)(us - l);
            snprintf(base, bsize, "%.*s", (int)(k < bsize ? k : bsize - 1), l);
            return;
        }
    snprintf(base, bsize, "%s", l);
}

/* The name says acceleration: "acceleration x", "accel_z", "acc z", "a",
 * "ax", "a_z", "az_m_per_s2".  Not "altitude" (a word starting with a) or
 * "accuracy" (GPS). */
static int is_accel_name(const char *base)
{
    if (strstr(base, "accel") || strstr(base, "beschleunigung") || strstr(base, "aceleraç") ||
        strstr(base, "acelerac"))
        return 1;
    for (const char *p = strstr(base, "acc"); p; p = strstr(p + 1, "acc"))
        if ((p == base || !isalpha((unsigned char)p[-1])) && !isalpha((unsigned char)p[3]))
            return 1;
    if (base[0] != 'a')
        return 0;
    const char *p = base + 1;
    if (*p == '_' || *p == ' ')
        p++;
    if (*p == 'x' || *p == 'y' || *p == 'z')
        p++;
    return *p == '\0' || *p == '_' || *p == ' ';
}

/* A bare axis name: "x", "z", "X (m/s^2)" (a phyphox export renamed),
 * Sensor Logger's "z". */
static int is_bare_axis(const char *base)
{
    return (base[0] == 'x' || base[0] == 'y' || base[0] == 'z') &&
           (base[1] == '\0' || base[1] == '_' || base[1] == ' ');
}

/* Gravity for g units: the caller's (the lab file's), else the registry's
 * default, never a second copy of the constant. */
static double gravity_m_s2(const dl_accel_read_opts *o)
{
    if (o && o->g_m_s2 > 0)
        return o->g_m_s2;
    dl_params p;
    dl_params_default(&p);
    return p.gravity_mm_s2 / 1000.0;
}

/* What a file without acceleration columns is, for the refusal. */
static void what_it_is(const dl_table *tb, char *buf, size_t size)
{
    int gps = 0, gyro = 0, mag = 0, light = 0, pressure = 0;
    char l[256], cols[300] = "";
    for (size_t c = 0; c < tb->ncols; c++) {
        lower(l, sizeof l, tb->names[c]);
        gps |= strstr(l, "latitude") || strstr(l, "longitude");
        gyro |= strstr(l, "gyro") || strstr(l, "rad/s") || strstr(l, "deg/s");
        mag |= strstr(l, "magnetic") || strstr(l, "µt") || strstr(l, "\xc2\xb5t") ||
               strstr(l, "(ut)");
        light |= strstr(l, "illuminance") || strstr(l, "(lx)");
        pressure |= strstr(l, "pressure") || strstr(l, "(hpa)");
        if (tb->names[c][0])
            dl_appendf(cols, sizeof cols, "%s'%s'", cols[0] ? ", " : "", tb->names[c]);
    }
    const char *kind = gps        ? "a GPS (location) export"
                       : gyro     ? "a gyroscope export (rotation rates)"
                       : mag      ? "a magnetometer export"
                       : light    ? "a light-sensor export"
                       : pressure ? "a pressure-sensor export"
                                  : "a table";
    snprintf(buf, size, "%s: no acceleration columns (it has %s); record 'Acceleration "
             "(without g)' or 'Acceleration with g' in phyphox, or give a CSV naming a time "
             "column and e.g. 'Acceleration z (m/s^2)', 'az_m_per_s2' or 'a (g)'",
             kind, cols);
}

/* ---- CSV ---------------------------------------------------------------- */

/* The columns a table's header names: time, the three axes and an
 * acceleration naming no axis, with the factors of their units (0: none
 * given). */
typedef struct accel_cols {
    long tcol;
    int tcol_rank; /* 3: seconds_elapsed, 2: a time with a unit, 1: a time */
    long acol[3];
    double au[3];
    long plain; /* an acceleration column naming no axis */
    double plain_u;
} accel_cols;

static void find_columns(const dl_table *tb, double g, accel_cols *k)
{
    *k = (accel_cols){-1, 0, {-1, -1, -1}, {0, 0, 0}, -1, 0};
    char l[256], base[256], u[64];
    for (size_t c = 0; c < tb->ncols; c++) {
        lower(l, sizeof l, tb->names[c]);
        split_unit(l, g, base, sizeof base, u, sizeof u);
        if (is_time_name(l)) {
            /* Sensor Logger writes 'time' (ns since 1970) and
             * 'seconds_elapsed': the latter is the recording's clock */
            int rank = strcmp(l, "seconds_elapsed") == 0 ? 3 : time_unit(l) > 0 ? 2 : 1;
            if (rank > k->tcol_rank) {
                k->tcol = (long)c;
                k->tcol_rank = rank;
            }
            continue;
        }
        if (strstr(l, "abs") || strstr(l, "magnitude") || strstr(l, "norm"))
            continue; /* phyphox's |a|: not a component */
        /* an acceleration by its name and its unit: a unit given that is not
         * one of acceleration (m, m/s, rad/s, µT) is never overridden, and a
         * bare axis ("x", Sensor Logger's "z") counts only without a unit
         * or with an acceleration unit */
        double f = u[0] ? accel_unit(u, g) : 1.0;
        if (!(f > 0))
            continue;
        int named = is_accel_name(base), bare = is_bare_axis(base);
        if (!named && !bare)
            continue;
        int ax = axis_letter(base);
        if (ax >= 0 && k->acol[ax] < 0) {
            k->acol[ax] = (long)c;
            k->au[ax] = u[0] ? f : 0.0;
        } else if (ax < 0 && named && k->plain < 0) {
            k->plain = (long)c;
            k->plain_u = u[0] ? f : 0.0;
        }
    }
}

/* The time column's factor to seconds (*epoch_guess: nanoseconds since
 * 1970, to be counted from the first sample), noted in s->notes. */
static double time_factor(const dl_table *tb, const accel_cols *k, dl_accel_series *s,
                          int *epoch_guess)
{
    char l[256];
    lower(l, sizeof l, tb->names[k->tcol]);
    if (k->tcol_rank == 3)
        dl_appendf(s->notes, sizeof s->notes, "time from column '%s' (Sensor Logger's seconds "
                   "since the start); ", tb->names[k->tcol]);
    double tu = time_unit(l);
    *epoch_guess = 0;
    if (tu != 0.0)
        return tu;
    /* No unit: seconds, unless the numbers are far too large for a
     * recording's seconds (Sensor Logger's 'time' counts nanoseconds
     * since 1970: 1.7e18). */
    double first = NAN;
    for (size_t r = 0; r < tb->nrows && isnan(first); r++)
        if (dl_table_number(tb, r, (size_t)k->tcol, &first, NULL) != DL_OK)
            break;
    if (first > 1e16) {
        *epoch_guess = 1;
        dl_appendf(s->notes, sizeof s->notes, "time column '%s' names no unit and holds "
                   "%.4g: read as nanoseconds since 1970 (as Sensor Logger writes it); ",
                   tb->names[k->tcol], first);
        return 1e-9;
    }
    dl_appendf(s->notes, sizeof s->notes, "time column '%s' names no unit: seconds assumed; ",
         tb->names[k->tcol]);
    return 1.0;
}

/* The rows with a timestamp into s (times increasing, in seconds). */
static dl_status read_samples(const dl_table *tb, const accel_cols *k, double tu,
                              int epoch_guess, dl_accel_series *s, dl_err *err)
{
    const long tcol = k->tcol;
    s->t = malloc((tb->nrows + 1) * sizeof *s->t);
    for (int a = 0; a < 3; a++)
        if (k->acol[a] >= 0)
            s->a[a] = malloc((tb->nrows + 1) * sizeof *s->a[a]);
    if (!s->t || (k->acol[0] >= 0 && !s->a[0]) || (k->acol[1] >= 0 && !s->a[1]) ||
        (k->acol[2] >= 0 && !s->a[2]))
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", tb->name);
    size_t n = 0;
    long prev_line = 0;
    double t_first = NAN;
    for (size_t r = 0; r < tb->nrows; r++) {
        double t;
        dl_status st = dl_table_number(tb, r, (size_t)tcol, &t, err);
        if (st != DL_OK)
            return st;
        if (isnan(t))
            continue; /* a row without a timestamp carries nothing usable */
        if (epoch_guess) {
            /* from the first sample: 1.7e9 s would leave 2e-7 s of digits */
            if (isnan(t_first))
                t_first = t;
            t -= t_first;
        }
        t *= tu;
        if (n > 0 && !(t > s->t[n - 1]))
            return dl_fail(err, DL_EINVAL,
                           "%s:%ld: column %ld ('%s'): time %.9g s does not increase (line %ld "
                           "has %.9g s)",
                           tb->name, tb->line[r], tcol + 1, tb->names[tcol], t, prev_line,
                           s->t[n - 1]);
        for (int a = 0; a < 3; a++) {
            if (k->acol[a] < 0)
                continue;
            double v;
            if ((st = dl_table_number(tb, r, (size_t)k->acol[a], &v, err)) != DL_OK)
                return st;
            s->a[a][n] = v * k->au[a];
        }
        s->t[n++] = t;
        prev_line = tb->line[r];
    }
    s->n = n;
    return DL_OK;
}

static dl_status from_table(const dl_table *tb, const dl_accel_read_opts *o,
                            dl_accel_series *s, dl_err *err)
{
    accel_cols k;
    find_columns(tb, gravity_m_s2(o), &k);
    /* a number past the header is refused here (Tracker's stray cells are
     * not phone exports): "0.01,9,9.1" is a decimal comma in a comma
     * separated file, where dropping the cell would read 9 for 9.1 */
    if (tb->overfull_text)
        return dl_fail(err, DL_EINVAL,
                       "%s:%ld: column %zu: more cells than the header (line %ld) names (%zu): "
                       "a decimal comma in a comma-separated file, or a stray delimiter",
                       tb->name, tb->overfull_line, tb->ncols + 1, tb->header_line, tb->ncols);
    if (k.tcol < 0)
        return dl_fail(err, DL_EINVAL,
                       "%s:%ld: no time column: expected a header naming it 'Time (s)', 't_s', "
                       "'time', 'seconds_elapsed' or 't'",
                       tb->name, tb->header_line);
    if (k.acol[0] < 0 && k.acol[1] < 0 && k.acol[2] < 0) {
        if (k.plain < 0) {
            char what[600];
            what_it_is(tb, what, sizeof what);
            return dl_fail(err, DL_EINVAL, "%s:%ld: %s", tb->name, tb->header_line, what);
        }
        k.acol[2] = k.plain;
        k.au[2] = k.plain_u;
        dl_appendf(s->notes, sizeof s->notes, "column '%s' (names no axis) taken as vertical (z); ",
             tb->names[k.plain]);
    }
    const long used[] = {k.tcol, k.acol[0], k.acol[1], k.acol[2]};
    for (size_t i = 0; i < 4; i++) {
        dl_status su = dl_table_unique(tb, used[i], err);
        if (su != DL_OK)
            return su;
    }
    int epoch_guess;
    const double tu = time_factor(tb, &k, s, &epoch_guess);
    for (int a = 0; a < 3; a++) {
        if (k.acol[a] < 0)
            continue;
        if (k.au[a] == 0.0) {
            k.au[a] = 1.0;
            dl_appendf(s->notes, sizeof s->notes, "column '%s' names no unit: m/s^2 assumed; ",
                 tb->names[k.acol[a]]);
        }
        snprintf(s->axis_name[a], sizeof s->axis_name[a], "%s", tb->names[k.acol[a]]);
    }
    dl_status st = read_samples(tb, &k, tu, epoch_guess, s, err);
    if (st != DL_OK)
        return st;
    if (s->n == 0)
        return dl_fail(err, DL_EINVAL, "%s: no row with a timestamp after the header (line %ld)",
                       tb->name, tb->header_line);
    if (tb->overfull)
        dl_appendf(s->notes, sizeof s->notes, "%zu row(s) with cells past the header (first at "
                   "line %ld) read without them; ", tb->overfull, tb->overfull_line);
    return DL_OK;
}

dl_status dl_accel_parse_csv(const char *text, size_t len, const char *name,
                             const dl_accel_read_opts *o, dl_accel_series *s, dl_err *err)
{
    memset(s, 0, sizeof *s);
    dl_table tb;
    dl_table_opts to = {0, -1};
    dl_status st = dl_table_parse(text, len, name, &to, &tb, err);
    if (st != DL_OK)
        return st;
    st = from_table(&tb, o, s, err);
    int quoted_phyphox = 0;
    for (size_t c = 0; c < tb.ncols; c++)
        if (strstr(tb.names[c], "Acceleration") && strstr(tb.names[c], "(m/s^2)"))
            quoted_phyphox = 1;
    snprintf(s->source, sizeof s->source, "%s (%s separated%s)",
             quoted_phyphox ? "phyphox CSV" : "CSV", dl_delim_name(tb.delim),
             tb.decimal_comma ? ", decimal comma" : "");
    dl_table_free(&tb);
    if (st != DL_OK)
        dl_accel_free(s);
    return st;
}

/* ---- containers: a phyphox zip, a workbook ------------------------------ */

typedef struct member {
    char name[200];
    const char *text; /* not owned */
    size_t len;
} member;

static size_t axes_of(const dl_accel_series *s)
{
    return (s->a[0] != NULL) + (s->a[1] != NULL) + (s->a[2] != NULL);
}

/* The member with acceleration in it, chosen by content and never by its
 * place in the container (a zip with Location.csv before Accelerometer.csv
 * is read from Accelerometer.csv): the most acceleration axes, then the
 * most samples, then the name.  The notes say which was taken and what the
 * others were. */
static dl_status pick_member(const char *path, const char *kind, const char *what,
                             const member *m, size_t n, const dl_accel_read_opts *o,
                             dl_accel_series *s, dl_err *err)
{
    dl_accel_series best;
    memset(&best, 0, sizeof best);
    long bi = -1;
    char others[700] = "";
    dl_err first;
    first.msg[0] = '\0';
    for (size_t i = 0; i < n; i++) {
        char name[512];
        snprintf(name, sizeof name, "%s[%s]", path, m[i].name);
        dl_accel_series cand;
        dl_err e;
        dl_status st = dl_accel_parse_csv(m[i].text, m[i].len, name, o, &cand, &e);
        if (st == DL_ENOMEM) {
            if (bi >= 0)
                dl_accel_free(&best);
            if (err)
                *err = e;
            return st;
        }
        if (st != DL_OK) {
            if (!first.msg[0])
                first = e;
            /* the reason without the file and line: "a GPS (location) export" */
            const char *r = e.msg + strlen(name);
            while (*r == ':' || (*r >= '0' && *r <= '9') || *r == ' ')
                r++;
            dl_appendf(others, sizeof others, "%s'%s' (%.60s%s)", others[0] ? ", " : "",
                       m[i].name, r, strlen(r) > 60 ? "..." : "");
            continue;
        }
        int better = bi < 0 || axes_of(&cand) > axes_of(&best) ||
                     (axes_of(&cand) == axes_of(&best) &&
                      (cand.n > best.n || (cand.n == best.n && strcmp(m[i].name, m[bi].name) < 0)));
        if (better) {
            if (bi >= 0) {
                dl_appendf(others, sizeof others, "%s'%s' (%zu axes, %zu samples)",
                           others[0] ? ", " : "", m[bi].name, axes_of(&best), best.n);
                dl_accel_free(&best);
            }
            best = cand;
            bi = (long)i;
        } else {
            dl_appendf(others, sizeof others, "%s'%s' (%zu axes, %zu samples)",
                       others[0] ? ", " : "", m[i].name, axes_of(&cand), cand.n);
            dl_accel_free(&cand);
        }
    }
    if (bi < 0) {
        if (n == 1) {
            if (err)
                *err = first;
            return DL_EINVAL;
        }
        return dl_fail(err, DL_EINVAL, "%s: no %s holds acceleration data: %s", path, what,
                       others);
    }
    *s = best;
    char src[64];
    snprintf(src, sizeof src, "%s", s->source);
    snprintf(s->source, sizeof s->source, "%s, %s '%.24s'", kind, what, m[bi].name);
    if (n > 1) {
        char note[sizeof s->notes] = "";
        /* dl_appendf truncates a long list of others rather than overflow */
        dl_appendf(note, sizeof note, "%s '%s' taken (%zu acceleration axes, %zu samples; %s); "
                   "others: %s; ", what, m[bi].name, axes_of(s), s->n, src, others);
        dl_appendf(note, sizeof note, "%s", s->notes);
        snprintf(s->notes, sizeof s->notes, "%s", note);
    }
    return DL_OK;
}

/* A phyphox zip in memory: its top-level .csv data sets (meta/ holds the
 * device and time tables). */
static dl_status parse_zip(const char *data, size_t len, const char *path,
                           const dl_accel_read_opts *o, dl_accel_series *s, dl_err *err)
{
    zip_t *z;
    dl_status st = dl_zip_open_memory(data, len, path, &z, err);
    if (st != DL_OK)
        return st;
    zip_int64_t n = zip_get_num_entries(z, 0);
    member *m = calloc((size_t)(n > 0 ? n : 1), sizeof *m);
    char **bufs = calloc((size_t)(n > 0 ? n : 1), sizeof *bufs);
    size_t k = 0, total = 0;
    st = DL_OK;
    if (!m || !bufs) {
        st = dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
        goto out;
    }
    for (zip_int64_t i = 0; i < n; i++) {
        const char *nm = zip_get_name(z, (zip_uint64_t)i, 0);
        size_t l = nm ? strlen(nm) : 0;
        if (!(l > 4 && strcmp(nm + l - 4, ".csv") == 0 && !strchr(nm, '/')))
            continue;
        zip_stat_t zs;
        zip_stat_init(&zs);
        if (zip_stat_index(z, (zip_uint64_t)i, 0, &zs) != 0 || !(zs.valid & ZIP_STAT_SIZE) ||
            zs.size > ((zip_uint64_t)256 << 20) - total) {
            st = dl_fail(err, DL_EINVAL, "%s: entry '%s' has no usable size (at most 256 MiB "
                         "in all)", path, nm);
            goto out;
        }
        char *buf = malloc(zs.size + 1);
        zip_file_t *zf = buf ? zip_fopen_index(z, (zip_uint64_t)i, 0) : NULL;
        zip_int64_t got = zf ? zip_fread(zf, buf, zs.size) : -1;
        if (zf)
            zip_fclose(zf);
        if (got < 0 || (zip_uint64_t)got != zs.size) {
            free(buf);
            st = dl_fail(err, buf ? DL_EIO : DL_ENOMEM, "%s: cannot read entry '%s' of the zip",
                         path, nm);
            goto out;
        }
        total += (size_t)got;
        bufs[k] = buf;
        snprintf(m[k].name, sizeof m[k].name, "%s", nm);
        m[k].text = buf;
        m[k].len = (size_t)got;
        k++;
    }
    if (k == 0)
        st = dl_fail(err, DL_EINVAL,
                     "%s: the zip holds no top-level .csv data set (a phyphox export has e.g. "
                     "'Raw Data.csv' beside meta/)",
                     path);
    else
        st = pick_member(path, "phyphox zip", "entry", m, k, o, s, err);
out:
    for (size_t i = 0; bufs && i < k; i++)
        free(bufs[i]);
    free(bufs);
    free(m);
    zip_close(z);
    return st;
}

static dl_status from_sheets(const char *path, const char *kind, dl_sheet *sh, size_t n,
                             const dl_accel_read_opts *o, dl_accel_series *s, dl_err *err)
{
    member *m = calloc(n ? n : 1, sizeof *m);
    if (!m) {
        dl_sheets_free(sh, n);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
    }
    for (size_t i = 0; i < n; i++) {
        snprintf(m[i].name, sizeof m[i].name, "%s", sh[i].name);
        m[i].text = sh[i].text;
        m[i].len = sh[i].len;
    }
    dl_status st = pick_member(path, kind, "sheet", m, n, o, s, err);
    free(m);
    dl_sheets_free(sh, n);
    return st;
}

dl_status dl_accel_parse(const char *data, size_t len, const char *name,
                         const dl_accel_read_opts *o, dl_accel_series *s, dl_err *err)
{
    memset(s, 0, sizeof *s);
    dl_status st;
    switch (dl_file_sniff(data, len)) {
    case DL_FILE_ZIP:
        if (dl_zip_is_xlsx(data, len)) {
            dl_sheet *sh;
            size_t n;
            if ((st = dl_xlsx_sheets(data, len, name, &sh, &n, err)) != DL_OK)
                return st;
            st = from_sheets(name, "Excel workbook (.xlsx)", sh, n, o, s, err);
        } else {
            st = parse_zip(data, len, name, o, s, err);
        }
        break;
    case DL_FILE_XML:
        return dl_fail(err, DL_EINVAL, "%s: an XML file (a Tracker project?), not an "
                       "acceleration recording", name);
    case DL_FILE_OLE2:
        return dl_fail(err, DL_EINVAL, "%s: an Excel 97-2003 workbook (.xls): read it from its "
                       "file (dl_accel_read), FreeXL opens files by path", name);
    case DL_FILE_SOUND:
        return dl_fail(err, DL_EINVAL, "%s: a sound file: read it from its file (dl_accel_read)",
                       name);
    case DL_FILE_IMAGE:
        return dl_fail(err, DL_EINVAL, "%s: an image, not an acceleration recording", name);
    default:
        return dl_accel_parse_csv(data, len, name, o, s, err);
    }
    if (st != DL_OK)
        dl_accel_free(s);
    return st;
}

/* ---- WAV ---------------------------------------------------------------- */

static dl_status read_wav(SNDFILE *sf, const SF_INFO *info, const char *path,
                          const dl_accel_read_opts *o, dl_accel_series *s, dl_err *err)
{
    if (!o || !(o->wav_scale_g > 0))
        return dl_fail(err, DL_EINVAL,
                       "%s: a sound file needs --scale S: the acceleration in g at full-scale "
                       "sample value 1.0 (from the sensor's sensitivity and the input's range)",
                       path);
    if (info->channels < 1 || info->channels > 3)
        return dl_fail(err, DL_EINVAL, "%s: %d channels; allowed 1 (vertical), 2 (vertical, "
                       "horizontal) or 3 (x, y, z)", path, info->channels);
    if (info->frames <= 0 || info->frames > (sf_count_t)50000000)
        return dl_fail(err, DL_EINVAL, "%s: %lld frames; allowed 1 to 50000000", path,
                       (long long)info->frames);
    size_t n = (size_t)info->frames, ch = (size_t)info->channels;
    double *buf = malloc(n * ch * sizeof *buf);
    s->t = malloc(n * sizeof *s->t);
    static const int map3[3] = {0, 1, 2}, map2[2] = {2, 0}, map1[1] = {2};
    const int *map = ch == 3 ? map3 : ch == 2 ? map2 : map1;
    int okalloc = buf && s->t;
    for (size_t c = 0; c < ch && okalloc; c++) {
        s->a[map[c]] = malloc(n * sizeof *s->a[0]);
        okalloc = s->a[map[c]] != NULL;
    }
    if (!okalloc) {
        free(buf);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
    }
    sf_count_t got = sf_readf_double(sf, buf, info->frames);
    if (got != info->frames) {
        free(buf);
        return dl_fail(err, DL_EIO, "%s: read %lld of %lld frames", path, (long long)got,
                       (long long)info->frames);
    }
    double fs = info->samplerate, scale = o->wav_scale_g * gravity_m_s2(o);
    for (size_t i = 0; i < n; i++) {
        s->t[i] = (double)i / fs;
        for (size_t c = 0; c < ch; c++)
            s->a[map[c]][i] = buf[i * ch + c] * scale;
    }
    free(buf);
    for (size_t c = 0; c < ch; c++)
        snprintf(s->axis_name[map[c]], sizeof s->axis_name[0], "channel %zu", c + 1);
    s->n = n;
    s->clip_m_s2 = scale;
    snprintf(s->source, sizeof s->source, "sound file, %d Hz, %d channel(s)", info->samplerate,
             info->channels);
    if (ch == 2)
        dl_appendf(s->notes, sizeof s->notes, "channel 1 taken as vertical, channel 2 as horizontal; ");
    return DL_OK;
}

dl_status dl_accel_read(const char *path, const dl_accel_read_opts *o, dl_accel_series *s,
                        dl_err *err)
{
    memset(s, 0, sizeof *s);
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return dl_fail(err, DL_EIO, "%s: cannot open the recording", path);
    char magic[8] = {0};
    size_t m = fread(magic, 1, sizeof magic, fp);
    fclose(fp);
    dl_file_kind kind = dl_file_sniff(magic, m);
    dl_status st;
    if (kind == DL_FILE_OLE2) {
        dl_sheet *sh;
        size_t n;
        if ((st = dl_xls_sheets(path, &sh, &n, err)) != DL_OK)
            return st;
        st = from_sheets(path, "Excel workbook (.xls)", sh, n, o, s, err);
    } else if (kind == DL_FILE_SOUND) {
        SF_INFO info;
        memset(&info, 0, sizeof info);
        SNDFILE *sf = sf_open(path, SFM_READ, &info);
        if (!sf)
            return dl_fail(err, DL_EINVAL, "%s: a sound file that libsndfile cannot read: %s",
                           path, sf_strerror(NULL));
        st = read_wav(sf, &info, path, o, s, err);
        sf_close(sf);
    } else {
        char *text;
        size_t len;
        if ((st = dl_read_file(path, &text, &len, err)) != DL_OK)
            return st;
        st = dl_accel_parse(text, len, path, o, s, err);
        free(text);
        return st;
    }
    if (st != DL_OK)
        dl_accel_free(s);
    return st;
}

/* ---- the fit ------------------------------------------------------------ */

static const char *ordinal(int k)
{
    static const char *names[] = {"fundamental", "2nd harmonic", "3rd harmonic"};
    return names[k];
}

/* One least-squares solve with the harmonics in `use`; fills fit. */
static dl_status solve(const double *t, const double *a, size_t n, double f, const int *use,
                       dl_accel_fit *fit, dl_err *err)
{
    size_t p = 1;
    for (int k = 0; k < DL_ACCEL_HARMONICS; k++)
        p += use[k] ? 2 : 0;
    size_t m = 0;
    for (size_t i = 0; i < n; i++)
        m += !isnan(a[i]);
    if (m < p + 2)
        return dl_fail(err, DL_ENUMERIC, "%zu valid samples for %zu unknowns: too few to fit", m,
                       p);
    gsl_matrix *X = gsl_matrix_alloc(m, p);
    gsl_vector *y = gsl_vector_alloc(m), *c = gsl_vector_alloc(p);
    gsl_matrix *cov = gsl_matrix_alloc(p, p);
    gsl_multifit_linear_workspace *w = gsl_multifit_linear_alloc(m, p);
    if (!X || !y || !c || !cov || !w) {
        gsl_matrix_free(X);
        gsl_vector_free(y);
        gsl_vector_free(c);
        gsl_matrix_free(cov);
        if (w)
            gsl_multifit_linear_free(w);
        return dl_fail(err, DL_ENOMEM, "out of memory for a %zu x %zu fit", m, p);
    }
    /* Times from the first sample: the phases are then those at t0 and the
     * arguments stay small, keeping the trigonometry exact to ~1e-13. */
    double t0 = t[0];
    size_t r = 0;
    for (size_t i = 0; i < n; i++) {
        if (isnan(a[i]))
            continue;
        double tt = t[i] - t0;
        gsl_matrix_set(X, r, 0, 1.0);
        size_t j = 1;
        for (int k = 0; k < DL_ACCEL_HARMONICS; k++) {
            if (!use[k])
                continue;
            double ph = 2.0 * M_PI * (k + 1) * f * tt;
            gsl_matrix_set(X, r, j++, sin(ph));
            gsl_matrix_set(X, r, j++, cos(ph));
        }
        gsl_vector_set(y, r, a[i]);
        r++;
    }
    double chisq;
    int rc = gsl_multifit_linear(X, y, c, cov, &chisq, w);
    fit->rcond = gsl_multifit_linear_rcond(w);
    fit->n = m;
    dl_status st = DL_OK;
    if (rc != GSL_SUCCESS) {
        st = dl_fail(err, DL_ENUMERIC, "least-squares fit failed: %s", gsl_strerror(rc));
    } else {
        fit->offset_m_s2 = gsl_vector_get(c, 0);
        fit->offset_sd_m_s2 = sqrt(gsl_matrix_get(cov, 0, 0));
        fit->resid_sd_m_s2 = sqrt(chisq / (double)(m - p));
        size_t j = 1;
        for (int k = 0; k < DL_ACCEL_HARMONICS; k++) {
            fit->fitted[k] = use[k];
            if (!use[k]) {
                fit->amp_m_s2[k] = fit->amp_sd_m_s2[k] = fit->phase_rad[k] = NAN;
                continue;
            }
            double s_ = gsl_vector_get(c, j), c_ = gsl_vector_get(c, j + 1);
            double A = hypot(s_, c_);
            /* First-order error propagation of A = hypot(s, c) from the
             * covariance (GSL scales it by the residual variance
             * chisq/(m - p)); fine while A is several standard errors. */
            double vs = gsl_matrix_get(cov, j, j), vc = gsl_matrix_get(cov, j + 1, j + 1);
            double vsc = gsl_matrix_get(cov, j, j + 1);
            double var = A > 0 ? (s_ * s_ * vs + c_ * c_ * vc + 2 * s_ * c_ * vsc) / (A * A)
                               : 0.5 * (vs + vc);
            fit->amp_m_s2[k] = A;
            fit->amp_sd_m_s2[k] = sqrt(var > 0 ? var : 0);
            fit->phase_rad[k] = atan2(c_, s_);
            j += 2;
        }
        double peak = 0;
        for (size_t i = 0; i < n; i++)
            if (!isnan(a[i]) && fabs(a[i] - fit->offset_m_s2) > peak)
                peak = fabs(a[i] - fit->offset_m_s2);
        fit->peak_abs_m_s2 = peak;
        if (!isfinite(fit->offset_m_s2) || !isfinite(fit->resid_sd_m_s2) ||
            !isfinite(fit->amp_m_s2[0]) || !isfinite(fit->amp_sd_m_s2[0]))
            st = dl_fail(err, DL_ENUMERIC, "the fit gave a non-finite value (values too large?)");
    }
    gsl_matrix_free(X);
    gsl_vector_free(y);
    gsl_vector_free(c);
    gsl_matrix_free(cov);
    gsl_multifit_linear_free(w);
    return st;
}

/* Below this reciprocal condition number (of the column-balanced design)
 * two terms are numerically the same function at the sample times: their
 * split is arbitrary and its variance blows up by 1/rcond^2. */
#define RCOND_MIN 1e-6

dl_status dl_accel_fit_axis(const double *t, const double *a, size_t n, double f_hz,
                            int harmonics, double fs_hz, dl_accel_fit *fit, dl_err *err)
{
    memset(fit, 0, sizeof *fit);
    gsl_set_error_handler_off();
    if (harmonics < 1 || harmonics > DL_ACCEL_HARMONICS)
        return dl_fail(err, DL_EINVAL, "harmonics %d: allowed 1 to %d", harmonics,
                       DL_ACCEL_HARMONICS);
    if (n < 8)
        return dl_fail(err, DL_ENUMERIC, "%zu samples: too few to fit (at least 8)", n);
    double span = t[n - 1] - t[0];
    double fs = fs_hz;
    if (!(fs > 0)) {
        double step;
        dl_status sst = dl_median_step(t, n, &step, err);
        if (sst != DL_OK)
            return sst;
        fs = 1.0 / step;
    }
    if (!(span > 0) || !isfinite(fs))
        return dl_fail(err, DL_EINVAL, "the timestamps span no time");
    /* Two frequencies closer than ~1/duration cannot be told apart from a
     * record of that length. */
    double res = 1.0 / span;
    int use[DL_ACCEL_HARMONICS] = {0};
    for (int k = 0; k < DL_ACCEL_HARMONICS; k++) {
        double al = dl_alias_hz((k + 1) * f_hz, fs);
        fit->alias_hz[k] = al;
        if (k >= harmonics) {
            snprintf(fit->why[k], sizeof fit->why[k], "not requested");
            continue;
        }
        const char *clash = NULL;
        int with = -1;
        if (al < res)
            clash = "0 Hz, where it cannot be told from gravity";
        else if (fabs(al - fs / 2) < res)
            clash = "the Nyquist frequency fs/2, where its sine vanishes at the samples";
        for (int j = 0; j < k && !clash; j++)
            if (use[j] && fabs(al - fit->alias_hz[j]) < res) {
                clash = "the same frequency as";
                with = j;
            }
        if (clash && k == 0)
            return dl_fail(err, DL_ENUMERIC,
                           "the drive at %.6g Hz sampled at %.6g Hz aliases onto %s (alias %.4g "
                           "Hz): its amplitude cannot be identified; record at another rate",
                           f_hz, fs, clash, al);
        if (clash) {
            if (with >= 0)
                snprintf(fit->why[k], sizeof fit->why[k],
                         "at %.4g Hz sampling it aliases onto %.4g Hz, %s the %s: dropped", fs, al,
                         clash, ordinal(with));
            else
                snprintf(fit->why[k], sizeof fit->why[k],
                         "at %.4g Hz sampling it aliases onto %s: dropped", fs, clash);
            continue;
        }
        use[k] = 1;
    }
    dl_status st = solve(t, a, n, f_hz, use, fit, err);
    /* The numerical check: irregular timestamps can make terms nearly
     * collinear even where the nominal rate predicts no clash. */
    while (st == DL_OK && fit->rcond < RCOND_MIN) {
        int k = DL_ACCEL_HARMONICS - 1;
        while (k > 0 && !use[k])
            k--;
        if (k == 0)
            return dl_fail(err, DL_ENUMERIC,
                           "the fit at %.6g Hz is singular at these timestamps (reciprocal "
                           "condition %.3g): the amplitude cannot be identified",
                           f_hz, fit->rcond);
        use[k] = 0;
        char why[160];
        snprintf(why, sizeof why, "numerically confounded at these timestamps (reciprocal "
                 "condition %.2g): dropped", fit->rcond);
        double aliases[DL_ACCEL_HARMONICS];
        memcpy(aliases, fit->alias_hz, sizeof aliases);
        char whys[DL_ACCEL_HARMONICS][160];
        memcpy(whys, fit->why, sizeof whys);
        st = solve(t, a, n, f_hz, use, fit, err);
        memcpy(fit->alias_hz, aliases, sizeof aliases);
        memcpy(fit->why, whys, sizeof whys);
        snprintf(fit->why[k], sizeof fit->why[k], "%s", why);
    }
    if (st == DL_OK)
        for (int k = 0; k < DL_ACCEL_HARMONICS; k++)
            if (!use[k] && fit->why[k][0] == '\0')
                snprintf(fit->why[k], sizeof fit->why[k], "dropped");
    return st;
}

/* ---- the report --------------------------------------------------------- */

/* Samples pinned at the extreme of one axis: a sensor at the end of its
 * range reads the same value again and again.  A smooth noisy sine almost
 * never repeats its extreme exactly, so >= 1 % (and >= 3) samples equal to
 * the extreme is taken as clipping. */
static size_t pinned(const double *a, size_t n, double clip)
{
    double hi = -INFINITY, lo = INFINITY;
    for (size_t i = 0; i < n; i++)
        if (!isnan(a[i])) {
            hi = a[i] > hi ? a[i] : hi;
            lo = a[i] < lo ? a[i] : lo;
        }
    double eps = 1e-9 * (hi - lo);
    size_t at_hi = 0, at_lo = 0, at_clip = 0;
    for (size_t i = 0; i < n; i++) {
        if (isnan(a[i]))
            continue;
        at_hi += a[i] >= hi - eps;
        at_lo += a[i] <= lo + eps;
        at_clip += clip > 0 && fabs(a[i]) >= 0.999 * clip;
    }
    size_t worst = at_hi > at_lo ? at_hi : at_lo;
    if (worst < 3 || (double)worst < 0.01 * (double)n)
        worst = 0;
    return worst > at_clip ? worst : (at_clip >= 3 ? at_clip : 0);
}

static void warn(dl_accel_report *r, unsigned flag, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static void warn(dl_accel_report *r, unsigned flag, const char *fmt, ...)
{
    r->flags |= flag;
    if (strlen(r->warnings) + 2 >= sizeof r->warnings)
        return;
    va_list ap;
    va_start(ap, fmt);
    dl_vappendf(r->warnings, sizeof r->warnings - 1, fmt, ap); /* room for the '\n' */
    va_end(ap);
    size_t used = strlen(r->warnings);
    if (used + 1 < sizeof r->warnings)
        strcat(r->warnings, "\n");
}

/* Timestamp errors show in the residuals: a sample stamped dt off leaves
 * a residual ~ a'(t) dt, so with white noise sigma_n the squared residual
 * is sigma_n^2 + sigma_t^2 a'(t)^2 on average.  A straight-line fit of
 * r^2 on a'^2 (gsl_fit_linear) gives sigma_t^2 as the slope; it counts
 * only when it is over 3 of its standard errors (noise alone: ~1e-3 false
 * alarms), so irregular but exact timestamps give 0. */
static double timing_error(const double *t, const double *a, size_t n, double f,
                           const dl_accel_fit *fit)
{
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
    double sd = 0;
    size_t m = 0;
    if (!x || !y)
        goto out; /* no estimate: the flag then stays off, as without the test */
    for (size_t i = 0; i < n; i++) {
        if (isnan(a[i]))
            continue;
        double tt = t[i] - t[0], model = fit->offset_m_s2, slope = 0;
        for (int k = 0; k < DL_ACCEL_HARMONICS; k++) {
            if (!fit->fitted[k])
                continue;
            double w = 2 * M_PI * (k + 1) * f, ph = w * tt + fit->phase_rad[k];
            model += fit->amp_m_s2[k] * sin(ph);
            slope += fit->amp_m_s2[k] * w * cos(ph);
        }
        double res = a[i] - model;
        x[m] = slope * slope;
        y[m] = res * res;
        m++;
    }
    if (m > 10) {
        double c0, c1, v00, v01, v11, ss;
        if (gsl_fit_linear(x, 1, y, 1, m, &c0, &c1, &v00, &v01, &v11, &ss) == GSL_SUCCESS &&
            c1 > 3 * sqrt(v11))
            sd = sqrt(c1);
    }
out:
    free(x);
    free(y);
    return sd;
}

/* The recording's clock: duration, mean rate, jitter, largest step. */
static void sampling(const dl_accel_series *s, dl_accel_report *r)
{
    r->duration_s = s->t[s->n - 1] - s->t[0];
    /* The mean rate, not the median step: aliases are predicted from the
     * long-run clock, which timestamp jitter does not bias. */
    r->rate_hz = (double)(s->n - 1) / r->duration_s;
    double sum = 0, sum2 = 0, maxd = 0;
    for (size_t i = 1; i < s->n; i++) {
        double d = s->t[i] - s->t[i - 1];
        sum += d;
        sum2 += d * d;
        maxd = d > maxd ? d : maxd;
    }
    double m = (double)(s->n - 1);
    r->jitter_s = sqrt(fmax(0.0, sum2 / m - (sum / m) * (sum / m)));
    r->max_gap_s = maxd;
}

/* Fits every axis and picks the vertical one (given, or the strongest
 * fundamental): r->fit, r->have, r->vertical. */
static dl_status fit_axes(const dl_accel_series *s, double f_hz, int vertical,
                          dl_accel_report *r, dl_err *err)
{
    dl_err axis_err[3];
    int failed[3] = {0, 0, 0};
    for (int k = 0; k < 3; k++) {
        if (!s->a[k])
            continue;
        dl_status st = dl_accel_fit_axis(s->t, s->a[k], s->n, f_hz, DL_ACCEL_HARMONICS,
                                         r->rate_hz, &r->fit[k], &axis_err[k]);
        if (st != DL_OK) {
            /* The vertical axis must fit; another that cannot (empty
             * column) only loses the horizontal ratio. */
            dl_err_prefix(&axis_err[k], "axis %c (%s): ", 'x' + k, s->axis_name[k]);
            if (k == vertical || st != DL_ENUMERIC) {
                if (err)
                    *err = axis_err[k];
                return st;
            }
            failed[k] = 1;
            continue;
        }
        r->have[k] = 1;
    }
    if (vertical < 0) {
        double best = -1;
        for (int k = 0; k < 3; k++)
            if (r->have[k] && r->fit[k].amp_m_s2[0] > best) {
                best = r->fit[k].amp_m_s2[0];
                vertical = k;
            }
    }
    if (vertical < 0) {
        for (int k = 0; k < 3; k++)
            if (failed[k]) {
                if (err)
                    *err = axis_err[k];
                return DL_ENUMERIC;
            }
    }
    if (vertical < 0 || vertical > 2 || !r->have[vertical])
        return dl_fail(err, DL_EINVAL, "axis %c is not in the recording", 'x' + (vertical & 3));
    for (int k = 0; k < 3; k++)
        if (failed[k])
            warn(r, 0, "%s: left out", axis_err[k].msg);
    r->vertical = vertical;
    return DL_OK;
}

/* Horizontal over vertical at the drive frequency, its sd and upper bound,
 * and whether the horizontal motion is detected at all. */
static void horizontal_ratio(dl_accel_report *r)
{
    const int vertical = r->vertical;
    const dl_accel_fit *v = &r->fit[vertical];
    double h2 = 0, h2var = 0;
    int nh = 0;
    for (int k = 0; k < 3; k++) {
        if (k == vertical || !r->have[k])
            continue;
        double A = r->fit[k].amp_m_s2[0], sA = r->fit[k].amp_sd_m_s2[0];
        h2 += A * A;
        h2var += 4 * A * A * sA * sA;
        nh++;
    }
    if (nh > 0 && v->amp_m_s2[0] > 0) {
        double H = sqrt(h2), V = v->amp_m_s2[0], sV = v->amp_sd_m_s2[0];
        double sH = H > 0 ? sqrt(h2var) / (2 * H) : 0;
        r->h_to_v = H / V;
        r->h_to_v_sd = r->h_to_v * sqrt((H > 0 ? (sH / H) * (sH / H) : 0) + (sV / V) * (sV / V));
        /* Noise alone gives H of ~1.25 SE (Rayleigh mean): below 3 SE the
         * ratio is not a measurement, only its bound is. */
        if (H == 0)
            for (int k = 0; k < 3; k++)
                if (k != vertical && r->have[k])
                    sH = fmax(sH, r->fit[k].amp_sd_m_s2[0]);
        r->h_detected = H >= 3 * sH && H > 0;
        r->h_to_v_upper = (H + 2 * sH) / V;
    }
}

/* Reasons not to trust it: length, gaps, timestamps, clipping, a harmonic
 * aliased onto the fundamental, a weak drive, a low rate. */
static void trust(const dl_accel_series *s, double step, double f_hz, double g_m_s2,
                  dl_accel_report *r)
{
    const dl_accel_fit *v = &r->fit[r->vertical];
    const double maxd = r->max_gap_s;
    /* say which limit is missed: "10.1 s, 197 samples (at least 2 s and
     * 200 samples)" read as if 10.1 s were too short */
    if (r->duration_s < 2.0 && s->n < 200)
        warn(r, DL_ACCEL_SHORT,
             "too short and too few samples: %.3g s and %zu samples, where at least 2 s (10 s "
             "is better) and 200 samples are needed",
             r->duration_s, s->n);
    else if (r->duration_s < 2.0)
        warn(r, DL_ACCEL_SHORT,
             "too short: %.3g s, where at least 2 s are needed (10 s is better)", r->duration_s);
    else if (s->n < 200)
        warn(r, DL_ACCEL_SHORT,
             "too few samples: %zu (at %.3g Hz over %.3g s), where at least 200 are needed: "
             "record longer or at a higher rate",
             s->n, r->rate_hz, r->duration_s);
    if (maxd > 3 * step)
        warn(r, DL_ACCEL_GAPS, "gaps in the recording: a step of %.4g s where the median is "
             "%.4g s (dropped samples)", maxd, step);
    r->timing_sd_s = timing_error(s->t, s->a[r->vertical], s->n, f_hz, v);
    {
        /* A timestamp error dt with sd sigma multiplies the fitted amplitude
         * by exp(-(w sigma)^2 / 2): w sigma > 0.15 costs over 1 %. */
        double ws = 2 * M_PI * f_hz * r->timing_sd_s;
        if (ws > 0.15)
            warn(r, DL_ACCEL_JITTER,
                 "timestamps are off by ~%.3g ms (sd, from the fit's residuals growing with the "
                 "signal's slope): the amplitude is about %.1f %% low",
                 1e3 * r->timing_sd_s, 100 * (1 - exp(-ws * ws / 2)));
        else if (2 * M_PI * f_hz * r->jitter_s > 0.3)
            warn(r, 0,
                 "note: irregular sampling (steps scatter by %.3g ms); harmless, the fit uses "
                 "each sample's own timestamp and its residuals show no timestamp error",
                 1e3 * r->jitter_s);
    }
    for (int k = 0; k < 3; k++) {
        if (!r->have[k])
            continue;
        size_t pin = pinned(s->a[k], s->n, s->clip_m_s2);
        if (pin)
            warn(r, DL_ACCEL_CLIPPED,
                 "axis %c clipped: %zu samples pinned at the sensor's range; the peak is "
                 "underestimated (use a sensor range above %.2g g)",
                 'x' + k, pin, (fabs(r->fit[k].offset_m_s2) + r->fit[k].peak_abs_m_s2) / g_m_s2);
    }
    for (int k = 1; k < DL_ACCEL_HARMONICS; k++)
        if (!v->fitted[k] && fabs(v->alias_hz[k] - v->alias_hz[0]) < 1.0 / r->duration_s)
            warn(r, DL_ACCEL_CONFOUNDED,
                 "the %s aliases onto the fundamental at %.4g Hz sampling: any %s content is "
                 "counted in the amplitude; record at another rate",
                 ordinal(k), r->rate_hz, ordinal(k));
    if (v->amp_m_s2[0] < 5 * v->amp_sd_m_s2[0])
        warn(r, DL_ACCEL_WEAK,
             "the drive is barely above the noise (%.3g +- %.2g m/s^2): is the shaker on, at "
             "%.6g Hz?",
             v->amp_m_s2[0], v->amp_sd_m_s2[0], f_hz);
    if (r->rate_hz < 2 * f_hz)
        r->flags |= DL_ACCEL_LOW_RATE;
}

dl_status dl_accel_analyse(const dl_accel_series *s, double f_hz, int vertical, double g_m_s2,
                           dl_accel_report *r, dl_err *err)
{
    memset(r, 0, sizeof *r);
    r->f_hz = f_hz;
    r->h_to_v = r->h_to_v_sd = r->h_to_v_upper = NAN;
    if (!(f_hz > 0) || !(g_m_s2 > 0))
        return dl_fail(err, DL_EINVAL, "drive frequency and gravity must be positive");
    if (s->n < 8)
        return dl_fail(err, DL_EINVAL, "%zu samples: too few to fit (at least 8)", s->n);
    double step;
    dl_status st = dl_median_step(s->t, s->n, &step, err);
    if (st != DL_OK)
        return st;
    sampling(s, r);
    if ((st = fit_axes(s, f_hz, vertical, r, err)) != DL_OK)
        return st;
    const dl_accel_fit *v = &r->fit[r->vertical];
    r->peak_g = v->amp_m_s2[0] / g_m_s2;
    r->peak_sd_g = v->amp_sd_m_s2[0] / g_m_s2;
    /* A flat recording (an all-zero WAV: 0 +- 0) has nothing to report: its
     * ratios and the threshold level would be NaN and infinity.  A weak but
     * noisy one is reported with a CAUTION (DL_ACCEL_WEAK, below). */
    if (!(v->amp_m_s2[0] > 0.0) && !(v->amp_sd_m_s2[0] > 0.0))
        return dl_fail(err, DL_EINVAL,
                       "the %c axis is flat (no %g Hz signal, no noise): a silent or empty "
                       "recording? is the tone on and the phone on the dish?",
                       'x' + r->vertical, f_hz);
    horizontal_ratio(r);
    trust(s, step, f_hz, g_m_s2, r);
    return DL_OK;
}
