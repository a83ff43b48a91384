/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* bench --suite track: droplab track on a 60 s 1080p 30 fps film made by
 * droplab animate (target: under 60 s on the 2-core machine), and its peak
 * memory against a film a quarter as long (flat in the clip's length). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bench.h"
#include "dl_json.h"
#include "commands.h"
#include "dl_track.h"

static int make_clip(const char *path, const char *size, double secs)
{
    char dur[32];
    snprintf(dur, sizeof dur, "%g", secs);
    /* a phone's look: noise, a little blur, H.264 at crf 23 (about 6 Mbit/s
     * at 1080p), the encoder's default speed */
    const char *args[] = {"animate", "--out", path, "--size", size, "--duration", dur,
                          "--noise", "3", "--blur", "1", "--crf", "23", NULL};
    char *argv[sizeof args / sizeof args[0]];
    for (size_t i = 0; i < sizeof args / sizeof args[0]; i++)
        argv[i] = (char *)(uintptr_t)args[i]; /* getopt's prototype; nothing writes them */
    int argc = (int)(sizeof argv / sizeof argv[0]) - 1;
    /* animate's summary line would break --json: stdout to stderr meanwhile */
    fflush(stdout);
    int saved = dup(1);
    dup2(2, 1);
    int rc = cmd_animate.run(argc, argv);
    fflush(stdout);
    if (saved >= 0) {
        dup2(saved, 1);
        close(saved);
    }
    return rc;
}

typedef struct result {
    double wall_s, cpu_s;
    long maxrss_kb;
    size_t frames, ok;
    int status;
} result;

/* Tracks in a child process, so that its peak memory is its own. */
static int track_child(const char *path, result *r)
{
    int fd[2];
    if (pipe(fd) != 0)
        return -1;
    double t0 = bench_now_s();
    pid_t pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0) {
        close(fd[0]);
        dl_track_opts o;
        dl_track_opts_default(&o);
        dl_track_result tr;
        dl_err err;
        result cr = {0};
        cr.status = dl_track_run(path, &o, &tr, &err) == DL_OK ? 0 : 1;
        if (cr.status == 0) {
            cr.frames = tr.n;
            cr.ok = tr.count[DL_FRAME_OK];
            dl_track_free(&tr);
        } else
            fprintf(stderr, "bench track: %s\n", err.msg);
        ssize_t w = write(fd[1], &cr, sizeof cr);
        _exit(w == (ssize_t)sizeof cr ? 0 : 1);
    }
    close(fd[1]);
    ssize_t got = read(fd[0], r, sizeof *r);
    close(fd[0]);
    int ws;
    struct rusage ru;
    if (wait4(pid, &ws, 0, &ru) < 0 || got != (ssize_t)sizeof *r)
        return -1;
    r->wall_s = bench_now_s() - t0;
    r->cpu_s = (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
               (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
    r->maxrss_kb = ru.ru_maxrss;
    return r->status;
}

static int run(const bench_opts *o)
{
    const char *size = o->quick ? "1280x720" : "1920x1080";
    double secs = o->quick ? 8 : 60;
    char dir[] = "/tmp/droplab-bench-XXXXXX";
    if (!mkdtemp(dir)) {
        perror("bench track: mkdtemp");
        return 1;
    }
    char longp[64], shortp[64];
    snprintf(longp, sizeof longp, "%s/long.mp4", dir);
    snprintf(shortp, sizeof shortp, "%s/short.mp4", dir);
    fprintf(stderr, "bench track: making the %g s and %g s films (%s, 30 fps)...\n", secs,
            secs / 4, size);
    int rc = 1;
    result rl, rs;
    if (make_clip(longp, size, secs) || make_clip(shortp, size, secs / 4))
        goto out;
    if (track_child(longp, &rl) || track_child(shortp, &rs)) {
        fprintf(stderr, "bench track: tracking failed\n");
        goto out;
    }
    if (o->json) {
        dl_json j;
        dl_json_begin(&j, stdout);
        dl_json_str(&j, "suite", "track");
        dl_json_str(&j, "size", size);
        dl_json_num(&j, "seconds", secs);
        dl_json_int(&j, "frames", (long)rl.frames);
        dl_json_int(&j, "ok", (long)rl.ok);
        dl_json_num(&j, "wall_s", rl.wall_s);
        dl_json_num(&j, "cpu_s", rl.cpu_s);
        dl_json_num(&j, "maxrss_mb", rl.maxrss_kb / 1024.0);
        dl_json_num(&j, "short_seconds", secs / 4);
        dl_json_num(&j, "short_wall_s", rs.wall_s);
        dl_json_num(&j, "short_maxrss_mb", rs.maxrss_kb / 1024.0);
        dl_json_end(&j);
    } else {
        printf("track: droplab track on a film of droplab animate (%s, 30 fps, noise 3, blur 1, "
               "H.264 crf 23)\n",
               size);
        printf("  %-8s %8s %8s %10s %10s %12s\n", "film", "frames", "ok", "wall (s)", "CPU (s)",
               "peak RSS (MB)");
        printf("  %-8s %8zu %8zu %10.2f %10.2f %12.1f\n", "long", rl.frames, rl.ok, rl.wall_s,
               rl.cpu_s, rl.maxrss_kb / 1024.0);
        printf("  %-8s %8zu %8zu %10.2f %10.2f %12.1f\n", "quarter", rs.frames, rs.ok, rs.wall_s,
               rs.cpu_s, rs.maxrss_kb / 1024.0);
        printf("  %.3g x real time (target for 60 s at 1080p: under 60 s); memory long / "
               "quarter = %.2f\n",
               rl.wall_s / secs, (double)rl.maxrss_kb / (double)rs.maxrss_kb);
    }
    rc = 0;
out:
    unlink(longp);
    unlink(shortp);
    rmdir(dir);
    return rc;
}

const bench_suite bench_track = {"track", "droplab track on a 60 s 1080p film (speed, memory)", run};
