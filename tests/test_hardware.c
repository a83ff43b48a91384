/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The printed kit: the geometry's refusals, droplab hardware, and every
 * OpenSCAD model rendered to STL (headless, DISPLAY unset) and measured
 * back from the triangle dl_mesh: bounding dl_box, channel centreline radius and
 * width, depth, floor, shelves, rim wall, lid seat, screw holes, adapter
 * bore, wall, flange and slope, volume, closedness.
 *
 * Measuring: both parts are solids of revolution.  A vertical ray at
 * radius r in a half-plane of angle th crosses the dl_mesh at the heights
 * where material begins and ends; a wall is where such a profile changes,
 * found by bisection on r.  Rays run at th = 0 + 2e-5 rad: OpenSCAD puts
 * a vertex of every rotate_extrude ring at angle 0, so the polygonal walls
 * there lie on their true radius (the chord's deviation 2e-5 rad away is
 * r * 2e-5 * tan(pi / $fn) < 1e-4 mm), and the offset (1.5e-3 mm) keeps the
 * ray off the edges at angle 0 even after the STL's 6-digit rounding.
 *
 * Environment: OPENSCAD (else openscad on PATH), DROPLAB (the CLI checks
 * are skipped without it; the parameter files are written through the
 * library either way). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "dl_hardware.h"
#include "test_util.h"
#include "dl_lab.h"
#include "dl_stl.h"

extern char **environ;

/* Radii and heights read back from an ASCII STL carry 6 significant digits
 * (5e-5 mm at 79 mm); the bisection stops at 1e-6 mm and the ray's chord
 * deviation is < 1e-4 mm (see the top): 2e-3 mm bounds all three with room. */
#define TOL_MM 2e-3
/* The tests render with $fn = 96: a multiple of 4, so that circles have
 * vertices on the axes and the bounding dl_box is exact; coarse enough to
 * render each part in about 2 s. */
#define TEST_FN 96
#define RAY_TH 2e-5

static int cmp_double(const void *pa, const void *pb)
{
    double a = *(const double *)pa, b = *(const double *)pb;
    return a < b ? -1 : a > b;
}

#define MAX_HITS 64

/* Heights where the vertical line through (x, y) crosses the dl_mesh, sorted.
 * Strict inside tests: a line exactly on an edge misses both triangles,
 * which the caller sees as an odd count. */
static int ray_z(const dl_mesh *m, double x, double y, double *zs)
{
    int n = 0;
    for (size_t i = 0; i < m->n; i++) {
        const double *t = m->t[i];
        double d = (t[3] - t[0]) * (t[7] - t[1]) - (t[6] - t[0]) * (t[4] - t[1]);
        if (fabs(d) < 1e-12) /* a vertical facet: the line runs along it */
            continue;
        double l1 = ((x - t[0]) * (t[7] - t[1]) - (t[6] - t[0]) * (y - t[1])) / d;
        double l2 = ((t[3] - t[0]) * (y - t[1]) - (x - t[0]) * (t[4] - t[1])) / d;
        double l0 = 1.0 - l1 - l2;
        if (l0 > 0.0 && l1 > 0.0 && l2 > 0.0 && n < MAX_HITS)
            zs[n++] = l0 * t[2] + l1 * t[5] + l2 * t[8];
    }
    qsort(zs, (size_t)n, sizeof *zs, cmp_double);
    return n;
}

/* The material along the vertical at radius r, angle th (radians): an even
 * number of crossings, each pair an interval of material.  Retries a
 * hair's breadth aside when the line grazes an edge. */
static int probe(const dl_mesh *m, double r, double th, double *zs)
{
    for (int k = 0; k < 5; k++) {
        double a = th + 1e-6 * k;
        int n = ray_z(m, r * cos(a), r * sin(a), zs);
        if (n % 2 == 0)
            return n;
    }
    fail_msg("the vertical at r = %g mm, angle %g rad crosses the dl_mesh an odd number of times",
             r, th);
    return -1;
}

static double top_at(const dl_mesh *m, double r, double th)
{
    double zs[MAX_HITS];
    int n = probe(m, r, th, zs);
    return n > 0 ? zs[n - 1] : (double)NAN;
}

static double bottom_at(const dl_mesh *m, double r, double th)
{
    double zs[MAX_HITS];
    int n = probe(m, r, th, zs);
    return n > 0 ? zs[0] : (double)NAN;
}

typedef enum { TOP_ABOVE, BOTTOM_BELOW, FIRST_TOP_ABOVE } pred_kind;

static int pred(const dl_mesh *m, pred_kind k, double r, double th, double z)
{
    double zs[MAX_HITS];
    int n = probe(m, r, th, zs);
    switch (k) {
    case TOP_ABOVE: return n > 0 && zs[n - 1] > z;
    case BOTTOM_BELOW: return n > 0 && zs[0] < z;
    case FIRST_TOP_ABOVE: return n > 1 && zs[1] > z;
    }
    return 0;
}

/* The radius between ra and rb where the profile changes (pred flips);
 * NAN when it does not flip there. */
static double find_edge(const dl_mesh *m, pred_kind k, double z, double ra, double rb, double th)
{
    int pa = pred(m, k, ra, th, z);
    if (pa == pred(m, k, rb, th, z))
        return NAN;
    for (int it = 0; it < 60 && fabs(rb - ra) > 1e-6; it++) {
        double mid = 0.5 * (ra + rb);
        if (pred(m, k, mid, th, z) == pa)
            ra = mid;
        else
            rb = mid;
    }
    return 0.5 * (ra + rb);
}

/* ------------------------------------------------------------ reports */

typedef struct report {
    int checks, failures;
    char text[8192];
    size_t len;
} report;

static void rep_add(report *r, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void rep_add(report *r, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    if (r->len < sizeof r->text) {
        int k = vsnprintf(r->text + r->len, sizeof r->text - r->len, fmt, ap);
        if (k > 0)
            r->len += (size_t)k;
    }
    va_end(ap);
}

/* Prints expected, measured and tolerance; counts a failure (NaN fails). */
static void rep_close(report *r, const char *what, double got, double want, double tol)
{
    int ok = fabs(got - want) <= tol;
    r->checks++;
    if (!ok) {
        r->failures++;
        rep_add(r, "FAILED %s: measured %.6f, expected %.6f, tolerance %g\n", what, got, want,
                tol);
    }
    printf("  %-4s %-40s measured %12.6f expected %12.6f tol %g\n", ok ? "ok" : "FAIL", what,
           got, want, tol);
}

static void rep_true(report *r, const char *what, int ok)
{
    r->checks++;
    if (!ok) {
        r->failures++;
        rep_add(r, "FAILED %s\n", what);
    }
    printf("  %-4s %s\n", ok ? "ok" : "FAIL", what);
}

/* ------------------------------------------------- expected geometry */

/* The oracle: the dimensions restated from the primary lab keys,
 * independently of dl_hardware.c (only the fixed screw sizes are shared). */
typedef struct expect {
    double rd, rci, rco, ris, rso, rlid, zf, zs, zi, zr, zl, r_screw, r_cb, z_cb;
    double rb, rt, rf, rp, ts, H, zp, z_fl, z_gu, z_vent;
} expect;

static expect expected(const dl_params *p)
{
    expect e;
    double clr = p->fit_clearance_mm;
    e.rd = p->dish_diameter_mm / 2;
    e.rci = p->channel_radius_mm - p->channel_width_mm / 2;
    e.rco = p->channel_radius_mm + p->channel_width_mm / 2;
    e.ris = e.rci - p->shelf_width_mm;
    e.rso = e.rco + p->shelf_width_mm;
    e.rlid = p->lid_diameter_mm / 2 + clr;
    e.zf = p->floor_thickness_mm;
    e.zs = e.zf + p->channel_depth_mm;
    e.zi = e.zs + p->island_height_mm;
    e.zr = e.zs + p->rim_height_mm;
    e.zl = e.zr - p->lid_thickness_mm;
    e.rb = p->dust_cap_diameter_mm / 2 + clr;
    e.rt = e.rb + p->adapter_wall_mm;
    e.rf = e.rt + p->glue_land_mm;
    e.rp = p->plate_diameter_mm / 2;
    e.ts = tan(p->cone_slope_deg * M_PI / 180);
    e.H = p->cone_depth_mm + p->frame_clearance_mm;
    e.zp = e.H - DL_HW_PLATE_T_MM;
    e.z_fl = (e.rf - e.rb) * e.ts + p->adapter_wall_mm;
    e.z_gu = e.z_fl + p->glue_land_mm;
    e.z_vent = (e.z_gu + e.zp) / 2;
    e.r_screw = e.rb - DL_HW_PILOT_D_MM / 2 - p->min_wall_mm;
    e.r_cb = DL_HW_HEAD_D_MM / 2 + clr;
    e.z_cb = DL_HW_SCREW_LEN_MM - DL_HW_PLATE_T_MM;
    return e;
}

/* Volume of revolution of a closed profile polygon (r, z), Pappus:
 * 2 pi times the first moment in r; times k for an n-gon revolution. */
static double pappus(const double (*pt)[2], int n)
{
    double s = 0.0;
    for (int i = 0; i < n; i++) {
        const double *a = pt[i], *b = pt[(i + 1) % n];
        s += (a[0] + b[0]) * (a[0] * b[1] - b[0] * a[1]);
    }
    return fabs(2.0 * M_PI * s / 6.0);
}

/* Area ratio of a regular fn-gon inscribed in its circle. */
static double polygon_k(int fn) { return fn * sin(2 * M_PI / fn) / (2 * M_PI); }

/* Area of {x < 0, |y| < a, x^2 + y^2 < R^2}: a strip through a half disc. */
static double strip_area(double R, double a) { return a * sqrt(R * R - a * a) + R * R * asin(a / R); }

/* Volumes are compared to 1e-4: the STL's 6-digit coordinates move the
 * volume by ~1e-5 relative, and the notch and vents (a few hundred mm^3)
 * are integrated on circles rather than the fn-gons (error < 0.1% of them,
 * below 1e-5 of the part). */
#define VOL_REL 1e-4

/* The dish's volume: its profile revolved (Pappus) on fn-gons, less the
 * screw holes and the finger notch. */
static double dish_volume(const dl_params *p, int fn)
{
    expect e = expected(p);
    const double prof[][2] = {
        {0, 0}, {e.rd, 0}, {e.rd, e.zr}, {e.rlid, e.zr}, {e.rlid, e.zl}, {e.rso, e.zl},
        {e.rso, e.zs}, {e.rco, e.zs}, {e.rco, e.zf}, {e.rci, e.zf}, {e.rci, e.zs}, {e.ris, e.zs},
        {e.ris, e.zi}, {0, e.zi}};
    double k = polygon_k(fn);
    double cr = DL_HW_CLEAR_D_MM / 2;
    double holes = 3 * k * M_PI * (cr * cr * e.z_cb + e.r_cb * e.r_cb * (e.zi - e.z_cb));
    double a = DL_HW_NOTCH_W_MM / 2;
    double notch = (e.zr - e.zl) * (strip_area(e.rd, a) - strip_area(e.rlid, a));
    double want = k * pappus(prof, (int)(sizeof prof / sizeof prof[0])) - holes - notch;
    return want;
}

/* The adapter's volume: its profile revolved, less pilot holes and vents. */
static double adapter_volume(const dl_params *p, int fn)
{
    expect e = expected(p);
    double z0 = (e.rf - e.rb) * e.ts;
    const double prof[][2] = {
        {e.rb, 0}, {e.rf, z0}, {e.rf, e.z_fl}, {e.rt, e.z_gu}, {e.rt, e.zp}, {e.rp, e.zp},
        {e.rp, e.H}, {0, e.H}, {0, e.zp}, {e.rb, e.zp}};
    double k = polygon_k(fn), pr = DL_HW_PILOT_D_MM / 2, vr = DL_HW_VENT_D_MM / 2;
    double holes = 3 * k * M_PI * pr * pr * DL_HW_PLATE_T_MM +
                   4 * k * M_PI * vr * vr * p->adapter_wall_mm;
    double want = k * pappus(prof, (int)(sizeof prof / sizeof prof[0])) - holes;
    return want;
}

static void check_dish(const dl_mesh *m, const dl_params *p, int fn, report *r)
{
    expect e = expected(p);
    const double th = RAY_TH;
    dl_box b = dl_mesh_box(m);
    rep_close(r, "dish diameter (vertex radius x 2)", 2 * b.r_max, p->dish_diameter_mm, TOL_MM);
    rep_close(r, "bounding dl_box x", b.hi[0] - b.lo[0], p->dish_diameter_mm, TOL_MM);
    rep_close(r, "bounding dl_box y", b.hi[1] - b.lo[1], p->dish_diameter_mm, TOL_MM);
    rep_close(r, "bounding dl_box z min (underside)", b.lo[2], 0.0, TOL_MM);
    rep_close(r, "bounding dl_box z (overall height)", b.hi[2], e.zr, TOL_MM);

    double zmid = e.zf + p->channel_depth_mm / 2;
    double rin = find_edge(m, TOP_ABOVE, zmid, p->channel_radius_mm,
                           e.rci - p->shelf_width_mm / 2, th);
    double rout = find_edge(m, TOP_ABOVE, zmid, p->channel_radius_mm,
                            e.rco + p->shelf_width_mm / 2, th);
    rep_close(r, "channel centreline radius", (rin + rout) / 2, p->channel_radius_mm, TOL_MM);
    rep_close(r, "channel width", rout - rin, p->channel_width_mm, TOL_MM);
    double zs[MAX_HITS];
    int n = probe(m, p->channel_radius_mm, th, zs);
    rep_true(r, "one layer of plastic under the channel", n == 2);
    rep_close(r, "floor thickness under the channel", n == 2 ? zs[1] - zs[0] : (double)NAN,
              p->floor_thickness_mm, TOL_MM);
    double floor_top = n == 2 ? zs[1] : (double)NAN;
    rep_close(r, "channel depth below the inner shelf",
              top_at(m, e.rci - p->shelf_width_mm / 2, th) - floor_top, p->channel_depth_mm,
              TOL_MM);
    rep_close(r, "channel depth below the outer shelf",
              top_at(m, e.rco + p->shelf_width_mm / 2, th) - floor_top, p->channel_depth_mm,
              TOL_MM);

    double ris = find_edge(m, TOP_ABOVE, (e.zs + e.zi) / 2, e.rci - p->shelf_width_mm / 2,
                           e.ris / 2, th);
    rep_close(r, "inner shelf width", rin - ris, p->shelf_width_mm, TOL_MM);
    rep_close(r, "island top", top_at(m, e.ris / 2, th), e.zi, TOL_MM);
    double rso = find_edge(m, TOP_ABOVE, (e.zs + e.zl) / 2, e.rco + p->shelf_width_mm / 2,
                           (e.rlid + e.rd) / 2, th);
    rep_close(r, "outer shelf width", rso - rout, p->shelf_width_mm, TOL_MM);
    rep_close(r, "rim wall thickness beside the shelf", b.r_max - rso, e.rd - e.rso, TOL_MM);
    double rlid = find_edge(m, TOP_ABOVE, (e.zl + e.zr) / 2, (e.rso + e.rlid) / 2,
                            (e.rlid + e.rd) / 2, th);
    rep_close(r, "lid seat diameter", 2 * rlid, p->lid_diameter_mm + 2 * p->fit_clearance_mm,
              2 * TOL_MM);
    rep_close(r, "rim wall thickness beside the lid", b.r_max - rlid, e.rd - e.rlid, TOL_MM);
    rep_close(r, "lid ledge width", rlid - rso, e.rlid - e.rso, TOL_MM);
    rep_close(r, "lid seat depth", top_at(m, (e.rlid + e.rd) / 2, th) -
              top_at(m, (e.rso + e.rlid) / 2, th), p->lid_thickness_mm, TOL_MM);

    static const double screws[] = DL_HW_SCREW_ANGLES_DEG;
    for (int i = 0; i < 3; i++) {
        double a = screws[i] * M_PI / 180 + th;
        char what[96];
        snprintf(what, sizeof what, "screw hole at %g deg goes through the island", screws[i]);
        rep_true(r, what, probe(m, e.r_screw, a, zs) == 0);
        snprintf(what, sizeof what, "counterbore floor at %g deg", screws[i]);
        rep_close(r, what, top_at(m, e.r_screw + (DL_HW_CLEAR_D_MM / 2 + e.r_cb) / 2, a), e.z_cb,
                  TOL_MM);
    }
    rep_close(r, "finger notch cuts the rim to the ledge",
              top_at(m, (e.rlid + e.rd) / 2, DL_HW_NOTCH_ANGLE_DEG * M_PI / 180 + th), e.zl,
              TOL_MM);

    size_t open = dl_mesh_open_edges(m);
    rep_true(r, "closed, consistently oriented surface", open == 0);
    double want = dish_volume(p, fn);
    rep_close(r, "volume, mm^3", dl_mesh_volume(m), want, VOL_REL * want);
}

static void check_adapter(const dl_mesh *m, const dl_params *p, int fn, report *r)
{
    expect e = expected(p);
    const double th = RAY_TH;
    dl_box b = dl_mesh_box(m);
    rep_close(r, "adapter diameter (vertex radius x 2)", 2 * b.r_max, 2 * fmax(e.rp, e.rf),
              TOL_MM);
    rep_close(r, "bounding dl_box z min", b.lo[2], 0.0, TOL_MM);
    rep_close(r, "adapter height", b.hi[2], e.H, TOL_MM);
    double zs[MAX_HITS];
    int n = probe(m, e.rb / 2, th, zs);
    rep_true(r, "only the plate over the dust cap", n == 2);
    rep_close(r, "plate thickness", n == 2 ? zs[1] - zs[0] : (double)NAN, DL_HW_PLATE_T_MM, TOL_MM);
    rep_close(r, "dust cap dome clearance under the plate",
              (n == 2 ? zs[0] : (double)NAN) - p->dust_cap_height_mm, e.zp - p->dust_cap_height_mm,
              TOL_MM);
    double rb = find_edge(m, BOTTOM_BELOW, e.zp / 2, e.rb / 2, e.rb + p->adapter_wall_mm / 2, th);
    rep_close(r, "bore clearance over the dust cap", rb - p->dust_cap_diameter_mm / 2,
              p->fit_clearance_mm, TOL_MM);
    double rt = find_edge(m, FIRST_TOP_ABOVE, (e.z_gu + e.zp) / 2, e.rb + p->adapter_wall_mm / 2,
                          e.rt + p->glue_land_mm / 2, th);
    rep_close(r, "tube wall thickness", rt - rb, p->adapter_wall_mm, TOL_MM);
    double rf = find_edge(m, BOTTOM_BELOW, e.zp / 2, e.rt + p->glue_land_mm / 2, e.rf + 1.0, th);
    rep_close(r, "glue land width", rf - rt, p->glue_land_mm, TOL_MM);
    double r1 = e.rt + 0.25 * p->glue_land_mm, r2 = e.rt + 0.75 * p->glue_land_mm;
    double b1 = bottom_at(m, r1, th), b2 = bottom_at(m, r2, th);
    /* the 2.5 mm baseline turns TOL_MM of height into < 0.05 degrees */
    rep_close(r, "cone slope of the flange underside, deg", atan2(b2 - b1, r2 - r1) * 180 / M_PI,
              p->cone_slope_deg, 0.05);
    n = probe(m, r2, th, zs);
    rep_close(r, "flange thickness (vertical) at 3/4 of the land", n >= 2 ? zs[1] - zs[0] : (double)NAN,
              (e.z_fl + (e.rf - r2)) - (r2 - e.rb) * e.ts, TOL_MM);
    if (e.rp > e.rf + 1.0) {
        n = probe(m, (e.rf + e.rp) / 2, th, zs);
        rep_true(r, "plate alone beyond the flange", n == 2);
    }
    static const double screws[] = DL_HW_SCREW_ANGLES_DEG, vents[] = DL_HW_VENT_ANGLES_DEG;
    for (int i = 0; i < 3; i++) {
        char what[96];
        snprintf(what, sizeof what, "pilot hole at %g deg goes through the plate", screws[i]);
        rep_true(r, what, probe(m, e.r_screw, screws[i] * M_PI / 180 + th, zs) == 0);
    }
    for (int i = 0; i < 4; i++) {
        char what[96];
        n = probe(m, (e.rb + e.rt) / 2, vents[i] * M_PI / 180 + th, zs);
        snprintf(what, sizeof what, "vent at %g deg: height of its axis", vents[i]);
        rep_close(r, what, n == 4 ? (zs[1] + zs[2]) / 2 : (double)NAN, e.z_vent, TOL_MM);
        snprintf(what, sizeof what, "vent at %g deg: diameter", vents[i]);
        rep_close(r, what, n == 4 ? zs[2] - zs[1] : (double)NAN, DL_HW_VENT_D_MM, TOL_MM);
    }
    rep_true(r, "closed, consistently oriented surface", dl_mesh_open_edges(m) == 0);
    double want = adapter_volume(p, fn);
    rep_close(r, "volume, mm^3", dl_mesh_volume(m), want, VOL_REL * want);
}

/* ---------------------------------------------------- files, programs */

static char tmpdir[256];

static void path_in(char *out, size_t len, const char *name)
{
    snprintf(out, len, "%s/%s", tmpdir, name);
}

static char *slurp(const char *path)
{
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return NULL;
    fseek(fp, 0, SEEK_END);
    long n = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    char *s = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (s) {
        size_t got = fread(s, 1, (size_t)n, fp);
        s[got] = '\0';
    }
    fclose(fp);
    return s;
}

static void write_text(const char *path, const char *text)
{
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    assert_true(fputs(text, fp) >= 0);
    assert_int_equal(fclose(fp), 0);
}

static void copy_file(const char *from, const char *to)
{
    char *s = slurp(from);
    if (!s)
        fail_msg("cannot read %s (run the tests from the repository root)", from);
    write_text(to, s);
    free(s);
}

/* Runs argv[0] (a path) with stdout and stderr into `log`, DISPLAY unset:
 * rendering must work headless.  Returns the exit status, -1 if it did not
 * run or was killed. */
static int run_logged(char *const argv[], const char *log)
{
    size_t ne = 0;
    while (environ[ne])
        ne++;
    char **env = calloc(ne + 1, sizeof *env);
    assert_non_null(env);
    size_t k = 0;
    for (size_t i = 0; i < ne; i++)
        if (strncmp(environ[i], "DISPLAY=", 8) != 0)
            env[k++] = environ[i];
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid;
    int rc = posix_spawn(&pid, argv[0], &fa, NULL, argv, env);
    posix_spawn_file_actions_destroy(&fa);
    free(env);
    if (rc != 0)
        return -1;
    int st;
    if (waitpid(pid, &st, 0) != pid)
        return -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static char openscad[1024];

static int find_openscad(void)
{
    const char *env = getenv("OPENSCAD");
    if (env && *env) {
        snprintf(openscad, sizeof openscad, "%s", env);
        return access(openscad, X_OK) == 0;
    }
    const char *path = getenv("PATH");
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", path ? path : "/usr/bin:/bin");
    for (char *save = NULL, *d = strtok_r(buf, ":", &save); d; d = strtok_r(NULL, ":", &save)) {
        snprintf(openscad, sizeof openscad, "%s/openscad", d);
        if (access(openscad, X_OK) == 0)
            return 1;
    }
    return 0;
}

static const char *droplab_bin(void)
{
    const char *d = getenv("DROPLAB");
    return d && *d && access(d, X_OK) == 0 ? d : NULL;
}

/* The parameter file for *p, through the library (as droplab hardware). */
static void write_params(const char *path, const dl_params *p)
{
    dl_dish g;
    dl_err err;
    if (dl_hardware_geometry(p, &g, &err) != DL_OK)
        fail_msg("geometry refused: %s", err.msg);
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    assert_int_equal(dl_hardware_write_scad(fp, "test_hardware", p, &g, &err), DL_OK);
    assert_int_equal(fclose(fp), 0);
}

/* Renders tmpdir/MODEL.scad to tmpdir/OUT with $fn = fn_segments and extra -D
 * definitions; fails the test on an error or any OpenSCAD warning (an
 * unknown variable is only a warning there, and would draw a wrong part). */
static void render(const char *model, const char *out, const char *format, int fn_segments,
                   const char *extra)
{
    char scad[512], stl[512], log[512], fn[32];
    snprintf(scad, sizeof scad, "%s/%s.scad", tmpdir, model);
    path_in(stl, sizeof stl, out);
    path_in(log, sizeof log, "openscad.log");
    snprintf(fn, sizeof fn, "$fn=%d", fn_segments);
    char *argv[12];
    int a = 0;
    argv[a++] = openscad;
    argv[a++] = (char *)"-q";
    argv[a++] = (char *)"-D";
    argv[a++] = fn;
    if (extra) {
        argv[a++] = (char *)"-D";
        argv[a++] = (char *)extra;
    }
    argv[a++] = (char *)"--export-format";
    argv[a++] = (char *)format;
    argv[a++] = (char *)"-o";
    argv[a++] = stl;
    argv[a++] = scad;
    argv[a] = NULL;
    int rc = run_logged(argv, log);
    char *text = slurp(log);
    if (rc != 0 || (text && (strstr(text, "WARNING") || strstr(text, "ERROR"))))
        fail_msg("openscad %s.scad: exit %d\n%s", model, rc, text ? text : "");
    free(text);
}

static void stage_models(const dl_params *p)
{
    static const char *files[] = {"droplab.scad", "dish.scad", "adapter.scad", "assembly.scad"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char from[256], to[512];
        snprintf(from, sizeof from, "hardware/%s", files[i]);
        path_in(to, sizeof to, files[i]);
        copy_file(from, to);
    }
    char params[512];
    path_in(params, sizeof params, "params.scad");
    write_params(params, p);
}

static void load_mesh(const char *name, dl_mesh *m)
{
    char path[512];
    dl_err err;
    path_in(path, sizeof path, name);
    if (dl_stl_read(path, m, &err) != DL_OK)
        fail_msg("%s", err.msg);
}

static int setup(void **state)
{
    (void)state;
    snprintf(tmpdir, sizeof tmpdir, "%s/droplab-hw-XXXXXX",
             getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    DIR *d = opendir(tmpdir);
    if (d) {
        struct dirent *de;
        while ((de = readdir(d)) != NULL) {
            if (de->d_name[0] == '.')
                continue;
            char p[600];
            snprintf(p, sizeof p, "%s/%s", tmpdir, de->d_name);
            unlink(p);
        }
        closedir(d);
    }
    rmdir(tmpdir);
    return 0;
}

/* --------------------------------------------------------------- tests */

/* A unit cube as 12 outward triangles: bbox, volume 1 and a ray give an
 * analytic oracle for both STL readers. */
static const double cube_tris[12][9] = {
    {0, 0, 0, 0, 1, 0, 1, 1, 0}, {0, 0, 0, 1, 1, 0, 1, 0, 0}, /* z = 0 */
    {0, 0, 1, 1, 0, 1, 1, 1, 1}, {0, 0, 1, 1, 1, 1, 0, 1, 1}, /* z = 1 */
    {0, 0, 0, 1, 0, 0, 1, 0, 1}, {0, 0, 0, 1, 0, 1, 0, 0, 1}, /* y = 0 */
    {0, 1, 0, 0, 1, 1, 1, 1, 1}, {0, 1, 0, 1, 1, 1, 1, 1, 0}, /* y = 1 */
    {0, 0, 0, 0, 0, 1, 0, 1, 1}, {0, 0, 0, 0, 1, 1, 0, 1, 0}, /* x = 0 */
    {1, 0, 0, 1, 1, 0, 1, 1, 1}, {1, 0, 0, 1, 1, 1, 1, 0, 1}, /* x = 1 */
};

static void write_cube_ascii(const char *path, int ntri)
{
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    fprintf(fp, "solid cube made by hand\n");
    for (int i = 0; i < ntri; i++) {
        fprintf(fp, "  facet normal 0 0 0\n    outer loop\n");
        for (int k = 0; k < 3; k++)
            fprintf(fp, "      vertex %g %g %g\n", cube_tris[i][3 * k], cube_tris[i][3 * k + 1],
                    cube_tris[i][3 * k + 2]);
        fprintf(fp, "    endloop\n  endfacet\n");
    }
    fprintf(fp, "endsolid cube\n");
    assert_int_equal(fclose(fp), 0);
}

static void check_cube(const dl_mesh *m)
{
    assert_int_equal(m->n, 12);
    dl_box b = dl_mesh_box(m);
    for (int d = 0; d < 3; d++) {
        assert_true(b.lo[d] == 0.0);
        assert_true(b.hi[d] == 1.0);
    }
    assert_true(fabs(dl_mesh_volume(m) - 1.0) < 1e-12);
    assert_int_equal(dl_mesh_open_edges(m), 0);
    double zs[MAX_HITS];
    assert_int_equal(ray_z(m, 0.3, 0.6, zs), 2);
    assert_true(fabs(zs[0]) < 1e-12 && fabs(zs[1] - 1.0) < 1e-12);
    assert_int_equal(ray_z(m, 1.3, 0.6, zs), 0);
}

static void test_stl_ascii_cube(void **state)
{
    (void)state;
    char path[512];
    path_in(path, sizeof path, "cube.stl");
    write_cube_ascii(path, 12);
    dl_mesh m;
    dl_err err;
    assert_int_equal(dl_stl_read(path, &m, &err), DL_OK);
    check_cube(&m);
    dl_mesh_free(&m);
}

static void test_stl_binary_cube(void **state)
{
    (void)state;
    char path[512];
    path_in(path, sizeof path, "cube-bin.stl");
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    unsigned char head[84] = {0};
    memcpy(head, "solid but binary", 16); /* a header may start like ASCII */
    head[80] = 12;
    fwrite(head, 1, 84, fp);
    for (int i = 0; i < 12; i++) {
        float f[12] = {0};
        for (int k = 0; k < 9; k++)
            f[3 + k] = (float)cube_tris[i][k];
        unsigned char rec[50] = {0};
        memcpy(rec, f, 48); /* little-endian host, as the reader assumes */
        fwrite(rec, 1, 50, fp);
    }
    assert_int_equal(fclose(fp), 0);
    dl_mesh m;
    dl_err err;
    assert_int_equal(dl_stl_read(path, &m, &err), DL_OK);
    check_cube(&m);
    dl_mesh_free(&m);
}

static void test_stl_bad_input(void **state)
{
    (void)state;
    char path[512];
    dl_mesh m;
    dl_err err;
    path_in(path, sizeof path, "bad.stl");

    write_text(path, "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 1,5 0 0\n");
    assert_int_equal(dl_stl_read(path, &m, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "bad.stl:4: expected a number, found '1,5'"));

    write_text(path, "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n"
                     "   vertex 1 0 0\n   vertex 0 1 0\n  endfacet\n");
    assert_int_equal(dl_stl_read(path, &m, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, ":7: expected 'endloop', found 'endfacet'"));

    write_text(path, "solid x\nendsolid x\n");
    assert_int_equal(dl_stl_read(path, &m, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "no triangles"));

    /* a binary file cut short: neither its count nor 'solid' fits */
    unsigned char head[100] = {0};
    head[80] = 3;
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    fwrite(head, 1, sizeof head, fp);
    fclose(fp);
    assert_int_equal(dl_stl_read(path, &m, &err), DL_EINVAL);
    assert_non_null(strstr(err.msg, "not an STL file"));

    /* must fail: a cube with a face missing is not a closed solid */
    write_cube_ascii(path, 11);
    assert_int_equal(dl_stl_read(path, &m, &err), DL_OK);
    assert_true(dl_mesh_open_edges(&m) > 0);
    dl_mesh_free(&m);
}

static void test_geometry_defaults(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_dish g;
    dl_err err;
    assert_int_equal(dl_hardware_geometry(&p, &g, &err), DL_OK);
    /* the dimensions */
    assert_true(g.r_dish == 79.0);
    assert_true(fabs(g.r_channel_in - (66.3 - 3.75)) < 1e-12);
    assert_true(fabs(g.z_shelf - g.z_floor - 4.6) < 1e-12);
    /* oil: pi (73.05^2 - 59.55^2) 1 + pi (70.05^2 - 62.55^2) 4.6 mm^3 */
    assert_true(fabs(g.oil_ml - 19.99560892) < 1e-8);
    /* amplitude gamma g / (2 pi f)^2 = 4.49163 * 9810 / (160 pi)^2 mm */
    assert_true(fabs(g.peak_displacement_mm - 4.49163 * 9810.0 / pow(160.0 * M_PI, 2)) < 1e-12);

    dl_ring ring;
    dl_hardware_ring(&p, &ring);
    /* model.md: 2 pi 66.3 / 4.75 = 87.7, a ring needs 88, lambda = 4.7338 mm */
    assert_true(fabs(ring.wavelengths - 87.7) < 1e-3);
    assert_int_equal(ring.n, 88);
    assert_false(ring.whole);
    assert_true(fabs(ring.wavelength_for_n_mm - 4.7338) < 5e-5);
    assert_true(fabs(ring.radius_for_n_mm - 88 * 4.75 / (2 * M_PI)) < 1e-12);
    p.channel_radius_mm = ring.radius_for_n_mm;
    dl_hardware_ring(&p, &ring);
    assert_true(ring.whole);
    assert_true(fabs(ring.wavelengths - 88.0) < 1e-12);
}

static void expect_refusal(const char *lab, const char *fields, const char *range)
{
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    assert_int_equal(dl_lab_load_string(lab, "refusal.ini", &p, &err), DL_OK);
    dl_dish g;
    assert_int_equal(dl_hardware_geometry(&p, &g, &err), DL_EINVAL);
    printf("refused as expected: %s\n", err.msg);
    assert_non_null(strstr(err.msg, fields));
    assert_non_null(strstr(err.msg, range));
}

/* Must fail: parts that cannot be printed are refused with the fields and
 * the allowed range named. */
static void test_geometry_refusals(void **state)
{
    (void)state;
    /* the example: a channel wider than the dish allows */
    expect_refusal("[channel]\nchannel_width_mm = 16\n", "channel_width_mm = 16 mm",
                   "allowed channel_width_mm up to 14.6 mm");
    expect_refusal("[dish]\nlid_diameter_mm = 157\n", "lid_diameter_mm = 157", "allowed 147.9 to 155 mm");
    expect_refusal("[dish]\nlid_diameter_mm = 140\n", "lid_diameter_mm = 140", "allowed");
    expect_refusal("[dish]\nshelf_width_mm = 40\n", "shelf_width_mm = 40",
                   "or shelf_width_mm up to 6.55 mm");
    expect_refusal("[channel]\nchannel_radius_mm = 20\n[dish]\nshelf_width_mm = 17\n",
                   "shelf_width_mm = 17 mm leaves no centre island", "below 16.25 mm");
    expect_refusal("[dish]\nisland_height_mm = 0.8\n", "island_height_mm = 0.8",
                   "shelf_depth_mm = 1");
    expect_refusal("[dish]\nrim_height_mm = 5\n", "rim_height_mm = 5",
                   "allowed rim_height_mm from 6 mm");
    expect_refusal("[speaker]\ndust_cap_diameter_mm = 120\n", "plate_diameter_mm = 70",
                   "must close the tube (dust_cap_diameter_mm = 120 mm");
    expect_refusal("[speaker]\ndust_cap_diameter_mm = 120\nplate_diameter_mm = 140\n",
                   "dust_cap_diameter_mm = 120",
                   "outside the dish's centre island (radius 59.55 mm: [dish] shelf_width_mm = 3 mm); "
                   "allowed dust_cap_diameter_mm up to 114.8 mm");
    expect_refusal("[speaker]\ndust_cap_diameter_mm = 6\n", "dust_cap_diameter_mm = 6",
                   "too small for the three screws");
    expect_refusal("[speaker]\ncone_depth_mm = 8\n", "cone_depth_mm + frame_clearance_mm = 14",
                   "from 17 mm");
    expect_refusal("[speaker]\nplate_diameter_mm = 40\n", "plate_diameter_mm = 40",
                   "allowed 50.4 to 158 mm");
    expect_refusal("[speaker]\ncone_slope_deg = 60\nglue_land_mm = 20\n", "cone_slope_deg = 60",
                   "raise cone_depth_mm");
}

/* Assignment lines only: the '//' header carries the version and git
 * revision, which change with every commit. */
static char *assignments(const char *text)
{
    size_t n = strlen(text);
    char *out = malloc(n + 1), *o = out;
    assert_non_null(out);
    for (const char *line = text; *line;) {
        const char *end = strchr(line, '\n');
        size_t len = end ? (size_t)(end - line + 1) : strlen(line);
        if (len > 1 && strncmp(line, "//", 2) != 0) {
            memcpy(o, line, len);
            o += len;
        }
        line += len;
    }
    *o = '\0';
    return out;
}

static void same_assignments(const char *path_a, const char *path_b)
{
    char *a = slurp(path_a), *b = slurp(path_b);
    if (!a || !b)
        fail_msg("cannot read %s or %s", path_a, path_b);
    char *sa = assignments(a), *sb = assignments(b);
    if (strcmp(sa, sb) != 0)
        fail_msg("%s is out of date with %s: run `build/droplab hardware --out "
                 "hardware/params.scad`",
                 path_b, path_a);
    free(a);
    free(b);
    free(sa);
    free(sb);
}

/* The example lab file of hardware/ loads and makes a printable kit. */
static void test_example_lab(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    if (dl_lab_load("hardware/lab-example.ini", &p, &err) != DL_OK)
        fail_msg("%s", err.msg);
    dl_dish g;
    if (dl_hardware_geometry(&p, &g, &err) != DL_OK)
        fail_msg("hardware/lab-example.ini: %s", err.msg);
}

static void test_committed_params_up_to_date(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    char gen[512];
    path_in(gen, sizeof gen, "defaults.scad");
    write_params(gen, &p);
    same_assignments(gen, "hardware/params.scad");
    const char *dl = droplab_bin();
    if (!dl) { /* reported as skipped, never a silent pass */
        printf("DROPLAB not set: the command-line half of this check is skipped\n");
        skip();
    }
    char out[512], log[512];
    path_in(out, sizeof out, "cli-defaults.scad");
    path_in(log, sizeof log, "cli.log");
    char *argv[] = {(char *)dl, (char *)"hardware", (char *)"--out", out, NULL};
    assert_int_equal(run_logged(argv, log), 0);
    same_assignments(out, "hardware/params.scad");
}

static char *run_droplab(const char *lab_text, const char *adjust, const char *out, int *rc)
{
    const char *dl = droplab_bin();
    char lab[512], log[512];
    path_in(lab, sizeof lab, "cli.ini");
    path_in(log, sizeof log, "cli.log");
    write_text(lab, lab_text);
    char *argv[] = {(char *)dl, (char *)"hardware", (char *)"--lab", lab, (char *)"--out",
                    (char *)out, (char *)"--adjust", (char *)adjust, NULL};
    *rc = run_logged(argv, log);
    char *text = slurp(log);
    assert_non_null(text);
    return text;
}

static void test_cli(void **state)
{
    (void)state;
    if (!droplab_bin()) {
        printf("DROPLAB not set: the command-line checks are skipped\n");
        skip();
    }
    char out[512];
    path_in(out, sizeof out, "cli.scad");
    int rc;
    char *log = run_droplab("[bath]\nwavelength_mm = 4.75\n", "none", out, &rc);
    assert_int_equal(rc, 0);
    assert_non_null(strstr(log, "warning: the channel centreline (channel_radius_mm = 66.3 mm) "
                                "holds 2 pi R_c / lambda_F = 87.7000 wavelengths"));
    assert_non_null(strstr(log, "lambda_F = 4.73381 mm"));
    free(log);

    log = run_droplab("", "radius", out, &rc);
    assert_int_equal(rc, 0);
    assert_non_null(strstr(log, "N = 88"));
    assert_non_null(strstr(log, "66.3 -> 66.52676621 mm"));
    assert_non_null(strstr(log, "would need lambda_F = 4.73381 mm"));
    assert_non_null(strstr(log, "put channel_radius_mm = 66.52676621 in the lab file"));
    assert_null(strstr(log, "warning"));
    free(log);
    char *scad = slurp(out);
    assert_non_null(scad);
    assert_non_null(strstr(scad, "\nchannel_radius_mm      = 66.52676621;"));
    assert_non_null(strstr(scad, "\nring_wavelengths       = 88;"));
    assert_non_null(strstr(scad, "// droplab " DROPLAB_VERSION));
    free(scad);

    /* must fail: refused with the lab file and the field named, no file */
    unlink(out);
    log = run_droplab("[channel]\nchannel_width_mm = 20\n", "none", out, &rc);
    assert_int_equal(rc, 1);
    assert_non_null(strstr(log, "cli.ini: [channel] channel_width_mm = 20 mm is too wide"));
    assert_int_not_equal(access(out, F_OK), 0);
    free(log);
    log = run_droplab("[dish]\nshelf_depth_mm = 9\n", "none", out, &rc);
    assert_int_equal(rc, 1);
    assert_non_null(strstr(log, "shelf_depth_mm = 9 mm is out of range: allowed 0.2 to 5 mm"));
    free(log);
    log = run_droplab("", "wavelength", out, &rc);
    assert_int_equal(rc, 2);
    assert_non_null(strstr(log, "--adjust: unknown value 'wavelength' (allowed: radius, none)"));
    free(log);
    assert_int_not_equal(access(out, F_OK), 0);
}

static void render_and_check(const dl_params *p, const char *label)
{
    printf("%s\n", label);
    stage_models(p);
    render("dish", "dish.stl", "asciistl", TEST_FN, NULL);
    render("adapter", "adapter.stl", "binstl", TEST_FN, NULL);
    dl_mesh m;
    report r = {0};
    load_mesh("dish.stl", &m);
    printf(" dish.stl: %zu triangles (ASCII)\n", m.n);
    check_dish(&m, p, TEST_FN, &r);
    dl_mesh_free(&m);
    load_mesh("adapter.stl", &m);
    printf(" adapter.stl: %zu triangles (binary)\n", m.n);
    check_adapter(&m, p, TEST_FN, &r);
    dl_mesh_free(&m);
    if (r.failures)
        fail_msg("%s: %d of %d checks failed\n%s", label, r.failures, r.checks, r.text);
}

/* Under the sanitizers (DROPLAB_SANITIZED=1) the renders after the first
 * are skipped: their time is OpenSCAD's, which is not sanitized, and the
 * project's code they reach (the parameter file, the STL reader, the
 * measurements) runs on the first render already. */
static void skip_if_sanitized(void)
{
    if (test_sanitized()) {
        printf("renders after the first: not repeated under the sanitizers (OpenSCAD's time)\n");
        skip();
    }
}

static void test_render_defaults(void **state)
{
    (void)state;
    dl_params p;
    dl_params_default(&p);
    render_and_check(&p, "the paper's dish on a 6.5-inch woofer (defaults)");
}

/* Every key moved at once: the parts follow the lab file, not constants
 * hidden in the models.  A smaller dish with a ring of 70 whole
 * wavelengths, a flat cone (slope 0) and a small speaker. */
static void test_render_variant(void **state)
{
    (void)state;
    skip_if_sanitized();
    dl_params p;
    dl_params_default(&p);
    dl_err err;
    const char *lab = "[bath]\nwavelength_mm = 4.5\n"
                      "[channel]\nchannel_width_mm = 6\nchannel_depth_mm = 3.5\n"
                      "channel_radius_mm = 50\ndish_diameter_mm = 120\n"
                      "[dish]\nshelf_width_mm = 2.5\nshelf_depth_mm = 0.8\nfloor_thickness_mm = 1.6\n"
                      "rim_height_mm = 7\nisland_height_mm = 4\nlid_diameter_mm = 114\n"
                      "lid_thickness_mm = 2\nfit_clearance_mm = 0.25\nmin_wall_mm = 1\n"
                      "[speaker]\ndust_cap_diameter_mm = 30\ndust_cap_height_mm = 8\n"
                      "cone_slope_deg = 0\ncone_depth_mm = 18\nframe_clearance_mm = 4\n"
                      "adapter_wall_mm = 2\nglue_land_mm = 4\nplate_diameter_mm = 50\n";
    assert_int_equal(dl_lab_load_string(lab, "variant.ini", &p, &err), DL_OK);
    dl_ring ring;
    dl_hardware_ring(&p, &ring);
    p.channel_radius_mm = ring.radius_for_n_mm;
    assert_int_equal(ring.n, 70);
    render_and_check(&p, "a 120 mm dish, ring of 70 x 4.5 mm, 4-inch speaker, flat cone");
}

/* The assembly view: the dish on the adapter's plate.  Rendered coarser
 * ($fn = 48: the union is the slow step) and checked as a whole: height,
 * one closed surface, and the two parts' volumes added (they touch on the
 * plate only).  The cover, oil and frame are background objects (%), which
 * OpenSCAD does not export. */
#define ASM_FN 48
static void test_render_assembly(void **state)
{
    (void)state;
    skip_if_sanitized();
    dl_params p;
    dl_params_default(&p);
    stage_models(&p);
    render("assembly", "assembly.stl", "binstl", ASM_FN, NULL);
    dl_mesh m;
    load_mesh("assembly.stl", &m);
    expect e = expected(&p);
    report r = {0};
    dl_box b = dl_mesh_box(&m);
    rep_close(&r, "assembly height (adapter + dish)", b.hi[2] - b.lo[2], e.H + e.zr, TOL_MM);
    rep_close(&r, "assembly diameter", 2 * b.r_max, p.dish_diameter_mm, TOL_MM);
    rep_true(&r, "closed, consistently oriented surface", dl_mesh_open_edges(&m) == 0);
    double want = dish_volume(&p, ASM_FN) + adapter_volume(&p, ASM_FN);
    rep_close(&r, "volume = dish + adapter, mm^3", dl_mesh_volume(&m), want, VOL_REL * want);
    dl_mesh_free(&m);
    if (r.failures)
        fail_msg("assembly: %d of %d checks failed\n%s", r.failures, r.checks, r.text);
}

/* Must fail: a part that differs from the lab file (here the channel's
 * outer wall drawn 0.5 mm too far out) fails the dimensional check. */
static void test_render_broken_part(void **state)
{
    (void)state;
    skip_if_sanitized();
    dl_params p;
    dl_params_default(&p);
    dl_dish g;
    dl_err err;
    assert_int_equal(dl_hardware_geometry(&p, &g, &err), DL_OK);
    stage_models(&p);
    char def[64];
    snprintf(def, sizeof def, "r_channel_out=%.10g", g.r_channel_out + 0.5);
    char scad[512], stl[512], log[512], fn[32];
    snprintf(scad, sizeof scad, "%s/dish.scad", tmpdir);
    path_in(stl, sizeof stl, "broken.stl");
    path_in(log, sizeof log, "openscad.log");
    snprintf(fn, sizeof fn, "$fn=%d", TEST_FN);
    /* -D is appended after params.scad: OpenSCAD warns of the reassignment,
     * which render() would reject, so this one runs openscad directly. */
    char *argv[] = {openscad, (char *)"-q", (char *)"-D", fn, (char *)"-D", def,
                    (char *)"-o", stl, scad, NULL};
    assert_int_equal(run_logged(argv, log), 0);
    dl_mesh m;
    load_mesh("broken.stl", &m);
    report r = {0};
    check_dish(&m, &p, TEST_FN, &r);
    dl_mesh_free(&m);
    printf("%s", r.text);
    assert_true(r.failures > 0);
    /* 0.5 mm wider, centre 0.25 mm out: far beyond TOL_MM */
    assert_non_null(strstr(r.text, "FAILED channel width: measured 7.99"));
    assert_non_null(strstr(r.text, "FAILED channel centreline radius: measured 66.54"));
    assert_non_null(strstr(r.text, "FAILED volume"));
}

int main(void)
{
    if (!find_openscad()) {
        fprintf(stderr, "test_hardware: openscad not found (set OPENSCAD or install the "
                        "Debian package openscad: make deps)\n");
        return 1;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stl_ascii_cube),
        cmocka_unit_test(test_stl_binary_cube),
        cmocka_unit_test(test_stl_bad_input),
        cmocka_unit_test(test_geometry_defaults),
        cmocka_unit_test(test_geometry_refusals),
        cmocka_unit_test(test_example_lab),
        cmocka_unit_test(test_committed_params_up_to_date),
        cmocka_unit_test(test_cli),
        cmocka_unit_test(test_render_defaults),
        cmocka_unit_test(test_render_variant),
        cmocka_unit_test(test_render_assembly),
        cmocka_unit_test(test_render_broken_part),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
