/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The shaker program end to end, run from $SHAKER (default build/shaker):
 *  - through PortAudio into the ALSA `file` plugin (tests/shaker-asound.conf,
 *    no sound card): what the device received is 80 Hz at the requested
 *    level, ramped, of the requested length;
 *  - into a WAV file: samples equal to the core rendered in memory, and the
 *    parameters in the metadata strings. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <limits.h>
#include <unistd.h>

#include <cmocka.h>
#include <sndfile.h>

#include "shaker_analysis.h"
#include "test_util.h"
#include "shk_cmd.h"
#include "shk_core.h"

#define FS 48000.0

static char dir[] = "/tmp/droplab-shaker-e2e-XXXXXX";

static const char *shaker(void)
{
    const char *s = getenv("SHAKER");
    return s && *s ? s : "build/shaker";
}

static int run(const char *args)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "'%s' %s", shaker(), args);
    print_message("$ %s\n", cmd);
    int rc = system(cmd);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/* Reads a whole sound file as float frames; *frames and *channels set. */
static float *slurp(const char *path, sf_count_t *frames, int *channels, SF_INFO *info_out,
                    SNDFILE **keep)
{
    SF_INFO info = {0};
    SNDFILE *sf = sf_open(path, SFM_READ, &info);
    if (!sf) {
        print_error("%s: %s\n", path, sf_strerror(NULL));
        fail();
    }
    float *x = malloc((size_t)info.frames * (size_t)info.channels * sizeof *x);
    assert_non_null(x);
    assert_int_equal(sf_readf_float(sf, x, info.frames), info.frames);
    *frames = info.frames;
    *channels = info.channels;
    if (info_out)
        *info_out = info;
    if (keep)
        *keep = sf;
    else
        sf_close(sf);
    return x;
}

static void test_capture_through_portaudio(void **state)
{
    (void)state;
    char cap[512], args[1024];
    snprintf(cap, sizeof cap, "%s/capture.wav", dir);
    setenv("ALSA_CONFIG_PATH", "tests/shaker-asound.conf", 1);
    setenv("CAPTURE_FILE", cap, 1);
    const double level = 0.2, ramp = 0.5, dur = 3.0;
    snprintf(args, sizeof args,
             "--device capture --level %g --frequency 80 --duration %g --ramp %g", level, dur,
             ramp);
    assert_int_equal(run(args), 0);
    sf_count_t n;
    int ch;
    SF_INFO info;
    float *x = slurp(cap, &n, &ch, &info, NULL);
    assert_int_equal(info.samplerate, 48000);
    assert_int_equal(ch, 1);
    /* stream priming puts silence before the tone, the last buffer after */
    sf_count_t a = 0, b = n - 1;
    while (a < n && x[a] == 0.0f)
        a++;
    while (b > a && x[b] == 0.0f)
        b--;
    assert_true(a >= 1);
    sf_count_t len = b - a + 1;
    print_message("capture: %lld frames, tone %lld frames from frame %lld\n", (long long)n,
                  (long long)len, (long long)a);
    /* 3 s = 144000 frames: the first frame is sin(0) = 0 and the last at
     * level 0, so 143998 are nonzero; 4 frames of slack */
    assert_true(len >= 144000 - 4 && len <= 144000);
    const float *t = x + a - 1; /* t[i]: frame i of the tone (t[0] the zero sample) */
    /* level: a fit over the hold, whole periods */
    size_t w = 48000;
    double amp, ph0, ph1;
    assert_int_equal(fit_sine(t + 30000, w, 1, 80.0, FS, 0.0, &amp, &ph0), 0);
    assert_close_msg(amp / level, 1.0, 1e-3, "captured amplitude / requested level");
    /* frequency: phase drift over 1.375 s between two 0.5 s windows of the
     * hold (0.5 s to 2.5 s), as in the core test; float32 -> S32 is exact
     * to ~1e-9, far below 1e-6 */
    assert_int_equal(fit_sine(t + 24000, 24000, 1, 80.0, FS, 24000 / FS, &amp, &ph0), 0);
    assert_int_equal(fit_sine(t + 90000, 24000, 1, 80.0, FS, 90000 / FS, &amp, &ph1), 0);
    double rel = remainder(ph1 - ph0, 2.0 * M_PI) / (2.0 * M_PI * 80.0 * 1.375);
    print_message("captured relative frequency error %.3g\n", rel);
    assert_close_msg(rel, 0.0, 1e-6, "captured relative frequency error");
    /* ramps: amplitude of 4-period windows (2400 frames) follows the
     * linear ramp up and down; a linear ramp over a window biases the fit
     * by ~(window/ramp)^2/24 of the level, < 1e-3 here */
    for (int k = 0; k < 10; k++) {
        size_t c = 1200 + (size_t)k * 2400; /* window centres in the ramp up */
        assert_int_equal(fit_sine(t + c - 1200, 2400, 1, 80.0, FS, (double)(c - 1200) / FS,
                                  &amp, &ph0), 0);
        assert_close_msg(amp, level * (double)c / (ramp * FS), 2e-3 * level,
                         "amplitude during the ramp up");
        size_t d = 120000 + c;
        assert_int_equal(fit_sine(t + d - 1200, 2400, 1, 80.0, FS, (double)(d - 1200) / FS,
                                  &amp, &ph0), 0);
        assert_close_msg(amp, level * (1.0 - (double)c / (ramp * FS)), 2e-3 * level,
                         "amplitude during the ramp down");
    }
    /* no click: every step within the sine's slope plus the ramp step */
    double bound = 2.0 * M_PI * 80.0 / FS * level + shk_max_step(FS) + 1e-6;
    for (sf_count_t i = 1; i < n; i++)
        if (fabs((double)x[i] - (double)x[i - 1]) > bound) {
            print_error("frame %lld: step %.3g > %.3g\n", (long long)i,
                        fabs((double)x[i] - (double)x[i - 1]), bound);
            fail();
        }
    free(x);
    unlink(cap);
}

/* The console through a device: commands from a pipe while the stream
 * runs.  The null device is not paced, so the frames between two commands
 * are not fixed; 'wait' counts frames, so the tone lasts at least 2 s. */
static void test_console_through_portaudio(void **state)
{
    (void)state;
    char cap[512], args[2048];
    snprintf(cap, sizeof cap, "%s/console.wav", dir);
    setenv("ALSA_CONFIG_PATH", "tests/shaker-asound.conf", 1);
    setenv("CAPTURE_FILE", cap, 1);
    snprintf(args, sizeof args,
             "printf 'level 0.3\\nstart\\nwait 2\\nlevel 0.1\\nwait 1\\nquit\\n' | "
             "'%s' --device capture --ramp 0.25 > /dev/null",
             shaker());
    print_message("$ %s\n", args);
    int rc = system(args);
    assert_true(WIFEXITED(rc) && WEXITSTATUS(rc) == 0);
    sf_count_t n;
    int ch;
    float *x = slurp(cap, &n, &ch, NULL, NULL);
    sf_count_t a = 0, b = n - 1;
    while (a < n && x[a] == 0.0f)
        a++;
    while (b > a && x[b] == 0.0f)
        b--;
    print_message("console capture: tone of %lld frames\n", (long long)(b - a + 1));
    assert_true(b - a + 1 >= (sf_count_t)(3.25 * FS));
    /* 0.3 after the ramp up, 0.1 at the end of the second wait */
    double amp, ph;
    assert_int_equal(fit_sine(x + a + 24000, 24000, 1, 80.0, FS, 0.0, &amp, &ph), 0);
    assert_close_msg(amp, 0.3, 1e-3 * 0.3, "console: first level");
    sf_count_t e = b - (sf_count_t)(0.25 * FS) - 24000; /* before the ramp down */
    assert_int_equal(fit_sine(x + e - 12000, 12000, 1, 80.0, FS, 0.0, &amp, &ph), 0);
    assert_close_msg(amp, 0.1, 1e-3 * 0.1, "console: second level");
    free(x);
    unlink(cap);
}

static void test_wav_roundtrip(void **state)
{
    (void)state;
    char lab[512], wav[512], args[2048];
    snprintf(lab, sizeof lab, "%s/lab.ini", dir);
    snprintf(wav, sizeof wav, "%s/drive.wav", dir);
    FILE *fp = fopen(lab, "w");
    assert_non_null(fp);
    fputs("[shaker]\nlevel_at_threshold = 0.2\n", fp);
    fclose(fp);
    snprintf(args, sizeof args, "--wav %s --lab %s --gamma 1.03 --duration 2 --ramp 0.5 --strobe",
             wav, lab);
    assert_int_equal(run(args), 0);
    sf_count_t n;
    int ch;
    SF_INFO info;
    SNDFILE *sf;
    float *x = slurp(wav, &n, &ch, &info, &sf);
    assert_int_equal(n, 96000); /* 2 s to the frame, ramps included */
    assert_int_equal(ch, 2);
    assert_int_equal(info.samplerate, 48000);
    assert_int_equal(info.format & SF_FORMAT_TYPEMASK, SF_FORMAT_WAV);
    const char *comment = sf_get_string(sf, SF_STR_COMMENT);
    const char *title = sf_get_string(sf, SF_STR_TITLE);
    const char *soft = sf_get_string(sf, SF_STR_SOFTWARE);
    assert_non_null(comment);
    assert_non_null(title);
    assert_non_null(soft);
    print_message("comment: %s\n", comment);
    static const char *const want[] = {"frequency_hz=80 ", "gamma_ratio=1.03 ", "level=0.206 ",
                                       "level_at_threshold=0.2 ", "ramp_s=0.5 ",
                                       "duration_s=2.000000 ", "strobe=half ", "max_level=0.5 "};
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++)
        if (!strstr(comment, want[i])) {
            print_error("metadata comment lacks '%s'\n", want[i]);
            fail();
        }
    assert_non_null(strstr(title, "gamma/gamma_F = 1.03"));
    assert_non_null(strstr(soft, "droplab shaker"));
    sf_close(sf);
    /* the same run rendered in memory by the core */
    shk_ctl c;
    shk_dsp d;
    dl_err err;
    assert_int_equal(shk_ctl_init(&c, FS, 80.0, 0.5, 0.5, &err), DL_OK);
    assert_int_equal(shk_ctl_set_level(&c, 0.206, &err), DL_OK);
    assert_int_equal(shk_ctl_set_strobe(&c, SHK_STROBE_HALF, 0.0, 0.5, &err), DL_OK);
    shk_ctl_stop_after(&c, (uint64_t)(1.5 * FS));
    assert_int_equal(shk_ctl_start(&c, &err), DL_OK);
    shk_dsp_init(&d);
    float *ref = calloc((size_t)n * 2, sizeof *ref);
    assert_non_null(ref);
    shk_mem_sink m = {ref, (size_t)n, 0, 2};
    while (m.frames < m.cap_frames)
        shk_mem_render(&m, &c, &d, 1000);
    /* 24-bit PCM: half a step is 2^-24 ~ 6e-8 of full scale */
    double worst = 0.0;
    for (size_t i = 0; i < (size_t)n * 2; i++)
        worst = fmax(worst, fabs((double)x[i] - (double)ref[i]));
    print_message("WAV vs memory render: largest difference %.3g\n", worst);
    assert_close_msg(worst, 0.0, 1.5e-7, "WAV samples against the core's memory render");
    free(ref);
    free(x);
    unlink(wav);
    unlink(lab);
}


/* Runs a bash script with $SHAKER, $DIR and the capture device set up;
 * returns its exit status.  The scripts synchronise with the shaker by
 * FIFOs (the console prints "waiting S s" before a wait, and "signal:" on
 * stderr once it acted on a signal): no sleeps.  `read -t 120` only keeps
 * a broken build from hanging the suite. */
static int sh(const char *script)
{
    char cmd[16384], exe[PATH_MAX], conf[PATH_MAX];
    /* absolute: the scripts cd to the test directory */
    assert_non_null(realpath(shaker(), exe));
    assert_non_null(realpath("tests/shaker-asound.conf", conf));
    snprintf(cmd, sizeof cmd,
             "SHAKER='%s' DIR='%s' ALSA_CONFIG_PATH='%s' CAPTURE_FILE='%s/cap.wav' bash -c '%s'",
             exe, dir, conf, dir, script);
    print_message("$ %s\n", script);
    int rc = system(cmd);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/* What a stopped run must look like: the last frame silent on every
 * channel, no step above the sine's slope at f_hz and amplitude `amp` plus
 * the envelope bound (2e-7: 24-bit PCM rounding), and the frame count.
 * Returns the frames and (if non-NULL) the index of the last nonzero
 * drive sample and of the last one within 0.1 % of the largest. */
static sf_count_t check_silent_end(const char *path, double f_hz, double amp, sf_count_t *last_nz,
                                   sf_count_t *peak_at)
{
    sf_count_t n;
    int ch;
    SF_INFO info;
    float *x = slurp(path, &n, &ch, &info, NULL);
    assert_true(n > 0);
    double rate = info.samplerate;
    double bound = 2.0 * M_PI * f_hz / rate * amp + shk_max_step(rate) + 2e-7;
    sf_count_t lnz = 0, pk = 0;
    for (int c = 0; c < ch; c++) {
        if (x[(size_t)(n - 1) * (size_t)ch + (size_t)c] != 0.0f) {
            print_error("%s: channel %d ends on %g, not silence\n", path, c + 1,
                        (double)x[(size_t)(n - 1) * (size_t)ch + (size_t)c]);
            fail();
        }
        for (sf_count_t i = 1; i < n; i++) {
            double d = fabs((double)x[(size_t)i * (size_t)ch + (size_t)c] -
                            (double)x[(size_t)(i - 1) * (size_t)ch + (size_t)c]);
            if (d > bound) {
                print_error("%s: channel %d frame %lld: step %.3g > %.3g\n", path, c + 1,
                            (long long)i, d, bound);
                fail();
            }
        }
    }
    double top = 0.0;
    for (sf_count_t i = 0; i < n; i++)
        top = fmax(top, fabs((double)x[(size_t)i * (size_t)ch]));
    for (sf_count_t i = 0; i < n; i++) {
        if (x[(size_t)i * (size_t)ch] != 0.0f)
            lnz = i;
        /* the last frame within 0.1 % of the loudest: where the ramp down began */
        if (fabs((double)x[(size_t)i * (size_t)ch]) >= 0.999 * top)
            pk = i;
    }
    if (last_nz)
        *last_nz = lnz;
    if (peak_at)
        *peak_at = pk;
    free(x);
    return n;
}

/* S1: an estop, then quit, ramps down in the fast ramp: the device and the
 * WAV file end silent (the WAV is kept), exit 0. */
static void test_estop_then_quit(void **state)
{
    (void)state;
    char path[600];
    snprintf(path, sizeof path, "%s/cap.wav", dir);
    assert_int_equal(sh("printf \"level 0.3\\nstart\\nwait 1\\nestop\\nquit\\n\" | "
                        "\"$SHAKER\" --device capture --ramp 0.5 >/dev/null"),
                     0);
    check_silent_end(path, 80.0, 0.3, NULL, NULL);
    unlink(path);
    snprintf(path, sizeof path, "%s/estop.wav", dir);
    assert_int_equal(sh("printf \"level 0.3\\nstart\\nwait 1\\nestop\\nquit\\n\" | "
                        "\"$SHAKER\" --wav \"$DIR/estop.wav\" --ramp 0.5 >/dev/null"),
                     0);
    sf_count_t lnz, pk;
    sf_count_t n = check_silent_end(path, 80.0, 0.3, &lnz, &pk);
    /* 1 s played (0.5 s ramp, then 0.3), then the 50 ms ramp down */
    print_message("estop: %lld frames, last sound at %lld\n", (long long)n, (long long)lnz);
    assert_true(lnz >= 48000 && lnz <= 48000 + (sf_count_t)(SHK_RAMP_MIN_S * FS) + 1);
    unlink(path);
}

/* The console with a signal during a long wait: the script below runs the
 * shaker on FIFOs, plays 0.6 s, waits for "waiting 86400 s" (printed before
 * that wait begins), sends the signal(s), and exits
 * with the shaker's status.  ulimit -f bounds the file a broken build
 * would write during the wait of a day. */
#define SIGNAL_SCRIPT(OUT, OPTS, SIG1, SIG2)                                                  \
    "set -u; cd \"$DIR\"; rm -f in out err; mkfifo in out err; "                              \
    "( ulimit -f 400000; exec \"$SHAKER\" " OUT " " OPTS " <in >out 2>err ) & pid=$!; "      \
    "exec 3>in 4<out 5<err; "                                                                 \
    "printf \"level 0.3\\nstart\\nwait 0.6\\nwait 86400\\n\" >&3; "                           \
    "while read -t 120 -r l <&4; do case $l in \"waiting 86400 s\") break;; esac; done; "    \
    "kill -" SIG1 " $pid; "                                                                   \
    "if [ -n \"" SIG2 "\" ]; then "                                                           \
    "  while read -t 120 -r l <&5; do case $l in *signal:*) break;; esac; done; "             \
    "  kill -" SIG2 " $pid; fi; "                                                            \
    "cat <&5 >err.txt & cat <&4 >/dev/null & wait $pid; rc=$?; exec 3>&-; wait; "            \
    "cat err.txt >&2; rm -f in out err err.txt; exit $rc"

static void signal_case(const char *script, const char *path, double ramp_down_s)
{
    assert_int_equal(sh(script), 0);
    sf_count_t lnz, pk;
    sf_count_t n = check_silent_end(path, 80.0, 0.3, &lnz, &pk);
    print_message("%lld frames (%.3f s), last sound at frame %lld, the largest at %lld\n",
                  (long long)n, (double)n / FS, (long long)lnz, (long long)pk);
    /* ended promptly: not the day of the wait; the stream completes once
     * silent, so at most the rest of a block (WAV: 1024 frames; a device
     * buffer, which PortAudio's ALSA back-end keeps under 8192 here) and
     * the device's own trailing frames follow the last sound */
    assert_true(n < (sf_count_t)(3600 * FS));
    assert_true(n - lnz <= 8192);
    /* the ramp down took at most its allowance after the loudest sample */
    assert_true(lnz - pk <= (sf_count_t)(ramp_down_s * FS) + 600);
    unlink(path);
}

/* S5/S6: SIGTERM, SIGINT or SIGHUP during a long console wait ramps down
 * and ends there (not after the wait), the file complete and silent;
 * mid-ramp (a ramp of an hour) and through PortAudio too; a second signal
 * cuts the ramp down to the fast ramp. */
static void test_signal_during_wait(void **state)
{
    (void)state;
    char wav[600], cap[600];
    snprintf(wav, sizeof wav, "%s/sig.wav", dir);
    snprintf(cap, sizeof cap, "%s/cap.wav", dir);
    signal_case(SIGNAL_SCRIPT("--wav sig.wav", "--ramp 0.5", "TERM", ""), wav, 1.0);
    signal_case(SIGNAL_SCRIPT("--wav sig.wav", "--ramp 0.5", "INT", ""), wav, 1.0);
    signal_case(SIGNAL_SCRIPT("--wav sig.wav", "--ramp 0.5", "HUP", ""), wav, 1.0);
    /* mid-ramp: the ramp up of an hour is still running when the signal comes */
    signal_case(SIGNAL_SCRIPT("--wav sig.wav", "--ramp 3600", "TERM", ""), wav, 1.0);
    signal_case(SIGNAL_SCRIPT("--device capture", "--ramp 0.5", "TERM", ""), cap, 1.0);
    signal_case(SIGNAL_SCRIPT("--device capture", "--ramp 3600", "INT", ""), cap, 1.0);
    /* a second signal after the first was acted on: the fast ramp */
    signal_case(SIGNAL_SCRIPT("--wav sig.wav", "--ramp 0.5", "TERM", "TERM"), wav, 1.0);
    signal_case(SIGNAL_SCRIPT("--device capture", "--ramp 0.5", "INT", "INT"), cap, 1.0);
}

/* S4: the strobe channel obeys --max-level, and the WAV metadata says at
 * which level it played. */
static void test_wav_strobe_max_level(void **state)
{
    (void)state;
    char wav[600], args[1400];
    snprintf(wav, sizeof wav, "%s/strobe.wav", dir);
    snprintf(args, sizeof args,
             "--wav %s --level 0.2 --duration 1 --ramp 0.2 --strobe --max-level 0.3", wav);
    assert_int_equal(run(args), 0);
    sf_count_t n;
    int ch;
    SNDFILE *sf;
    float *x = slurp(wav, &n, &ch, NULL, &sf);
    assert_int_equal(ch, 2);
    const char *comment = sf_get_string(sf, SF_STR_COMMENT);
    assert_non_null(comment);
    print_message("comment: %s\n", comment);
    assert_non_null(strstr(comment, "strobe_level=0.3 "));
    assert_non_null(strstr(comment, "max_level=0.3 "));
    double peak = 0.0;
    for (sf_count_t i = 0; i < n; i++)
        peak = fmax(peak, fabs((double)x[(size_t)i * 2 + 1]));
    print_message("strobe peak %.9g under max level 0.3\n", peak);
    /* 24-bit PCM: libsndfile's conversion (through a 2^31 scale in float)
     * may land one step of 2^-23 = 1.2e-7 above the float sample */
    assert_true(peak <= 0.3 + 1.2e-7);
    assert_true(peak > 0.29);
    sf_close(sf);
    free(x);
    unlink(wav);
}

static int setup(void **state)
{
    (void)state;
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    return rmdir(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_capture_through_portaudio),
        cmocka_unit_test(test_console_through_portaudio),
        cmocka_unit_test(test_wav_roundtrip),
        cmocka_unit_test(test_estop_then_quit),
        cmocka_unit_test(test_wav_strobe_max_level),
        cmocka_unit_test(test_signal_during_wait),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
