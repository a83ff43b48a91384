/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "dl_params.h"
#include "converge_cli.h"

static const char usage[] =
    "usage: droplab converge [--scene NAME|FILE] [--lab FILE] [--gamma R] [--starts N]\n"
    "                        [--T-max T] [--dts LIST] [--tols LIST] [--out DIR] [--json]\n\n"
    "The speed/accuracy trade on the statistics users read.  The paper's ensembles\n"
    "(velocity: N-1 starts x0 = k/N; diffusion: N starts x0 = k/N, k = 0..N-1; default\n"
    "N = " DL_STR(DL_PAPER_STARTS) ", T = " DL_STR(DL_PAPER_T_MAX)
        " T_F) are run in paper mode at each search step dt and with the\n"
    "certified solver (the converged model: the exact dt -> 0 limit of paper mode) at\n"
    "each tolerance.  Each statistic (velocity sd, excess kurtosis, D) is shown with its\n"
    "bootstrap interval, its error against the converged model (the tightest tolerance)\n"
    "from a paired bootstrap over the starts, and each run's cost; the last line names\n"
    "the cheapest setting whose sd and D are within 1 % of the converged values.\n\n"
    "  --gamma R        gamma/gamma_F (default: the lab file's, the scene's, or "
        DL_STR(DL_PAPER_GAMMA_RATIO) ")\n"
    "  --scene S        a built-in scene or a scene file: its parameters and T_max (its\n"
    "                   physics must be the paper's: law and shadowing = paper)\n"
    "  --lab FILE       lab file (INI) overriding any parameter\n"
    "  --starts N       diffusion starts (>= 3; the velocity ensemble has N - 1)\n"
    "  --T-max T        length of each run, Faraday periods\n"
    "  --dts LIST       paper-mode steps, T_F (default 1e-3,3e-4,1e-4,3e-5,1e-5)\n"
    "  --tols LIST      certified tolerances, T_F (default 1e-6,1e-8,1e-10,1e-12)\n"
    "  --out DIR        converge.csv, converge.json and fig_converge_{sd,D} (PNG, SVG)\n"
    "  --json           the summary as one JSON object on standard output\n"
    "  --threads N      OpenMP threads (results do not depend on it)\n"
    "  --bootstrap B    bootstrap resamples (default " DL_STR(DL_DEFAULT_BOOTSTRAP) ")\n"
    "  --seed S         bootstrap seed (default 1)\n"
    "  --level P        confidence level of the intervals (default " DL_STR(DL_DEFAULT_LEVEL) ")\n"
    "  --help           this text\n";

/* "a,b,c" of numbers in [lo, hi], at most `cap`. */
static int parse_list(const char *opt, const char *text, double lo, double hi, double *out,
                      size_t cap, size_t *n)
{
    char buf[512];
    if (strlen(text) >= sizeof buf) {
        cli_error("converge", "%s: the list is too long", opt);
        return 1;
    }
    snprintf(buf, sizeof buf, "%s", text);
    *n = 0;
    for (char *tok = buf, *end; tok; tok = end) {
        end = strchr(tok, ',');
        if (end)
            *end++ = '\0';
        if (*n == cap) {
            cli_error("converge", "%s: at most %zu values", opt, cap);
            return 1;
        }
        /* cli_double refuses an empty item with the option named */
        if (cli_double("converge", opt, tok, lo, hi, &out[*n]))
            return 1;
        (*n)++;
    }
    if (*n == 0) {
        cli_error("converge", "%s: no values", opt);
        return 1;
    }
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct option opts[] = {
        {"gamma", required_argument, 0, 'g'},   {"scene", required_argument, 0, 'S'},
        {"lab", required_argument, 0, 'l'},     {"starts", required_argument, 0, 'N'},
        {"T-max", required_argument, 0, 'T'},   {"dts", required_argument, 0, 'd'},
        {"tols", required_argument, 0, 't'},    {"out", required_argument, 0, 'o'},
        {"json", no_argument, 0, 'j'},          {"threads", required_argument, 0, 'p'},
        {"bootstrap", required_argument, 0, 'B'}, {"seed", required_argument, 0, 's'},
        {"level", required_argument, 0, 'L'},   {"help", no_argument, 0, 'h'},
        {0, 0, 0, 0}};
    cv_opts o;
    cv_opts_default(&o);
    const char *dts = "1e-3,3e-4,1e-4,3e-5,1e-5", *tols = "1e-6,1e-8,1e-10,1e-12";
    long l;
    int c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'g': o.gamma = optarg; break;
        case 'S': o.scene = optarg; break;
        case 'l': o.lab = optarg; break;
        case 'N':
            if (cli_long("converge", "--starts", optarg, 3, 1000000, &l))
                return 2;
            o.cc.diff_starts = (size_t)l;
            o.cc.vel_starts = (size_t)l - 1;
            break;
        case 'T':
            if (cli_double("converge", "--T-max", optarg, 1.0, 1e6, &o.cc.T_max))
                return 2;
            o.T_given = 1;
            break;
        case 'd': dts = optarg; break;
        case 't': tols = optarg; break;
        case 'o': o.out = optarg; break;
        case 'j': o.json = 1; break;
        case 'p':
            if (cli_long("converge", "--threads", optarg, 1, 1024, &l))
                return 2;
            o.cc.threads = (int)l;
            break;
        case 'B':
            if (cli_long("converge", "--bootstrap", optarg, 10, 1000000, &o.cc.boot))
                return 2;
            break;
        case 's':
            if (cli_long("converge", "--seed", optarg, 0, 4294967295L, &l))
                return 2;
            o.cc.seed = (unsigned long)l;
            break;
        case 'L':
            if (cli_double("converge", "--level", optarg, 0.5, 0.999, &o.cc.level))
                return 2;
            break;
        case 'h': fputs(usage, stdout); return 0;
        default: return cli_usage_error(argv[0]);
        }
    }
    if (optind < argc) {
        cli_error("converge", "unexpected argument '%s'", argv[optind]);
        return 2;
    }
    double dv[CV_MAX_SETTINGS], tv[CV_MAX_SETTINGS];
    size_t nd, nt;
    /* dt below 1e-6 costs hours per ensemble; tolerances as the registry allows */
    if (parse_list("--dts", dts, 1e-6, 0.05, dv, CV_MAX_SETTINGS / 2, &nd) ||
        parse_list("--tols", tols, 1e-14, 1e-2, tv, CV_MAX_SETTINGS / 2, &nt))
        return 2;
    for (size_t i = 0; i < nd; i++)
        o.set[o.n++] = (dl_conv_setting){&dl_solver_paper, dv[i]};
    size_t ref = o.n;
    for (size_t i = 0; i < nt; i++) {
        o.set[o.n] = (dl_conv_setting){&dl_solver_certified, tv[i]};
        if (tv[i] < o.set[ref].value)
            ref = o.n;
        o.n++;
    }
    o.ref = ref;
    return cv_main(&o);
}

const cli_command cmd_converge = {
    "converge", "statistics against dt and tolerance, error against cost, the converged model",
    run};
