/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_XLS_WRITER_H
#define DROPLAB_XLS_WRITER_H

/* A small BIFF8 workbook writer for tests: records into a growing buffer,
 * and the OLE2 compound file around a Workbook stream (512- or 4096-byte
 * sectors; a stream under 4096 bytes goes into the mini stream, as the
 * format wants).  Written from [MS-CFB] and [MS-XLS], independently of the
 * reader, so that the two check each other (and FreeXL checks both). */

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct xbuf {
    unsigned char *p;
    size_t n, cap;
} xbuf;

static void xput(xbuf *b, const void *p, size_t n)
{
    if (b->n + n > b->cap) {
        size_t cap = b->cap ? 2 * b->cap : 4096;
        while (cap < b->n + n)
            cap *= 2;
        b->p = realloc(b->p, cap);
        if (!b->p)
            abort();
        b->cap = cap;
    }
    memcpy(b->p + b->n, p, n);
    b->n += n;
}

static void xput8(xbuf *b, unsigned v)
{
    unsigned char c = (unsigned char)v;
    xput(b, &c, 1);
}

static void xput16(xbuf *b, unsigned v)
{
    xput8(b, v & 0xFF);
    xput8(b, v >> 8 & 0xFF);
}

static void xput32(xbuf *b, uint32_t v)
{
    xput16(b, v & 0xFFFF);
    xput16(b, v >> 16);
}

static void xputd(xbuf *b, double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    xput32(b, (uint32_t)(u & 0xFFFFFFFFu));
    xput32(b, (uint32_t)(u >> 32));
}

static void xset32(xbuf *b, size_t at, uint32_t v)
{
    for (int k = 0; k < 4; k++)
        b->p[at + (size_t)k] = (unsigned char)(v >> (8 * k));
}

/* A record: type, then the body built in `body` (emptied). */
static void xrec(xbuf *b, unsigned type, xbuf *body)
{
    xput16(b, type);
    xput16(b, (unsigned)body->n);
    if (body->n)
        xput(b, body->p, body->n);
    body->n = 0;
}

static void xbof(xbuf *b, unsigned version, unsigned dt)
{
    xbuf r = {0};
    xput16(&r, version);
    xput16(&r, dt);
    xput16(&r, 0x0DBB);
    xput16(&r, 0x07CC);
    xput32(&r, 0x41);
    xput32(&r, 6);
    xrec(b, 0x0809, &r);
    free(r.p);
}

/* DIMENSIONS: the used rows [0, rows) and columns [0, cols) (FreeXL needs
 * it in a workbook of several sheets, as [MS-XLS] says every sheet has it) */
static void xdimensions(xbuf *b, uint32_t rows, unsigned cols)
{
    xbuf r = {0};
    xput32(&r, 0);
    xput32(&r, rows);
    xput16(&r, 0);
    xput16(&r, cols);
    xput16(&r, 0);
    xrec(b, 0x0200, &r);
    free(r.p);
}

static void xeof(xbuf *b)
{
    xbuf r = {0};
    xrec(b, 0x000A, &r);
}

/* row, column, XF index: the start of every cell record */
static void xcell_head(xbuf *r, unsigned row, unsigned col)
{
    xput16(r, row);
    xput16(r, col);
    xput16(r, 15);
}

static void xnumber(xbuf *b, unsigned row, unsigned col, double v)
{
    xbuf r = {0};
    xcell_head(&r, row, col);
    xputd(&r, v);
    xrec(b, 0x0203, &r);
    free(r.p);
}

static void xrk(xbuf *b, unsigned row, unsigned col, uint32_t rk)
{
    xbuf r = {0};
    xcell_head(&r, row, col);
    xput32(&r, rk);
    xrec(b, 0x027E, &r);
    free(r.p);
}

static void xlabelsst(xbuf *b, unsigned row, unsigned col, uint32_t i)
{
    xbuf r = {0};
    xcell_head(&r, row, col);
    xput32(&r, i);
    xrec(b, 0x00FD, &r);
    free(r.p);
}

/* A LABEL with a 16-bit (UTF-16LE) string of n units. */
static void xlabel16(xbuf *b, unsigned row, unsigned col, const uint16_t *u, size_t n)
{
    xbuf r = {0};
    xcell_head(&r, row, col);
    xput16(&r, (unsigned)n);
    xput8(&r, 1);
    for (size_t i = 0; i < n; i++)
        xput16(&r, u[i]);
    xrec(b, 0x0204, &r);
    free(r.p);
}

/* The compound file around `stream`: sector size 1 << shift (9 or 12). */
static void xcfb(const xbuf *stream, unsigned shift, xbuf *out)
{
    const size_t ssz = (size_t)1 << shift, per = ssz / 4;
    const int mini = stream->n < 4096;
    const size_t unit = mini ? 64 : ssz;
    const size_t nunits = (stream->n + unit - 1) / unit;
    /* the stream's sectors: the mini stream's own sectors when it is small */
    const size_t ndata = mini ? (nunits * 64 + ssz - 1) / ssz : nunits;
    const size_t nminifat = mini ? (nunits + per - 1) / per : 0;
    size_t nfat = 1;
    while (nfat * per < nfat + 1 + nminifat + ndata)
        nfat++;
    /* sectors: FAT, directory, mini FAT, data */
    const uint32_t dir = (uint32_t)nfat, minifat = dir + 1;
    const uint32_t data = (uint32_t)(minifat + nminifat);
    xbuf h = {0};
    static const unsigned char sig[8] = {0xD0, 0xCF, 0x11, 0xE0, 0xA1, 0xB1, 0x1A, 0xE1};
    xput(&h, sig, 8);
    for (int i = 0; i < 16; i++)
        xput8(&h, 0);
    xput16(&h, 0x3E);
    xput16(&h, shift == 12 ? 4 : 3);
    xput16(&h, 0xFFFE);
    xput16(&h, shift);
    xput16(&h, 6);
    for (int i = 0; i < 6; i++)
        xput8(&h, 0);
    xput32(&h, shift == 12 ? 1 : 0);
    xput32(&h, (uint32_t)nfat);
    xput32(&h, dir);
    xput32(&h, 0);
    xput32(&h, 4096);
    xput32(&h, mini ? minifat : 0xFFFFFFFEu);
    xput32(&h, (uint32_t)nminifat);
    xput32(&h, 0xFFFFFFFEu);
    xput32(&h, 0);
    for (size_t i = 0; i < 109; i++)
        xput32(&h, i < nfat ? (uint32_t)i : 0xFFFFFFFFu);
    while (h.n < ssz)
        xput8(&h, 0);
    xput(out, h.p, h.n);
    free(h.p);
    /* the FAT */
    size_t total = nfat * per;
    for (size_t s = 0; s < total; s++) {
        uint32_t v = 0xFFFFFFFFu;
        if (s < nfat)
            v = 0xFFFFFFFDu;
        else if (s == dir)
            v = 0xFFFFFFFEu;
        else if (s >= minifat && s < data)
            v = s + 1 < data ? (uint32_t)s + 1 : 0xFFFFFFFEu;
        else if (s >= data && s < data + ndata)
            v = s + 1 < data + ndata ? (uint32_t)s + 1 : 0xFFFFFFFEu;
        xput32(out, v);
    }
    /* the directory: root, Workbook, empty entries */
    for (size_t e = 0; e < ssz / 128; e++) {
        static const char *names[2] = {"Root Entry", "Workbook"};
        size_t nl = e < 2 ? strlen(names[e]) : 0;
        for (size_t i = 0; i < 32; i++)
            xput16(out, i < nl ? (unsigned char)names[e][i] : 0);
        xput16(out, nl ? (unsigned)(2 * nl + 2) : 0);
        xput8(out, e == 0 ? 5 : e == 1 ? 2 : 0);
        xput8(out, 1);
        xput32(out, 0xFFFFFFFFu);
        xput32(out, 0xFFFFFFFFu);
        xput32(out, e == 0 ? 1 : 0xFFFFFFFFu);
        for (int i = 0; i < 36; i++)
            xput8(out, 0);
        uint32_t start = 0xFFFFFFFEu, size = 0;
        if (e == 0 && mini) {
            start = data;
            size = (uint32_t)(nunits * 64);
        } else if (e == 1) {
            start = mini ? 0 : data;
            size = (uint32_t)stream->n;
        }
        xput32(out, start);
        xput32(out, size);
        xput32(out, 0);
    }
    /* the mini FAT */
    for (size_t s = 0; s < nminifat * per; s++)
        xput32(out, s < nunits ? (s + 1 < nunits ? (uint32_t)s + 1 : 0xFFFFFFFEu)
                               : 0xFFFFFFFFu);
    xput(out, stream->p, stream->n);
    while ((out->n) % ssz)
        xput8(out, 0);
}

#endif
