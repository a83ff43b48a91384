/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Lab files (dl_lab_load, dl_lab_load_string).  Oracle: the file reader
 * and the string reader agree on text without a NUL (same verdict, same
 * parameters); a loaded file validates; a refused one names the file. */
#include <string.h>

#include "dl_lab.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_file(data, size, ".ini");
    dl_params a, b;
    dl_params_default(&a);
    dl_params_default(&b);
    dl_err ea, eb;
    dl_status sa = dl_lab_load(path, &a, &ea);
    char *text = fuzz_text(data, size);
    dl_status sb = dl_lab_load_string(text, "lab.ini", &b, &eb);
    free(text);
    if (sa == DL_OK) {
        dl_err v;
        FUZZ_CHECK(dl_params_validate(&a, &v) == DL_OK, "loaded but invalid: %s", v.msg);
    } else {
        FUZZ_CHECK(strstr(ea.msg, path) != NULL, "message without the file: %s", ea.msg);
    }
    if (!memchr(data, '\0', size)) {
        FUZZ_CHECK((sa == DL_OK) == (sb == DL_OK), "file %s, string %s: %s / %s",
                   sa == DL_OK ? "loads" : "refused", sb == DL_OK ? "loads" : "refused",
                   sa == DL_OK ? "" : ea.msg, sb == DL_OK ? "" : eb.msg);
        if (sa == DL_OK)
            FUZZ_CHECK(memcmp(&a, &b, sizeof a) == 0, "file and string give other parameters");
    }
    return 0;
}
