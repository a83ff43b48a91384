/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The lab-file updater (dl_lab_update): the input is a lab file; its last
 * byte picks the field set and the value written.  Oracle: when the update
 * reports success the written file loads and holds the value (and every
 * other field it held before); when it refuses, the file is unchanged
 * byte for byte. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dl_lab.h"
#include "fuzz.h"

static size_t slurp(const char *path, uint8_t *buf, size_t cap)
{
    FILE *fp = fopen(path, "rb");
    FUZZ_CHECK(fp != NULL, "the lab file is gone: %s", path);
    size_t n = fread(buf, 1, cap, fp);
    fclose(fp);
    return n;
}

static int same(double a, double b) { return a == b || (isnan(a) && isnan(b)); }

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > 65536)
        return 0;
    size_t nf;
    const dl_field *all = dl_fields(&nf);
    const dl_field *f = &all[data[size - 1] % nf];
    /* a value inside the field's range (a whole one for integer fields),
     * or now and then one outside it */
    const double u = (double)(data[size - 1] >> 1) / 127.0;
    double v = f->min + u * (f->max - f->min);
    if (f->integer)
        v = floor(v);
    if ((data[size - 1] & 0x81) == 0x81)
        v = f->max + 1.0;
    char value[64];
    snprintf(value, sizeof value, "%.17g", v);
    const char *path = fuzz_file(data, size - 1, ".ini");
    dl_params before;
    dl_params_default(&before);
    dl_err err;
    const int loaded = dl_lab_load(path, &before, &err) == DL_OK;
    dl_status st = dl_lab_update(path, f->section, f->key, value, &err);
    static uint8_t back[65536 + 1];
    size_t n = slurp(path, back, sizeof back);
    if (st != DL_OK) {
        FUZZ_CHECK(n == size - 1 && memcmp(back, data, n) == 0,
                   "refused ([%s] %s = %s: %s) but the file changed", f->section, f->key, value,
                   err.msg);
        return 0;
    }
    dl_params after;
    dl_params_default(&after);
    FUZZ_CHECK(dl_lab_load(path, &after, &err) == DL_OK,
               "updated [%s] %s = %s but the file does not load: %s", f->section, f->key, value,
               err.msg);
    FUZZ_CHECK(dl_field_get(&after, f) == v, "[%s] %s holds %.17g, not %s", f->section, f->key,
               dl_field_get(&after, f), value);
    if (loaded)
        for (size_t i = 0; i < nf; i++)
            FUZZ_CHECK(&all[i] == f ||
                           same(dl_field_get(&after, &all[i]), dl_field_get(&before, &all[i])),
                       "[%s] %s changed by updating [%s] %s", all[i].section, all[i].key,
                       f->section, f->key);
    return 0;
}
