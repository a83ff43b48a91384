/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The measured band of gamma/gamma_F from a session log and the model over
 * it (dl_gamma_band.h). */
#include "dl_gamma_band.h"

#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dl_mctest.h"
#include "dl_table.h"
#include "dl_text.h"

enum { C_T, C_STATE, C_SET, C_MEAS, C_SE, C_HOLD, C_SENSOR, C_N };
static const char *const col_names[C_N] = {"t_s", "state", "gamma_over_gammaF",
                                           "measured_gamma_over_gammaF", "measured_se", "hold",
                                           "sensor"};

static void band_init(dl_gamma_band *b, const char *name)
{
    memset(b, 0, sizeof *b);
    snprintf(b->path, sizeof b->path, "%s", name);
    b->target = b->mean = b->sd = b->se = b->tau = b->sensor_se = NAN;
    b->lo = b->hi = NAN;
    b->window_s = 0.5;
    b->sd_min = b->sd_max = b->D_min = b->D_max = NAN;
    b->sd_ci_lo = b->sd_ci_hi = b->D_ci_lo = b->D_ci_hi = NAN;
    b->at_mean_sd = b->at_mean_D = NAN;
}

/* The '# sensor.window_s = V s' and '# sensor.threshold_measured_g = V g'
 * lines the shaker writes at the top (dl_write_header). */
static void header_lines(const char *text, size_t len, dl_gamma_band *b)
{
    for (size_t i = 0; i < len;) {
        size_t j = i;
        while (j < len && text[j] != '\n')
            j++;
        char buf[256];
        size_t l = j - i;
        if (l > 2 && l < sizeof buf && text[i] == '#') {
            memcpy(buf, text + i, l);
            buf[l] = '\0';
            double v;
            if (sscanf(buf, "# sensor.window_s = %lf", &v) == 1 && v > 0 && v < 100)
                b->window_s = v;
            if (sscanf(buf, "# sensor.threshold_measured_g = %lf", &v) == 1 && v > 0)
                b->scale_cancels = 1;
        }
        i = j + 1;
    }
}

typedef struct row {
    double t, set, meas, se;
    const char *state, *hold, *sensor;
    long line;
} row;

static dl_status read_row(const dl_table *tb, const long *col, size_t r, row *o, dl_err *err)
{
    o->line = tb->line[r];
    o->state = dl_table_cell(tb, r, (size_t)col[C_STATE]);
    o->hold = dl_table_cell(tb, r, (size_t)col[C_HOLD]);
    o->sensor = dl_table_cell(tb, r, (size_t)col[C_SENSOR]);
    if (!o->state)
        o->state = "";
    if (!o->hold)
        o->hold = "";
    if (!o->sensor)
        o->sensor = "";
    const int kind[] = {C_T, C_SET, C_MEAS, C_SE};
    double *dst[] = {&o->t, &o->set, &o->meas, &o->se};
    for (int k = 0; k < 4; k++)
        if (dl_table_number(tb, r, (size_t)col[kind[k]], dst[k], err) != DL_OK)
            return DL_EINVAL;
    if (!isfinite(o->t))
        return dl_fail(err, DL_EINVAL, "%s:%ld: field t_s is %s, not a time", tb->name, o->line,
                       isnan(o->t) ? "NaN" : "infinite");
    return DL_OK;
}

/* A running row's reading, or why it is left out (0 = used). */
enum { USE = 0, OUT_OPEN, OUT_FAULT, OUT_PAUSED, OUT_SETTLING, OUT_SENSOR };
static int classify(const row *w, double settled_from)
{
    if (strcmp(w->hold, "hold") == 0) {
        if (strcmp(w->sensor, "ok") != 0)
            return OUT_SENSOR;
        return w->t < settled_from - 1e-9 ? OUT_SETTLING : USE; /* the log's 0.1 s digits */
    }
    if (strcmp(w->hold, "frozen") == 0 || strcmp(w->hold, "down") == 0)
        return OUT_FAULT;
    if (strcmp(w->hold, "paused") == 0)
        return OUT_PAUSED;
    return OUT_OPEN;
}

static dl_status finish(dl_gamma_band *b, double *g, size_t n, double *se_list, size_t n_se,
                        dl_err *err)
{
    (void)err;
    b->used = n;
    if (n == 0)
        return DL_OK;
    b->mean = gsl_stats_mean(g, 1, n);
    b->sd = n >= 2 ? gsl_stats_sd_m(g, 1, n, b->mean) : 0.0;
    b->tau = n >= 4 ? dl_autocorr_time(g, n) : 1.0;
    b->se = n >= 2 ? b->sd * sqrt(b->tau / (double)n) : (double)NAN;
    gsl_sort(g, 1, n);
    b->lo = gsl_stats_quantile_from_sorted_data(g, 1, n, 0.025);
    b->hi = gsl_stats_quantile_from_sorted_data(g, 1, n, 0.975);
    if (n_se) {
        gsl_sort(se_list, 1, n_se);
        b->sensor_se = gsl_stats_median_from_sorted_data(se_list, 1, n_se);
    }
    return DL_OK;
}

/* The settling window: a running row is settling within window_s of the
 * loop's closing or of a new target (the window still averages the level
 * before). */
typedef struct settle {
    double from, prev_set;
    int prev_hold;
} settle;

static void settle_init(settle *s)
{
    s->from = -INFINITY;
    s->prev_set = NAN;
    s->prev_hold = 0;
}

/* 1 for a running row (the window moved on by it), 0 for any other */
static int settle_row(settle *s, const row *w, double window_s)
{
    if (strcmp(w->state, "running") != 0) {
        s->prev_hold = 0;
        return 0;
    }
    int is_hold = strcmp(w->hold, "hold") == 0;
    if ((is_hold && !s->prev_hold) || (isfinite(s->prev_set) && w->set != s->prev_set))
        s->from = w->t + window_s;
    s->prev_hold = is_hold;
    s->prev_set = w->set;
    return 1;
}

/* The readings of the held rows (pass 0) or, when not held, of every
 * running row at the target whose sensor is ok (pass 1). */
static dl_status collect(const dl_table *tb, const long *col, dl_gamma_band *b, double *g,
                         double *se, int open_loop, size_t *n, size_t *n_se, dl_err *err)
{
    settle sw;
    settle_init(&sw);
    *n = *n_se = 0;
    for (size_t r = 0; r < tb->nrows; r++) {
        row w;
        if (read_row(tb, col, r, &w, err) != DL_OK)
            return DL_EINVAL;
        if (!settle_row(&sw, &w, b->window_s) || w.set != b->target)
            continue;
        int is_hold = strcmp(w.hold, "hold") == 0;
        int why = classify(&w, sw.from);
        int take = open_loop ? strcmp(w.sensor, "ok") == 0 : why == USE;
        if (take && open_loop && !(isfinite(w.meas) && w.meas > 0))
            continue; /* an open loop's row measures what it can */
        if (take && !(isfinite(w.meas) && w.meas > 0))
            return dl_fail(err, DL_EINVAL,
                           "%s:%ld: field measured_gamma_over_gammaF is %g where the sensor "
                           "was ok%s: not a reading",
                           tb->name, w.line, w.meas, is_hold ? " and the loop held" : "");
        if (!take)
            continue;
        g[(*n)++] = w.meas;
        if (isfinite(w.se) && w.se >= 0)
            se[(*n_se)++] = w.se;
    }
    return DL_OK;
}

/* Counts of the running rows at the target by reason, and the times. */
static dl_status count(const dl_table *tb, const long *col, dl_gamma_band *b, dl_err *err)
{
    double step = NAN;
    settle sw;
    settle_init(&sw);
    /* a row stands for the time to the next row (the last for the median step) */
    double *steps = malloc(tb->nrows * sizeof *steps);
    if (!steps)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    size_t ns = 0;
    for (size_t r = 0; r + 1 < tb->nrows; r++) {
        row a, c;
        if (read_row(tb, col, r, &a, err) != DL_OK || read_row(tb, col, r + 1, &c, err) != DL_OK) {
            free(steps);
            return DL_EINVAL;
        }
        if (c.t > a.t)
            steps[ns++] = c.t - a.t;
    }
    if (ns) {
        gsl_sort(steps, 1, ns);
        step = gsl_stats_median_from_sorted_data(steps, 1, ns);
    }
    free(steps);
    if (!isfinite(step))
        step = 0.1;
    for (size_t r = 0; r < tb->nrows; r++) {
        row w, nx;
        read_row(tb, col, r, &w, err);
        double dt = step;
        if (r + 1 < tb->nrows && read_row(tb, col, r + 1, &nx, err) == DL_OK && nx.t > w.t)
            dt = fmin(nx.t - w.t, 10 * step); /* a gap in the log is not held time */
        if (!settle_row(&sw, &w, b->window_s))
            continue;
        if (w.set != b->target) {
            b->out_target++;
            continue;
        }
        b->running++;
        b->run_s += dt;
        switch (classify(&w, sw.from)) {
        case USE: b->used_s += dt; b->held_s += dt; break;
        case OUT_SETTLING: b->out_settling++; b->held_s += dt; break;
        case OUT_OPEN: b->out_open++; break;
        case OUT_FAULT: b->out_fault++; break;
        case OUT_PAUSED: b->out_paused++; break;
        default: b->out_sensor++; break;
        }
    }
    return DL_OK;
}

static dl_status from_table(const dl_table *tb, dl_gamma_band *b, dl_err *err)
{
    long col[C_N];
    for (int k = 0; k < C_N; k++) {
        col[k] = -1;
        for (size_t c = 0; c < tb->ncols; c++)
            if (strcmp(tb->names[c], col_names[k]) == 0)
                col[k] = (long)c;
        if (col[k] < 0)
            return dl_fail(err, DL_EINVAL,
                           "%s:%ld: no column '%s' (a shaker --hold session log has t_s, state, "
                           "gamma_over_gammaF, measured_gamma_over_gammaF, measured_se, hold, "
                           "sensor)",
                           tb->name, tb->header_line, col_names[k]);
    }
    b->hold_log = 1;
    if (tb->nrows < 2)
        return dl_fail(err, DL_EINVAL, "%s:%ld: %zu data row(s): a session needs at least 2",
                       tb->name, tb->header_line, tb->nrows);
    if (tb->nrows > DL_BAND_MAX_ROWS)
        return dl_fail(err, DL_EINVAL, "%s: %zu rows, more than %d", tb->name, tb->nrows,
                       DL_BAND_MAX_ROWS);
    b->rows = tb->nrows;
    /* the target: the set gamma of the last running row */
    for (size_t r = 0; r < tb->nrows; r++) {
        row w;
        if (read_row(tb, col, r, &w, err) != DL_OK)
            return DL_EINVAL;
        if (strcmp(w.state, "running") == 0 && isfinite(w.set))
            b->target = w.set;
    }
    if (!isfinite(b->target))
        return DL_OK; /* never running: no band, said by the text */
    dl_status st = count(tb, col, b, err);
    if (st != DL_OK)
        return st;
    double *g = malloc(tb->nrows * sizeof *g), *se = malloc(tb->nrows * sizeof *se);
    if (!g || !se) {
        free(g);
        free(se);
        return dl_fail(err, DL_ENOMEM, "out of memory");
    }
    size_t n, n_se;
    st = collect(tb, col, b, g, se, 0, &n, &n_se, err);
    b->held = st == DL_OK && n >= 2 && b->run_s > 0 && b->held_s >= DL_BAND_HELD_SHARE * b->run_s;
    if (st == DL_OK && !b->held)
        st = collect(tb, col, b, g, se, 1, &n, &n_se, err);
    if (st == DL_OK) {
        st = finish(b, g, n, se, n_se, err);
    }
    free(g);
    free(se);
    return st;
}

dl_status dl_gamma_band_parse(const char *text, size_t len, const char *name, dl_gamma_band *b,
                              dl_err *err)
{
    band_init(b, name);
    header_lines(text, len, b);
    dl_table tb;
    dl_table_opts to = {',', 0};
    if (dl_table_parse(text, len, name, &to, &tb, err) != DL_OK)
        return DL_EINVAL;
    dl_status st = from_table(&tb, b, err);
    dl_table_free(&tb);
    return st;
}

dl_status dl_gamma_band_read(const char *path, dl_gamma_band *b, dl_err *err)
{
    char *text;
    size_t len;
    band_init(b, path);
    dl_status st = dl_read_file(path, &text, &len, err);
    if (st != DL_OK)
        return st;
    st = dl_gamma_band_parse(text, len, path, b, err);
    free(text);
    return st;
}

size_t dl_gamma_band_gammas(const dl_gamma_band *b, double *g)
{
    if (!(isfinite(b->lo) && isfinite(b->hi)))
        return 0;
    if (b->hi == b->lo) {
        g[0] = b->lo;
        return 1;
    }
    for (int i = 0; i < DL_BAND_SAMPLES; i++)
        g[i] = b->lo + (b->hi - b->lo) * (double)i / (DL_BAND_SAMPLES - 1);
    g[DL_BAND_SAMPLES - 1] = b->hi; /* exactly */
    return DL_BAND_SAMPLES;
}

/* The value at gamma g by linear interpolation between the samples. */
static double interp(const dl_gamma_band *b, int sd, double g)
{
    const size_t n = b->n_model;
    if (n == 1)
        return sd ? b->model[0].sd.estimate : b->model[0].D.estimate;
    for (size_t i = 0; i + 1 < n; i++) {
        const dl_band_model *a = &b->model[i], *c = &b->model[i + 1];
        if (g >= a->gamma && g <= c->gamma) {
            double u = (g - a->gamma) / (c->gamma - a->gamma);
            double va = sd ? a->sd.estimate : a->D.estimate,
                   vc = sd ? c->sd.estimate : c->D.estimate;
            return va + u * (vc - va);
        }
    }
    return NAN;
}

dl_status dl_gamma_band_model(dl_gamma_band *b, const dl_model *models, size_t n,
                              const dl_ens_config *c, const double *x0, size_t n_starts,
                              long boot, dl_err *err)
{
    if (n == 0 || n > DL_BAND_SAMPLES)
        return dl_fail(err, DL_EINVAL, "the band's model: %zu gammas (1 to %d)", n,
                       DL_BAND_SAMPLES);
    dl_ens_result *res = calloc(n, sizeof *res);
    if (!res)
        return dl_fail(err, DL_ENOMEM, "out of memory");
    dl_status st = dl_ens_run(c, models, n, x0, n_starts, res, err);
    b->n_model = 0;
    for (size_t i = 0; st == DL_OK && i < n; i++) {
        dl_band_model *bm = &b->model[i];
        bm->gamma = models[i].params.gamma_ratio;
        st = dl_ens_boot_velocity_sd(&res[i], boot, 0.95, 1, &bm->sd, err);
        dl_err derr;
        /* runs too short for D's window (its last 20 T_F): sd alone */
        if (st == DL_OK &&
            dl_ens_boot_D(&res[i], DL_DCONV_PAPER, boot, 0.95, 1, &bm->D, &derr) != DL_OK)
            bm->D.estimate = bm->D.lo = bm->D.hi = NAN;
        if (st == DL_OK)
            b->n_model = i + 1;
    }
    for (size_t i = 0; i < n; i++)
        dl_ens_result_free(&res[i]);
    free(res);
    if (st != DL_OK) {
        b->n_model = 0;
        dl_err_prefix(err, "the model over the measured band: ");
        return st;
    }
    b->sd_min = b->D_min = b->sd_ci_lo = b->D_ci_lo = INFINITY;
    b->sd_max = b->D_max = b->sd_ci_hi = b->D_ci_hi = -INFINITY;
    /* fmin/fmax skip a NaN (D not computed): all NaN leaves +-inf, put back to NaN */
    for (size_t i = 0; i < n; i++) {
        const dl_band_model *bm = &b->model[i];
        b->sd_min = fmin(b->sd_min, bm->sd.estimate);
        b->sd_max = fmax(b->sd_max, bm->sd.estimate);
        b->D_min = fmin(b->D_min, bm->D.estimate);
        b->D_max = fmax(b->D_max, bm->D.estimate);
        b->sd_ci_lo = fmin(b->sd_ci_lo, bm->sd.lo);
        b->sd_ci_hi = fmax(b->sd_ci_hi, bm->sd.hi);
        b->D_ci_lo = fmin(b->D_ci_lo, bm->D.lo);
        b->D_ci_hi = fmax(b->D_ci_hi, bm->D.hi);
    }
    double *inf[] = {&b->D_min, &b->D_max, &b->D_ci_lo, &b->D_ci_hi};
    for (int k = 0; k < 4; k++)
        if (isinf(*inf[k]))
            *inf[k] = NAN;
    b->at_mean_sd = interp(b, 1, b->mean);
    b->at_mean_D = interp(b, 0, b->mean);
    return DL_OK;
}

void dl_gamma_band_ratio(const dl_gamma_band *b, int sd, double *lo, double *hi)
{
    *lo = *hi = 1.0;
    double mid = sd ? b->at_mean_sd : b->at_mean_D;
    if (b->n_model == 0 || !(mid > 0))
        return;
    *lo = (sd ? b->sd_min : b->D_min) / mid;
    *hi = (sd ? b->sd_max : b->D_max) / mid;
}

static void left_out(const dl_gamma_band *b, char *t, size_t ts)
{
    const struct { size_t n; const char *why; } o[] = {
        {b->out_open, "open loop (warm-up, or never closed)"},
        {b->out_settling, "settling (within a window of closing or of a new target)"},
        {b->out_fault, "frozen or down on a sensor fault"},
        {b->out_paused, "paused by hand"},
        {b->out_sensor, "the sensor not ok"},
        {b->out_target, "at an earlier target"},
    };
    int any = 0;
    for (size_t i = 0; i < sizeof o / sizeof o[0]; i++)
        if (o[i].n) {
            dl_appendf(t, ts, "%s%zu %s", any ? ", " : "; left out: ", o[i].n, o[i].why);
            any = 1;
        }
}

void dl_gamma_band_text(const dl_gamma_band *b, char *t, size_t ts)
{
    t[0] = '\0';
    if (!isfinite(b->target)) {
        dl_appendf(t, ts, "%s: the shaker never ran (no running row): no measured gamma", b->path);
        return;
    }
    if (b->used == 0) {
        dl_appendf(t, ts, "the drive was NOT held and nothing was measured (%zu running rows, "
                          "none with the sensor ok): only the set gamma/gamma_F %.6g is known",
                   b->running, b->target);
        left_out(b, t, ts);
        return;
    }
    if (b->held)
        dl_appendf(t, ts, "measured gamma/gamma_F %.6g +/- %.2g (held %.1f s of %.1f s running, "
                          "%zu readings, sd %.2g, band %.6g to %.6g: 2.5-97.5 %%)",
                   b->mean, isfinite(b->se) ? b->se : 0.0, b->held_s, b->run_s, b->used, b->sd,
                   b->lo, b->hi);
    else
        dl_appendf(t, ts, "the drive was NOT held (held %.1f s of %.1f s running, under %.0f %%): "
                          "the band is the open-loop spread of the measured gamma/gamma_F, %.6g "
                          "+/- %.2g (%zu readings, sd %.2g, band %.6g to %.6g: 2.5-97.5 %%)",
                   b->held_s, b->run_s, 100 * DL_BAND_HELD_SHARE, b->mean,
                   isfinite(b->se) ? b->se : 0.0, b->used, b->sd, b->lo, b->hi);
    left_out(b, t, ts);
    if (!b->scale_cancels)
        dl_appendf(t, ts, "; gamma_F is the lab file's threshold_g, not this sensor's reading at "
                          "the threshold: the sensor's calibration error is not in the band");
    if (b->n_model && isfinite(b->D_min))
        dl_appendf(t, ts, ": model sd %.3g-%.3g cm/s (95 %% CI %.3g-%.3g), D %.3g-%.3g "
                          "lambda_F^2/T_F (95 %% CI %.3g-%.3g) over that band (%zu gammas)",
                   b->sd_min, b->sd_max, b->sd_ci_lo, b->sd_ci_hi, b->D_min, b->D_max,
                   b->D_ci_lo, b->D_ci_hi, b->n_model);
    else if (b->n_model)
        dl_appendf(t, ts, ": model sd %.3g-%.3g cm/s (95 %% CI %.3g-%.3g) over that band (%zu "
                          "gammas; no D: the runs are shorter than its window)",
                   b->sd_min, b->sd_max, b->sd_ci_lo, b->sd_ci_hi, b->n_model);
}
