/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "cli.h"
#include "dl_params.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dl_lab.h"
#include "dl_sim.h"
#include "dl_time.h"

void cli_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "droplab %s: ", cmd);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

int cli_usage_error(const char *cmd)
{
    fprintf(stderr, "droplab %s: see 'droplab %s --help' for the options\n", cmd, cmd);
    return 2;
}

int cli_double(const char *cmd, const char *opt, const char *arg, double lo, double hi,
               double *out)
{
    dl_err err;
    if (dl_parse_double_range(opt, arg, lo, hi, out, &err) != DL_OK) {
        cli_error(cmd, "%s", err.msg);
        return 1;
    }
    return 0;
}

int cli_long(const char *cmd, const char *opt, const char *arg, long lo, long hi, long *out)
{
    char *end = NULL;
    errno = 0;
    long v = arg ? strtol(arg, &end, 10) : 0;
    if (!arg || end == arg || *end != '\0' || errno == ERANGE) {
        cli_error(cmd, "%s: '%s' is not a whole number (allowed %ld to %ld)", opt,
                  arg ? arg : "", lo, hi);
        return 1;
    }
    if (v < lo || v > hi) {
        cli_error(cmd, "%s: %ld is out of range: allowed %ld to %ld", opt, v, lo, hi);
        return 1;
    }
    *out = v;
    return 0;
}

int cli_params(const char *cmd, const char *lab, const char *gamma, dl_params *p)
{
    dl_err err;
    dl_params_default(p);
    if (lab && dl_lab_load(lab, p, &err) != DL_OK) {
        cli_error(cmd, "%s", err.msg);
        return 1;
    }
    if (gamma && dl_params_set(p, "bath", "gamma_ratio", gamma, "--gamma: ", &err) != DL_OK) {
        cli_error(cmd, "%s", err.msg);
        return 1;
    }
    if (dl_params_validate(p, &err) != DL_OK) {
        cli_error(cmd, "%s", err.msg);
        return 1;
    }
    return 0;
}

int cli_solver(const char *cmd, const char *name, const char *tol, dl_params *p,
               const dl_solver **out)
{
    dl_err err;
    const dl_solver *s = dl_solver_find(name ? name : "paper");
    if (!s) {
        char list[256];
        dl_solver_list(list, sizeof list);
        cli_error(cmd, "--solver: unknown solver '%s' (allowed: %s)", name, list);
        return 1;
    }
    if (tol && dl_params_set(p, "numerics", "solver_tolerance", tol, "--tol: ", &err) != DL_OK) {
        cli_error(cmd, "%s", err.msg);
        return 1;
    }
    *out = s;
    return 0;
}

int cli_shadowing_kind(const char *cmd, const char *name, const dl_solver *solver, int paper_law,
                       unsigned variants, dl_shadow_kind *out)
{
    dl_shadow_kind k;
    if (dl_shadow_parse(name ? name : "paper", &k) != 0) {
        cli_error(cmd, "--shadowing: unknown contact physics '%s' (allowed: paper, moving, stick)",
                  name);
        return 1;
    }
    const dl_refusal r = dl_solver_refusal(solver->caps, k, paper_law, variants);
    if (r != DL_COMPUTES) {
        cli_error(cmd, "--solver %s --shadowing %s: %s: use %s", solver->name, dl_shadow_name(k),
                  dl_refusal_reason(r),
                  r == DL_REFUSE_CONVERGED_LAW ? "--shadowing stick or --solver paper"
                  : dl_refusal_wants_stepped(r) ? "--solver paper"
                                                : "--solver certified");
        return 1;
    }
    *out = k;
    return 0;
}

const char cli_help_params[] =
    "  --lab FILE       lab file (INI) overriding any parameter (droplab params --keys)\n"
    "  --gamma R        forcing gamma/gamma_F (default " DL_STR(DL_PAPER_GAMMA_RATIO) "; 0 to 2)\n";

/* Under mpirun, rank 0's stderr is a pipe to mpirun, which passes it on to
 * the launching terminal: show progress when mpirun's own stderr (rank 0's
 * parent on the launching node) is a terminal, so that it stays quiet when
 * the launch is piped or in a batch job. */
static int launcher_on_terminal(void)
{
    const char *rank = getenv("OMPI_COMM_WORLD_RANK");
    if (!rank || strcmp(rank, "0") != 0)
        return 0;
    char link[64], target[256];
    snprintf(link, sizeof link, "/proc/%ld/fd/2", (long)getppid());
    ssize_t n = readlink(link, target, sizeof target - 1);
    if (n <= 0)
        return 0;
    target[n] = '\0';
    return strncmp(target, "/dev/pts/", 9) == 0 || strncmp(target, "/dev/tty", 8) == 0;
}

void cli_progress_start(cli_progress *pg, const char *label, double total)
{
    pg->label = label;
    pg->total = total > 0.0 ? total : 1.0;
    pg->active = (isatty(STDERR_FILENO) || launcher_on_terminal()) &&
                 getenv("DROPLAB_NO_PROGRESS") == NULL;
    pg->last_permille = -1;
    pg->base = -1.0;
    pg->t0 = pg->last_t = dl_clock_s(0);
}

void cli_progress_update(cli_progress *pg, double done)
{
    if (!pg->active)
        return;
    double now = dl_clock_s(0);
    if (pg->base < 0.0) {
        pg->base = done;
        pg->t0 = now;
    }
    int pm = (int)(1000.0 * done / pg->total);
    if (pm > 1000)
        pm = 1000;
    /* a new line per permille, and twice a second for the rate */
    if (pm == pg->last_permille && now - pg->last_t < 0.5)
        return;
    pg->last_permille = pm;
    pg->last_t = now;
    int width = 30, fill = pm * width / 1000;
    fprintf(stderr, "\r%-12s [", pg->label);
    for (int i = 0; i < width; i++)
        fputc(i < fill ? '#' : '.', stderr);
    fprintf(stderr, "] %5.1f%% %.0f/%.0f", pm / 10.0, done, pg->total);
    double rate = now > pg->t0 ? (done - pg->base) / (now - pg->t0) : 0.0;
    if (rate > 0.0) {
        double left = (pg->total - done) / rate;
        fprintf(stderr, " %.3g/s %ld:%02ld left  ", rate, (long)(left / 60.0),
                (long)fmod(left, 60.0));
    }
    fflush(stderr);
}

void cli_progress_end(cli_progress *pg)
{
    if (pg->active) {
        cli_progress_update(pg, pg->total);
        fputc('\n', stderr);
    }
    pg->active = 0;
}

int cli_text(const char *cmd, const char *opt, const char *arg, char *dst, size_t size)
{
    size_t n = strlen(arg);
    if (n == 0 || n >= size) {
        cli_error(cmd, "%s: '%s' (allowed 1 to %zu characters)", opt, arg, size - 1);
        return 1;
    }
    memcpy(dst, arg, n + 1);
    return 0;
}

int cli_centre(const char *cmd, const char *arg, double *x, double *y)
{
    const char *comma = strchr(arg, ',');
    char a[64], b[64];
    size_t la = comma ? (size_t)(comma - arg) : 0;
    if (comma && la > 0 && la < sizeof a && strlen(comma + 1) < sizeof b) {
        memcpy(a, arg, la);
        a[la] = '\0';
        snprintf(b, sizeof b, "%s", comma + 1);
        if (dl_parse_double(a, x) == DL_OK && dl_parse_double(b, y) == DL_OK)
            return 0;
    }
    cli_error(cmd, "--centre: '%s' is not X,Y (two numbers, '.' as decimal point)", arg);
    return 1;
}
