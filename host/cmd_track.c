/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* droplab track VIDEO|DIR: the droplet found in every frame of a video (or
 * a folder of numbered images) and written as a track that `observe` and
 * `compare` read unchanged. */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "dl_out.h"
#include "dl_params.h"
#include "dl_track.h"

static void help(void)
{
    printf("usage: droplab track VIDEO|DIR --out FILE [--lab FILE] [--bath annulus|disk]\n"
           "                     [--centre X,Y --radius PX] [--fps F] [--ring-png FILE]\n"
           "                     [--preview FILE.mp4] [--disk-diameter MM] [--threshold K]\n"
           "                     [--droplet-px D]\n\n"
           "Finds the droplet in every frame of a video (any container and codec FFmpeg\n"
           "reads: MP4, MOV, MKV, H.264, HEVC, MJPEG...; time stamps and rotation from the\n"
           "container) or of a folder of numbered images (NAME<number>.jpg/.png: the number\n"
           "is the frame number, gaps allowed, time = number / --fps).  The background is\n"
           "the temporal median of frames spread over the clip; the droplet is what differs\n"
           "from it inside the channel (or the bath), its sub-pixel centroid.  Every frame\n"
           "gets a row and a status: ok, unsure (a position, with the reason in the note),\n"
           "lost, glare or ambiguous (no position: never guessed).\n\n"
           "Output: CSV after '#' lines (parameters, what was found): t_s,x_mm,x_lambda\n"
           "(along the channel centreline, as `droplab observe` writes), frame, x_px, y_px\n"
           "(origin top left, pixel centres at integers), status, candidates, contrast\n"
           "(peak over noise sd), note.  A disk bath: t_s,x_mm,y_mm (about the centre,\n"
           "y up; empty without --disk-diameter),...\n\n"
           "  --out FILE        the track CSV (required; '-' = standard output)\n"
           "  --lab FILE        lab file: channel radius and width, wavelength, droplet radius\n"
           "  --bath K          annulus (default: the channel is found as two concentric\n"
           "                    circles in the lab file's width ratio) or disk (a round bath:\n"
           "                    its rim is the strongest circle; plain x, y)\n"
           "  --centre X,Y      the bath's centre in pixels (with --radius: no search)\n"
           "  --radius PX       annulus: the centreline radius in pixels; disk: the bath's\n"
           "  --fps F           frame rate of an image folder (required there)\n"
           "  --disk-diameter MM  disk: the bath's diameter, for positions in mm\n"
           "  --ring-png FILE   the first frame with the ring and a 10 mm scale drawn\n"
           "  --preview FILE    the clip again with the track drawn on it (.mp4, .mkv, .avi)\n"
           "  --threshold K     detection threshold in noise sd (default 6; 3 to 50)\n"
           "  --droplet-px D    the droplet's apparent diameter in pixels (default: the lab\n"
           "                    file's droplet radius times the scale; none without a scale):\n"
           "                    among blobs of similar contrast, the one of this size is taken\n"
           "                    (status unsure, note size)\n"
           "  --help            this text\n");
}

static void progress(void *user, long done, long total)
{
    cli_progress *pg = user;
    if (total > 0)
        cli_progress_update(pg, (double)done / (double)total);
}

/* What the command line asked for. */
typedef struct track_args {
    dl_track_opts o;
    const char *out, *lab, *png, *preview, *path;
} track_args;

/* The options into a: 0 to go on, 1 after --help, 2 on a bad option (said). */
static int parse_args(int argc, char **argv, track_args *a)
{
    static const struct option opts[] = {
        {"out", required_argument, 0, 'o'},       {"lab", required_argument, 0, 'l'},
        {"bath", required_argument, 0, 'b'},      {"centre", required_argument, 0, 'c'},
        {"center", required_argument, 0, 'c'},    {"radius", required_argument, 0, 'r'},
        {"fps", required_argument, 0, 'f'},       {"ring-png", required_argument, 0, 'p'},
        {"preview", required_argument, 0, 'v'},   {"disk-diameter", required_argument, 0, 'd'},
        {"threshold", required_argument, 0, 't'}, {"droplet-px", required_argument, 0, 'D'},
        {"help", no_argument, 0, 'h'},
        {0, 0, 0, 0}};
    memset(a, 0, sizeof *a);
    dl_track_opts *o = &a->o;
    dl_track_opts_default(o);
    int have_centre = 0, have_radius = 0;
    int c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'o': a->out = optarg; break;
        case 'l': a->lab = optarg; break;
        case 'b':
            if (strcmp(optarg, "annulus") == 0)
                o->bath = DL_BATH_ANNULUS;
            else if (strcmp(optarg, "disk") == 0)
                o->bath = DL_BATH_DISK;
            else {
                cli_error("track", "--bath: '%s' (allowed annulus, disk)", optarg);
                return 2;
            }
            break;
        case 'c':
            if (cli_centre("track", optarg, &o->cx, &o->cy))
                return 2;
            have_centre = 1;
            break;
        case 'r':
            if (cli_double("track", "--radius", optarg, 2, 1e5, &o->radius_px))
                return 2;
            have_radius = 1;
            break;
        case 'f':
            if (cli_double("track", "--fps", optarg, 1e-3, 1e6, &o->fps))
                return 2;
            break;
        case 'p': a->png = optarg; break;
        case 'v': a->preview = optarg; break;
        case 'd':
            if (cli_double("track", "--disk-diameter", optarg, 1, 1e4, &o->disk_diameter_mm))
                return 2;
            break;
        case 't':
            if (cli_double("track", "--threshold", optarg, 3, 50, &o->threshold_sigma))
                return 2;
            break;
        case 'D':
            if (cli_double("track", "--droplet-px", optarg, 1, 500, &o->droplet_px))
                return 2;
            break;
        case 'h': help(); return 1;
        default: return cli_usage_error(argv[0]);
        }
    }
    if (optind + 1 != argc) {
        cli_error("track", optind >= argc ? "VIDEO (a video file or a folder of images) is required"
                                          : "one VIDEO only (unexpected '%s')",
                  optind < argc ? argv[optind + 1] : "");
        return 2;
    }
    if (!a->out) {
        cli_error("track", "--out FILE is required (the track CSV; '-' for standard output)");
        return 2;
    }
    if (have_centre != have_radius) {
        cli_error("track", "--centre and --radius go together (the ring given, or found)");
        return 2;
    }
    o->have_ring = have_centre;
    a->path = argv[optind];
    return 0;
}

/* What was found of the bath, and how well the circles fit, as said in the
 * CSV's header and the summary. */
static void describe_bath(const dl_track_geometry *g, const dl_params *p, char *found,
                          size_t nfound, char *fitinfo, size_t nfit)
{
    if (g->bath == DL_BATH_DISK)
        snprintf(found, nfound,
                 "bath (disk) %s: centre (%.2f, %.2f) px, radius %.2f px%s; %s", g->fitted ? "fitted" : "given",
                 g->cx, g->cy, g->r_out, g->fitted ? "" : "", g->px_per_mm > 0 ? "scale from --disk-diameter" : "no scale: positions in pixels only");
    else
        snprintf(found, nfound,
                 "channel %s: centre (%.2f, %.2f) px, edges %.2f and %.2f px, centreline %.2f px "
                 "= R_c %g mm: %.4f px/mm",
                 g->fitted ? "fitted" : "given", g->cx, g->cy, g->r_in, g->r_out, g->r_centre,
                 p->channel_radius_mm, g->px_per_mm);
    fitinfo[0] = '\0';
    if (g->fitted)
        snprintf(fitinfo, nfit, " (circle fit rms %.3f px over %zu edge pixels)", g->fit_rms_px,
                 g->fit_points);
}

/* The track CSV (atomically, with its '#' header), the ring PNG and the
 * preview; then the summary.  0 or 1 (said). */
static int write_outputs(const track_args *a, const dl_params *p, const dl_track_result *r)
{
    const dl_track_geometry *g = &r->geo;
    char found[600], fitinfo[160];
    describe_bath(g, p, found, sizeof found, fitinfo, sizeof fitinfo);
    dl_err err;
    dl_out f;
    if (dl_out_open(&f, a->out, &err) != DL_OK) {
        cli_error("track", "--out %s", err.msg);
        return 1;
    }
    char what[1400];
    snprintf(what, sizeof what, "track %s", a->path);
    dl_write_header(f.fp, what, p);
    fprintf(f.fp, "# source: %s\n", r->source);
    fprintf(f.fp, "# %s%s\n", found, fitinfo);
    fprintf(f.fp, "# background: median of %zu frames; noise sd %.3g grey levels; threshold %.3g"
                  "; %.3g %% of the mask saturated (glare)\n",
            r->background_used, r->noise_sigma, r->threshold, 100 * r->glare_fraction);
    fprintf(f.fp, "# frames: %zu: %zu ok, %zu unsure, %zu lost, %zu glare, %zu ambiguous\n", r->n,
            r->count[DL_FRAME_OK], r->count[DL_FRAME_UNSURE], r->count[DL_FRAME_LOST],
            r->count[DL_FRAME_GLARE], r->count[DL_FRAME_AMBIGUOUS]);
    if (g->bath == DL_BATH_ANNULUS)
        fprintf(f.fp, "# x is along the channel centreline: R_c * angle, counter-clockwise on "
                      "screen from the +x axis\n");
    dl_track_write_csv(f.fp, r);
    if (a->png && dl_track_ring_png(r, a->png, &err) != DL_OK) {
        dl_out_abort(&f);
        cli_error("track", "--ring-png %s", err.msg);
        return 1;
    }
    if (a->preview && dl_track_preview(a->path, a->o.fps, r, a->preview, &err) != DL_OK) {
        dl_out_abort(&f);
        cli_error("track", "--preview %s", err.msg);
        return 1;
    }
    if (dl_out_commit(&f, &err) != DL_OK) {
        cli_error("track", "%s", err.msg);
        return 1;
    }
    FILE *sum = f.is_stdout ? stderr : stdout;
    fprintf(sum, "droplab track: %s\n  %s%s\n  %zu frames: %zu ok, %zu unsure, %zu lost, %zu "
                 "glare, %zu ambiguous\n",
            r->source, found, fitinfo, r->n, r->count[DL_FRAME_OK], r->count[DL_FRAME_UNSURE],
            r->count[DL_FRAME_LOST], r->count[DL_FRAME_GLARE], r->count[DL_FRAME_AMBIGUOUS]);
    return 0;
}

static int run(int argc, char **argv)
{
    track_args a;
    int rc = parse_args(argc, argv, &a);
    if (rc)
        return rc == 1 ? 0 : rc;
    dl_track_opts *o = &a.o;
    dl_params p;
    if (cli_params("track", a.lab, NULL, &p))
        return 1;
    o->channel_radius_mm = p.channel_radius_mm;
    o->channel_width_mm = p.channel_width_mm;
    o->wavelength_mm = p.wavelength_mm;
    o->droplet_radius_mm = p.radius_mm;
    if (o->have_ring && o->bath == DL_BATH_ANNULUS &&
        o->radius_px * (1 - o->channel_width_mm / (2 * o->channel_radius_mm)) < 2) {
        cli_error("track", "--radius %g px: the channel's inner edge would be under 2 px",
                  o->radius_px);
        return 2;
    }
    cli_progress pg;
    cli_progress_start(&pg, "track", 1.0);
    o->progress = progress;
    o->progress_user = &pg;
    dl_track_result r;
    dl_err err;
    dl_status st = dl_track_run(a.path, o, &r, &err);
    cli_progress_end(&pg);
    if (st != DL_OK) {
        cli_error("track", "%s", err.msg);
        return 1;
    }
    rc = write_outputs(&a, &p, &r);
    dl_track_free(&r);
    return rc;
}

const cli_command cmd_track = {"track", "find the droplet in a video or image folder (a track)", run};
