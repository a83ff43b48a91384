/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "live_sweep.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "dl_params.h"
#include "live_json.h"
#include "live_req.h"



int live_sweep_init(live_sweep *s, double from, double to, double step, char *why, size_t n)
{
    memset(s, 0, sizeof *s);
    const dl_field *g = dl_field_find("bath", "gamma_ratio");
    const size_t k = dl_gamma_count(from, to, step);
    if (k == 0 || k > LIVE_SWEEP_MAX_GAMMA)
        return live_refuse(why, n, "sweep %g:%g:%g: 1 to %d values allowed", from, to, step,
                      LIVE_SWEEP_MAX_GAMMA);
    if (!(from >= g->min && from + (double)(k - 1) * step <= g->max))
        return live_refuse(why, n, "sweep %g:%g:%g: gamma/gamma_F allowed %g to %g", from, to, step,
                      g->min, g->max);
    s->n = (int)k;
    for (int i = 0; i < s->n; i++)
        s->gamma[i] = from + (double)i * step;
    return 0;
}

double live_sweep_task(live_sweep *s)
{
    /* the gamma with the fewest results, from the round-robin position on:
     * late joiners fill the gaps first */
    int best = s->next % s->n;
    for (int k = 0; k < s->n; k++) {
        const int i = (s->next + k) % s->n;
        if (s->count[i] < s->count[best])
            best = i;
    }
    s->next = (best + 1) % s->n;
    return s->gamma[best];
}

/* One field "name=value" of the form into v; 0, or -1 with the reason. */
static int field(const char *p, size_t len, const char *name, double *v, char *why, size_t n)
{
    const size_t k = strlen(name);
    if (len <= k + 1 || memcmp(p, name, k) != 0 || p[k] != '=')
        return live_refuse(why, n, "expected %s=NUMBER", name);
    char text[64];
    if (len - k - 1 >= sizeof text)
        return live_refuse(why, n, "%s: value too long", name);
    memcpy(text, p + k + 1, len - k - 1);
    text[len - k - 1] = '\0';
    if (dl_parse_double(text, v) != DL_OK) {
        const char *pr = dl_number_problem(text);
        return live_refuse(why, n, "%s: '%.40s' %s", name, text, pr ? pr : "is not a number");
    }
    return 0;
}

static int client_ok(live_sweep *s, const char *key, double now_s)
{
    int slot = -1, oldest = 0;
    for (int i = 0; i < LIVE_SWEEP_CLIENTS; i++) {
        if (s->client[i].key[0] && strcmp(s->client[i].key, key) == 0) {
            slot = i;
            break;
        }
        if (s->client[i].last < s->client[oldest].last)
            oldest = i;
    }
    if (slot >= 0 && now_s - s->client[slot].last < LIVE_SWEEP_INTERVAL_S)
        return 0;
    if (slot < 0) {
        slot = oldest;
        snprintf(s->client[slot].key, sizeof s->client[slot].key, "%s", key);
    }
    s->client[slot].last = now_s;
    return 1;
}

int live_sweep_post(live_sweep *s, const char *key, double now_s, const char *body, size_t len,
                    char *why, size_t n)
{
    if (len == 0 || len > LIVE_SWEEP_BODY_MAX || memchr(body, '\0', len)) {
        s->refused++;
        return live_refuse(why, n, "a sweep result is gamma=G&D=V, at most %d bytes",
                      LIVE_SWEEP_BODY_MAX);
    }
    const char *amp = memchr(body, '&', len);
    double g, D;
    if (!amp || memchr(amp + 1, '&', len - (size_t)(amp + 1 - body)) ||
        field(body, (size_t)(amp - body), "gamma", &g, why, n) ||
        field(amp + 1, len - (size_t)(amp + 1 - body), "D", &D, why, n)) {
        if (!amp || memchr(amp + 1, '&', len - (size_t)(amp + 1 - body)))
            live_refuse(why, n, "a sweep result is exactly gamma=G&D=V");
        s->refused++;
        return -1;
    }
    const dl_field *gf = dl_field_find("bath", "gamma_ratio");
    if (!(g >= gf->min && g <= gf->max)) {
        s->refused++;
        return live_refuse(why, n, "gamma: %g is out of range: allowed %g to %g", g, gf->min, gf->max);
    }
    int i = 0;
    while (i < s->n && fabs(s->gamma[i] - g) > 1e-9)
        i++;
    if (i == s->n) {
        s->refused++;
        return live_refuse(why, n, "gamma: %g is not one of the sweep's values", g);
    }
    if (!(D >= 0.0 && D <= LIVE_SWEEP_D_MAX)) {
        s->refused++;
        return live_refuse(why, n, "D: %g is out of range: allowed 0 to %g lambda_F^2/T_F", D,
                      LIVE_SWEEP_D_MAX);
    }
    if (s->count[i] >= LIVE_SWEEP_PER_GAMMA) {
        s->refused++;
        return live_refuse(why, n, "gamma %g has %d results already", g, LIVE_SWEEP_PER_GAMMA);
    }
    if (!client_ok(s, key, now_s)) {
        s->limited++;
        live_refuse(why, n, "one result a second from one phone: retry later");
        return 1;
    }
    s->count[i]++;
    s->sum[i] += D;
    s->sum2[i] += D * D;
    s->accepted++;
    return 0;
}

size_t live_sweep_json(const live_sweep *s, char *buf, size_t size)
{
    live_json lj;
    if (live_json_open(&lj, buf, size))
        return 0;
    dl_json *j = &lj.j;
    dl_json_int(j, "starts", LIVE_SWEEP_STARTS);
    dl_json_num(j, "T_max", LIVE_SWEEP_T_MAX);
    dl_json_array_begin(j, "grid");
    for (int i = 0; i < s->n; i++)
        dl_json_num(j, NULL, s->gamma[i]);
    dl_json_array_end(j);
    dl_json_array_begin(j, "points");
    for (int i = 0; i < s->n; i++) {
        if (!s->count[i])
            continue;
        const double k = s->count[i], mean = s->sum[i] / k;
        const double var = k > 1 ? fmax(0.0, (s->sum2[i] - k * mean * mean) / (k - 1)) : (double)NAN;
        dl_json_array_begin(j, NULL);
        dl_json_num(j, NULL, s->gamma[i]);
        dl_json_num(j, NULL, mean);
        dl_json_int(j, NULL, s->count[i]);
        dl_json_num(j, NULL, sqrt(var / k));
        dl_json_array_end(j);
    }
    dl_json_array_end(j);
    dl_json_int(j, "accepted", s->accepted);
    dl_json_int(j, "refused", s->refused);
    dl_json_int(j, "limited", s->limited);
    return live_json_close(&lj);
}
