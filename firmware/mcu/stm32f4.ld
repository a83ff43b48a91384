/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Sections for an STM32F4; the board's script sets MEMORY and includes
 * this one.  RAM: .data (+ picolibc's thread-local .tdata), .tbss, .bss,
 * then the stack at the top, STACK_SIZE bytes reserved so that the link
 * fails rather than the stack overruns the data. */
ENTRY(reset_handler)
STACK_SIZE = DEFINED(STACK_SIZE) ? STACK_SIZE : 0x1000;

SECTIONS
{
    .text : {
        KEEP(*(.vectors))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH
    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH
    .init_array : { KEEP(*(.init_array*)) KEEP(*(.preinit_array*)) } > FLASH

    .data : ALIGN(8) {
        __data_start = .;
        *(.data .data.*)
        . = ALIGN(8);
    } > RAM AT > FLASH
    .tdata : ALIGN(8) {
        __tls_base = .;
        *(.tdata .tdata.*)
        . = ALIGN(8);
        __data_end = .;
    } > RAM AT > FLASH
    __data_source = LOADADDR(.data);
    /* picolibc's _set_tls: the thread pointer sits this far before the block */
    __arm32_tls_tcb_offset = MAX(8, MAX(ALIGNOF(.tdata), ALIGNOF(.tbss)));
    .tbss (NOLOAD) : ALIGN(8) {
        __zero_start = .;
        *(.tbss .tbss.*)
        . = ALIGN(8);
    } > RAM
    /* .tbss takes no address space of its own: reserve it */
    .tbss_space (NOLOAD) : { . = ADDR(.tbss) + SIZEOF(.tbss); } > RAM
    .bss (NOLOAD) : ALIGN(8) {
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(8);
        __zero_end = .;
    } > RAM
    .stack (NOLOAD) : ALIGN(8) {
        . = . + STACK_SIZE;
    } > RAM
    __stack_top = ORIGIN(RAM) + LENGTH(RAM);
    __ram_used = __zero_end - ORIGIN(RAM);
    /DISCARD/ : { *(.ARM.attributes) *(.comment) }
}
