/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* jack_plant: the test bench's loudspeaker and accelerometer as a JACK
 * client.  It waits for the shaker's PortAudio client, reads its output
 * port (the drive), runs the plant model (tests/plant.h) and writes the
 * sensor's signal into the shaker's input port: `shaker --device system
 * --hold input:1` then holds gamma through the real PortAudio path with
 * no sound card (a dummy JACK server).
 *
 *   jack_plant [--client NAME] [--fault KIND:AT_S[:UNTIL_S]]... [--gain G]
 *              [--drift D] [--drift-s S] [--noise G] [--seed N] [--truth FILE]
 *
 * --fault: the sensor's fault KIND from AT_S to UNTIL_S (drive time, the
 * plant's clock; to the end without UNTIL_S); several, one after another,
 * make the phases of one run (the first that covers a moment counts).
 *
 * --truth FILE writes the dish's true peak acceleration (the fundamental
 * at the drive frequency, before sensor noise and faults) every 0.1 s:
 * "t_s,accel_g" with t on the plant's clock.  The plant exits 0 once the
 * shaker's client has gone (or on SIGINT/SIGTERM); "plant: connected" on
 * stdout says the ports are joined. */
#include <jack/jack.h>
#include <math.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "plant.h"
#include "shk_lockin.h"

#define RING (1u << 18)

static plant pl;
static jack_port_t *in_port, *out_port;
static float ring[RING]; /* the true acceleration, for --truth */
static _Atomic uint64_t written;
static _Atomic int64_t start_frame = -1; /* ring index of the first non-zero drive sample */
static volatile sig_atomic_t stop;

/* the faults' schedule (read by the audio callback, written before it runs) */
#define MAX_FAULTS 8
static struct {
    plant_fault kind;
    double from, until;
} faults[MAX_FAULTS];
static int n_faults;

/* The fault of the moment into the plant's configuration: once a block
 * (2048 frames, 43 ms at 48 kHz: the phases are seconds long). */
static void schedule(void)
{
    double t = plant_time_s(&pl);
    pl.cfg.fault = PLANT_OK;
    for (int k = 0; k < n_faults; k++)
        if (t >= faults[k].from && t < faults[k].until) {
            pl.cfg.fault = faults[k].kind;
            pl.cfg.fault_at_s = faults[k].from;
            break;
        }
}

static void on_signal(int s)
{
    (void)s;
    stop = 1;
}

static int process(jack_nframes_t n, void *arg)
{
    (void)arg;
    const float *drive = jack_port_get_buffer(in_port, n);
    float *sensor = jack_port_get_buffer(out_port, n);
    uint64_t w = atomic_load_explicit(&written, memory_order_relaxed);
    if (n_faults)
        schedule();
    /* sample by sample: the truth is the plant's acceleration after each */
    for (jack_nframes_t i = 0; i < n; i++) {
        int was = pl.started;
        plant_process(&pl, &drive[i], &sensor[i], 1);
        if (!was && pl.started)
            atomic_store_explicit(&start_frame, (int64_t)(w + i), memory_order_relaxed);
        ring[(w + i) % RING] = (float)pl.accel_g;
    }
    atomic_store_explicit(&written, w + n, memory_order_release);
    return 0;
}

static void nap_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

static int usage(void)
{
    fprintf(stderr, "usage: jack_plant [--client NAME] [--fault KIND:AT_S[:UNTIL_S]]... "
                    "[--gain G] [--drift D] [--drift-s S] [--noise G] [--seed N] "
                    "[--truth FILE]\n"
                    "  KIND: silent, stall, noise, gain, clip\n");
    return 2;
}

static int parse(int argc, char **argv, plant_cfg *c, const char **client, const char **truth)
{
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!v)
            return usage();
        i++;
        if (strcmp(a, "--client") == 0) {
            *client = v;
        } else if (strcmp(a, "--truth") == 0) {
            *truth = v;
        } else if (strcmp(a, "--fault") == 0) {
            char kind[32];
            double at, until = INFINITY;
            int k = sscanf(v, "%31[a-z]:%lf:%lf", kind, &at, &until);
            if (k < 2 || plant_fault_parse(kind) < 0 || !(until > at) ||
                n_faults == MAX_FAULTS) {
                fprintf(stderr, "jack_plant: --fault %s: expected KIND:AT_S[:UNTIL_S] (%d at "
                                "most)\n", v, MAX_FAULTS);
                return 2;
            }
            faults[n_faults].kind = (plant_fault)plant_fault_parse(kind);
            faults[n_faults].from = at;
            faults[n_faults].until = until;
            n_faults++;
        } else if (strcmp(a, "--gain") == 0) {
            c->gain_g = atof(v);
        } else if (strcmp(a, "--drift") == 0) {
            c->drift = atof(v);
        } else if (strcmp(a, "--drift-s") == 0) {
            c->drift_s = atof(v);
        } else if (strcmp(a, "--noise") == 0) {
            c->noise_g = atof(v);
        } else if (strcmp(a, "--seed") == 0) {
            c->seed = strtoull(v, NULL, 10);
        } else {
            return usage();
        }
    }
    return 0;
}

/* The truth: a lock-in on the noise-free acceleration, one row per 0.1 s. */
static void truth_rows(FILE *fp, shk_lockin *w, uint64_t *read, double *next)
{
    uint64_t end = atomic_load_explicit(&written, memory_order_acquire);
    int64_t s0 = atomic_load_explicit(&start_frame, memory_order_relaxed);
    for (; *read < end; (*read)++) {
        shk_lockin_push_uniform(w, &ring[*read % RING], 1, 1, *read);
        double t = (double)*read / w->cfg.rate_hz;
        if (t >= *next) {
            shk_lockin_result r;
            dl_err err;
            if (s0 >= 0 && shk_lockin_measure(w, &r, &err) == DL_OK)
                fprintf(fp, "%.4f,%.7g\n", r.t_end_s - (double)s0 / w->cfg.rate_hz, r.amp);
            *next = t + 0.1;
        }
    }
    fflush(fp);
}

int main(int argc, char **argv)
{
    plant_cfg c;
    plant_default(&c);
    const char *client = "PortAudio", *truth = NULL;
    int rc = parse(argc, argv, &c, &client, &truth);
    if (rc)
        return rc;
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    jack_client_t *jc = NULL;
    /* a name of its own: JACK 2 names a client's socket after the client,
     * not its server, and a test may run plants on several servers */
    char name[64];
    snprintf(name, sizeof name, "plant-%ld", (long)getpid());
    /* the server may still be starting: try for 10 s */
    for (int i = 0; i < 200 && !jc && !stop; i++) {
        jc = jack_client_open(name, JackNoStartServer, NULL);
        if (!jc)
            nap_ms(50);
    }
    if (!jc) {
        fprintf(stderr, "jack_plant: no JACK server\n");
        return 1;
    }
    c.rate_hz = jack_get_sample_rate(jc);
    if (plant_init(&pl, &c) != 0) {
        fprintf(stderr, "jack_plant: the plant's configuration is out of range\n");
        jack_client_close(jc);
        return 2;
    }
    in_port = jack_port_register(jc, "drive", JACK_DEFAULT_AUDIO_TYPE, JackPortIsInput, 0);
    out_port = jack_port_register(jc, "sensor", JACK_DEFAULT_AUDIO_TYPE, JackPortIsOutput, 0);
    if (!in_port || !out_port || jack_set_process_callback(jc, process, NULL) ||
        jack_activate(jc)) {
        fprintf(stderr, "jack_plant: cannot set up the JACK client\n");
        jack_client_close(jc);
        return 1;
    }
    FILE *tf = NULL;
    if (truth && !(tf = fopen(truth, "w"))) {
        perror(truth);
        jack_client_close(jc);
        return 1;
    }
    if (tf)
        fprintf(tf, "# the dish's true fundamental, plant clock\nt_s,accel_g\n");
    static shk_lockin win;
    shk_lockin_cfg lc;
    dl_err err;
    shk_lockin_cfg_default(&lc);
    lc.f_hz = c.f_ref_hz;
    lc.rate_hz = c.rate_hz;
    shk_lockin_init(&win, &lc, &err);
    uint64_t read = 0;
    double next = 0.1;
    char src[300], dst[300];
    snprintf(src, sizeof src, "%s:out_0", client);
    snprintf(dst, sizeof dst, "%s:in_0", client);
    /* the drive is needed; the sensor's way back only when the shaker
     * records its input (open loop it has none) */
    int connected = 0, back = 0;
    while (!stop) {
        jack_port_t *o = jack_port_by_name(jc, src), *i = jack_port_by_name(jc, dst);
        if (!connected && o && jack_connect(jc, src, jack_port_name(in_port)) == 0) {
            connected = 1;
            printf("plant: connected\n");
            fflush(stdout);
        } else if (connected && !o) {
            break; /* the shaker has gone */
        }
        if (connected && i && !back && jack_connect(jc, jack_port_name(out_port), dst) == 0)
            back = 1;
        if (tf)
            truth_rows(tf, &win, &read, &next);
        nap_ms(20);
    }
    jack_deactivate(jc);
    jack_client_close(jc);
    if (tf) {
        truth_rows(tf, &win, &read, &next);
        fclose(tf);
    }
    return 0;
}
