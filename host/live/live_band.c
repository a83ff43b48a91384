/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "live_band.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dl_scene_band.h"
#include "dl_table.h"

void live_band_init(live_band *b)
{
    memset(b, 0, sizeof *b);
    pthread_mutex_init(&b->mu, NULL);
    b->last_mean = b->last_sd = NAN;
    b->last_held = -2;
}

int live_band_due(const live_band *b, const live_follow *fw, double now)
{
    if (b->busy || !fw->hold_log || fw->meas_n < LIVE_BAND_FIRST)
        return 0;
    if (!b->computed)
        return 1;
    if (fw->meas_n == b->last_n)
        return 0;
    if (fw->ended_said)
        return 1; /* the run's last word, at once */
    if (now - b->last_start < LIVE_BAND_MIN_S)
        return 0;
    double sd = fw->meas_n > 1 ? sqrt(fw->meas_m2 / (double)(fw->meas_n - 1)) : 0.0;
    return fabs(fw->meas_mean - b->last_mean) > LIVE_BAND_DMEAN ||
           fabs(sd - b->last_sd) > LIVE_BAND_DSD * b->last_sd + 1e-6 ||
           fw->held != b->last_held;
}

/* The log as it is now, up to its last complete line (the shaker may be
 * writing the next), read and computed as compare --session does. */
static void *work(void *arg)
{
    live_band *b = arg;
    char *text = NULL;
    size_t len = 0;
    dl_gamma_band *res = malloc(sizeof *res);
    dl_err err;
    dl_status st = res ? dl_read_file(b->path, &text, &len, &err)
                       : dl_fail(&err, DL_ENOMEM, "out of memory");
    if (st == DL_OK) {
        while (len && text[len - 1] != '\n')
            len--;
        st = dl_gamma_band_parse(text, len, b->path, res, &err);
    }
    free(text);
    if (st == DL_OK && res->used > 0)
        st = dl_scene_band(&b->sc, res, LIVE_BAND_BOOT, 1, &err);
    pthread_mutex_lock(&b->mu);
    if (res)
        b->res = *res;
    b->st = st;
    b->err = err;
    b->busy = 0;
    b->done = 1;
    pthread_mutex_unlock(&b->mu);
    free(res);
    return NULL;
}

int live_band_start(live_band *b, const live_follow *fw, const dl_scene *sc, double now)
{
    pthread_mutex_lock(&b->mu);
    int busy = b->busy;
    pthread_mutex_unlock(&b->mu);
    if (busy)
        return -1;
    if (b->started)
        pthread_join(b->th, NULL);
    b->started = 0;
    snprintf(b->path, sizeof b->path, "%s", fw->current);
    b->sc = *sc;
    b->computed = 1;
    b->last_mean = fw->meas_mean;
    b->last_sd = fw->meas_n > 1 ? sqrt(fw->meas_m2 / (double)(fw->meas_n - 1)) : 0.0;
    b->last_n = fw->meas_n;
    b->last_held = fw->held;
    b->last_start = now;
    b->busy = 1;
    b->done = 0;
    if (pthread_create(&b->th, NULL, work, b) != 0) {
        b->busy = 0;
        return -1;
    }
    b->started = 1;
    return 0;
}

int live_band_take(live_band *b, dl_gamma_band *out, dl_status *st, dl_err *err)
{
    pthread_mutex_lock(&b->mu);
    int done = b->done;
    if (done) {
        *out = b->res;
        *st = b->st;
        *err = b->err;
        b->done = 0;
    }
    pthread_mutex_unlock(&b->mu);
    return done;
}

void live_band_finish(live_band *b)
{
    if (b->started)
        pthread_join(b->th, NULL);
    b->started = 0;
    pthread_mutex_destroy(&b->mu);
}
