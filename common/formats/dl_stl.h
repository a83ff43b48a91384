/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_STL_H
#define DROPLAB_DL_STL_H

/* STL meshes (binary or ASCII), as OpenSCAD writes the printable parts:
 * read, and measured (bounding box, volume, whether the surface is closed).
 * `droplab hardware --check FILE.stl` and the hardware tests use them. */

#include <stddef.h>

#include "dl_error.h"

typedef struct dl_mesh {
    size_t n;        /* triangles */
    double (*t)[9];  /* x0 y0 z0 x1 y1 z1 x2 y2 z2, mm */
} dl_mesh;

/* Binary when the size matches the triangle count (a binary header may
 * itself begin with "solid"), else ASCII; an error names the file and, in
 * ASCII, the line.  No triangles is an error. */
dl_status dl_stl_read(const char *path, dl_mesh *m, dl_err *err);
/* The same from memory: buf[len] must be '\0' (the ASCII reader tokenises
 * buf in place); name is used in messages. */
dl_status dl_stl_read_buffer(const char *name, unsigned char *buf, size_t len, dl_mesh *m,
                             dl_err *err);
void dl_mesh_free(dl_mesh *m);

typedef struct dl_box {
    double lo[3], hi[3];
    double r_max; /* largest vertex distance from the z axis */
} dl_box;

dl_box dl_mesh_box(const dl_mesh *m);
/* Signed volume by the divergence theorem, mm^3: positive for outward
 * normals. */
double dl_mesh_volume(const dl_mesh *m);
/* A closed, consistently oriented surface has every directed edge once and
 * its reverse once: the number of edges that break this ((size_t)-1 when
 * out of memory). */
size_t dl_mesh_open_edges(const dl_mesh *m);

#endif
