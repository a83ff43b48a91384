/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The 8-byte atomics the core's shk_ctl uses (_Atomic double, uint64_t):
 * ARMv7-M has no LDREXD/STREXD, so GCC calls these.  One core: masking
 * interrupts around the access makes it indivisible. */
#include <stdint.h>

uint64_t __atomic_load_8(const volatile void *p, int order);
void __atomic_store_8(volatile void *p, uint64_t v, int order);
uint64_t __atomic_fetch_add_8(volatile void *p, uint64_t v, int order);
_Bool __atomic_compare_exchange_8(volatile void *p, void *expected, uint64_t desired,
                                  _Bool weak, int success, int failure);

static inline uint32_t irq_save(void)
{
    uint32_t m;
    __asm__ volatile("mrs %0, primask\n cpsid i" : "=r"(m)::"memory");
    return m;
}

static inline void irq_restore(uint32_t m) { __asm__ volatile("msr primask, %0" ::"r"(m) : "memory"); }

uint64_t __atomic_load_8(const volatile void *p, int order)
{
    (void)order;
    uint32_t m = irq_save();
    uint64_t v = *(const volatile uint64_t *)p;
    irq_restore(m);
    return v;
}

void __atomic_store_8(volatile void *p, uint64_t v, int order)
{
    (void)order;
    uint32_t m = irq_save();
    *(volatile uint64_t *)p = v;
    irq_restore(m);
}

uint64_t __atomic_fetch_add_8(volatile void *p, uint64_t v, int order)
{
    (void)order;
    uint32_t m = irq_save();
    uint64_t old = *(volatile uint64_t *)p;
    *(volatile uint64_t *)p = old + v;
    irq_restore(m);
    return old;
}

_Bool __atomic_compare_exchange_8(volatile void *p, void *expected, uint64_t desired,
                                  _Bool weak, int success, int failure)
{
    (void)weak, (void)success, (void)failure;
    uint32_t m = irq_save();
    uint64_t cur = *(volatile uint64_t *)p;
    _Bool ok = cur == *(uint64_t *)expected;
    if (ok)
        *(volatile uint64_t *)p = desired;
    else
        *(uint64_t *)expected = cur;
    irq_restore(m);
    return ok;
}
