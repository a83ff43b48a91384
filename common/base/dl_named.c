/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_named.h"

#include <stdio.h>
#include <string.h>

static const char *name_of(const void *item)
{
    return *(const char *const *)item;
}

const void *dl_named_find(const void *const *items, size_t n, const char *name)
{
    for (size_t i = 0; name && i < n; i++)
        if (strcmp(name_of(items[i]), name) == 0)
            return items[i];
    return NULL;
}

void dl_named_list(const void *const *items, size_t n, char *buf, size_t size)
{
    size_t used = 0;
    if (size)
        buf[0] = '\0';
    for (size_t i = 0; i < n && used < size; i++)
        used += (size_t)snprintf(buf + used, size - used, "%s%s", i ? ", " : "", name_of(items[i]));
}
