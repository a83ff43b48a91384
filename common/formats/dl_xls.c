/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The compound file ([MS-CFB]) and BIFF8 ([MS-XLS]) readers of dl_xls.h. */
#include "dl_xls.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define ENDOFCHAIN 0xFFFFFFFEu
#define MINI_SECTOR 64u

static uint16_t le16(const unsigned char *p) { return (uint16_t)(p[0] | (unsigned)p[1] << 8); }

static uint32_t le32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* ---- the compound file -------------------------------------------------- */

typedef struct cfb {
    const unsigned char *d;
    size_t len;
    const char *name;
    size_t ssz;            /* sector size: 512 (version 3) or 4096 (version 4) */
    uint32_t nsec;         /* sectors after the header, the last one maybe short */
    uint32_t *fat;         /* nsec entries: the next sector of each sector */
    uint32_t *minifat;     /* nmini entries, loaded only for a small stream */
    uint32_t nmini;
    unsigned char *mini;   /* the mini stream (the root entry's stream) */
    size_t mini_len;
} cfb;

/* The bytes of sector s there are (0 past the file's end) at *p. */
static size_t sector_bytes(const cfb *c, uint32_t s, const unsigned char **p)
{
    size_t off = ((size_t)s + 1) * c->ssz;
    if (s >= c->nsec || off >= c->len)
        return 0;
    *p = c->d + off;
    return c->len - off < c->ssz ? c->len - off : c->ssz;
}

/* How many sectors the chain from `start` holds up to ENDOFCHAIN.  A chain
 * longer than there are sectors has a cycle. */
static dl_status chain_length(const cfb *c, uint32_t start, const char *what, size_t *n,
                              dl_err *err)
{
    *n = 0;
    for (uint32_t s = start; s != ENDOFCHAIN; s = c->fat[s]) {
        if (s >= c->nsec)
            return dl_fail(err, DL_EINVAL, "%s: the %s's sector chain points to sector %u of %u: "
                           "a damaged compound file", c->name, what, (unsigned)s,
                           (unsigned)c->nsec);
        if (++*n > c->nsec)
            return dl_fail(err, DL_EINVAL, "%s: the %s's sector chain loops: a damaged compound "
                           "file", c->name, what);
    }
    return DL_OK;
}

/* The `size` bytes of the stream from sector `start`: in the file's sectors,
 * or (mini) in the mini stream's 64-byte sectors. */
static dl_status read_chain(const cfb *c, uint32_t start, size_t size, int mini,
                            const char *what, unsigned char **out, dl_err *err)
{
    *out = NULL;
    const size_t unit = mini ? MINI_SECTOR : c->ssz;
    const uint32_t nent = mini ? c->nmini : c->nsec;
    const uint32_t *next = mini ? c->minifat : c->fat;
    if (size / unit > nent)
        return dl_fail(err, DL_EINVAL, "%s: the %s says %zu bytes, more than the file holds",
                       c->name, what, size);
    unsigned char *buf = malloc(size ? size : 1);
    /* the sectors met so far: a chain that comes back to one loops */
    unsigned char *seen = calloc((size_t)nent / 8 + 1, 1);
    if (!buf || !seen) {
        free(buf);
        free(seen);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", c->name);
    }
    size_t got = 0;
    int loops = 0;
    for (uint32_t s = start; got < size; s = next[s]) {
        const unsigned char *p = NULL;
        size_t avail = 0;
        loops = s < nent && (seen[s / 8] >> (s % 8) & 1);
        if (s < nent && !loops) {
            seen[s / 8] |= (unsigned char)(1u << (s % 8));
            if (!mini)
                avail = sector_bytes(c, s, &p);
            else if ((size_t)s * MINI_SECTOR < c->mini_len) {
                p = c->mini + (size_t)s * MINI_SECTOR;
                avail = c->mini_len - (size_t)s * MINI_SECTOR;
            }
        }
        size_t want = size - got < unit ? size - got : unit;
        if (avail < want) {
            free(buf);
            free(seen);
            return dl_fail(err, DL_EINVAL, "%s: the %s ends after %zu of its %zu bytes (its "
                           "sector chain %s): a damaged or truncated compound file", c->name,
                           what, got, size, loops ? "loops" : "breaks off");
        }
        memcpy(buf + got, p, want);
        got += want;
    }
    free(seen);
    *out = buf;
    return DL_OK;
}

/* The FAT: the sectors the header and the DIFAT chain name, read in order. */
static dl_status load_fat(cfb *c, const unsigned char *h, dl_err *err)
{
    uint32_t nfat = le32(h + 44), difat = le32(h + 68);
    if (nfat == 0 || nfat > c->nsec)
        return dl_fail(err, DL_EINVAL, "%s: a compound file header with %u FAT sectors for %u "
                       "sectors", c->name, (unsigned)nfat, (unsigned)c->nsec);
    c->fat = malloc((size_t)c->nsec * sizeof *c->fat);
    if (!c->fat)
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", c->name);
    const size_t per = c->ssz / 4;
    size_t filled = 0, steps = 0;
    const unsigned char *list = h + 76;
    size_t in_list = 109, at = 0;
    for (uint32_t k = 0; k < nfat; k++) {
        if (at == in_list) { /* the next DIFAT sector: per - 1 entries, then its successor */
            const unsigned char *p = NULL;
            if (difat >= c->nsec || ++steps > c->nsec || sector_bytes(c, difat, &p) < c->ssz)
                return dl_fail(err, DL_EINVAL, "%s: the DIFAT lists %u of %u FAT sectors: a "
                               "damaged compound file", c->name, (unsigned)k, (unsigned)nfat);
            list = p;
            in_list = per - 1;
            at = 0;
            difat = le32(p + 4 * in_list);
        }
        uint32_t s = le32(list + 4 * at++);
        const unsigned char *p = NULL;
        size_t avail = s < c->nsec ? sector_bytes(c, s, &p) : 0;
        if (avail == 0)
            return dl_fail(err, DL_EINVAL, "%s: FAT sector %u is sector %u, outside the file",
                           c->name, (unsigned)k, (unsigned)s);
        for (size_t i = 0; i < per && filled < c->nsec; i++)
            c->fat[filled++] = 4 * i + 4 <= avail ? le32(p + 4 * i) : ENDOFCHAIN;
    }
    while (filled < c->nsec) /* sectors no FAT sector covers end every chain */
        c->fat[filled++] = ENDOFCHAIN;
    return DL_OK;
}

/* The mini stream and its FAT, for a stream below the header's cutoff. */
static dl_status load_mini(cfb *c, const unsigned char *h, const unsigned char *root,
                           dl_err *err)
{
    size_t n;
    dl_status st = chain_length(c, le32(h + 60), "mini FAT", &n, err);
    if (st != DL_OK)
        return st;
    unsigned char *raw;
    if ((st = read_chain(c, le32(h + 60), n * c->ssz, 0, "mini FAT", &raw, err)) != DL_OK)
        return st;
    c->nmini = (uint32_t)(n * c->ssz / 4);
    c->minifat = malloc(((size_t)c->nmini + 1) * sizeof *c->minifat);
    if (!c->minifat) {
        free(raw);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", c->name);
    }
    for (uint32_t i = 0; i < c->nmini; i++)
        c->minifat[i] = le32(raw + 4 * (size_t)i);
    free(raw);
    c->mini_len = le32(root + 120); /* version 3: the high half is not to be trusted */
    return read_chain(c, le32(root + 116), c->mini_len, 0, "mini stream", &c->mini, err);
}

/* 1 if the directory entry's name is `want` (ASCII, any case). */
static int entry_named(const unsigned char *e, const char *want)
{
    size_t nbytes = le16(e + 64), n = strlen(want);
    if (nbytes != 2 * (n + 1))
        return 0;
    for (size_t i = 0; i < n; i++) {
        unsigned ch = le16(e + 2 * i);
        unsigned w = (unsigned char)want[i];
        if (ch >= 128 || (ch | 0x20) != (w | 0x20))
            return 0;
    }
    return 1;
}

/* The workbook stream of the compound file: "Workbook" (BIFF8) or else
 * "Book" (BIFF5 and older). */
static dl_status cfb_workbook(cfb *c, unsigned char **out, size_t *out_len, dl_err *err)
{
    const unsigned char *h = c->d;
    static const unsigned char sig[8] = {0xD0, 0xCF, 0x11, 0xE0, 0xA1, 0xB1, 0x1A, 0xE1};
    if (c->len < 512 || memcmp(h, sig, 8) != 0)
        return dl_fail(err, DL_EINVAL, "%s: not an OLE2 compound file (no signature)", c->name);
    unsigned shift = le16(h + 30);
    if (le16(h + 28) != 0xFFFE || (shift != 9 && shift != 12) || le16(h + 32) != 6)
        return dl_fail(err, DL_EINVAL, "%s: a compound file header with byte order 0x%04x, "
                       "sector shift %u and mini sector shift %u (allowed 0xfffe, 9 or 12, 6)",
                       c->name, le16(h + 28), shift, le16(h + 32));
    c->ssz = (size_t)1 << shift;
    if (c->len <= c->ssz)
        return dl_fail(err, DL_EINVAL, "%s: a compound file with no sectors", c->name);
    size_t nsec = (c->len - c->ssz + c->ssz - 1) / c->ssz;
    c->nsec = nsec > 0xFFFFFFF0u ? 0xFFFFFFF0u : (uint32_t)nsec;
    dl_status st = load_fat(c, h, err);
    size_t ndir = 0;
    unsigned char *dir = NULL;
    if (st == DL_OK)
        st = chain_length(c, le32(h + 48), "directory", &ndir, err);
    if (st == DL_OK)
        st = read_chain(c, le32(h + 48), ndir * c->ssz, 0, "directory", &dir, err);
    if (st != DL_OK)
        return st;
    const size_t nent = ndir * c->ssz / 128;
    const unsigned char *root = NULL, *book = NULL, *old = NULL;
    for (size_t i = 0; i < nent; i++) {
        const unsigned char *e = dir + 128 * i;
        if (e[66] == 5 && !root)
            root = e;
        else if (e[66] == 2 && !book && entry_named(e, "Workbook"))
            book = e;
        else if (e[66] == 2 && !old && entry_named(e, "Book"))
            old = e;
    }
    if (!book)
        book = old;
    if (!book || !root) {
        free(dir);
        return dl_fail(err, DL_EINVAL, "%s: a compound file without a %s: not an Excel "
                       "workbook", c->name, root ? "Workbook stream" : "root entry");
    }
    size_t size = le32(book + 120);
    uint32_t start = le32(book + 116);
    st = DL_OK;
    if (size < le32(h + 56)) /* below the cutoff (4096): in the mini stream */
        st = load_mini(c, h, root, err);
    if (st == DL_OK)
        st = read_chain(c, start, size, size < le32(h + 56), "Workbook stream", out, err);
    free(dir);
    *out_len = size;
    return st;
}

/* ---- text --------------------------------------------------------------- */

/* One UTF-16 unit sequence to UTF-8 (a lone surrogate and U+0000 become
 * U+FFFD), appended at o (room: 3 bytes a unit). */
static size_t put_utf8(char *o, unsigned cp)
{
    if (cp == 0 || (cp >= 0xD800 && cp < 0xE000))
        cp = 0xFFFD;
    if (cp < 0x80) {
        o[0] = (char)cp;
        return 1;
    }
    if (cp < 0x800) {
        o[0] = (char)(0xC0 | cp >> 6);
        o[1] = (char)(0x80 | (cp & 0x3F));
        return 2;
    }
    if (cp < 0x10000) {
        o[0] = (char)(0xE0 | cp >> 12);
        o[1] = (char)(0x80 | (cp >> 6 & 0x3F));
        o[2] = (char)(0x80 | (cp & 0x3F));
        return 3;
    }
    o[0] = (char)(0xF0 | cp >> 18);
    o[1] = (char)(0x80 | (cp >> 12 & 0x3F));
    o[2] = (char)(0x80 | (cp >> 6 & 0x3F));
    o[3] = (char)(0x80 | (cp & 0x3F));
    return 4;
}

/* A growing UTF-8 text built from characters that may arrive in pieces
 * (a shared string continued in the next record). */
typedef struct utext {
    char *s;
    size_t n;
    unsigned hi; /* a high surrogate waiting for its low half, or 0 */
} utext;

static void utext_add(utext *t, unsigned u)
{
    if (t->hi) {
        if (u >= 0xDC00 && u < 0xE000) {
            t->n += put_utf8(t->s + t->n, 0x10000 + ((t->hi - 0xD800) << 10) + (u - 0xDC00));
            t->hi = 0;
            return;
        }
        t->n += put_utf8(t->s + t->n, 0xFFFD);
        t->hi = 0;
    }
    if (u >= 0xD800 && u < 0xDC00)
        t->hi = u;
    else
        t->n += put_utf8(t->s + t->n, u);
}

static void utext_end(utext *t)
{
    if (t->hi)
        t->n += put_utf8(t->s + t->n, 0xFFFD);
    t->hi = 0;
    t->s[t->n] = '\0';
}

/* An XLUnicodeString's characters wholly inside one record: cch characters
 * at p (one byte each, or two with wide), UTF-8 in a new string. */
static char *chars_utf8(const unsigned char *p, size_t cch, int wide)
{
    utext t = {malloc(3 * cch + 1), 0, 0};
    if (!t.s)
        return NULL;
    for (size_t i = 0; i < cch; i++)
        utext_add(&t, wide ? le16(p + 2 * i) : p[i]);
    utext_end(&t);
    return t.s;
}

/* A number as text that reads back to the same double, as short as that
 * allows ("0.1", not "0.10000000000000001"). */
static void number_text(char *b, size_t n, double v)
{
    for (int prec = 15; prec <= 17; prec++) {
        snprintf(b, n, "%.*g", prec, v);
        if (strtod(b, NULL) == v)
            return;
    }
}

/* ---- BIFF8 records ------------------------------------------------------ */

enum {
    R_FORMULA = 0x0006,
    R_EOF = 0x000A,
    R_FILEPASS = 0x002F,
    R_CONTINUE = 0x003C,
    R_BOUNDSHEET = 0x0085,
    R_MULRK = 0x00BD,
    R_RSTRING = 0x00D6,
    R_SST = 0x00FC,
    R_LABELSST = 0x00FD,
    R_NUMBER = 0x0203,
    R_LABEL = 0x0204,
    R_BOOLERR = 0x0205,
    R_STRING = 0x0207,
    R_RK = 0x027E,
    R_BOF = 0x0809
};

typedef struct book {
    const unsigned char *s; /* the Workbook stream */
    size_t n;
    const char *name;
    const dl_xls_sink *sink;
    char **sst; /* the shared strings, UTF-8 */
    size_t nsst;
} book;

/* The record at *pos: its type, body and length; *pos moves past it. */
static dl_status next_record(const book *b, size_t *pos, const char *where, unsigned *type,
                             const unsigned char **body, size_t *len, dl_err *err)
{
    if (*pos > b->n || b->n - *pos < 4)
        return dl_fail(err, DL_EINVAL, "%s: the %s ends at byte %zu without its EOF record: a "
                       "truncated workbook", b->name, where, *pos);
    *type = le16(b->s + *pos);
    *len = le16(b->s + *pos + 2);
    if (b->n - *pos - 4 < *len)
        return dl_fail(err, DL_EINVAL, "%s: the %s's record 0x%04x at byte %zu runs past the "
                       "end of the workbook stream", b->name, where, *type, *pos);
    *body = b->s + *pos + 4;
    *pos += 4 + *len;
    return DL_OK;
}

/* The SST's records (the SST and its CONTINUEs) read as one byte sequence,
 * except that characters continued in a new record start with a new flags
 * byte there. */
typedef struct segs {
    const unsigned char *p[1024]; /* more than any SST needs: 8 MiB of strings */
    size_t len[1024];
    size_t n, i, at;
} segs;

static int segs_byte(segs *g, unsigned *v)
{
    while (g->i < g->n && g->at == g->len[g->i]) {
        g->i++;
        g->at = 0;
    }
    if (g->i == g->n)
        return 0;
    *v = g->p[g->i][g->at++];
    return 1;
}

static int segs_u(segs *g, int bytes, unsigned long *v)
{
    *v = 0;
    for (int k = 0; k < bytes; k++) {
        unsigned byte;
        if (!segs_byte(g, &byte))
            return 0;
        *v |= (unsigned long)byte << (8 * k);
    }
    return 1;
}

static int segs_skip(segs *g, unsigned long n)
{
    unsigned byte;
    for (unsigned long k = 0; k < n; k++)
        if (!segs_byte(g, &byte))
            return 0;
    return 1;
}

/* One XLUnicodeRichExtendedString.  0 at the end of the data. */
static int sst_string(segs *g, char **out)
{
    unsigned long cch, flags, runs = 0, ext = 0;
    if (!segs_u(g, 2, &cch) || !segs_u(g, 1, &flags))
        return 0;
    if ((flags & 8) && !segs_u(g, 2, &runs))
        return 0;
    if ((flags & 4) && !segs_u(g, 4, &ext))
        return 0;
    utext t = {malloc(3 * cch + 1), 0, 0};
    if (!t.s)
        return 0;
    int wide = flags & 1;
    for (unsigned long k = 0; k < cch; k++) {
        if (g->i < g->n && g->at == g->len[g->i] && g->i + 1 < g->n) {
            g->i++; /* continued: this record says how wide the rest is */
            g->at = 0;
            unsigned f;
            if (!segs_byte(g, &f))
                break;
            wide = f & 1;
        }
        unsigned long u;
        if (!segs_u(g, wide ? 2 : 1, &u)) {
            free(t.s);
            return 0;
        }
        utext_add(&t, (unsigned)u);
    }
    utext_end(&t);
    if (!segs_skip(g, 4 * runs + ext)) {
        free(t.s);
        return 0;
    }
    *out = t.s;
    return 1;
}

/* The SST at body (its CONTINUEs follow at *pos and are consumed). */
static dl_status read_sst(book *b, const unsigned char *body, size_t len, size_t *pos,
                          dl_err *err)
{
    if (len < 8 || b->sst)
        return dl_fail(err, DL_EINVAL, "%s: %s shared-string table (SST record)", b->name,
                       b->sst ? "a second" : "a short");
    segs *g = calloc(1, sizeof *g);
    if (!g)
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", b->name);
    unsigned long unique = le32(body + 4);
    g->p[0] = body + 8;
    g->len[0] = len - 8;
    g->n = 1;
    size_t bytes = len - 8;
    while (*pos + 4 <= b->n && le16(b->s + *pos) == R_CONTINUE && g->n < 1024) {
        unsigned type;
        size_t clen;
        dl_status st = next_record(b, pos, "shared-string table", &type, &g->p[g->n], &clen, err);
        if (st != DL_OK) {
            free(g);
            return st;
        }
        g->len[g->n++] = clen;
        bytes += clen;
    }
    /* every string takes 3 bytes at least: the count stated cannot ask more */
    size_t cap = unique < bytes / 3 ? unique : bytes / 3;
    b->sst = calloc(cap ? cap : 1, sizeof *b->sst);
    if (!b->sst) {
        free(g);
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", b->name);
    }
    while (b->nsst < cap && sst_string(g, &b->sst[b->nsst]))
        b->nsst++;
    int short_table = b->nsst < cap || cap < unique;
    free(g);
    if (short_table)
        return dl_fail(err, DL_EINVAL, "%s: the shared-string table ends after %zu of its %lu "
                       "strings: a damaged workbook", b->name, b->nsst, unique);
    return DL_OK;
}

/* A worksheet named in the globals. */
typedef struct sheet_ref {
    uint32_t offset;
    char *name;
} sheet_ref;

/* The workbook globals: the sheets' names and offsets, the shared strings. */
static dl_status read_globals(book *b, sheet_ref **refs, size_t *nref, int *old_biff,
                              dl_err *err)
{
    size_t pos = 0, cap = 0, len;
    unsigned type;
    const unsigned char *body;
    dl_status st = next_record(b, &pos, "workbook globals", &type, &body, &len, err);
    if (st != DL_OK)
        return st;
    if (type == 0x0009 || type == 0x0209 || type == 0x0409 ||
        (type == R_BOF && len >= 4 && le16(body) != 0x0600)) {
        *old_biff = 1;
        return dl_fail(err, DL_EINVAL, "%s: an Excel workbook older than Excel 97 (BIFF %s)",
                       b->name, type == R_BOF ? "5/7" : "2-4");
    }
    if (type != R_BOF || len < 4 || le16(body + 2) != 0x0005)
        return dl_fail(err, DL_EINVAL, "%s: the Workbook stream does not start with the "
                       "workbook globals' BOF record: not an Excel workbook", b->name);
    for (;;) {
        if ((st = next_record(b, &pos, "workbook globals", &type, &body, &len, err)) != DL_OK)
            return st;
        if (type == R_EOF)
            return DL_OK;
        if (type == R_FILEPASS)
            return dl_fail(err, DL_EINVAL, "%s: a password-protected (encrypted) workbook: "
                           "save it again without a password", b->name);
        if (type == R_SST && (st = read_sst(b, body, len, &pos, err)) != DL_OK)
            return st;
        if (type != R_BOUNDSHEET)
            continue;
        size_t cch = len >= 8 ? body[6] : 0, wide = len >= 8 ? body[7] & 1 : 0;
        if (len < 8 || 8 + cch * (wide + 1) > len)
            return dl_fail(err, DL_EINVAL, "%s: a sheet's entry (BOUNDSHEET record at byte "
                           "%zu) is cut short", b->name, pos - len - 4);
        if (body[5] != 0) /* a chart, macro or VBA sheet: no cells for us */
            continue;
        if (*nref == cap) {
            size_t nc = cap ? 2 * cap : 8;
            sheet_ref *nr = realloc(*refs, nc * sizeof *nr);
            if (!nr)
                return dl_fail(err, DL_ENOMEM, "%s: out of memory", b->name);
            *refs = nr;
            cap = nc;
        }
        char *name = chars_utf8(body + 8, cch, (int)wide);
        if (!name)
            return dl_fail(err, DL_ENOMEM, "%s: out of memory", b->name);
        (*refs)[(*nref)++] = (sheet_ref){le32(body), name};
    }
}

/* An XLUnicodeString (16-bit count) at p, wholly inside the record's `len`
 * bytes.  NULL if it does not fit (or out of memory: *oom). */
static char *record_string(const unsigned char *p, size_t len, int *oom)
{
    if (len < 3)
        return NULL;
    size_t cch = le16(p);
    int wide = p[2] & 1;
    if (3 + cch * (size_t)(wide + 1) > len)
        return NULL;
    char *s = chars_utf8(p + 3, cch, wide);
    *oom = s == NULL;
    return s;
}

static double rk_number(uint32_t rk, int *integer)
{
    double v;
    *integer = (rk & 3) == 2;
    if (rk & 2) {
        int64_t i = (int64_t)(rk >> 2);
        if (rk & 0x80000000u)
            i -= (int64_t)1 << 30; /* a signed 30-bit integer */
        v = (double)i;
    } else {
        uint64_t bits = (uint64_t)(rk & 0xFFFFFFFCu) << 32;
        memcpy(&v, &bits, sizeof v);
    }
    return rk & 1 ? v / 100 : v;
}

static int put_number(const book *b, unsigned row, unsigned col, double v, int integer)
{
    char num[40];
    if (!isfinite(v))
        return b->sink->cell(b->sink->ctx, row, col, "#NUM!", 1);
    if (integer)
        snprintf(num, sizeof num, "%.0f", v);
    else
        number_text(num, sizeof num, v);
    return b->sink->cell(b->sink->ctx, row, col, num, 0);
}

static int put_owned_text(const book *b, unsigned row, unsigned col, char *s)
{
    int r = b->sink->cell(b->sink->ctx, row, col, s, 1);
    free(s);
    return r;
}

/* One cell record of a worksheet.  *pending is the cell of a FORMULA whose
 * text result comes in the next STRING record (-1: none). */
static dl_status sheet_cell(const book *b, const char *sheet, unsigned type,
                            const unsigned char *p, size_t len, size_t at, long *pending,
                            dl_err *err)
{
    size_t need = type == R_NUMBER ? 14 : type == R_RK ? 10 : type == R_LABELSST ? 10
                : type == R_MULRK ? 12 : type == R_BOOLERR ? 8 : type == R_FORMULA ? 20 : 6;
    if (type == R_STRING)
        need = 3;
    if (len < need)
        return dl_fail(err, DL_EINVAL, "%s: sheet '%s': a cell record (0x%04x at byte %zu) of "
                       "%zu bytes, at least %zu expected", b->name, sheet, type, at, len, need);
    unsigned row = le16(p), col = le16(p + 2);
    int fail = 0, oom = 0;
    char *s;
    switch (type) {
    case R_NUMBER: {
        double v;
        memcpy(&v, p + 6, sizeof v); /* little-endian IEEE 754, as on every target here */
        fail = put_number(b, row, col, v, 0);
        break;
    }
    case R_RK: {
        int integer;
        double v = rk_number(le32(p + 6), &integer);
        fail = put_number(b, row, col, v, integer);
        break;
    }
    case R_MULRK:
        if ((len - 6) % 6 != 0)
            return dl_fail(err, DL_EINVAL, "%s: sheet '%s': a MULRK record (byte %zu) of %zu "
                           "bytes", b->name, sheet, at, len);
        for (size_t k = 0; k < (len - 6) / 6 && !fail; k++) {
            int integer;
            double v = rk_number(le32(p + 6 + 6 * k), &integer);
            fail = put_number(b, row, col + (unsigned)k, v, integer);
        }
        break;
    case R_LABELSST: {
        uint32_t i = le32(p + 6);
        if (i >= b->nsst)
            return dl_fail(err, DL_EINVAL, "%s: sheet '%s': the text cell at row %u, column %u "
                           "names shared string %u of %zu", b->name, sheet, row + 1, col + 1,
                           (unsigned)i, b->nsst);
        fail = b->sink->cell(b->sink->ctx, row, col, b->sst[i], 1);
        break;
    }
    case R_LABEL:
    case R_RSTRING:
        if (!(s = record_string(p + 6, len - 6, &oom)) && !oom)
            return dl_fail(err, DL_EINVAL, "%s: sheet '%s': the text of the cell at row %u, "
                           "column %u runs past its record", b->name, sheet, row + 1, col + 1);
        fail = s ? put_owned_text(b, row, col, s) : 1;
        break;
    case R_BOOLERR:
        if (p[7] == 0) /* a boolean; an error value (#N/A...) stays an empty cell */
            fail = b->sink->cell(b->sink->ctx, row, col, p[6] ? "1" : "0", 0);
        break;
    case R_FORMULA:
        if (le16(p + 12) != 0xFFFF) {
            double v;
            memcpy(&v, p + 6, sizeof v);
            fail = put_number(b, row, col, v, 0);
        } else if (p[6] == 0) {
            *pending = (long)row << 16 | col;
            return DL_OK;
        } else if (p[6] == 1) {
            fail = b->sink->cell(b->sink->ctx, row, col, p[8] ? "1" : "0", 0);
        }
        break;
    case R_STRING:
        if (*pending >= 0) {
            if (!(s = record_string(p, len, &oom)) && !oom)
                return dl_fail(err, DL_EINVAL, "%s: sheet '%s': a formula's text result (byte "
                               "%zu) runs past its record", b->name, sheet, at);
            fail = s ? put_owned_text(b, (unsigned)(*pending >> 16),
                                      (unsigned)(*pending & 0xFFFF), s) : 1;
        }
        break;
    default:
        break;
    }
    *pending = -1;
    if (fail)
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", b->name);
    return DL_OK;
}

static int is_cell_record(unsigned t)
{
    return t == R_NUMBER || t == R_RK || t == R_MULRK || t == R_LABELSST || t == R_LABEL ||
           t == R_RSTRING || t == R_BOOLERR || t == R_FORMULA || t == R_STRING;
}

/* One worksheet's substream from its BOF to its EOF (embedded charts' own
 * BOF..EOF inside it skipped). */
static dl_status read_sheet(const book *b, const sheet_ref *r, dl_err *err)
{
    size_t pos = r->offset, len;
    unsigned type;
    const unsigned char *p;
    dl_status st = next_record(b, &pos, "sheet", &type, &p, &len, err);
    if (st != DL_OK || type != R_BOF || len < 4)
        return dl_fail(err, DL_EINVAL, "%s: sheet '%s' should start at byte %u of the workbook "
                       "stream, where there is no BOF record: a damaged workbook", b->name,
                       r->name, (unsigned)r->offset);
    if (le16(p + 2) != 0x0010) /* a chart or macro sheet listed as a worksheet */
        return DL_OK;
    if (b->sink->sheet(b->sink->ctx, r->name))
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", b->name);
    long pending = -1;
    for (int depth = 1; depth > 0;) {
        size_t at = pos;
        char where[160];
        snprintf(where, sizeof where, "sheet '%.120s'", r->name);
        if ((st = next_record(b, &pos, where, &type, &p, &len, err)) != DL_OK)
            return st;
        if (type == R_BOF)
            depth++;
        else if (type == R_EOF)
            depth--;
        else if (depth == 1 && is_cell_record(type) &&
                 (st = sheet_cell(b, r->name, type, p, len, at, &pending, err)) != DL_OK)
            return st;
    }
    if (b->sink->sheet_end(b->sink->ctx))
        return dl_fail(err, DL_ENOMEM, "%s: out of memory", b->name);
    return DL_OK;
}

dl_status dl_xls_read(const unsigned char *data, size_t len, const char *name,
                      const dl_xls_sink *sink, int *old_biff, dl_err *err)
{
    *old_biff = 0;
    cfb c = {.d = data, .len = len, .name = name};
    unsigned char *stream = NULL;
    size_t slen = 0;
    dl_status st = cfb_workbook(&c, &stream, &slen, err);
    free(c.fat);
    free(c.minifat);
    free(c.mini);
    if (st != DL_OK) {
        free(stream);
        return st;
    }
    book b = {stream, slen, name, sink, NULL, 0};
    sheet_ref *refs = NULL;
    size_t nref = 0;
    st = read_globals(&b, &refs, &nref, old_biff, err);
    for (size_t i = 0; i < nref && st == DL_OK; i++)
        st = read_sheet(&b, &refs[i], err);
    for (size_t i = 0; i < nref; i++)
        free(refs[i].name);
    free(refs);
    for (size_t i = 0; i < b.nsst; i++)
        free(b.sst[i]);
    free(b.sst);
    free(stream);
    return st;
}
