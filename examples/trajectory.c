/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* One trajectory against the public API: the paper's model at its default
 * parameters, solved exactly (the certified solver on the paper's
 * shadowing: the converged model), printing each impact for 20 T_F.
 * Build: make examples; run: build/examples/trajectory [x0]. */
#include <stdio.h>
#include <stdlib.h>

#include "dl_sim.h"

int main(int argc, char **argv)
{
    dl_params p;
    dl_params_default(&p); /* gamma/gamma_F = 1.047, f = 80 Hz, ... */
    dl_model m;
    dl_err err;
    if (dl_model_init(&m, &p, &err) != DL_OK) {
        fprintf(stderr, "%s\n", err.msg);
        return 1;
    }
    dl_sim s;
    dl_sim_start(&s, &m, &dl_solver_certified, argc > 1 ? atof(argv[1]) : 0.37,
                 dl_time_make(0.0));
    printf("T_TF,x_lambda,vx_lambda_per_TF\n");
    dl_event ev;
    while (dl_sim_next(&s, &ev, &err) == DL_OK && dl_time_to_double(ev.state.T) < 20.0)
        if (ev.kind == DL_EV_IMPACT || ev.kind == DL_EV_FIRST_IMPACT)
            printf("%.9f,%.9f,%.9f\n", dl_time_to_double(ev.state.T), ev.state.x, ev.state.vx);
    return 0;
}
