/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Start-up for a Cortex-M4F: the vector table, the reset handler (FPU on,
 * .data copied, .bss zeroed, the C library's thread pointer set for its
 * errno) and the fault handlers, which silence the DAC's input. */
#include <stdint.h>
#include <string.h>

#include "stm32f4.h"

extern uint32_t __stack_top[];
extern uint8_t __data_start[], __data_end[], __data_source[], __zero_start[], __zero_end[];
extern uint8_t __tls_base[];
extern void _set_tls(void *tls); /* picolibc: errno is thread-local */
int main(void);
void board_fault(const char *what) __attribute__((noreturn));

void reset_handler(void) __attribute__((noreturn));
void reset_handler(void)
{
    /* CP10 and CP11 full access: the M4F's single-precision FPU, which
     * the hard-float ABI uses from the first function on */
    SCB_CPACR |= 0xFu << 20;
    __asm__ volatile("dsb\n isb" ::: "memory");
    memcpy(__data_start, __data_source, (size_t)(__data_end - __data_start));
    memset(__zero_start, 0, (size_t)(__zero_end - __zero_start));
    _set_tls(__tls_base);
    (void)main();
    board_fault("main returned");
}

/* The faulting instruction's address, from the exception frame. */
void fault_frame(const uint32_t *frame) __attribute__((noreturn, used));
void fault_frame(const uint32_t *frame)
{
    static char what[48];
    static const char hex[] = "0123456789abcdef";
    memcpy(what, "hard fault at pc 0x", 19);
    for (int i = 0; i < 8; i++)
        what[19 + i] = hex[(frame[6] >> (28 - 4 * i)) & 0xFu];
    what[27] = '\0';
    board_fault(what);
}

__attribute__((naked)) static void hard_fault(void)
{
    __asm__ volatile("tst lr, #4\n ite eq\n mrseq r0, msp\n mrsne r0, psp\n b fault_frame");
}
static void mem_fault(void) { board_fault("memory fault"); }
static void bus_fault(void) { board_fault("bus fault"); }
static void usage_fault(void) { board_fault("usage fault"); }
static void nmi(void) { board_fault("NMI"); }
static void unexpected_irq(void) { board_fault("unexpected interrupt"); }

void isr_tim2(void) __attribute__((weak, alias("unexpected_irq")));
void isr_usart1(void) __attribute__((weak, alias("unexpected_irq")));
void isr_dma1_stream4(void) __attribute__((weak, alias("unexpected_irq")));
void isr_systick(void) __attribute__((weak, alias("unexpected_irq")));

typedef void (*vector)(void);

/* Device interrupt n's handler (a constant expression: the table below is
 * built at compile time). */
#define IRQ(n) ((n) == IRQ_TIM2 ? isr_tim2 : (n) == IRQ_USART1 ? isr_usart1 \
                : (n) == IRQ_DMA1_STREAM4 ? isr_dma1_stream4 : unexpected_irq)
#define IRQ4(n) IRQ(n), IRQ((n) + 1), IRQ((n) + 2), IRQ((n) + 3)
#define IRQ16(n) IRQ4(n), IRQ4((n) + 4), IRQ4((n) + 8), IRQ4((n) + 12)

/* 16 core vectors, then the device's: 96 covers the F405 (82) and the
 * F411 (86). */
__attribute__((section(".vectors"), used)) const vector vector_table[16 + 96] = {
    (vector)(uintptr_t)__stack_top, reset_handler, nmi, hard_fault, mem_fault, bus_fault,
    usage_fault, 0, 0, 0, 0, unexpected_irq /* SVC */, 0, 0, unexpected_irq /* PendSV */,
    isr_systick,
    IRQ16(0), IRQ16(16), IRQ16(32), IRQ16(48), IRQ16(64), IRQ16(80)};
