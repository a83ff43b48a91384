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

static int run(int argc, char **argv)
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
    dl_track_opts o;
    dl_track_opts_default(&o);
    const char *out = NULL, *lab = NULL, *png = NULL, *preview = NULL;
    int have_centre = 0, have_radius = 0;
    int c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'o': out = optarg; break;
        case 'l': lab = optarg; break;
        case 'b':
            if (strcmp(optarg, "annulus") == 0)
                o.bath = DL_BATH_ANNULUS;
            else if (strcmp(optarg, "disk") == 0)
                o.bath = DL_BATH_DISK;
            else {
                cli_error("track", "--bath: '%s' (allowed annulus, disk)", optarg);
                return 2;
            }
            break;
        case 'c':
            if (cli_centre("track", optarg, &o.cx, &o.cy))
                return 2;
            have_centre = 1;
            break;
        case 'r':
            if (cli_double("track", "--radius", optarg, 2, 1e5, &o.radius_px))
                return 2;
            have_radius = 1;
            break;
        case 'f':
            if (cli_double("track", "--fps", optarg, 1e-3, 1e6, &o.fps))
                return 2;
            break;
        case 'p': png = optarg; break;
        case 'v': preview = optarg; break;
        case 'd':
            if (cli_double("track", "--disk-diameter", optarg, 1, 1e4, &o.disk_diameter_mm))
                return 2;
            break;
        case 't':
            if (cli_double("track", "--threshold", optarg, 3, 50, &o.threshold_sigma))
                return 2;
            break;
        case 'D':
            if (cli_double("track", "--droplet-px", optarg, 1, 500, &o.droplet_px))
                return 2;
            break;
        case 'h': help(); return 0;
        default: return cli_usage_error(argv[0]);
        }
    }
    if (optind + 1 != argc) {
        cli_error("track", optind >= argc ? "VIDEO (a video file or a folder of images) is required"
                                          : "one VIDEO only (unexpected '%s')",
                  optind < argc ? argv[optind + 1] : "");
        return 2;
    }
    if (!out) {
        cli_error("track", "--out FILE is required (the track CSV; '-' for standard output)");
        return 2;
    }
    if (have_centre != have_radius) {
        cli_error("track", "--centre and --radius go together (the ring given, or found)");
        return 2;
    }
    o.have_ring = have_centre;
    const char *path = argv[optind];
    dl_params p;
    if (cli_params("track", lab, NULL, &p))
        return 1;
    o.channel_radius_mm = p.channel_radius_mm;
    o.channel_width_mm = p.channel_width_mm;
    o.wavelength_mm = p.wavelength_mm;
    o.droplet_radius_mm = p.radius_mm;
    if (o.have_ring && o.bath == DL_BATH_ANNULUS &&
        o.radius_px * (1 - o.channel_width_mm / (2 * o.channel_radius_mm)) < 2) {
        cli_error("track", "--radius %g px: the channel's inner edge would be under 2 px", o.radius_px);
        return 2;
    }
    cli_progress pg;
    cli_progress_start(&pg, "track", 1.0);
    o.progress = progress;
    o.progress_user = &pg;
    dl_track_result r;
    dl_err err;
    dl_status st = dl_track_run(path, &o, &r, &err);
    cli_progress_end(&pg);
    if (st != DL_OK) {
        cli_error("track", "%s", err.msg);
        return 1;
    }
    const dl_track_geometry *g = &r.geo;
    char found[600];
    if (g->bath == DL_BATH_DISK)
        snprintf(found, sizeof found,
                 "bath (disk) %s: centre (%.2f, %.2f) px, radius %.2f px%s; %s", g->fitted ? "fitted" : "given",
                 g->cx, g->cy, g->r_out, g->fitted ? "" : "", g->px_per_mm > 0 ? "scale from --disk-diameter" : "no scale: positions in pixels only");
    else
        snprintf(found, sizeof found,
                 "channel %s: centre (%.2f, %.2f) px, edges %.2f and %.2f px, centreline %.2f px "
                 "= R_c %g mm: %.4f px/mm",
                 g->fitted ? "fitted" : "given", g->cx, g->cy, g->r_in, g->r_out, g->r_centre,
                 p.channel_radius_mm, g->px_per_mm);
    char fitinfo[160] = "";
    if (g->fitted)
        snprintf(fitinfo, sizeof fitinfo, " (circle fit rms %.3f px over %zu edge pixels)",
                 g->fit_rms_px, g->fit_points);
    int rc = 0;
    dl_out f;
    if (dl_out_open(&f, out, &err) != DL_OK) {
        cli_error("track", "--out %s", err.msg);
        dl_track_free(&r);
        return 1;
    }
    char what[1400];
    snprintf(what, sizeof what, "track %s", path);
    dl_write_header(f.fp, what, &p);
    fprintf(f.fp, "# source: %s\n", r.source);
    fprintf(f.fp, "# %s%s\n", found, fitinfo);
    fprintf(f.fp, "# background: median of %zu frames; noise sd %.3g grey levels; threshold %.3g"
                  "; %.3g %% of the mask saturated (glare)\n",
            r.background_used, r.noise_sigma, r.threshold, 100 * r.glare_fraction);
    fprintf(f.fp, "# frames: %zu: %zu ok, %zu unsure, %zu lost, %zu glare, %zu ambiguous\n", r.n,
            r.count[DL_FRAME_OK], r.count[DL_FRAME_UNSURE], r.count[DL_FRAME_LOST],
            r.count[DL_FRAME_GLARE], r.count[DL_FRAME_AMBIGUOUS]);
    if (g->bath == DL_BATH_ANNULUS)
        fprintf(f.fp, "# x is along the channel centreline: R_c * angle, counter-clockwise on "
                      "screen from the +x axis\n");
    dl_track_write_csv(f.fp, &r);
    if (png && dl_track_ring_png(&r, png, &err) != DL_OK) {
        dl_out_abort(&f);
        cli_error("track", "--ring-png %s", err.msg);
        dl_track_free(&r);
        return 1;
    }
    if (preview && dl_track_preview(path, o.fps, &r, preview, &err) != DL_OK) {
        dl_out_abort(&f);
        cli_error("track", "--preview %s", err.msg);
        dl_track_free(&r);
        return 1;
    }
    if (dl_out_commit(&f, &err) != DL_OK) {
        cli_error("track", "%s", err.msg);
        rc = 1;
    } else {
        FILE *sum = f.is_stdout ? stderr : stdout;
        fprintf(sum, "droplab track: %s\n  %s%s\n  %zu frames: %zu ok, %zu unsure, %zu lost, %zu "
                     "glare, %zu ambiguous\n",
                r.source, found, fitinfo, r.n, r.count[DL_FRAME_OK], r.count[DL_FRAME_UNSURE],
                r.count[DL_FRAME_LOST], r.count[DL_FRAME_GLARE], r.count[DL_FRAME_AMBIGUOUS]);
    }
    dl_track_free(&r);
    return rc;
}

const cli_command cmd_track = {"track", "find the droplet in a video or image folder (a track)", run};
