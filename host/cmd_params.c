/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <getopt.h>
#include <math.h>
#include <stdio.h>

#include "commands.h"
#include "dl_params.h"

static void help(void)
{
    printf("usage: droplab params [--lab FILE] [--gamma R] [--keys]\n\n"
           "Prints every physical parameter with its unit, and the derived scales and\n"
           "dimensionless set of the model (A*, gamma*, R*, phi*, G).\n\n%s"
           "  --keys           list the lab-file keys with their ranges and defaults\n"
           "  --help           this text\n",
           cli_help_params);
}

static int run(int argc, char **argv)
{
    static const struct option opts[] = {
        {"lab", required_argument, 0, 'l'}, {"gamma", required_argument, 0, 'g'},
        {"keys", no_argument, 0, 'k'},      {"help", no_argument, 0, 'h'},
        {0, 0, 0, 0}};
    const char *lab = NULL, *gamma = NULL;
    int keys = 0, c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'l': lab = optarg; break;
        case 'g': gamma = optarg; break;
        case 'k': keys = 1; break;
        case 'h': help(); return 0;
        default: return cli_usage_error(argv[0]);
        }
    }
    if (optind < argc) {
        cli_error("params", "unexpected argument '%s'", argv[optind]);
        return 2;
    }
    size_t n;
    const dl_field *f = dl_fields(&n);
    if (keys) {
        printf("%-9s %-22s %-14s %-12s %s\n", "section", "key", "unit", "default", "allowed");
        for (size_t i = 0; i < n; i++)
            printf("%-9s %-22s %-14s %-12.6g %g to %g%s   %s\n", f[i].section, f[i].key,
                   f[i].unit, f[i].def, f[i].min, f[i].max, f[i].integer ? " (whole)" : "",
                   f[i].doc);
        return 0;
    }
    dl_params p;
    if (cli_params("params", lab, gamma, &p))
        return 1;
    dl_derived d;
    dl_params_derive(&p, &d);
    printf("physical parameters (paper defaults%s%s%s)\n", lab ? ", then " : "", lab ? lab : "",
           gamma ? ", then --gamma" : "");
    const char *sec = "";
    for (size_t i = 0; i < n; i++) {
        if (f[i].section != sec)
            printf("  [%s]\n", sec = f[i].section);
        printf("    %-22s = %-14.10g %-14s %s\n", f[i].key, dl_field_get(&p, &f[i]), f[i].unit,
               f[i].doc);
    }
    printf("scales\n"
           "    Faraday period T_F   = %.10g s\n"
           "    vertical unit Y      = %.10g mm   (g/(2 pi f)^2)\n"
           "    velocity units       = %.10g mm/s horizontal (lambda_F/T_F), %.10g mm/s vertical (Y/T_F)\n"
           "    wave amplitude A     = %.10g mm\n"
           "dimensionless\n"
           "    A*                   = %.10g\n"
           "    gamma*               = %.10g\n"
           "    R*                   = %.10g\n"
           "    G                    = %.10g   (16 pi^2)\n"
           "    phi* = f phi         = %.17g   (only its fraction matters)\n"
           "    frac(phi*)           = %.17g\n",
           d.T_F_s, d.Y_mm, d.vx_mm_s, d.vy_mm_s, d.A_mm, d.A_star, d.gamma_star, d.R_star,
           d.G, p.frequency_hz * p.phase_pi_s * M_PI, d.phi_star_frac);
    return 0;
}

const cli_command cmd_params = {"params", "print the parameters, scales and dimensionless set", run};
