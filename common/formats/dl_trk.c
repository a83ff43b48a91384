/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_trk.h"

#include <libxml/parser.h>
#include <libxml/tree.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dl_table.h"

void dl_trk_free(dl_trk *trk)
{
    for (size_t i = 0; i < trk->ntracks; i++) {
        free(trk->tracks[i].frame);
        free(trk->tracks[i].t_s);
        free(trk->tracks[i].x);
        free(trk->tracks[i].y);
    }
    free(trk->tracks);
    memset(trk, 0, sizeof *trk);
}

/* ---- XMLEncoder-like tree helpers ---------------------------------------- */
/* OSP's XML: <object class="C"> holds <property name="N" type="T">value
 * </property>; a property of type object, array or collection holds an
 * <object> or further properties. */

static int is_elem(const xmlNode *n, const char *tag)
{
    return n && n->type == XML_ELEMENT_NODE && strcmp((const char *)n->name, tag) == 0;
}

static int attr_is(const xmlNode *n, const char *attr, const char *value)
{
    xmlChar *v = xmlGetProp(n, (const xmlChar *)attr);
    int eq = v && strcmp((const char *)v, value) == 0;
    xmlFree(v);
    return eq;
}

/* The first <property name="name"> directly under n. */
static xmlNode *prop(const xmlNode *n, const char *name)
{
    if (!n)
        return NULL;
    for (xmlNode *c = n->children; c; c = c->next)
        if (is_elem(c, "property") && attr_is(c, "name", name))
            return c;
    return NULL;
}

/* The <object> directly under a property. */
static xmlNode *object_of(const xmlNode *p)
{
    if (!p)
        return NULL;
    for (xmlNode *c = p->children; c; c = c->next)
        if (is_elem(c, "object"))
            return c;
    return NULL;
}

/* The class of an <object>, "" if none (copied into buf). */
static const char *class_of(const xmlNode *o, char *buf, size_t size)
{
    buf[0] = '\0';
    if (!o)
        return buf;
    xmlChar *v = xmlGetProp(o, (const xmlChar *)"class");
    if (v)
        snprintf(buf, size, "%s", (const char *)v);
    xmlFree(v);
    return buf;
}

/* A property's text as a number; 0 on success. */
static int prop_number(const xmlNode *n, const char *name, double *v)
{
    xmlNode *p = prop(n, name);
    if (!p)
        return 1;
    xmlChar *s = xmlNodeGetContent(p);
    int bad = !s || dl_table_parse_number((const char *)s, 0, v) != 0;
    xmlFree(s);
    return bad;
}

static void prop_text(const xmlNode *n, const char *name, char *buf, size_t size)
{
    buf[0] = '\0';
    xmlNode *p = prop(n, name);
    if (!p)
        return;
    xmlChar *s = xmlNodeGetContent(p);
    if (s)
        snprintf(buf, size, "%s", (const char *)s);
    xmlFree(s);
}

/* "[k]" -> k; -1 if the name is not an array index. */
static long index_of(const xmlNode *p)
{
    xmlChar *v = xmlGetProp(p, (const xmlChar *)"name");
    long k = -1;
    if (v && v[0] == '[') {
        char *end;
        long x = strtol((const char *)v + 1, &end, 10);
        if (end != (const char *)v + 1 && *end == ']' && end[1] == '\0' && x >= 0 &&
            x < INT_MAX)
            k = x;
    }
    xmlFree(v);
    return k;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && strcmp(s + a - b, suffix) == 0;
}

/* ---- the coordinate system ---------------------------------------------- */

typedef struct key_frame {
    long frame;
    double xo, yo, angle, sx, sy;
} key_frame;

static int by_frame(const void *a, const void *b)
{
    long x = ((const key_frame *)a)->frame, y = ((const key_frame *)b)->frame;
    return (x > y) - (x < y);
}

/* The coordinate system's key frames, sorted; a frame's system is the last
 * key frame at or before it (Tracker keeps one when origin, angle and scale
 * are fixed). */
static dl_status read_coords(const xmlNode *panel, const char *name, key_frame **out,
                             size_t *count, dl_err *err)
{
    xmlNode *cs = object_of(prop(panel, "coords"));
    xmlNode *fd = prop(cs, "framedata");
    size_t cap = 0, n = 0;
    key_frame *v = NULL;
    for (xmlNode *c = fd ? fd->children : NULL; c; c = c->next) {
        if (!is_elem(c, "property"))
            continue;
        long k = index_of(c);
        xmlNode *o = object_of(c);
        if (k < 0 || !o)
            continue;
        key_frame kf = {.frame = k};
        if (prop_number(o, "xorigin", &kf.xo) || prop_number(o, "yorigin", &kf.yo) ||
            prop_number(o, "angle", &kf.angle) || prop_number(o, "xscale", &kf.sx) ||
            prop_number(o, "yscale", &kf.sy)) {
            free(v);
            return dl_fail(err, DL_EINVAL,
                           "%s: the coordinate system's frame %ld lacks its origin, angle or "
                           "scale: a damaged Tracker project",
                           name, k);
        }
        if (!(kf.sx > 0) || !(kf.sy > 0)) {
            free(v);
            return dl_fail(err, DL_EINVAL, "%s: the coordinate system's frame %ld has scale "
                           "%g x %g: not positive", name, k, kf.sx, kf.sy);
        }
        if (n == cap) {
            cap = cap ? 2 * cap : 8;
            key_frame *nv = realloc(v, cap * sizeof *nv);
            if (!nv) {
                free(v);
                return dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
            }
            v = nv;
        }
        v[n++] = kf;
    }
    if (n == 0)
        return dl_fail(err, DL_EINVAL,
                       "%s: a Tracker project without a coordinate system (coords framedata): "
                       "its pixel positions cannot be placed; export the data from Tracker "
                       "instead (File > Export > Data)",
                       name);
    qsort(v, n, sizeof *v, by_frame);
    *out = v;
    *count = n;
    return DL_OK;
}

static const key_frame *coords_at(const key_frame *kf, size_t n, long frame)
{
    const key_frame *best = &kf[0];
    for (size_t i = 0; i < n && kf[i].frame <= frame; i++)
        best = &kf[i];
    return best;
}

/* ---- tracks ------------------------------------------------------------- */

static dl_status read_point_mass(const xmlNode *o, const dl_trk *trk, const key_frame *kf,
                                 size_t nkf, const char *name, dl_trk_track *tr, dl_err *err)
{
    prop_text(o, "name", tr->name, sizeof tr->name);
    xmlNode *fd = prop(o, "framedata");
    size_t cap = 0;
    for (xmlNode *c = fd ? fd->children : NULL; c; c = c->next) {
        if (!is_elem(c, "property"))
            continue;
        long k = index_of(c);
        xmlNode *f = object_of(c);
        double px, py;
        if (k < 0 || !f || prop_number(f, "x", &px) || prop_number(f, "y", &py))
            continue; /* an unmarked frame */
        if (tr->n > 0 && k <= tr->frame[tr->n - 1])
            return dl_fail(err, DL_EINVAL, "%s: track '%s': frame %ld after frame %ld: the "
                           "frames do not increase", name, tr->name, k, tr->frame[tr->n - 1]);
        if (tr->n == cap) {
            cap = cap ? 2 * cap : 64;
            long *nf = realloc(tr->frame, cap * sizeof *nf);
            if (nf)
                tr->frame = nf;
            double *nt = realloc(tr->t_s, cap * sizeof *nt);
            if (nt)
                tr->t_s = nt;
            double *nx = realloc(tr->x, cap * sizeof *nx);
            if (nx)
                tr->x = nx;
            double *ny = realloc(tr->y, cap * sizeof *ny);
            if (ny)
                tr->y = ny;
            if (!nf || !nt || !nx || !ny)
                return dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
        }
        const key_frame *cs = coords_at(kf, nkf, k);
        double dx = px - cs->xo, dy = py - cs->yo, ca = cos(cs->angle), sa = sin(cs->angle);
        tr->frame[tr->n] = k;
        tr->t_s[tr->n] = trk->start_time_s + (double)(k - trk->start_frame) * trk->frame_dt_s;
        tr->x[tr->n] = ca * dx / cs->sx - sa * dy / cs->sy;
        tr->y[tr->n] = -(sa * dx / cs->sx + ca * dy / cs->sy);
        tr->n++;
    }
    return DL_OK;
}

dl_status dl_trk_parse(const char *data, size_t len, const char *name, dl_trk *trk,
                       dl_err *err)
{
    memset(trk, 0, sizeof *trk);
    if (len > (size_t)INT_MAX)
        return dl_fail(err, DL_EINVAL, "%s: too large for a Tracker project", name);
    /* no network, no entity expansion, no DTD loading: a project file is
     * data, never a reason to fetch or expand anything */
    xmlDoc *doc = xmlReadMemory(data, (int)len, NULL, NULL,
                                XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING);
    if (!doc) {
        const xmlError *xe = xmlGetLastError();
        dl_status st = dl_fail(err, DL_EINVAL, "%s:%d: not well-formed XML (%s): a damaged "
                               "Tracker project?", name, xe ? xe->line : 0,
                               xe && xe->message ? xe->message : "unknown error");
        /* libxml2's message ends with a newline */
        if (err) {
            char *nl = strchr(err->msg, '\n');
            if (nl)
                memmove(nl, nl + 1, strlen(nl));
        }
        xmlResetLastError();
        return st;
    }
    dl_status st = DL_OK;
    key_frame *kf = NULL;
    size_t nkf = 0;
    char cls[256];
    xmlNode *panel = xmlDocGetRootElement(doc);
    if (!is_elem(panel, "object") ||
        !ends_with(class_of(panel, cls, sizeof cls), "tracker.TrackerPanel")) {
        st = dl_fail(err, DL_EINVAL,
                     "%s: XML, but not a Tracker project (the root is <%s%s%s>, not a "
                     "TrackerPanel object)",
                     name, panel ? (const char *)panel->name : "nothing", cls[0] ? " class=" : "",
                     cls);
        goto out;
    }
    prop_text(panel, "semantic_version", trk->version, sizeof trk->version);
    {
        xmlNode *clip = object_of(prop(panel, "videoclip"));
        xmlNode *ctl = object_of(prop(panel, "clipcontrol"));
        xmlNode *video = object_of(prop(clip, "video"));
        double v, dt_ms = NAN, t0_ms = 0;
        trk->start_frame = 0;
        trk->step_size = 1;
        if (!prop_number(clip, "startframe", &v) && v >= 0 && v < INT_MAX)
            trk->start_frame = (long)v;
        if (!prop_number(clip, "stepsize", &v) && v >= 1 && v < INT_MAX)
            trk->step_size = (long)v;
        if (!prop_number(clip, "starttime", &v) && isfinite(v))
            t0_ms = v;
        /* the clip control's frame duration is what Tracker's time column
         * uses; the video's is the file's own */
        if (prop_number(ctl, "delta_t", &dt_ms) && prop_number(video, "delta_t", &dt_ms))
            dt_ms = NAN;
        if (!(dt_ms > 0) || !isfinite(dt_ms)) {
            st = dl_fail(err, DL_EINVAL,
                         "%s: a Tracker project without a frame duration (clipcontrol delta_t): "
                         "the times of its frames are unknown; export the data from Tracker "
                         "instead (File > Export > Data)",
                         name);
            goto out;
        }
        trk->frame_dt_s = dt_ms / 1000.0;
        trk->start_time_s = t0_ms / 1000.0;
    }
    if ((st = read_coords(panel, name, &kf, &nkf, err)) != DL_OK)
        goto out;
    if (!kf || nkf == 0) { /* read_coords never succeeds without one */
        st = dl_fail(err, DL_EINVAL, "%s: no coordinate system", name);
        goto out;
    }
    trk->xorigin = kf[0].xo;
    trk->yorigin = kf[0].yo;
    trk->angle_rad = kf[0].angle;
    trk->xscale = kf[0].sx;
    prop_text(panel, "length_unit", trk->length_unit, sizeof trk->length_unit);
    /* Tracker's default scale is 1 pixel per unit: the project was never
     * calibrated and its "metres" are pixels */
    if (kf[0].sx == 1.0 && kf[0].sy == 1.0)
        snprintf(trk->length_unit, sizeof trk->length_unit, "px");
    {
        xmlNode *tracks = prop(panel, "tracks");
        size_t cap = 0;
        for (xmlNode *c = tracks ? tracks->children : NULL; c; c = c->next) {
            if (!is_elem(c, "property"))
                continue;
            xmlNode *o = object_of(c);
            class_of(o, cls, sizeof cls);
            char tname[128];
            prop_text(o, "name", tname, sizeof tname);
            if (!ends_with(cls, "tracker.PointMass")) {
                if (strstr(cls, "Particle") || strstr(cls, "Model"))
                    dl_appendf(trk->models, sizeof trk->models, "%s'%s'",
                               trk->models[0] ? ", " : "", tname);
                continue;
            }
            if (trk->ntracks == cap) {
                cap = cap ? 2 * cap : 4;
                dl_trk_track *nt = realloc(trk->tracks, cap * sizeof *nt);
                if (!nt) {
                    st = dl_fail(err, DL_ENOMEM, "%s: out of memory", name);
                    goto out;
                }
                trk->tracks = nt;
            }
            dl_trk_track *tr = &trk->tracks[trk->ntracks++];
            memset(tr, 0, sizeof *tr);
            if ((st = read_point_mass(o, trk, kf, nkf, name, tr, err)) != DL_OK)
                goto out;
        }
    }
out:
    free(kf);
    xmlFreeDoc(doc);
    if (st != DL_OK)
        dl_trk_free(trk);
    return st;
}
