/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The one zlib function the stats layer calls (crc32: the checkpoint's
 * and the ensemble specification's checksums), for the WebAssembly build,
 * where no zlib is built.  The same CRC-32 (ISO 3309, reflected 0xEDB88320,
 * zlib's crc32(0, NULL, 0) = 0 start): web/dl_web_shim.c. */
#ifndef DROPLAB_WEB_SHIM_ZLIB_H
#define DROPLAB_WEB_SHIM_ZLIB_H
typedef unsigned long uLong;
typedef unsigned int uInt;
typedef unsigned char Bytef;
#define Z_NULL 0
uLong crc32(uLong crc, const Bytef *buf, uInt len);
#endif
