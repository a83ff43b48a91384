/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* CRC-32 for the WebAssembly build (shim/zlib.h says why). */
#include "zlib.h"

uLong crc32(uLong crc, const Bytef *buf, uInt len)
{
    if (!buf)
        return 0;
    unsigned long c = ~crc & 0xffffffffUL;
    for (uInt i = 0; i < len; i++) {
        c ^= buf[i];
        for (int k = 0; k < 8; k++)
            c = (c >> 1) ^ (0xEDB88320UL & (0UL - (c & 1UL)));
    }
    return ~c & 0xffffffffUL;
}
