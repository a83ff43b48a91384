/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "dl_sampler.h"
#include "dl_sim.h"

/* The embedded default run: one droplet in the erratic regime, in paper
 * mode, summarised for a teacher. */

typedef struct vel_acc {
    double x_prev, rate_hz, lambda_mm;
    long n;
    double sum, sum2;
} vel_acc;

static void on_sample(void *user, long k, dl_time T, double x)
{
    (void)T;
    vel_acc *a = user;
    if (k > 0) {
        double v = (x - a->x_prev) * a->lambda_mm * a->rate_hz / 10.0; /* cm/s */
        a->n++;
        a->sum += v;
        a->sum2 += v * v;
    }
    a->x_prev = x;
}

static int run(int argc, char **argv)
{
    if (argc > 1) {
        int asked = strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0;
        fprintf(asked ? stdout : stderr,
                "usage: droplab demo\n\nRuns the default scene (gamma/gamma_F = 1.047, paper "
                "mode, T = 80)\nand prints what a teacher needs to know.\n");
        return asked ? 0 : 2;
    }
    dl_params p;
    dl_params_default(&p);
    dl_model m;
    dl_err err;
    if (dl_model_init(&m, &p, &err) != DL_OK) {
        cli_error("demo", "%s", err.msg);
        return 1;
    }
    const double x0 = 0.37, T_max = 80.0, rate = 30.0;
    dl_sim s;
    dl_sim_start(&s, &m, &dl_solver_paper, x0, dl_time_make(0.0));
    dl_sampler smp;
    dl_sampler_init(&smp, dl_time_make(0.0), dl_s_to_T(&p, 1.0 / rate), &s.cur);
    vel_acc acc = {x0, rate, p.wavelength_mm, 0, 0.0, 0.0};
    dl_time T_end = dl_time_make(T_max);
    dl_event ev;
    long impacts = 0;
    double x_min = x0, x_max = x0;
    for (;;) {
        if (dl_sim_next(&s, &ev, &err) != DL_OK) {
            cli_error("demo", "%s", err.msg);
            return 1;
        }
        if (dl_time_cmp(ev.state.T, T_end) > 0)
            break;
        dl_sampler_event(&smp, &ev.state, on_sample, &acc);
        impacts += ev.kind != DL_EV_SNAP;
        x_min = fmin(x_min, ev.state.x);
        x_max = fmax(x_max, ev.state.x);
    }
    dl_sampler_advance(&smp, T_end, 1, on_sample, &acc);
    double mean = acc.sum / (double)acc.n;
    double sd = sqrt((acc.sum2 - acc.n * mean * mean) / (double)(acc.n - 1));
    printf("droplab demo: one droplet, gamma/gamma_F = %.3f (erratic regime), paper mode\n"
           "  bath: f = %g Hz, gamma_F = %g g, wave amplitude A = %.3f mm, lambda_F = %g mm\n"
           "  %.0f Faraday periods = %.1f s of motion from x0 = %.2f lambda_F\n"
           "  %ld impacts; the droplet wandered over %.1f mm of channel\n"
           "  velocity sampled at %g Hz (as a camera would): mean %.3f cm/s, spread %.3f cm/s\n"
           "  (one trajectory; the statistics commands average many)\n",
           p.gamma_ratio, p.frequency_hz, p.threshold_g, m.derived.A_mm, p.wavelength_mm, T_max,
           dl_T_to_s(&p, T_max), x0, impacts, dl_x_to_mm(&p, x_max - x_min), rate, mean, sd);
    return 0;
}

const dl_command cmd_demo = {"demo", "the default run, summarised for a teacher", run};
