/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_io.h"

#include <errno.h>
#include <locale.h>
#include <pthread.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/* ---- the C locale, whatever the program's ---------------------------- */

static locale_t c_locale;
static pthread_once_t c_locale_once = PTHREAD_ONCE_INIT;

static void make_c_locale(void)
{
    c_locale = newlocale(LC_ALL_MASK, "C", (locale_t)0);
}

dl_locale dl_c_locale_push(void)
{
    pthread_once(&c_locale_once, make_c_locale);
    return c_locale ? (dl_locale)uselocale(c_locale) : NULL;
}

void dl_c_locale_pop(dl_locale previous)
{
    if (previous)
        uselocale((locale_t)previous);
}

/* ---- temporary files removed on SIGINT/SIGTERM ------------------------ */

#define MAX_PENDING 32
static char pending[MAX_PENDING][1060];
static volatile sig_atomic_t pending_used[MAX_PENDING];

static void remember(const char *tmp)
{
    for (int i = 0; i < MAX_PENDING; i++)
        if (!pending_used[i]) {
            snprintf(pending[i], sizeof pending[i], "%s", tmp);
            pending_used[i] = 1;
            return;
        }
}

static void forget(const char *tmp)
{
    for (int i = 0; i < MAX_PENDING; i++)
        if (pending_used[i] && strcmp(pending[i], tmp) == 0)
            pending_used[i] = 0;
}

static void on_signal(int sig)
{
    /* unlink() is async-signal-safe; then die of the same signal. */
    for (int i = 0; i < MAX_PENDING; i++)
        if (pending_used[i])
            unlink(pending[i]);
    signal(sig, SIG_DFL);
    raise(sig);
}

void dl_out_cleanup_on_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

dl_status dl_out_open(dl_out *o, const char *path, dl_err *err)
{
    memset(o, 0, sizeof *o);
    if (strcmp(path, "-") == 0) {
        o->fp = stdout;
        o->is_stdout = 1;
        snprintf(o->path, sizeof o->path, "(standard output)");
        return DL_OK;
    }
    if (strlen(path) >= sizeof o->path)
        return dl_fail(err, DL_EINVAL, "%s: the path is too long", path);
    snprintf(o->path, sizeof o->path, "%s", path);
    snprintf(o->tmp, sizeof o->tmp, "%s.tmp.XXXXXX", path);
    int fd = mkstemp(o->tmp);
    if (fd < 0)
        return dl_fail(err, DL_EIO, "%s: cannot create a file there: %s", path, strerror(errno));
    /* mkstemp creates 0600; a data file should follow the umask like any other */
    mode_t mask = umask(0);
    umask(mask);
    fchmod(fd, 0666 & ~mask);
    remember(o->tmp);
    o->fp = fdopen(fd, "w");
    if (!o->fp) {
        forget(o->tmp);
        close(fd);
        unlink(o->tmp);
        return dl_fail(err, DL_EIO, "%s: %s", path, strerror(errno));
    }
    return DL_OK;
}

dl_status dl_out_commit(dl_out *o, dl_err *err)
{
    if (!o->fp)
        return dl_fail(err, DL_EIO, "%s: not open", o->path);
    if (o->is_stdout) {
        int bad = fflush(stdout) != 0 || ferror(stdout);
        o->fp = NULL;
        return bad ? dl_fail(err, DL_EIO, "standard output: write error") : DL_OK;
    }
    int bad = fflush(o->fp) != 0 || ferror(o->fp) || fsync(fileno(o->fp)) != 0;
    int saved = errno;
    if (fclose(o->fp) != 0)
        bad = 1;
    o->fp = NULL;
    if (bad) {
        unlink(o->tmp);
        forget(o->tmp);
        return dl_fail(err, DL_EIO, "%s: write error: %s", o->path, strerror(saved));
    }
    if (rename(o->tmp, o->path) != 0) {
        saved = errno;
        unlink(o->tmp);
        forget(o->tmp);
        return dl_fail(err, DL_EIO, "%s: cannot rename into place: %s", o->path, strerror(saved));
    }
    forget(o->tmp);
    return DL_OK;
}

void dl_out_abort(dl_out *o)
{
    if (o->fp && !o->is_stdout) {
        fclose(o->fp);
        unlink(o->tmp);
        forget(o->tmp);
    }
    o->fp = NULL;
}

const char *dl_format_double(char *buf, size_t size, double v)
{
    /* The shortest of %.15g..%.17g that reads back to the same double. */
    dl_locale old = dl_c_locale_push();
    for (int prec = 15; prec <= 17; prec++) {
        snprintf(buf, size, "%.*g", prec, v);
        if (strtod(buf, NULL) == v)
            break;
    }
    dl_c_locale_pop(old);
    return buf;
}

void dl_write_header(FILE *fp, const char *what, const dl_params *p)
{
    dl_locale old = dl_c_locale_push();
    fprintf(fp, "# droplab %s (%s): %s\n", DROPLAB_VERSION, DROPLAB_GIT, what);
    size_t n;
    const dl_field *f = dl_fields(&n);
    char num[32];
    for (size_t i = 0; i < n; i++)
        fprintf(fp, "# %s.%s = %s%s%s\n", f[i].section, f[i].key,
                dl_format_double(num, sizeof num, dl_field_get(p, &f[i])),
                f[i].unit[0] ? " " : "", f[i].unit);
    dl_derived d;
    dl_params_derive(p, &d);
    fprintf(fp, "# derived: A* = %.10g, gamma* = %.10g, R* = %.10g, G = %.10g, frac(phi*) = %.17g, "
                "T_F = %.10g s, Y = %.10g mm\n",
            d.A_star, d.gamma_star, d.R_star, d.G, d.phi_star_frac, d.T_F_s, d.Y_mm);
    dl_c_locale_pop(old);
}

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

double dl_clock_s(int cpu)
{
    struct timespec ts;
    clock_gettime(cpu ? CLOCK_PROCESS_CPUTIME_ID : CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
