/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_io.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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
    o->fp = fdopen(fd, "w");
    if (!o->fp) {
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
        return dl_fail(err, DL_EIO, "%s: write error: %s", o->path, strerror(saved));
    }
    if (rename(o->tmp, o->path) != 0) {
        saved = errno;
        unlink(o->tmp);
        return dl_fail(err, DL_EIO, "%s: cannot rename into place: %s", o->path, strerror(saved));
    }
    return DL_OK;
}

void dl_out_abort(dl_out *o)
{
    if (o->fp && !o->is_stdout) {
        fclose(o->fp);
        unlink(o->tmp);
    }
    o->fp = NULL;
}

const char *dl_format_double(char *buf, size_t size, double v)
{
    /* The shortest of %.15g..%.17g that reads back to the same double. */
    for (int prec = 15; prec <= 17; prec++) {
        snprintf(buf, size, "%.*g", prec, v);
        if (strtod(buf, NULL) == v)
            break;
    }
    return buf;
}

void dl_write_header(FILE *fp, const char *what, const dl_params *p)
{
    fprintf(fp, "# droplab %s (%s): %s\n", DROPLAB_VERSION, DROPLAB_GIT, what);
    size_t n;
    const dl_field *f = dl_fields(&n);
    char num[32];
    for (size_t i = 0; i < n; i++)
        fprintf(fp, "# %s.%s = %s %s\n", f[i].section, f[i].key,
                dl_format_double(num, sizeof num, dl_field_get(p, &f[i])), f[i].unit);
    dl_derived d;
    dl_params_derive(p, &d);
    fprintf(fp, "# derived: A* = %.10g, gamma* = %.10g, R* = %.10g, G = %.10g, frac(phi*) = %.17g, "
                "T_F = %.10g s, Y = %.10g mm\n",
            d.A_star, d.gamma_star, d.R_star, d.G, d.phi_star_frac, d.T_F_s, d.Y_mm);
}
