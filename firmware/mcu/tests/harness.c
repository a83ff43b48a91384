/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "harness.h"

#include <stdarg.h>
#include <stdio.h>

#include "semihost.h"

static int case_failed;

void mt_print(const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    sh_puts(buf);
}

void mt_fail(const char *file, int line, const char *what)
{
    mt_print("%s:%d: check failed: %s\n", file, line, what);
    case_failed = 1;
}

int mt_main(const mt_case *cases, size_t n)
{
    int failed = 0;
    for (size_t i = 0; i < n; i++) {
        case_failed = 0;
        cases[i].fn();
        mt_print("%s %s\n", case_failed ? "FAIL" : "ok  ", cases[i].name);
        failed += case_failed;
    }
    mt_print("%d of %d cases failed\n", failed, (int)n);
    sh_exit(failed > 100 ? 100 : failed);
}

/* picolibc's exit() and abort() end here: abort() is raise(SIGABRT), then
 * _exit(1), so it can never read as a pass */
void _exit(int code) __attribute__((noreturn));
void _exit(int code)
{
    mt_print("exit(%d)\n", code);
    sh_exit(code);
}

void board_fault(const char *what) __attribute__((noreturn));
void board_fault(const char *what)
{
    mt_print("fault: %s\n", what);
    sh_exit(70);
}

/* raise() (abort's first step) asks for these: the signal ends the run
 * with the shell's status for it, 128 + signal */
int getpid(void);
int getpid(void) { return 1; }
int kill(int pid, int sig);
int kill(int pid, int sig)
{
    (void)pid;
    mt_print("killed by signal %d\n", sig);
    sh_exit(128 + sig);
}

/* picolibc's stdio for the tests (assert() prints to stderr): every
 * character through semihosting */
static int sh_putc(char c, FILE *f)
{
    (void)f;
    char s[2] = {c, '\0'};
    sh_puts(s);
    return (unsigned char)c;
}

static FILE sh_stdio = FDEV_SETUP_STREAM(sh_putc, NULL, NULL, _FDEV_SETUP_WRITE);
FILE *const stdout = &sh_stdio;
FILE *const stderr = &sh_stdio;
