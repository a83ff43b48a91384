/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_stl.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "dl_params.h"


void dl_mesh_free(dl_mesh *m)
{
    free(m->t);
    m->t = NULL;
    m->n = 0;
}

static dl_status mesh_push(dl_mesh *m, size_t *cap, const double v[9], dl_err *err)
{
    if (m->n == *cap) {
        size_t nc = *cap ? 2 * *cap : 1024;
        void *t = realloc(m->t, nc * sizeof *m->t);
        if (!t)
            return dl_fail(err, DL_ENOMEM, "out of memory at %zu triangles", m->n);
        m->t = t;
        *cap = nc;
    }
    memcpy(m->t[m->n++], v, sizeof m->t[0]);
    return DL_OK;
}

static uint32_t le32(const unsigned char *b)
{
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static double lefloat(const unsigned char *b)
{
    uint32_t u = le32(b);
    float f;
    memcpy(&f, &u, sizeof f);
    return (double)f;
}

static dl_status stl_binary(const char *path, const unsigned char *buf, size_t len, dl_mesh *m,
                            dl_err *err)
{
    size_t n = le32(buf + 80), cap = 0;
    if (len != 84 + 50 * n)
        return dl_fail(err, DL_EINVAL, "%s: binary STL of %zu triangles needs %zu bytes, has %zu",
                       path, n, 84 + 50 * n, len);
    for (size_t i = 0; i < n; i++) {
        const unsigned char *f = buf + 84 + 50 * i + 12; /* skip the normal */
        double v[9];
        for (int k = 0; k < 9; k++) {
            v[k] = lefloat(f + 4 * k);
            if (!isfinite(v[k]))
                return dl_fail(err, DL_EINVAL, "%s: triangle %zu has a non-finite coordinate",
                               path, i + 1);
        }
        dl_status s = mesh_push(m, &cap, v, err);
        if (s != DL_OK)
            return s;
    }
    return DL_OK;
}

/* ASCII STL: whitespace-separated tokens, each with the line it is on. */
typedef struct toks {
    char *p;
    int line;  /* line of the cursor */
    int tline; /* line of the last token */
    const char *path;
} toks;

static char *tok_next(toks *t)
{
    while (*t->p == ' ' || *t->p == '\t' || *t->p == '\r' || *t->p == '\n') {
        if (*t->p == '\n')
            t->line++;
        t->p++;
    }
    t->tline = t->line;
    if (!*t->p)
        return NULL;
    char *s = t->p;
    while (*t->p && *t->p != ' ' && *t->p != '\t' && *t->p != '\r' && *t->p != '\n')
        t->p++;
    if (*t->p) {
        if (*t->p == '\n')
            t->line++;
        *t->p++ = '\0';
    }
    return s;
}

static dl_status tok_word(toks *t, const char *want, dl_err *err)
{
    char *s = tok_next(t);
    if (!s || strcmp(s, want) != 0)
        return dl_fail(err, DL_EINVAL, "%s:%d: expected '%s', found '%s'", t->path, t->tline,
                       want, s ? s : "end of file");
    return DL_OK;
}

static dl_status tok_numbers(toks *t, double *v, int count, dl_err *err)
{
    for (int k = 0; k < count; k++) {
        char *s = tok_next(t);
        if (!s || dl_parse_double(s, &v[k]) != DL_OK)
            return dl_fail(err, DL_EINVAL, "%s:%d: expected a number, found '%s'", t->path,
                           t->tline, s ? s : "end of file");
    }
    return DL_OK;
}

static dl_status stl_ascii(const char *path, char *text, dl_mesh *m, dl_err *err)
{
    toks t = {text, 1, 1, path};
    size_t cap = 0;
    dl_status s = tok_word(&t, "solid", err);
    if (s != DL_OK)
        return s;
    /* the solid's optional name: skip tokens up to the first facet */
    for (;;) {
        char *w = tok_next(&t);
        int line = t.tline;
        if (!w)
            return dl_fail(err, DL_EINVAL, "%s:%d: no 'endsolid'", path, t.line);
        if (strcmp(w, "endsolid") == 0)
            return DL_OK;
        if (strcmp(w, "facet") != 0) {
            if (m->n == 0 && line == 1)
                continue; /* part of the name */
            return dl_fail(err, DL_EINVAL, "%s:%d: expected 'facet' or 'endsolid', found '%s'",
                           path, line, w);
        }
        double nrm[3], v[9];
        if ((s = tok_word(&t, "normal", err)) || (s = tok_numbers(&t, nrm, 3, err)) ||
            (s = tok_word(&t, "outer", err)) || (s = tok_word(&t, "loop", err)))
            return s;
        for (int k = 0; k < 3; k++)
            if ((s = tok_word(&t, "vertex", err)) || (s = tok_numbers(&t, v + 3 * k, 3, err)))
                return s;
        if ((s = tok_word(&t, "endloop", err)) || (s = tok_word(&t, "endfacet", err)) ||
            (s = mesh_push(m, &cap, v, err)))
            return s;
    }
}

/* Binary when the size matches the triangle count (a binary header may
 * itself begin with "solid"), else ASCII. */
dl_status dl_stl_read(const char *path, dl_mesh *m, dl_err *err)
{
    memset(m, 0, sizeof *m);
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return dl_fail(err, DL_EIO, "%s: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fileno(fp), &st) != 0 || st.st_size < 0) {
        fclose(fp);
        return dl_fail(err, DL_EIO, "%s: cannot stat", path);
    }
    size_t len = (size_t)st.st_size;
    unsigned char *buf = malloc(len + 1);
    if (!buf) {
        fclose(fp);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", path);
    }
    size_t got = fread(buf, 1, len, fp);
    fclose(fp);
    buf[got] = '\0';
    dl_status s = got != len ? dl_fail(err, DL_EIO, "%s: short read", path)
                             : dl_stl_read_buffer(path, buf, len, m, err);
    free(buf);
    return s;
}

dl_status dl_stl_read_buffer(const char *name, unsigned char *buf, size_t len, dl_mesh *m,
                             dl_err *err)
{
    const char *path = name;
    memset(m, 0, sizeof *m);
    dl_status s;
    if (buf[len] != '\0')
        s = dl_fail(err, DL_EINVAL, "%s: the buffer is not terminated", path);
    else if (len >= 84 && len == 84 + 50 * (size_t)le32(buf + 80))
        s = stl_binary(path, buf, len, m, err);
    else if (len >= 5 && memcmp(buf, "solid", 5) == 0)
        s = stl_ascii(path, (char *)buf, m, err);
    else
        s = dl_fail(err, DL_EINVAL, "%s: not an STL file (%zu bytes, neither binary nor 'solid')",
                    path, len);
    if (s == DL_OK && m->n == 0)
        s = dl_fail(err, DL_EINVAL, "%s: no triangles", path);
    if (s != DL_OK)
        dl_mesh_free(m);
    return s;
}

/* ------------------------------------------------------ dl_mesh measures */

dl_box dl_mesh_box(const dl_mesh *m)
{
    dl_box b = {{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}, 0.0};
    for (size_t i = 0; i < m->n; i++)
        for (int k = 0; k < 3; k++) {
            const double *v = m->t[i] + 3 * k;
            for (int d = 0; d < 3; d++) {
                b.lo[d] = fmin(b.lo[d], v[d]);
                b.hi[d] = fmax(b.hi[d], v[d]);
            }
            b.r_max = fmax(b.r_max, hypot(v[0], v[1]));
        }
    return b;
}

/* Signed volume by the divergence theorem: positive for outward normals. */
double dl_mesh_volume(const dl_mesh *m)
{
    double v = 0.0;
    for (size_t i = 0; i < m->n; i++) {
        const double *a = m->t[i], *b = a + 3, *c = a + 6;
        v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
             a[2] * (b[0] * c[1] - b[1] * c[0]);
    }
    return v / 6.0;
}

typedef struct vref {
    const double *v;
    size_t idx;
} vref;

static int cmp_vref(const void *pa, const void *pb)
{
    const vref *a = pa, *b = pb;
    for (int d = 0; d < 3; d++)
        if (a->v[d] != b->v[d])
            return a->v[d] < b->v[d] ? -1 : 1;
    return 0;
}

typedef struct edge {
    size_t a, b;
} edge;

static int cmp_edge(const void *pa, const void *pb)
{
    const edge *x = pa, *y = pb;
    if (x->a != y->a)
        return x->a < y->a ? -1 : 1;
    return x->b < y->b ? -1 : x->b > y->b;
}

/* A closed, consistently oriented surface: every directed edge appears
 * once, and its reverse once.  Returns the number of bad edges. */
size_t dl_mesh_open_edges(const dl_mesh *m)
{
    size_t nv = 3 * m->n;
    vref *vr = malloc(nv * sizeof *vr);
    size_t *id = malloc(nv * sizeof *id);
    edge *e = malloc(nv * sizeof *e);
    if (!vr || !id || !e) {
        free(vr);
        free(id);
        free(e);
        return (size_t)-1;
    }
    for (size_t i = 0; i < nv; i++)
        vr[i] = (vref){m->t[i / 3] + 3 * (i % 3), i};
    qsort(vr, nv, sizeof *vr, cmp_vref);
    size_t next = 0;
    for (size_t i = 0; i < nv; i++) {
        if (i > 0 && cmp_vref(&vr[i - 1], &vr[i]) != 0)
            next++;
        id[vr[i].idx] = next;
    }
    for (size_t i = 0; i < m->n; i++)
        for (int k = 0; k < 3; k++)
            e[3 * i + (size_t)k] = (edge){id[3 * i + (size_t)k], id[3 * i + (size_t)(k + 1) % 3]};
    qsort(e, nv, sizeof *e, cmp_edge);
    size_t bad = 0;
    for (size_t i = 0; i < nv; i++) {
        edge r = {e[i].b, e[i].a};
        if ((i > 0 && cmp_edge(&e[i - 1], &e[i]) == 0) ||
            !bsearch(&r, e, nv, sizeof *e, cmp_edge))
            bad++;
    }
    free(vr);
    free(id);
    free(e);
    return bad;
}

