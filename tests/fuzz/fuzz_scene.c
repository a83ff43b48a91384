/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Scene files (dl_scene_load), and the plan compiled from a scene that
 * loads.  Oracle: file and string readers agree on text without a NUL. */
#include <string.h>

#include "dl_plan.h"
#include "dl_scene.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_file(data, size, ".ini");
    dl_scene a, b;
    dl_err ea, eb;
    dl_status sa = dl_scene_load(path, &a, &ea);
    char *text = fuzz_text(data, size);
    dl_status sb = dl_scene_load_string(text, "scene.ini", &b, &eb);
    free(text);
    if (!memchr(data, '\0', size))
        FUZZ_CHECK((sa == DL_OK) == (sb == DL_OK), "file %s, string %s: %s / %s",
                   sa == DL_OK ? "loads" : "refused", sb == DL_OK ? "loads" : "refused",
                   sa == DL_OK ? "" : ea.msg, sb == DL_OK ? "" : eb.msg);
    if (sa == DL_OK) {
        dl_plan plan;
        dl_err e;
        (void)dl_plan_compile(&a, &plan, &e);
    }
    return 0;
}
