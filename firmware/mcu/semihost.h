/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_MCU_SEMIHOST_H
#define DROPLAB_MCU_SEMIHOST_H

/* Arm semihosting (the "Semihosting for AArch32 and AArch64" spec): a
 * BKPT 0xAB that the debugger or QEMU answers.  Only ever called under
 * emulation: on a board without a debugger the BKPT is a HardFault. */

#include <stddef.h>
#include <stdint.h>

#define SH_SYS_OPEN 0x01u
#define SH_SYS_CLOSE 0x02u
#define SH_SYS_WRITE0 0x04u
#define SH_SYS_WRITE 0x05u
#define SH_SYS_READ 0x06u
#define SH_SYS_EXIT_EXTENDED 0x20u
#define SH_ADP_STOPPED_APPLICATION_EXIT 0x20026u
#define SH_MODE_RB 1
#define SH_MODE_WB 5

static inline intptr_t sh_call(uintptr_t op, const void *arg)
{
    register uintptr_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return (intptr_t)r0;
}

static inline int sh_open(const char *path, size_t len, int mode)
{
    const uintptr_t a[3] = {(uintptr_t)path, (uintptr_t)mode, len};
    return (int)sh_call(SH_SYS_OPEN, a);
}

/* Returns the bytes NOT written (0 = all). */
static inline size_t sh_write(int fd, const void *buf, size_t n)
{
    const uintptr_t a[3] = {(uintptr_t)fd, (uintptr_t)buf, n};
    return (size_t)sh_call(SH_SYS_WRITE, a);
}

/* Returns the bytes NOT read (n = end of file). */
static inline size_t sh_read(int fd, void *buf, size_t n)
{
    const uintptr_t a[3] = {(uintptr_t)fd, (uintptr_t)buf, n};
    return (size_t)sh_call(SH_SYS_READ, a);
}

static inline void sh_close(int fd)
{
    const uintptr_t a[1] = {(uintptr_t)fd};
    (void)sh_call(SH_SYS_CLOSE, a);
}

static inline void sh_puts(const char *s) { (void)sh_call(SH_SYS_WRITE0, s); }

/* The exit status reaches QEMU's own: a failing test fails the run. */
static inline __attribute__((noreturn)) void sh_exit(int code)
{
    const uintptr_t a[2] = {SH_ADP_STOPPED_APPLICATION_EXIT, (uintptr_t)code};
    for (;;)
        (void)sh_call(SH_SYS_EXIT_EXTENDED, a);
}

#endif
