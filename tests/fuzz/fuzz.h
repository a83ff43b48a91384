/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_FUZZ_H
#define DROPLAB_FUZZ_H

/* The fuzz harness (tests/fuzz/README.md).  A target is one file,
 * tests/fuzz/fuzz_NAME.c, defining LLVMFuzzerTestOneInput, plus its line in
 * tests/fuzz/targets.txt.  It is built twice:
 *  - by clang with libFuzzer, ASan and UBSan (make fuzz): the fuzzer;
 *  - by the project's compiler with replay.c as main (make all, and the
 *    sanitizer build): replays the stored corpus as a regression test.
 * A target checks its own oracle with FUZZ_CHECK: a broken promise aborts,
 * which both builds report as a failure with the input that did it. */

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FUZZ_CHECK(cond, ...)                                                                  \
    do {                                                                                       \
        if (!(cond)) {                                                                         \
            fprintf(stderr, "fuzz oracle failed (%s:%d): ", __FILE__, __LINE__);               \
            fprintf(stderr, __VA_ARGS__);                                                      \
            fputc('\n', stderr);                                                               \
            abort();                                                                           \
        }                                                                                      \
    } while (0)

/* The input as a NUL-terminated string (a NUL inside ends it, as for any C
 * string API); free() it. */
char *fuzz_text(const uint8_t *data, size_t size);

/* The input as a file (its bytes exactly), for readers that take a path:
 * the same path every call of a process, in a folder of its own that is
 * removed at exit.  `suffix` (".csv", ".zip", "") ends the name. */
const char *fuzz_file(const uint8_t *data, size_t size, const char *suffix);

/* The process's scratch folder (for targets that write files). */
const char *fuzz_dir(void);

#endif
