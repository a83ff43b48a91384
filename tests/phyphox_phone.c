/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* A phone on the dish, for the end-to-end test of `shaker --hold phyphox:`:
 * a JACK client whose input takes the shaker's drive, turns it into the
 * dish's acceleration with the plant model (tests/plant.h: the
 * loudspeaker), and feeds it to the phyphox emulator (tests/phyphox_emu.h),
 * which serves it on 127.0.0.1 as the app would, on the phone's clock.
 *
 *   phyphox_phone --port-file F [--rate HZ] [--clock-error E] [--rate-error E]
 *                 [--offset S] [--hv R] [--fault T:NAME]... [--connect PORT]
 *
 * Writes the emulator's port to F once listening; connects its input to the
 * JACK port named by --connect (default PortAudio:out_0) whenever it
 * appears; --hv R: the phone's x axis sees R x the dish's vertical
 * acceleration (the dish rocking: h/v = R exactly, the ratio of the
 * fundamentals, whatever the distortion); sets the emulator's fault NAME
 * (stall, stopped, gone, hang, cut, drop, nulls, nulltime, huge, ctype,
 * ragged, error: phyphox_emu.h; none ends it) when T seconds of drive have
 * passed.  Ends on
 * SIGTERM or SIGINT.  The audio callback only copies into a ring; the
 * plant and the emulator run on the main thread. */
#include <errno.h>
#include <getopt.h>
#include <jack/jack.h>
#include <jack/ringbuffer.h>
#include <math.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "phyphox_emu.h"
#include "plant.h"

#define MAX_FAULTS 16
#define RING_FRAMES (1 << 18)
#define G_M_S2 9.81
/* a phone's accelerometer noise, g rms (a MEMS part's 150 ug/sqrt(Hz) over
 * a 400 Hz phone's 200 Hz band is 0.002 g; a phone's sample is one pushed
 * value or between two) */
#define PHONE_NOISE_G 0.003

static volatile sig_atomic_t stop;
static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

static jack_port_t *in_port;
static jack_ringbuffer_t *ring;
static atomic_ulong overruns;

static int process(jack_nframes_t n, void *arg)
{
    (void)arg;
    const float *x = jack_port_get_buffer(in_port, n);
    size_t bytes = n * sizeof *x;
    if (jack_ringbuffer_write_space(ring) < bytes)
        atomic_fetch_add(&overruns, 1);
    else
        jack_ringbuffer_write(ring, (const char *)x, bytes);
    return 0;
}

static const struct {
    const char *name;
    emu_fault f;
} fault_names[] = {
    {"none", EMU_FAULT_NONE},   {"stall", EMU_FAULT_STALL}, {"stopped", EMU_FAULT_STOPPED},
    {"gone", EMU_FAULT_GONE},   {"hang", EMU_FAULT_HANG},   {"cut", EMU_FAULT_CUT},
    {"drop", EMU_FAULT_DROP},   {"nulls", EMU_FAULT_NULLS}, {"nulltime", EMU_FAULT_NULL_TIME},
    {"huge", EMU_FAULT_HUGE},   {"ctype", EMU_FAULT_CTYPE}, {"ragged", EMU_FAULT_RAGGED},
    {"error", EMU_FAULT_ERROR},
};

typedef struct fault_at {
    double t;
    emu_fault f;
    const char *name;
} fault_at;

static int parse_fault(const char *s, fault_at *out)
{
    char *end;
    out->t = strtod(s, &end);
    if (end == s || *end != ':' || !(out->t >= 0.0))
        return -1;
    for (size_t i = 0; i < sizeof fault_names / sizeof *fault_names; i++)
        if (strcmp(end + 1, fault_names[i].name) == 0) {
            out->f = fault_names[i].f;
            out->name = fault_names[i].name;
            return 0;
        }
    return -1;
}

/* a standard normal deviate (xorshift64* and Box-Muller): deterministic */
static double uniform01(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return ((double)((*s * 0x2545f4914f6cdd1du) >> 11) + 0.5) / 9007199254740992.0;
}

static double gauss(uint64_t *s)
{
    double u = uniform01(s), v = uniform01(s);
    return sqrt(-2.0 * log(u)) * cos(2.0 * M_PI * v);
}

static void nap_ms(int ms)
{
    struct timespec ts = {0, ms * 1000000L};
    nanosleep(&ts, NULL);
}

int main(int argc, char **argv)
{
    emu_config ec;
    emu_config_default(&ec);
    const char *port_file = NULL, *source = "PortAudio:out_0";
    fault_at faults[MAX_FAULTS];
    int nf = 0, c;
    double hv = 0.0;
    static const struct option lo[] = {
        {"port-file", required_argument, 0, 'p'}, {"rate", required_argument, 0, 'r'},
        {"clock-error", required_argument, 0, 'c'}, {"rate-error", required_argument, 0, 'e'},
        {"offset", required_argument, 0, 'o'},    {"fault", required_argument, 0, 'f'},
        {"connect", required_argument, 0, 'C'},   {"hv", required_argument, 0, 'h'},
        {0, 0, 0, 0}};
    while ((c = getopt_long(argc, argv, "", lo, NULL)) != -1) {
        switch (c) {
        case 'p': port_file = optarg; break;
        case 'r': ec.rate_hz = atof(optarg); break;
        case 'c': ec.clock_error = atof(optarg); break;
        case 'e': ec.rate_error = atof(optarg); break;
        case 'o': ec.clock_offset_s = atof(optarg); break;
        case 'C': source = optarg; break;
        case 'h': hv = atof(optarg); break;
        case 'f':
            if (nf == MAX_FAULTS || parse_fault(optarg, &faults[nf]) != 0) {
                fprintf(stderr, "phyphox_phone: --fault T:NAME (%d at most), not '%s'\n",
                        MAX_FAULTS, optarg);
                return 2;
            }
            nf++;
            break;
        default: return 2;
        }
    }
    if (!port_file) {
        fprintf(stderr, "phyphox_phone: --port-file F is required\n");
        return 2;
    }
    signal(SIGTERM, on_signal);
    signal(SIGINT, on_signal);
    char err[256];
    phyphox_emu *emu = emu_start(&ec, err, sizeof err);
    if (!emu) {
        fprintf(stderr, "phyphox_phone: %s\n", err);
        return 1;
    }
    jack_status_t js;
    /* a name of its own: JACK 2 names a client's socket after the client,
     * not its server, and a test may run phones on several servers */
    char name[64];
    snprintf(name, sizeof name, "phone-%ld", (long)getpid());
    jack_client_t *jc = jack_client_open(name, JackNoStartServer, &js);
    if (!jc) {
        fprintf(stderr, "phyphox_phone: no JACK server (status 0x%x)\n", (unsigned)js);
        emu_stop(emu);
        return 77;
    }
    double rate = jack_get_sample_rate(jc);
    plant_cfg pc;
    plant_default(&pc);
    pc.rate_hz = rate;
    static plant pl;
    if (plant_init(&pl, &pc) != 0) {
        fprintf(stderr, "phyphox_phone: the plant's configuration is out of range\n");
        return 1;
    }
    uint64_t rng = 0x9e3779b97f4a7c15u;
    ring = jack_ringbuffer_create(RING_FRAMES * sizeof(float));
    in_port = jack_port_register(jc, "in", JACK_DEFAULT_AUDIO_TYPE, JackPortIsInput, 0);
    if (!ring || !in_port || jack_set_process_callback(jc, process, NULL) != 0 ||
        jack_activate(jc) != 0) {
        fprintf(stderr, "phyphox_phone: JACK client setup failed\n");
        return 1;
    }
    /* the port, written whole (a reader never sees half a number) */
    char tmp[1024];
    snprintf(tmp, sizeof tmp, "%s.tmp", port_file);
    FILE *fp = fopen(tmp, "w");
    if (!fp || fprintf(fp, "%u\n", emu_port(emu)) < 0 || fclose(fp) != 0 ||
        rename(tmp, port_file) != 0) {
        fprintf(stderr, "phyphox_phone: %s: %s\n", port_file, strerror(errno));
        return 1;
    }
    fprintf(stderr, "phyphox_phone: listening on 127.0.0.1:%u, %g Hz, clock error %g\n",
            emu_port(emu), ec.rate_hz, ec.clock_error);
    uint64_t frames = 0;
    int connected = 0, next_fault = 0;
    float buf[4096];
    while (!stop) {
        if (!connected && jack_connect(jc, source, jack_port_name(in_port)) == 0) {
            connected = 1;
            fprintf(stderr, "phyphox_phone: connected to %s\n", source);
        }
        size_t avail;
        while ((avail = jack_ringbuffer_read_space(ring) / sizeof(float)) > 0) {
            size_t k = avail < 4096 ? avail : 4096;
            jack_ringbuffer_read(ring, (char *)buf, k * sizeof(float));
            for (size_t i = 0; i < k; i++, frames++) {
                double t = (double)frames / rate;
                float sensor;
                plant_process(&pl, &buf[i], &sensor, 1);
                /* the phone flat on the dish: the dish's acceleration on z
                 * with gravity, its own sensor's noise on every axis */
                double n[3];
                for (int a = 0; a < 3; a++)
                    n[a] = PHONE_NOISE_G * gauss(&rng);
                emu_push(emu, t, G_M_S2 * (hv * pl.accel_g + n[0]), G_M_S2 * n[1],
                         G_M_S2 * (1.0 + pl.accel_g + n[2]));
            }
        }
        /* the drive's time: the plant's clock starts at its first sample */
        double t = plant_time_s(&pl);
        while (next_fault < nf && pl.started && t >= faults[next_fault].t) {
            emu_set_fault(emu, faults[next_fault].f);
            fprintf(stderr, "phyphox_phone: t = %.2f s: fault %s\n", t, faults[next_fault].name);
            next_fault++;
        }
        nap_ms(5);
    }
    jack_deactivate(jc);
    jack_client_close(jc);
    emu_stop(emu);
    jack_ringbuffer_free(ring);
    if (atomic_load(&overruns))
        fprintf(stderr, "phyphox_phone: %lu ring overruns\n", atomic_load(&overruns));
    return 0;
}
