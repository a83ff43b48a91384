/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_MCU_STM32F4_H
#define DROPLAB_MCU_STM32F4_H

/* The few STM32F4 and Cortex-M4 registers the board layer touches, from
 * the reference manual RM0090 (F405) / RM0383 (F411), which agree on all
 * of them.  Plain addresses: no vendor headers needed. */

#include <stdint.h>

#define REG(addr) (*(volatile uint32_t *)(uintptr_t)(addr))

/* ---- core peripherals ---- */
#define SCB_CPACR REG(0xE000ED88u)
#define SCB_VTOR REG(0xE000ED08u)
#define SCB_AIRCR REG(0xE000ED0Cu)
#define NVIC_ISER(n) REG(0xE000E100u + 4u * (n))
#define NVIC_ICER(n) REG(0xE000E180u + 4u * (n))
#define NVIC_IPR8(n) (*(volatile uint8_t *)(uintptr_t)(0xE000E400u + (n)))
#define SYST_CSR REG(0xE000E010u)
#define SYST_RVR REG(0xE000E014u)
#define SYST_CVR REG(0xE000E018u)
#define DWT_CTRL REG(0xE0001000u)
#define DWT_CYCCNT REG(0xE0001004u)
#define DEMCR REG(0xE000EDFCu)

/* ---- RCC (RM0090 7.3) ---- */
#define RCC_BASE 0x40023800u
#define RCC_CR REG(RCC_BASE + 0x00u)
#define RCC_PLLCFGR REG(RCC_BASE + 0x04u)
#define RCC_CFGR REG(RCC_BASE + 0x08u)
#define RCC_AHB1ENR REG(RCC_BASE + 0x30u)
#define RCC_APB1ENR REG(RCC_BASE + 0x40u)
#define RCC_APB2ENR REG(RCC_BASE + 0x44u)
#define RCC_PLLI2SCFGR REG(RCC_BASE + 0x84u)
#define RCC_CR_HSION (1u << 0)
#define RCC_CR_HSIRDY (1u << 1)
#define RCC_CR_HSEON (1u << 16)
#define RCC_CR_HSERDY (1u << 17)
#define RCC_CR_PLLON (1u << 24)
#define RCC_CR_PLLRDY (1u << 25)
#define RCC_CR_PLLI2SON (1u << 26)
#define RCC_CR_PLLI2SRDY (1u << 27)
#define FLASH_ACR REG(0x40023C00u)

/* ---- GPIO ---- */
#define GPIO_BASE(port) (0x40020000u + 0x400u * (uint32_t)(port)) /* 0 = A */
#define GPIO_MODER(p) REG(GPIO_BASE(p) + 0x00u)
#define GPIO_OTYPER(p) REG(GPIO_BASE(p) + 0x04u)
#define GPIO_OSPEEDR(p) REG(GPIO_BASE(p) + 0x08u)
#define GPIO_PUPDR(p) REG(GPIO_BASE(p) + 0x0Cu)
#define GPIO_AFR(p, i) REG(GPIO_BASE(p) + 0x20u + 4u * (i))

/* ---- USART (RM0090 30.6) ---- */
#define USART1_BASE 0x40011000u
#define USART_SR(b) REG((b) + 0x00u)
#define USART_DR(b) REG((b) + 0x04u)
#define USART_BRR(b) REG((b) + 0x08u)
#define USART_CR1(b) REG((b) + 0x0Cu)
#define USART_SR_ORE (1u << 3)
#define USART_SR_RXNE (1u << 5)
#define USART_SR_TXE (1u << 7)
#define USART_CR1_RE (1u << 2)
#define USART_CR1_TE (1u << 3)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_TXEIE (1u << 7)
#define USART_CR1_UE (1u << 13)
#define IRQ_USART1 37

/* ---- TIM2 (general purpose, 32 bit) ---- */
#define TIM2_BASE 0x40000000u
#define TIM_CR1(b) REG((b) + 0x00u)
#define TIM_DIER(b) REG((b) + 0x0Cu)
#define TIM_SR(b) REG((b) + 0x10u)
#define TIM_EGR(b) REG((b) + 0x14u)
#define TIM_CNT(b) REG((b) + 0x24u)
#define TIM_PSC(b) REG((b) + 0x28u)
#define TIM_ARR(b) REG((b) + 0x2Cu)
#define IRQ_TIM2 28

/* ---- SPI2 as I2S2, and DMA1 stream 4 channel 0 (SPI2_TX) ---- */
#define SPI2_BASE 0x40003800u
#define SPI_CR2(b) REG((b) + 0x04u)
#define SPI_SR(b) REG((b) + 0x08u)
#define SPI_DR(b) REG((b) + 0x0Cu)
#define SPI_I2SCFGR(b) REG((b) + 0x1Cu)
#define SPI_I2SPR(b) REG((b) + 0x20u)
#define DMA1_BASE 0x40026000u
#define DMA_HISR(b) REG((b) + 0x04u)
#define DMA_HIFCR(b) REG((b) + 0x0Cu)
#define DMA_SCR(b, s) REG((b) + 0x10u + 0x18u * (s))
#define DMA_SNDTR(b, s) REG((b) + 0x14u + 0x18u * (s))
#define DMA_SPAR(b, s) REG((b) + 0x18u + 0x18u * (s))
#define DMA_SM0AR(b, s) REG((b) + 0x1Cu + 0x18u * (s))
#define DMA_SFCR(b, s) REG((b) + 0x24u + 0x18u * (s))
#define IRQ_DMA1_STREAM4 15
/* stream 4's flags in HISR/HIFCR: bits 0..5 */
#define DMA_S4_HTIF (1u << 4)
#define DMA_S4_TCIF (1u << 5)
#define DMA_S4_TEIF (1u << 3)
#define DMA_S4_ALL 0x3Du

/* ---- I2C1 (RM0090 27.6) ---- */
#define I2C1_BASE 0x40005400u
#define I2C_CR1(b) REG((b) + 0x00u)
#define I2C_CR2(b) REG((b) + 0x04u)
#define I2C_DR(b) REG((b) + 0x10u)
#define I2C_SR1(b) REG((b) + 0x14u)
#define I2C_SR2(b) REG((b) + 0x18u)
#define I2C_CCR(b) REG((b) + 0x1Cu)
#define I2C_TRISE(b) REG((b) + 0x20u)
#define I2C_CR1_PE (1u << 0)
#define I2C_CR1_START (1u << 8)
#define I2C_CR1_STOP (1u << 9)
#define I2C_CR1_ACK (1u << 10)
#define I2C_CR1_SWRST (1u << 15)
#define I2C_SR1_SB (1u << 0)
#define I2C_SR1_ADDR (1u << 1)
#define I2C_SR1_BTF (1u << 2)
#define I2C_SR1_RXNE (1u << 6)
#define I2C_SR1_TXE (1u << 7)
#define I2C_SR1_AF (1u << 10)

static inline void nvic_enable(int irq, uint8_t prio)
{
    NVIC_IPR8(irq) = prio;
    NVIC_ISER((unsigned)irq / 32u) = 1u << ((unsigned)irq % 32u);
}

#endif
