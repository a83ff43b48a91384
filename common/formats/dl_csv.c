/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_csv.h"

#include "dl_text.h"

void dl_write_impact_header(FILE *fp)
{
    fprintf(fp, "# each row is the launch state just after an event; We, C_N, C_T are "
                "dimensionless; shadow_start is 1 when the impact began shadowing\n");
    fprintf(fp, "kind,T_TF,x_lambda,y_Y,vx_lambda_per_TF,vy_Y_per_TF,t_s,x_mm,vx_mm_per_s,"
                "vy_mm_per_s,We,C_N,C_T,shadow_start\n");
}

void dl_write_impact_row(FILE *fp, const dl_params *p, const dl_event *ev)
{
    static const char *const kinds[] = {"first", "impact", "snap", "stick", "liftoff"};
    const dl_launch *s = &ev->state;
    double T = dl_time_to_double(s->T);
    unsigned k = (unsigned)ev->kind;
    dl_locale old = dl_c_locale_push();
    fprintf(fp, "%s,%.10f,%.12f,%.10f,%.12f,%.10f,%.9f,%.9f,%.9f,%.9f,%.10g,%.10g,%.10g,%d\n",
            k < sizeof kinds / sizeof kinds[0] ? kinds[k] : "?", T, s->x, s->y, s->vx, s->vy,
            dl_T_to_s(p, T), dl_x_to_mm(p, s->x), dl_vx_to_mm_s(p, s->vx), dl_vy_to_mm_s(p, s->vy),
            ev->We, ev->C_N, ev->C_T, ev->shadow_start);
    dl_c_locale_pop(old);
}
