/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* droplab animate --out movie.mp4: a model run filmed from above (test clips
 * for `droplab track`, and clips for slides). */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "scene_cli.h"
#include "dl_out.h"
#include "dl_params.h"
#include "dl_film.h"
#include "dl_render.h"
#include "dl_text.h"
#include "dl_video.h"

static void help(void)
{
    printf("usage: droplab animate --out FILE [--truth FILE] [--duration S] [--fps F]\n"
           "                       [--size WxH] [--gamma R] [--lab FILE] [--x0 X] [--skip S]\n"
           "                       [--noise SD] [--blur PX] [--exposure F] [--glare G]\n"
           "                       [--vignette V] [--reflection A] [--tilt DEG] [--crf Q]\n"
           "                       [--rotate DEG] [--vfr J] [--droplets N] [--seed N]\n"
           "                       [--preset P] [--solver NAME]\n\n"
           "Runs the model (the paper's numerics unless --solver) and films it from above:\n"
           "the dish, its channel and the droplet at its position along the centreline,\n"
           "encoded through FFmpeg (H.264 in MP4 by default; the container from the name).\n\n"
           "  --out FILE       the video (.mp4, .mkv, .mov, .avi)\n"
           "  --truth FILE     CSV of the true position per frame: t_s,x_mm,x_lambda,frame,\n"
           "                   x_px,y_px (the columns `droplab track` writes)\n"
           "  --duration S     seconds of film (default 5)\n"
           "  --fps F          frames per second (default 30; 240 for slow motion)\n"
           "  --size WxH       frame size, even numbers (default 1280x720)\n"
           "  --x0 X           start, wavelengths (default 0.37); --skip S: seconds of the\n"
           "                   run before filming starts (default 2: the start from rest)\n"
           "  --noise SD       sensor noise, grey levels (default 0)\n"
           "  --blur PX        optical blur sd, px (default 0)\n"
           "  --exposure F     shutter open for this fraction of a frame (motion blur;\n"
           "                   default 0.5; 0 = instantaneous)\n"
           "  --glare G        lid glare over part of the channel, 0..1 (default 0)\n"
           "  --vignette V     darkening at the corners, 0..1 (default 0)\n"
           "  --reflection A   the droplet's faint second image beside it, 0..1 (default 0)\n"
           "  --tilt DEG       camera tilt (foreshortening), up to 30 (default 0)\n"
           "  --crf Q          compression: 0 lossless .. 51 worst (default 18)\n"
           "  --preset P       H.264 encoder speed: ultrafast .. slow (default veryfast)\n"
           "  --rotate DEG     store the frames rotated with rotation metadata (0, 90,\n"
           "                   180, 270), as a phone filming upright does\n"
           "  --vfr J          variable frame rate: each frame's time jittered by up to\n"
           "                   J/2 frames (0..0.9; time base 1/90000 s)\n"
           "  --droplets N     0 (an empty dish), 1 (default) or 2\n"
           "  --seed N         noise seed (default 1)\n"
           "%s"
           "  --help           this text\n",
           cli_help_params);
}

typedef struct model_progress {
    const dl_params *p;
    cli_progress pg;
} model_progress;

static void on_event(void *user, const dl_sim *s, const dl_event *ev)
{
    model_progress *mp = user;
    if ((s->impacts & 1023) == 0)
        cli_progress_update(&mp->pg, dl_T_to_s(mp->p, dl_time_to_double(ev->state.T)));
}

static int parse_size(const char *s, int *w, int *h)
{
    char *e;
    long a = strtol(s, &e, 10);
    if (*e != 'x' && *e != 'X')
        return -1;
    long b = strtol(e + 1, &e, 10);
    if (*e || a < 16 || b < 16 || a > 8192 || b > 8192 || (a & 1) || (b & 1))
        return -1;
    *w = (int)a;
    *h = (int)b;
    return 0;
}

/* The options (help() lists them). */
typedef struct anim_opts {
    const char *out, *truth, *gamma, *lab, *solver_name, *preset;
    double duration, fps, x0, skip, exposure, vfr;
    long crf, rotate, droplets, seed;
    dl_render_opts ro;
} anim_opts;

/* Returns -1 to go on, else the exit status (0 after --help). */
static int parse_opts(int argc, char **argv, anim_opts *a)
{
    static const struct option opts[] = {
        {"out", required_argument, 0, 'o'},        {"truth", required_argument, 0, 'T'},
        {"duration", required_argument, 0, 'd'},   {"fps", required_argument, 0, 'f'},
        {"size", required_argument, 0, 'S'},       {"gamma", required_argument, 0, 'g'},
        {"lab", required_argument, 0, 'l'},        {"x0", required_argument, 0, 'x'},
        {"skip", required_argument, 0, 'k'},       {"noise", required_argument, 0, 'n'},
        {"blur", required_argument, 0, 'b'},       {"exposure", required_argument, 0, 'e'},
        {"glare", required_argument, 0, 'G'},      {"vignette", required_argument, 0, 'V'},
        {"reflection", required_argument, 0, 'R'}, {"tilt", required_argument, 0, 't'},
        {"crf", required_argument, 0, 'q'},        {"rotate", required_argument, 0, 'r'},
        {"vfr", required_argument, 0, 'j'},        {"droplets", required_argument, 0, 'D'},
        {"seed", required_argument, 0, 's'},       {"solver", required_argument, 0, 'v'},
        {"preset", required_argument, 0, 'P'},
        {"help", no_argument, 0, 'h'},             {0, 0, 0, 0}};
    *a = (anim_opts){.duration = 5, .fps = 30, .x0 = 0.37, .skip = 2, .exposure = 0.5,
                     .crf = 18, .droplets = 1, .seed = 1};
    dl_render_opts_default(&a->ro);
    int c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        int bad = 0;
        switch (c) {
        case 'o': a->out = optarg; break;
        case 'T': a->truth = optarg; break;
        case 'd': bad = cli_double("animate", "--duration", optarg, 0.01, 3600, &a->duration); break;
        case 'f': bad = cli_double("animate", "--fps", optarg, 1, 1000, &a->fps); break;
        case 'S':
            if (parse_size(optarg, &a->ro.width, &a->ro.height)) {
                cli_error("animate", "--size: '%s' is not WxH with even numbers from 16 to 8192", optarg);
                return 2;
            }
            break;
        case 'g': a->gamma = optarg; break;
        case 'l': a->lab = optarg; break;
        case 'x': bad = cli_double("animate", "--x0", optarg, -1e6, 1e6, &a->x0); break;
        case 'k': bad = cli_double("animate", "--skip", optarg, 0, 3600, &a->skip); break;
        case 'n': bad = cli_double("animate", "--noise", optarg, 0, 100, &a->ro.noise_sd); break;
        case 'b': bad = cli_double("animate", "--blur", optarg, 0, 20, &a->ro.blur_px); break;
        case 'e': bad = cli_double("animate", "--exposure", optarg, 0, 1, &a->exposure); break;
        case 'G': bad = cli_double("animate", "--glare", optarg, 0, 1, &a->ro.glare); break;
        case 'V': bad = cli_double("animate", "--vignette", optarg, 0, 1, &a->ro.vignette); break;
        case 'R': bad = cli_double("animate", "--reflection", optarg, 0, 1, &a->ro.reflection); break;
        case 't': bad = cli_double("animate", "--tilt", optarg, -30, 30, &a->ro.tilt_deg); break;
        case 'q': bad = cli_long("animate", "--crf", optarg, 0, 51, &a->crf); break;
        case 'r':
            bad = cli_long("animate", "--rotate", optarg, 0, 270, &a->rotate);
            if (!bad && a->rotate % 90) {
                cli_error("animate", "--rotate %ld: 0, 90, 180 or 270", a->rotate);
                return 2;
            }
            break;
        case 'j': bad = cli_double("animate", "--vfr", optarg, 0, 0.9, &a->vfr); break;
        case 'D': bad = cli_long("animate", "--droplets", optarg, 0, 2, &a->droplets); break;
        case 's': bad = cli_long("animate", "--seed", optarg, 0, 1L << 30, &a->seed); break;
        case 'v': a->solver_name = optarg; break;
        case 'P':
            if (strcmp(optarg, "ultrafast") && strcmp(optarg, "superfast") && strcmp(optarg, "veryfast") &&
                strcmp(optarg, "faster") && strcmp(optarg, "fast") && strcmp(optarg, "medium") &&
                strcmp(optarg, "slow")) {
                cli_error("animate", "--preset: '%s' (allowed ultrafast, superfast, veryfast, faster, "
                          "fast, medium, slow)", optarg);
                return 2;
            }
            a->preset = optarg;
            break;
        case 'h': help(); return 0;
        default: return cli_usage_error(argv[0]);
        }
        if (bad)
            return 2;
    }
    if (optind != argc) {
        cli_error("animate", "unexpected '%s'", argv[optind]);
        return 2;
    }
    if (!a->out) {
        cli_error("animate", "--out FILE is required (the video)");
        return 2;
    }
    return -1;
}

/* The encoder's settings: an exact time base 1/fps for a whole, fixed
 * rate, else 1/90000 s (a variable or fractional rate). */
static void writer_opts(dl_video_write_opts *wo, const dl_render_opts *ro, const anim_opts *a)
{
    dl_video_write_opts_default(wo);
    wo->width = ro->width;
    wo->height = ro->height;
    wo->fps = a->fps;
    wo->crf = (int)a->crf;
    wo->rotation_deg = (int)a->rotate;
    wo->preset = a->preset;
    if (a->vfr == 0 && fabs(a->fps - round(a->fps)) < 1e-9) {
        wo->tb_num = 1;
        wo->tb_den = (int)lround(a->fps);
    } else {
        wo->tb_num = 1;
        wo->tb_den = 90000;
    }
}

/* The --truth file's header: the command, every parameter, the scale. */
static void truth_header(FILE *fp, const anim_opts *a, const dl_render_opts *ro,
                         const char *solver, const dl_params *p, double px_per_mm)
{
    char what[1400];
    snprintf(what, sizeof what,
             "animate --duration %g --fps %g --size %dx%d --x0 %g --skip %g --noise %g --blur "
             "%g --exposure %g --glare %g --vignette %g --reflection %g --tilt %g --crf %ld "
             "--rotate %ld --vfr %g --droplets %ld --seed %ld --solver %s",
             a->duration, a->fps, ro->width, ro->height, a->x0, a->skip, ro->noise_sd,
             ro->blur_px, a->exposure, ro->glare, ro->vignette, ro->reflection, ro->tilt_deg,
             a->crf, a->rotate, a->vfr, a->droplets, a->seed, solver);
    dl_write_header(fp, what, p);
    fprintf(fp, "# true droplet centre per frame (mid-exposure centroid); %.6g px per mm; "
                "time 0 = %g s into the run\n",
            px_per_mm, a->skip);
    fprintf(fp, "t_s,x_mm,x_lambda,frame,x_px,y_px\n");
}

static int run(int argc, char **argv)
{
    anim_opts ao;
    int prc = parse_opts(argc, argv, &ao);
    if (prc >= 0)
        return prc;
    const char *out = ao.out, *truth = ao.truth, *gamma = ao.gamma, *lab = ao.lab;
    const char *solver_name = ao.solver_name;
    const double duration = ao.duration, fps = ao.fps, x0 = ao.x0, skip = ao.skip;
    const double exposure = ao.exposure, vfr = ao.vfr;
    const long crf = ao.crf, droplets = ao.droplets, seed = ao.seed;
    dl_render_opts ro = ao.ro;
    /* the one-trajectory model of simulate: defaults < --lab < --gamma, --solver */
    const cli_physics ph = {.lab = lab, .gamma = gamma, .solver = solver_name};
    dl_scene sc;
    dl_model m;
    const dl_solver *solver;
    int mrc = cli_model("animate", &ph, &sc, &m, &solver);
    if (mrc)
        return mrc;
    const dl_params p = m.params;
    dl_err err;
    ro.channel_radius_mm = p.channel_radius_mm;
    ro.channel_width_mm = p.channel_width_mm;
    ro.dish_diameter_mm = p.dish_diameter_mm;
    ro.shelf_width_mm = p.shelf_width_mm;
    ro.droplet_radius_mm = p.radius_mm;
    ro.droplets = (int)droplets;
    ro.seed = (unsigned long)seed;

    dl_film film;
    model_progress mp = {&p, {0}};
    double t_end = skip + duration + 2.0 / fps;
    cli_progress_start(&mp.pg, "animate: model", t_end);
    dl_status st = dl_film_run(&film, &m, solver, x0, t_end, on_event, &mp, &err);
    cli_progress_end(&mp.pg);
    if (st != DL_OK) {
        cli_error("animate", "%s", err.msg);
        return 1;
    }
    cli_progress pg;

    dl_render rd;
    if (dl_render_init(&rd, &ro, &err) != DL_OK) {
        dl_film_free(&film);
        cli_error("animate", "%s", err.msg);
        return 1;
    }
    dl_video_write_opts wo;
    writer_opts(&wo, &ro, &ao);
    dl_video_writer *w = NULL;
    dl_out tf = {0};
    unsigned char *gray = malloc((size_t)ro.width * (size_t)ro.height);
    int rc = 1;
    if (!gray) {
        cli_error("animate", "out of memory");
        goto out;
    }
    if (dl_video_create(&w, out, &wo, &err) != DL_OK) {
        cli_error("animate", "--out %s", err.msg);
        goto out;
    }
    if (truth) {
        if (dl_out_open(&tf, truth, &err) != DL_OK) {
            cli_error("animate", "--truth %s", err.msg);
            goto out;
        }
        truth_header(tf.fp, &ao, &ro, solver->name, &p, rd.k);
    }
    long nframes = (long)floor(duration * fps + 1e-9);
    unsigned long long js = 0x2545F4914F6CDD1Dull ^ (unsigned long long)seed;
    cli_progress_start(&pg, "animate: frames", (double)nframes);
    for (long k = 0; k < nframes; k++) {
        const int64_t pts = dl_film_frame_pts(k, fps, vfr, &js, wo.tb_num, wo.tb_den);
        double t = (double)pts * wo.tb_num / wo.tb_den; /* the time the container will say */
        double sub[DL_FILM_SUBFRAMES];
        int ns = dl_film_exposure(&film, skip + t, exposure, fps, p.wavelength_mm, sub);
        double xp, yp;
        dl_render_frame(&rd, sub, ns, gray, &xp, &yp);
        if (dl_video_write(w, gray, (size_t)ro.width, DL_PIX_GRAY, pts, &err) != DL_OK) {
            cli_error("animate", "%s", err.msg);
            goto out;
        }
        if (tf.fp) {
            double xm = dl_film_at(&film, skip + t) * p.wavelength_mm;
            char a[32], b[32], d[32], e[32], f[32];
            fprintf(tf.fp, "%s,%s,%s,%ld,%s,%s\n", dl_format_double(a, sizeof a, t),
                    dl_format_double(b, sizeof b, xm), dl_format_double(d, sizeof d, xm / p.wavelength_mm), k,
                    droplets ? dl_format_double(e, sizeof e, round(xp * 1e4) / 1e4) : "",
                    droplets ? dl_format_double(f, sizeof f, round(yp * 1e4) / 1e4) : "");
        }
        cli_progress_update(&pg, (double)k);
    }
    cli_progress_end(&pg);
    const char *codec = dl_video_writer_codec(w);
    char codec_name[32];
    snprintf(codec_name, sizeof codec_name, "%s", codec);
    st = dl_video_finish(w, &err);
    w = NULL;
    if (st != DL_OK) {
        cli_error("animate", "%s", err.msg);
        goto out;
    }
    if (tf.fp && dl_out_commit(&tf, &err) != DL_OK) {
        cli_error("animate", "--truth %s", err.msg);
        goto out;
    }
    printf("droplab animate: %s: %ld frames %dx%d at %g frames/s (%s, crf %ld%s), gamma/gamma_F = "
           "%.4g, %.4f px/mm\n",
           out, nframes, ro.width, ro.height, fps, codec_name, crf, vfr > 0 ? ", variable rate" : "",
           p.gamma_ratio, rd.k);
    rc = 0;
out:
    dl_video_abort(w);
    if (rc)
        dl_out_abort(&tf);
    dl_render_free(&rd);
    free(gray);
    dl_film_free(&film);
    return rc;
}

const cli_command cmd_animate = {"animate", "film a model run from above (a test video)", run};
