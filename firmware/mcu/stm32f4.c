/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The board layer for the STM32F4 family (board.h): clock, console,
 * audio stream, accelerometer.  Every wait on a hardware flag is bounded:
 * QEMU 7.2's STM32F405 does not model RCC, I2S, DMA or I2C (reads 0,
 * writes ignored), and real hardware can lack a crystal or a sensor. */
#include <string.h>

#include "board.h"
#include "semihost.h"
#include "stm32f4.h"

/* Polls of a flag before giving up: at 168 MHz a few ms, far above the
 * HSE's (~2 ms worst case) and the PLL's (~0.1 ms) start-up times. */
#define WAIT_POLLS 200000u
#define I2C_POLLS 20000u

static int emulated;

static int wait_set(volatile uint32_t *reg, uint32_t mask, uint32_t polls)
{
    for (uint32_t i = 0; i < polls; i++)
        if (*reg & mask)
            return 1;
    return 0;
}

/* ---- clock ---------------------------------------------------------------- */

/* HSE -> PLL -> SYSCLK, and the I2S PLL; on any timeout the chip stays on
 * its 16 MHz HSI (the reset clock) and says so. */
static int clock_init(void)
{
    const board_config *c = &board_cfg;
    RCC_CR |= RCC_CR_HSEON;
    if (!wait_set(&RCC_CR, RCC_CR_HSERDY, WAIT_POLLS))
        return 0;
    RCC_PLLCFGR = c->pll_m | (c->pll_n << 6) | (((c->pll_p / 2u) - 1u) << 16) |
                  (1u << 22) /* source HSE */ | (c->pll_q << 24);
    RCC_CR |= RCC_CR_PLLON;
    if (!wait_set(&RCC_CR, RCC_CR_PLLRDY, WAIT_POLLS))
        return 0;
    FLASH_ACR = (1u << 8) | (1u << 9) | (1u << 10) | c->flash_ws; /* prefetch, I and D cache */
    RCC_CFGR = (RCC_CFGR & ~0xFCF3u) | c->ahb_div_bits;
    RCC_CFGR = (RCC_CFGR & ~3u) | 2u; /* SYSCLK = PLL */
    for (uint32_t i = 0; i < WAIT_POLLS; i++)
        if (((RCC_CFGR >> 2) & 3u) == 2u)
            return 1;
    return 0;
}

static int plli2s_init(void)
{
    RCC_PLLI2SCFGR = board_cfg.plli2s_m | (board_cfg.plli2s_n << 6) | (board_cfg.plli2s_r << 28);
    RCC_CR |= RCC_CR_PLLI2SON;
    return wait_set(&RCC_CR, RCC_CR_PLLI2SRDY, WAIT_POLLS);
}

/* ---- GPIO ------------------------------------------------------------------ */

static void pin_af(int port, int pin, uint32_t af, int open_drain)
{
    GPIO_MODER(port) = (GPIO_MODER(port) & ~(3u << (2 * pin))) | (2u << (2 * pin));
    GPIO_OSPEEDR(port) |= 2u << (2 * pin);
    if (open_drain) {
        GPIO_OTYPER(port) |= 1u << pin;
        GPIO_PUPDR(port) = (GPIO_PUPDR(port) & ~(3u << (2 * pin))) | (1u << (2 * pin));
    }
    GPIO_AFR(port, pin / 8) =
        (GPIO_AFR(port, pin / 8) & ~(0xFu << (4 * (pin % 8)))) | (af << (4 * (pin % 8)));
}

/* ---- console: USART1 on PA9 (TX) / PA10 (RX) -------------------------------- */

#define RX_RING 256u
#define TX_RING 1024u
static volatile uint8_t rx_buf[RX_RING], tx_buf[TX_RING];
/* bit i: bytes were lost just before the byte in slot i (a full ring):
 * the line they belonged to is refused, not run with a hole in it */
static volatile uint32_t rx_gap[RX_RING / 32];
static volatile uint32_t rx_head, rx_tail, tx_head, tx_tail;
static volatile int rx_lost;
volatile unsigned board_breaks; /* 0x03 bytes received: app.c acts on them */

static void usart_init(uint32_t pclk)
{
    RCC_APB2ENR |= 1u << 4; /* USART1 */
    pin_af(0, 9, 7, 0);
    pin_af(0, 10, 7, 0);
    USART_BRR(USART1_BASE) = (pclk + CONSOLE_BAUD / 2u) / CONSOLE_BAUD;
    USART_CR1(USART1_BASE) = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
    nvic_enable(IRQ_USART1, 0x80); /* below the audio's priority */
}

void isr_usart1(void);
void isr_usart1(void)
{
    uint32_t sr = USART_SR(USART1_BASE);
    if (sr & USART_SR_ORE)
        rx_lost = 1; /* the hardware lost a byte before this one */
    if (sr & (USART_SR_RXNE | USART_SR_ORE)) {
        uint8_t c = (uint8_t)USART_DR(USART1_BASE);
        if (c == 0x03) {
            board_breaks++; /* a break is seen even behind a full ring */
        } else if (rx_head - rx_tail < RX_RING) {
            uint32_t i = rx_head % RX_RING;
            rx_buf[i] = c;
            if (rx_lost)
                rx_gap[i / 32] |= 1u << (i % 32);
            else
                rx_gap[i / 32] &= ~(1u << (i % 32));
            rx_lost = 0;
            rx_head++;
        } else {
            rx_lost = 1;
        }
    }
    if ((USART_CR1(USART1_BASE) & USART_CR1_TXEIE) && (sr & USART_SR_TXE)) {
        if (tx_tail != tx_head) {
            USART_DR(USART1_BASE) = tx_buf[tx_tail % TX_RING];
            tx_tail++;
        } else {
            USART_CR1(USART1_BASE) &= ~USART_CR1_TXEIE;
        }
    }
}

static int gap_seen;

int board_rx(uint8_t *c)
{
    if (rx_tail == rx_head)
        return 0;
    uint32_t i = rx_tail % RX_RING;
    *c = rx_buf[i];
    if (rx_gap[i / 32] & (1u << (i % 32)))
        gap_seen = 1;
    rx_tail++;
    return 1;
}

int board_rx_overrun(void)
{
    int l = gap_seen;
    gap_seen = 0;
    return l;
}

unsigned board_tx_room(void) { return TX_RING - (tx_head - tx_tail); }

/* Moves queued bytes to the USART while it can take them.  QEMU 7.2's
 * USART raises no TXE interrupt (only RXNE) but is always ready: this
 * poll, called by board_tx and the main loop, is its transmitter; on
 * hardware the TXE interrupt does the rest. */
void board_tx_poll(void)
{
    __asm__ volatile("cpsid i" ::: "memory");
    while (tx_tail != tx_head && (USART_SR(USART1_BASE) & USART_SR_TXE)) {
        USART_DR(USART1_BASE) = tx_buf[tx_tail % TX_RING];
        tx_tail++;
    }
    if (tx_tail != tx_head)
        USART_CR1(USART1_BASE) |= USART_CR1_TXEIE;
    __asm__ volatile("cpsie i" ::: "memory");
}

unsigned board_tx(const char *s, unsigned n)
{
    unsigned k = 0;
    while (k < n && tx_head - tx_tail < TX_RING) {
        tx_buf[tx_head % TX_RING] = (uint8_t)s[k++];
        tx_head++;
    }
    board_tx_poll();
    return k;
}

/* ---- audio ------------------------------------------------------------------ */

uint16_t board_audio[AUDIO_FRAMES * 4u] __attribute__((aligned(4)));
static volatile int half_done = -1; /* the half last finished by the DAC */
static volatile uint32_t halves_done, halves_taken;
static volatile int late;
static volatile uint32_t emu_pos;
static volatile uint32_t emu_sink; /* what the emulated DAC latched (kept: a real read) */
static int cap_fd = -1;
static int cap_failed;

/* One half finished playing: the other one starts now. */
static void half_finished(int h)
{
    if (halves_done != halves_taken)
        late = 1; /* the previous free half was never taken: played twice */
    half_done = h;
    halves_done++;
}

/* I2S2 on PB12 (WS), PB13 (CK), PB15 (SD), philips standard, 24 bits in
 * 32-bit channels, master transmit, no master clock (PCM5102A: SCK to
 * ground); DMA1 stream 4 channel 0 streams the ring in circular mode. */
static void i2s_start(void)
{
    RCC_AHB1ENR |= 1u << 21; /* DMA1 */
    RCC_APB1ENR |= 1u << 14; /* SPI2 */
    pin_af(1, 12, 5, 0);
    pin_af(1, 13, 5, 0);
    pin_af(1, 15, 5, 0);
    SPI_I2SPR(SPI2_BASE) = board_cfg.i2s_div | (board_cfg.i2s_odd << 8);
    /* I2SMOD, master transmit (I2SCFG = 10), DATLEN 24 bit, CHLEN 32 bit */
    SPI_I2SCFGR(SPI2_BASE) = (1u << 11) | (2u << 8) | (1u << 1) | 1u;
    SPI_CR2(SPI2_BASE) = 1u << 1; /* TXDMAEN */
    DMA_SCR(DMA1_BASE, 4) = 0;
    DMA_HIFCR(DMA1_BASE) = DMA_S4_ALL;
    DMA_SPAR(DMA1_BASE, 4) = (uint32_t)(uintptr_t)&SPI_DR(SPI2_BASE);
    DMA_SM0AR(DMA1_BASE, 4) = (uint32_t)(uintptr_t)board_audio;
    DMA_SNDTR(DMA1_BASE, 4) = AUDIO_FRAMES * 4u;
    DMA_SFCR(DMA1_BASE, 4) = 0;
    /* channel 0, high priority, 16-bit both sides, memory increment,
     * circular, memory to peripheral, half and complete interrupts */
    DMA_SCR(DMA1_BASE, 4) = (2u << 16) | (1u << 13) | (1u << 11) | (1u << 10) | (1u << 8) |
                            (1u << 6) | (1u << 4) | (1u << 3) | (1u << 2) | 1u;
    nvic_enable(IRQ_DMA1_STREAM4, 0x40);
    SPI_I2SCFGR(SPI2_BASE) |= 1u << 10; /* I2SE */
}

void isr_dma1_stream4(void);
void isr_dma1_stream4(void)
{
    uint32_t f = DMA_HISR(DMA1_BASE);
    DMA_HIFCR(DMA1_BASE) = f & DMA_S4_ALL;
    if (f & DMA_S4_HTIF)
        half_finished(0);
    if (f & DMA_S4_TCIF)
        half_finished(1);
}

/* Under emulation TIM2 is the DAC's frame clock: one interrupt a frame,
 * as the I2S would take one frame from the DMA (board_audio_tick: one
 * every that many frames, a cheaper emulation with the same samples). */
static uint32_t emu_tick = 1;

int board_audio_tick(unsigned frames)
{
    if (frames == 0 || frames > AUDIO_HALF || AUDIO_HALF % frames != 0)
        return -1;
    emu_tick = frames;
    return 0;
}
static void emu_start(uint32_t timer_hz)
{
    RCC_APB1ENR |= 1u << 0;
    TIM_PSC(TIM2_BASE) = 0;
    TIM_ARR(TIM2_BASE) = timer_hz / AUDIO_RATE_HZ * emu_tick - 1u;
    TIM_EGR(TIM2_BASE) = 1u;
    TIM_SR(TIM2_BASE) = 0;
    TIM_DIER(TIM2_BASE) = 1u;
    nvic_enable(IRQ_TIM2, 0x40);
    TIM_CR1(TIM2_BASE) = 1u;
}

void isr_tim2(void);
void isr_tim2(void)
{
    TIM_SR(TIM2_BASE) = 0;
    uint32_t p = emu_pos;
    emu_sink = board_audio[p * 4u];
    p += emu_tick;
    if (p == AUDIO_HALF) {
        half_finished(0);
    } else if (p == AUDIO_FRAMES) {
        half_finished(1);
        p = 0;
    }
    emu_pos = p;
}

static uint32_t timer_clock_hz;

void board_audio_start(void)
{
    if (emulated)
        emu_start(timer_clock_hz);
    else
        i2s_start();
}

int board_audio_free_half(int *was_late)
{
    __asm__ volatile("cpsid i" ::: "memory");
    int h = -1;
    if (halves_taken != halves_done) {
        h = half_done;
        halves_taken = halves_done;
    }
    *was_late = late;
    late = 0;
    __asm__ volatile("cpsie i" ::: "memory");
    /* the emulated DAC "plays" into the capture file: the half just
     * finished, as the ring holds it, before it is refilled */
    if (h >= 0 && emulated && cap_fd >= 0 && !cap_failed) {
        /* little-endian 24-bit in 32: the DAC's sample, sign-extended;
         * a quarter of a half at a time (RAM) */
        static int32_t out[AUDIO_HALF / 2u];
        const uint16_t *w = board_audio + (size_t)h * AUDIO_HALF * 4u;
        for (uint32_t q = 0; q < 4u && !cap_failed; q++) {
            for (uint32_t i = 0; i < AUDIO_HALF / 2u; i++) {
                uint32_t k = q * (AUDIO_HALF / 2u) + i;
                uint32_t v = ((uint32_t)w[2 * k] << 16) | w[2 * k + 1];
                out[i] = (int32_t)v >> 8;
            }
            if (sh_write(cap_fd, out, sizeof out) != 0)
                cap_failed = 1;
        }
    }
    return h;
}

int board_audio_capture(const char *path)
{
    if (!emulated)
        return -1;
    if (cap_fd >= 0)
        sh_close(cap_fd);
    cap_failed = 0;
    cap_fd = sh_open(path, strlen(path), SH_MODE_WB);
    return cap_fd >= 0 ? 0 : -1;
}

void board_audio_capture_close(void)
{
    if (emulated && cap_fd >= 0)
        sh_close(cap_fd);
    cap_fd = -1;
}

/* ---- accelerometer: ADXL345 on I2C1, PB6 (SCL) / PB7 (SDA) -------------------- */

#define ADXL345_ADDR 0x53u

static void i2c_init(uint32_t pclk)
{
    RCC_APB1ENR |= 1u << 21;
    pin_af(1, 6, 4, 1);
    pin_af(1, 7, 4, 1);
    I2C_CR1(I2C1_BASE) = I2C_CR1_SWRST;
    I2C_CR1(I2C1_BASE) = 0;
    uint32_t mhz = pclk / 1000000u;
    I2C_CR2(I2C1_BASE) = mhz;
    /* fast mode 400 kHz, duty 2:1: T_high + T_low = 3 CCR / pclk */
    I2C_CCR(I2C1_BASE) = (1u << 15) | (pclk / (3u * 400000u));
    I2C_TRISE(I2C1_BASE) = mhz * 300u / 1000u + 1u;
    I2C_CR1(I2C1_BASE) = I2C_CR1_PE;
}

static int i2c_wait(uint32_t mask)
{
    for (uint32_t i = 0; i < I2C_POLLS; i++) {
        uint32_t s = I2C_SR1(I2C1_BASE);
        if (s & I2C_SR1_AF)
            return 0;
        if (s & mask)
            return 1;
    }
    return 0;
}

static int i2c_fail(void)
{
    I2C_CR1(I2C1_BASE) |= I2C_CR1_STOP;
    I2C_SR1(I2C1_BASE) = 0;
    return -1;
}

/* Writes reg then reads n bytes (n >= 2) or, with n == 0, writes val. */
static int i2c_xfer(uint8_t reg, uint8_t val, uint8_t *in, unsigned n)
{
    I2C_CR1(I2C1_BASE) |= I2C_CR1_START;
    if (!i2c_wait(I2C_SR1_SB))
        return i2c_fail();
    I2C_DR(I2C1_BASE) = ADXL345_ADDR << 1;
    if (!i2c_wait(I2C_SR1_ADDR))
        return i2c_fail();
    (void)I2C_SR2(I2C1_BASE);
    I2C_DR(I2C1_BASE) = reg;
    if (!i2c_wait(I2C_SR1_TXE))
        return i2c_fail();
    if (n == 0) {
        I2C_DR(I2C1_BASE) = val;
        if (!i2c_wait(I2C_SR1_BTF))
            return i2c_fail();
        I2C_CR1(I2C1_BASE) |= I2C_CR1_STOP;
        return 0;
    }
    I2C_CR1(I2C1_BASE) |= I2C_CR1_START | I2C_CR1_ACK;
    if (!i2c_wait(I2C_SR1_SB))
        return i2c_fail();
    I2C_DR(I2C1_BASE) = (ADXL345_ADDR << 1) | 1u;
    if (!i2c_wait(I2C_SR1_ADDR))
        return i2c_fail();
    (void)I2C_SR2(I2C1_BASE);
    for (unsigned i = 0; i < n; i++) {
        if (i + 1 == n) {
            I2C_CR1(I2C1_BASE) &= ~I2C_CR1_ACK;
            I2C_CR1(I2C1_BASE) |= I2C_CR1_STOP;
        }
        if (!i2c_wait(I2C_SR1_RXNE))
            return i2c_fail();
        in[i] = (uint8_t)I2C_DR(I2C1_BASE);
    }
    return 0;
}

static int accel_init(void)
{
    uint8_t id[2];
    if (i2c_xfer(0x00, 0, id, 2) != 0 || id[0] != 0xE5) /* DEVID */
        return 0;
    /* 3200 Hz output rate, full resolution +-16 g (3.9 mg/LSB), measure */
    return i2c_xfer(0x2C, 0x0F, NULL, 0) == 0 && i2c_xfer(0x31, 0x0B, NULL, 0) == 0 &&
           i2c_xfer(0x2D, 0x08, NULL, 0) == 0;
}

static int accel_present;

int board_accel_read(float xyz[3])
{
    uint8_t b[6];
    if (!accel_present || i2c_xfer(0x32, 0, b, 6) != 0)
        return -1;
    for (int i = 0; i < 3; i++)
        xyz[i] = (float)(int16_t)(b[2 * i] | (b[2 * i + 1] << 8)) * 0.0039f;
    return 0;
}

/* ---- the rest ------------------------------------------------------------------ */

uint32_t board_cycles(void) { return DWT_CYCCNT; }

void board_idle(void) { __asm__ volatile("wfi" ::: "memory"); }

void board_exit(int code)
{
    if (emulated)
        sh_exit(code);
    SCB_AIRCR = (0x5FAu << 16) | (1u << 2); /* SYSRESETREQ */
    for (;;)
        ;
}

/* A fault: the audio stops (the DMA off, the ring zeroed: the DAC holds 0,
 * never a frozen sample), then the emulated run ends with status 70. */
void board_fault(const char *what) __attribute__((noreturn));
void board_fault(const char *what)
{
    __asm__ volatile("cpsid i" ::: "memory");
    DMA_SCR(DMA1_BASE, 4) = 0;
    for (uint32_t i = 0; i < AUDIO_FRAMES * 4u; i++)
        board_audio[i] = 0;
    if (emulated) {
        sh_puts("shaker-mcu: ");
        sh_puts(what);
        sh_puts("\n");
    }
    board_exit(70);
}

void board_init(board_info *info)
{
    /* Real silicon starts on its HSI, whose ready flag is then set; QEMU
     * 7.2 has no RCC (reads 0): that is how emulation is told apart. */
    emulated = !(RCC_CR & RCC_CR_HSIRDY);
    info->emulated = emulated;
    RCC_AHB1ENR |= 0x3u; /* GPIOA, GPIOB */
    info->clock_ok = !emulated && clock_init();
    uint32_t apb1 = info->clock_ok ? board_cfg.apb1_hz : 16000000u;
    uint32_t apb2 = info->clock_ok ? board_cfg.apb2_hz : 16000000u;
    info->sysclk_hz = info->clock_ok ? board_cfg.sysclk_hz : 16000000u;
    /* timers on APB1 run at twice its clock when it is divided */
    timer_clock_hz = info->clock_ok ? 2u * apb1 : 16000000u;
    if (emulated)
        timer_clock_hz = 1000000000u; /* QEMU's STM32 timers count at 1 GHz */
    if (!emulated)
        (void)plli2s_init();
    DEMCR |= 1u << 24; /* trace on: the DWT cycle counter */
    DWT_CYCCNT = 0;
    DWT_CTRL |= 1u;
    usart_init(apb2);
    i2c_init(apb1);
    accel_present = accel_init();
    info->accel = accel_present;
}
