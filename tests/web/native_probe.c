/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* web/dl_web.c built natively (with GSL and glibc's libm), for the node
 * test's bit-identity report (tests/web/model.test.mjs):
 *   native_probe events MODE X0 GAMMA N     N events: kind and the bits of T x vx vy
 *   native_probe ensemble MODE GAMMA RULE STARTS T_MAX   dl_web_ensemble's JSON
 *   native_probe libm < lines "FN XBITS YBITS"   dl_web_libm's bits, one a line
 *   native_probe bench MODE RULE STARTS T_MAX REPS   the ensemble REPS times: the
 *       fastest run's wall and CPU seconds (make bench: tests/web/bench.mjs)
 * Bits as 16 hexadecimal digits of the IEEE double. */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dl_web.h"

static uint64_t bits(double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

static double from_bits(uint64_t u)
{
    double v;
    memcpy(&v, &u, sizeof v);
    return v;
}

static int usage(void)
{
    fprintf(stderr, "usage: native_probe events MODE X0 GAMMA N | ensemble MODE GAMMA RULE STARTS "
                    "T_MAX | libm\n");
    return 2;
}

static int events(dl_web *w, char **argv)
{
    if (dl_web_set(w, "bath", "gamma_ratio", argv[2]) || dl_web_start(w, argv[0], atof(argv[1]))) {
        fprintf(stderr, "native_probe: %s\n", dl_web_error(w));
        return 1;
    }
    const long n = atol(argv[3]);
    for (long i = 0; i < n; i++) {
        int kind = dl_web_next(w);
        if (kind < 0) {
            printf("error %s\n", dl_web_error(w));
            break;
        }
        printf("%d", kind);
        for (int f = 0; f < 4; f++)
            printf(" %016" PRIx64, bits(dl_web_event(w, f)));
        printf("\n");
    }
    return 0;
}

static double wall_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int bench(dl_web *w, char **argv)
{
    if (dl_web_start(w, argv[0], 0.0)) {
        fprintf(stderr, "native_probe: %s\n", dl_web_error(w));
        return 1;
    }
    double best_wall = INFINITY, best_cpu = INFINITY;
    for (int r = 0; r < atoi(argv[4]); r++) {
        const double w0 = wall_s();
        const clock_t c0 = clock();
        if (!dl_web_ensemble(w, argv[1], atoi(argv[2]), atof(argv[3]))) {
            fprintf(stderr, "native_probe: %s\n", dl_web_error(w));
            return 1;
        }
        best_cpu = fmin(best_cpu, (double)(clock() - c0) / CLOCKS_PER_SEC);
        best_wall = fmin(best_wall, wall_s() - w0);
    }
    printf("{\"wall_s\": %.6f, \"cpu_s\": %.6f}\n", best_wall, best_cpu);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2)
        return usage();
    dl_web *w = dl_web_new();
    if (!w)
        return 1;
    int rc = 0;
    if (strcmp(argv[1], "events") == 0 && argc == 6) {
        rc = events(w, argv + 2);
    } else if (strcmp(argv[1], "ensemble") == 0 && argc == 7) {
        const char *out = NULL;
        if (dl_web_set(w, "bath", "gamma_ratio", argv[3]) == 0 && dl_web_start(w, argv[2], 0.0) == 0)
            out = dl_web_ensemble(w, argv[4], atoi(argv[5]), atof(argv[6]));
        if (out)
            printf("%s\n", out);
        else
            fprintf(stderr, "native_probe: %s\n", dl_web_error(w)), rc = 1;
    } else if (strcmp(argv[1], "bench") == 0 && argc == 7) {
        rc = bench(w, argv + 2);
    } else if (strcmp(argv[1], "libm") == 0 && argc == 2) {
        int fn;
        uint64_t x, y;
        while (scanf("%d %" SCNx64 " %" SCNx64, &fn, &x, &y) == 3)
            printf("%016" PRIx64 "\n", bits(dl_web_libm(fn, from_bits(x), from_bits(y))));
    } else {
        rc = usage();
    }
    dl_web_free(w);
    return rc;
}
