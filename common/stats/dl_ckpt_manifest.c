/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The checkpoint's manifest of an ensemble (dl_ckpt.h): its text lines and
 * the checksum over what they do not spell out. */
#include "dl_ckpt.h"

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <zlib.h>

#include "dl_ensemble.h"
#include "dl_text.h"

/* What an ensemble's results depend on. */
typedef struct ens_what {
    const dl_ens_config *c;
    const dl_model *models;
    size_t n_models, n_starts;
    const double *x0;
} ens_what;

/* A checksum over every value the results depend on, field by field (never
 * a struct's bytes: padding is not a value), for what the manifest's lines
 * do not spell out: every model in full and every start. */
static uLong crc_d(uLong c, double v) { return crc32(c, (const Bytef *)&v, sizeof v); }

static uint32_t results_crc(const ens_what *e)
{
    uLong c = crc32(0L, Z_NULL, 0);
    size_t nf;
    const dl_field *f = dl_fields(&nf);
    for (size_t g = 0; g < e->n_models; g++) {
        const dl_model *m = &e->models[g];
        for (size_t k = 0; k < nf; k++)
            c = crc_d(c, dl_field_get(&m->params, &f[k]));
        const double v[] = {m->A,        m->gamma,         m->R,
                            m->G,        m->phi,           m->params.dt_TF,
                            m->tol,      m->max_flight,    (double)m->max_halvings,
                            m->stepper_trust, m->solver_tol, (double)m->shadowing,
                            m->drag,     (double)m->normal_offset, m->e_normal,
                            m->e_tangential};
        for (size_t k = 0; k < sizeof v / sizeof v[0]; k++)
            c = crc_d(c, v[k]);
        const char *law = m->law ? m->law->name : "paper";
        c = crc32(c, (const Bytef *)law, (uInt)strlen(law));
    }
    for (size_t i = 0; i < e->n_starts; i++)
        c = crc_d(c, e->x0[i]);
    return (uint32_t)c;
}

static void man_line(FILE *b, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void man_line(FILE *b, const char *key, const char *fmt, ...)
{
    char v[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(v, sizeof v, fmt, ap);
    va_end(ap);
    char line[640];
    int n = snprintf(line, sizeof line, "%s = %s\n", key, v);
    fwrite(line, 1, n < (int)sizeof line ? (size_t)n : sizeof line - 1, b);
}

static const char *num(char *buf, double v) { return dl_format_double(buf, 32, v); }

/* What the results depend on, one "key = value" line each, so that a
 * refusal names the field: the command, the configuration, each model's
 * parameters (those of the first in full, then what differs by gamma) and
 * the starts.  Threads, output folders and progress are not in it. */
static void manifest_lines(const ens_what *e, FILE *b, uint32_t spec_crc)
{
    const dl_ens_config *c = e->c;
    char n1[32], n2[32];
    man_line(b, "format", "droplab checkpoint 2 (%zu-byte records of %s)", sizeof(double),
             DROPLAB_VERSION);
    man_line(b, "command", "%s", c->command ? c->command : "?");
    man_line(b, "solver", "%s", c->solver ? c->solver->name : "paper");
    man_line(b, "T_max", "%s", num(n1, c->T_max));
    man_line(b, "velocities", "%d (every %s T_F, paper sampling %d, zeros dropped %d)",
             c->velocities, num(n1, c->vel_dT), c->paper_sampling, c->drop_zeros);
    man_line(b, "histogram", "[%s, %s) cm/s in %zu bins", num(n1, c->hist_lo),
             num(n2, c->hist_hi), c->hist_bins);
    man_line(b, "dT", "%s (tail %zu, paths %d)", num(n1, c->disp_dT), c->tail, c->keep_paths);
    man_line(b, "residence", "%d (radius %s)", c->residence, num(n1, c->site_radius));
    man_line(b, "models", "%zu", e->n_models);
    man_line(b, "starts", "%zu (first %s, last %s)", e->n_starts, num(n1, e->x0[0]),
             num(n2, e->x0[e->n_starts - 1]));
    size_t nf;
    const dl_field *f = dl_fields(&nf);
    const dl_model *m0 = &e->models[0];
    for (size_t k = 0; k < nf; k++) {
        char key[96];
        snprintf(key, sizeof key, "%s.%s", f[k].section, f[k].key);
        if (strcmp(f[k].key, "gamma_ratio") != 0)
            man_line(b, key, "%s", num(n1, dl_field_get(&m0->params, &f[k])));
    }
    man_line(b, "shadowing", "%d", (int)m0->shadowing);
    man_line(b, "law", "%s", m0->law ? m0->law->name : "paper");
    man_line(b, "drag", "%s (normal offset %d, e %s/%s)", num(n1, m0->drag), m0->normal_offset,
             num(n2, m0->e_normal), num(n1, m0->e_tangential));
    for (size_t g = 0; g < e->n_models; g++) {
        char key[48];
        snprintf(key, sizeof key, "model %zu", g);
        man_line(b, key, "gamma/gamma_F %s", num(n1, e->models[g].params.gamma_ratio));
    }
    /* everything else (each model in full, every start) in one checksum */
    man_line(b, "crc32", "%08x", spec_crc);
}

char *dl_ckpt_manifest(const dl_ens_config *c, const dl_model *models, size_t n_models,
                       const double *x0, size_t n_starts)
{
    const ens_what e = {c, models, n_models, n_starts, x0};
    char *text = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&text, &len); /* a failed write is seen at the end */
    if (!f)
        return NULL;
    manifest_lines(&e, f, results_crc(&e));
    int bad = ferror(f) != 0;
    if (fclose(f) != 0)
        bad = 1;
    if (bad) {
        free(text);
        return NULL;
    }
    return text;
}
