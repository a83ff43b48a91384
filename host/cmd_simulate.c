/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "scene_cli.h"
#include "dl_out.h"
#include "dl_params.h"
#include "dl_csv.h"
#include "dl_sampler.h"
#include "dl_sim.h"

static void help(void)
{
    printf("usage: droplab simulate [--gamma R] [--x0 X] [--T-max T] [--lab FILE]\n"
           "                        [--impacts FILE] [--positions FILE --rate HZ]\n\n"
           "One trajectory of the paper's model from rest above x0.  Without an output\n"
           "file it prints a short summary.  FILE may be '-' for standard output.\n\n%s"
           "  --x0 X           start position, wavelengths (default 0.37)\n"
           "  --T-max T        length of the run, Faraday periods (default " DL_STR(DL_PAPER_T_MAX)
               "; > 0)\n"
           "  --solver NAME    contact search: paper (default: fixed steps dt, the author's\n"
           "                   numerics) or certified (exact: with shadowing = paper it\n"
           "                   computes the dt -> 0 limit of the paper's model)\n"
           "  --shadowing K    contact physics: paper (default: frozen x, the author's),\n"
           "                   moving (paper solver only) or stick (certified only)\n"
           "  --tol T          impact-time tolerance of non-paper solvers, T_F\n"
           "  --dt T           paper-mode search step, T_F (default 0.001)\n"
           "  --law NAME       collision law: paper (default) or classic\n"
           "  --restitution-normal E, --restitution-tangential E\n"
           "                   constant coefficients of the classic law (0 to 1)\n"
           "  --T0 T           start time, Faraday periods (default 0)\n"
           "  --y0 Y, --vx0 V, --vy0 V\n"
           "                   explicit launch state (Y, lambda_F/T_F, Y/T_F): the droplet\n"
           "                   flies from (T0, x0, y0) with this velocity and its first\n"
           "                   contact is an ordinary impact (default: rest at 1.1 (A* + 1))\n"
           "  --impacts FILE   CSV, one row per impact: the dimensionless launch state,\n"
           "                   the same in mm and mm/s, We, C_N, C_T, shadow_start\n"
           "                   (certified: also the stick and liftoff events as rows)\n"
           "  --snaps          also write the shadowing snaps as rows (kind = snap)\n"
           "  --positions FILE CSV of positions sampled in time, in wavelengths and mm\n"
           "  --rate HZ        sampling rate for --positions (default 30 Hz)\n"
           "  --help           this text\n",
           cli_help_params);
}

typedef struct sim_opts {
    const char *lab, *gamma, *impacts, *positions, *solver, *tol, *dt;
    const char *law, *e_n, *e_t, *shadowing;
    double x0, T_max, rate;
    double T0, y0, vx0, vy0;
    int snaps, explicit_launch, y0_given;
} sim_opts;

typedef struct pos_ctx {
    FILE *fp;
    const dl_params *p;
    double rate;
} pos_ctx;

static void emit_position(void *user, long k, dl_time T, double x)
{
    pos_ctx *c = user;
    fprintf(c->fp, "%.9f,%.10f,%.12f,%.9f\n", (double)k / c->rate, dl_time_to_double(T), x,
            dl_x_to_mm(c->p, x));
}

/* What the run keeps of each event: the impacts file, the counts, the
 * flight in progress, the progress bar. */
typedef struct sim_run {
    const sim_opts *o;
    const dl_params *p;
    FILE *imp;
    dl_launch flight; /* the flight in progress at the last event kept */
    long impacts, snaps, shadow_starts;
    cli_progress pg;
} sim_run;

static void on_event(void *user, const dl_sim *s, const dl_event *ev)
{
    sim_run *r = user;
    if (r->imp && (ev->kind != DL_EV_SNAP || r->o->snaps))
        dl_write_impact_row(r->imp, r->p, ev);
    r->flight = ev->state;
    r->shadow_starts += ev->shadow_start;
    /* the certified loop's stick and lift-off events are counted on their
     * own line below, not as impacts */
    r->impacts += ev->kind == DL_EV_IMPACT || ev->kind == DL_EV_FIRST_IMPACT;
    r->snaps += ev->kind == DL_EV_SNAP;
    if ((s->impacts & 1023) == 0)
        cli_progress_update(&r->pg, dl_time_to_double(ev->state.T) - r->o->T0);
}

static int simulate(const sim_opts *o)
{
    const cli_physics ph = {o->lab, o->gamma, o->solver, o->tol, o->dt, o->law, o->e_n, o->e_t,
                            o->shadowing};
    dl_scene sc;
    dl_model m;
    const dl_solver *solver;
    int rc = cli_model("simulate", &ph, &sc, &m, &solver);
    if (rc)
        return rc;
    const dl_params p = m.params;
    dl_err err;
    dl_out imp = {0}, pos = {0};
    if (o->impacts && dl_out_open(&imp, o->impacts, &err) != DL_OK) {
        cli_error("simulate", "--impacts %s", err.msg);
        return 1;
    }
    if (o->positions && dl_out_open(&pos, o->positions, &err) != DL_OK) {
        dl_out_abort(&imp);
        cli_error("simulate", "--positions %s", err.msg);
        return 1;
    }
    dl_sim s;
    dl_time T0 = dl_time_make(o->T0);
    dl_sim_start(&s, &m, solver, o->x0, T0);
    if (o->explicit_launch) {
        dl_launch L = s.cur;
        if (o->y0_given)
            L.y = o->y0;
        L.vx = o->vx0;
        L.vy = o->vy0;
        dl_sim_start_state(&s, &m, solver, &L);
    }
    char what[256];
    snprintf(what, sizeof what, "simulate --x0 %.10g --T-max %.10g --solver %s --shadowing %s --law %s%s%s%s%s",
             o->x0, o->T_max, solver->name, dl_shadow_name(m.shadowing), m.law->name, o->lab ? " --lab " : "",
             o->lab ? o->lab : "", o->gamma ? " --gamma " : "", o->gamma ? o->gamma : "");
    if (imp.fp) {
        dl_write_header(imp.fp, what, &p);
        if ((o->explicit_launch || o->T0 != 0.0))
            fprintf(imp.fp, "# launch: T0 = %.17g, x0 = %.17g, y0 = %.17g, vx0 = %.17g, vy0 = %.17g\n",
                    o->T0, s.cur.x, s.cur.y, s.cur.vx, s.cur.vy);
        dl_write_impact_header(imp.fp);
    }
    pos_ctx pc = {pos.fp, &p, o->rate};
    if (pos.fp) {
        dl_write_header(pos.fp, what, &p);
        fprintf(pos.fp, "# positions sampled at %.10g Hz; x is along the channel centreline\n",
                o->rate);
        fprintf(pos.fp, "t_s,T_TF,x_lambda,x_mm\n");
    }

    dl_sampler smp;
    dl_sampler_init(&smp, T0, dl_s_to_T(&p, 1.0 / o->rate), &s.cur);
    dl_time T_end = dl_time_make(o->T0 + o->T_max);
    sim_run r = {.o = o, .p = &p, .imp = imp.fp, .flight = s.cur};
    cli_progress_start(&r.pg, "simulate", o->T_max);
    dl_status st = dl_sim_run_sampled(&s, T_end, pos.fp ? &smp : NULL, emit_position, &pc,
                                      on_event, &r, &err);
    cli_progress_end(&r.pg);
    const dl_launch flight = r.flight;
    const long impacts = r.impacts, snaps = r.snaps, shadow_starts = r.shadow_starts;
    if (st != DL_OK) {
        dl_out_abort(&imp);
        dl_out_abort(&pos);
        cli_error("simulate", "%s", err.msg);
        return 1;
    }
    double x_end = dl_launch_position(&flight, T_end);
    if ((imp.fp && dl_out_commit(&imp, &err) != DL_OK) ||
        (pos.fp && dl_out_commit(&pos, &err) != DL_OK)) {
        dl_out_abort(&imp);
        dl_out_abort(&pos);
        cli_error("simulate", "%s", err.msg);
        return 1;
    }
    FILE *sum = (imp.is_stdout || pos.is_stdout) ? stderr : stdout;
    double seconds = dl_T_to_s(&p, o->T_max);
    fprintf(sum,
            "droplet at gamma/gamma_F = %.4f from x0 = %.4f lambda_F, %.6g Faraday periods (%.4g s):\n"
            "  %ld impacts (%ld of them began %s, %ld shadowing snaps)\n"
            "  moved from %.3f mm to %.3f mm along the channel (%.3f wavelengths net)\n",
            p.gamma_ratio, o->x0, o->T_max, seconds, impacts, shadow_starts,
            m.shadowing == DL_SHADOW_STICK ? "sticking" : "shadowing", snaps,
            dl_x_to_mm(&p, o->x0),
            dl_x_to_mm(&p, x_end), x_end - o->x0);
    if (solver->depth_threshold)
        fprintf(sum,
                "  %s solver: no contact deeper than %.3g Y skipped (max(tol, 1e-12 Y, the gap's "
                "rounding over the flight window)), impact times to %.3g T_F\n",
                solver->name,
                s.cert.depth_max > solver->depth_threshold(&m) ? s.cert.depth_max
                                                          : solver->depth_threshold(&m),
                m.solver_tol);
    if (s.ex.sticks || s.ex.liftoffs)
        fprintf(sum, "  %ld stick(s) (settling summed analytically), %ld lift-off(s)\n", s.ex.sticks,
                s.ex.liftoffs);
    if (s.unconverged)
        fprintf(sum, "  note: %ld paper-mode bisection(s) kept their last point (start inside the bath)\n",
                s.unconverged);
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct option opts[] = {
        {"lab", required_argument, 0, 'l'},       {"gamma", required_argument, 0, 'g'},
        {"x0", required_argument, 0, 'x'},        {"T-max", required_argument, 0, 'T'},
        {"impacts", required_argument, 0, 'i'},   {"positions", required_argument, 0, 'p'},
        {"rate", required_argument, 0, 'r'},      {"solver", required_argument, 0, 's'},
        {"snaps", no_argument, 0, 'S'},           {"tol", required_argument, 0, 't'},
        {"law", required_argument, 0, 'L'},       {"restitution-normal", required_argument, 0, 'n'},
        {"restitution-tangential", required_argument, 0, 'e'},
        {"T0", required_argument, 0, '0'},        {"y0", required_argument, 0, 'y'},
        {"vx0", required_argument, 0, 'u'},       {"vy0", required_argument, 0, 'v'},
        {"shadowing", required_argument, 0, 'H'}, {"help", no_argument, 0, 'h'},
        {"dt", required_argument, 0, 'D'},
        {0, 0, 0, 0}};
    sim_opts o = {.x0 = 0.37, .T_max = DL_PAPER_T_MAX, .rate = 30.0, .solver = "paper"};
    int c, rate_given = 0;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'l': o.lab = optarg; break;
        case 'g': o.gamma = optarg; break;
        case 'x':
            if (cli_double("simulate", "--x0", optarg, -1e6, 1e6, &o.x0))
                return 2;
            break;
        case 'T':
            if (cli_double("simulate", "--T-max", optarg, 1e-9, 1e9, &o.T_max))
                return 2;
            break;
        case 'i': o.impacts = optarg; break;
        case 'p': o.positions = optarg; break;
        case 'r':
            if (cli_double("simulate", "--rate", optarg, 1e-3, 1e6, &o.rate))
                return 2;
            rate_given = 1;
            break;
        case 's': o.solver = optarg; break;
        case 'D': o.dt = optarg; break;
        case 't': o.tol = optarg; break;
        case 'S': o.snaps = 1; break;
        case 'L': o.law = optarg; break;
        case 'n': o.e_n = optarg; break;
        case 'e': o.e_t = optarg; break;
        case '0':
            if (cli_double("simulate", "--T0", optarg, 0.0, 1e12, &o.T0))
                return 2;
            break;
        case 'y':
            if (cli_double("simulate", "--y0", optarg, -1e6, 1e6, &o.y0))
                return 2;
            o.explicit_launch = o.y0_given = 1;
            break;
        case 'u':
            if (cli_double("simulate", "--vx0", optarg, -1e3, 1e3, &o.vx0))
                return 2;
            o.explicit_launch = 1;
            break;
        case 'v':
            if (cli_double("simulate", "--vy0", optarg, -1e6, 1e6, &o.vy0))
                return 2;
            o.explicit_launch = 1;
            break;
        case 'H': o.shadowing = optarg; break;
        case 'h': help(); return 0;
        default: return cli_usage_error(argv[0]);
        }
    }
    if (optind < argc) {
        cli_error("simulate", "unexpected argument '%s'", argv[optind]);
        return 2;
    }
    if (rate_given && !o.positions) {
        cli_error("simulate", "--rate needs --positions FILE");
        return 2;
    }
    if (o.impacts && o.positions && strcmp(o.impacts, o.positions) == 0) {
        cli_error("simulate", "--impacts and --positions name the same file '%s'", o.impacts);
        return 2;
    }
    return simulate(&o);
}

const cli_command cmd_simulate = {"simulate", "one trajectory: impacts and sampled positions", run};
