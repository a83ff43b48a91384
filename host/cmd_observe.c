/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* droplab observe FILE: a tracked droplet (Tracker, trackpy, CSV) as the
 * position along the channel centreline, in mm and wavelengths. */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "dl_out.h"
#include "dl_text.h"
#include "dl_params.h"
#include "dl_observe.h"

static void help(void)
{
    printf("usage: droplab observe FILE [--format auto|tracker|trackpy|csv] [--delimiter D]\n"
           "                       [--track NAME] [--particle N]\n"
           "                       [--angle-unit deg|rad] [--length-unit mm|cm|m|px]\n"
           "                       [--px-per-mm S] [--centre X,Y] [--radius MM] [--fps F]\n"
           "                       [--lab FILE] [--out FILE]\n\n"
           "Reads a droplet track and writes the position along the channel centreline\n"
           "against time: CSV with columns t_s,x_mm,x_lambda after '#' lines holding the\n"
           "parameters (to standard output unless --out).  Columns are found by name.\n"
           "FILE is a Tracker text export (File > Export > Data) or project (.trk, found\n"
           "by its content), a trackpy CSV, or a CSV with a time column and positions.\n"
           "trackpy's files count frames in pixels: they need --fps, --centre and\n"
           "--px-per-mm (and --particle when they hold several); Tracker's text export\n"
           "writes no units: --length-unit, unless its radius tells (the .trk project\n"
           "has them).  Whatever is missing is named in one message.\n\n"
           "  --format F       tracker (Tracker's text export: track name, column names,\n"
           "                   rows), trackpy (frame,x,y,... in pixels), csv (a time column\n"
           "                   and x, y, an angle or x alone; units in the header); default auto\n"
           "  --delimiter D    tab, comma, semicolon, space or one character (default: detect)\n"
           "  --track NAME     the track of a Tracker export or project holding several\n"
           "                   (their names are listed when none is given)\n"
           "  --particle N     trackpy: the particle to read (listed with their lengths\n"
           "                   when the file holds several and none is given)\n"
           "  --angle-unit U   the angle column's unit (default: header, else detected)\n"
           "  --length-unit U  x, y unit (default: header, trackpy px, else inferred from the\n"
           "                   track's radius against the channel's)\n"
           "  --px-per-mm S    pixels per mm, for lengths in pixels\n"
           "  --centre X,Y     the channel's centre in the file's length unit (default: the\n"
           "                   file's origin; required for pixels)\n"
           "  --radius MM      channel centreline radius (default [channel] channel_radius_mm)\n"
           "  --fps F          frame rate, for files that count frames (trackpy); with a time\n"
           "                   column, the rate 'compare' puts the times on\n"
           "  --lab FILE       lab file (wavelength, channel radius)\n"
           "  --out FILE       output CSV ('-' = standard output, the default)\n"
           "  --help           this text\n");
}

static int run(int argc, char **argv)
{
    static const struct option opts[] = {
        {"format", required_argument, 0, 'F'},      {"delimiter", required_argument, 0, 'd'},
        {"angle-unit", required_argument, 0, 'a'},  {"length-unit", required_argument, 0, 'u'},
        {"px-per-mm", required_argument, 0, 'p'},   {"centre", required_argument, 0, 'c'},
        {"center", required_argument, 0, 'c'},      {"radius", required_argument, 0, 'r'},
        {"fps", required_argument, 0, 'f'},         {"lab", required_argument, 0, 'l'},
        {"track", required_argument, 0, 'T'},       {"particle", required_argument, 0, 'P'},
        {"out", required_argument, 0, 'o'},         {"help", no_argument, 0, 'h'},
        {0, 0, 0, 0}};
    dl_obs_opts o;
    dl_obs_opts_default(&o);
    const char *lab = NULL, *out = "-";
    double radius = 0;
    int c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'F':
            if (strcmp(optarg, "auto") == 0) o.format = DL_OBS_AUTO;
            else if (strcmp(optarg, "tracker") == 0) o.format = DL_OBS_TRACKER;
            else if (strcmp(optarg, "trackpy") == 0) o.format = DL_OBS_TRACKPY;
            else if (strcmp(optarg, "csv") == 0) o.format = DL_OBS_CSV;
            else {
                cli_error("observe", "--format: '%s' (allowed auto, tracker, trackpy, csv)", optarg);
                return 2;
            }
            break;
        case 'd':
            if (strcmp(optarg, "tab") == 0 || strcmp(optarg, "\\t") == 0) o.delimiter = '\t';
            else if (strcmp(optarg, "comma") == 0) o.delimiter = ',';
            else if (strcmp(optarg, "semicolon") == 0) o.delimiter = ';';
            else if (strcmp(optarg, "space") == 0) o.delimiter = ' ';
            else if (strlen(optarg) == 1 && optarg[0] != '"' && optarg[0] != '\n') o.delimiter = optarg[0];
            else {
                cli_error("observe", "--delimiter: '%s' (allowed tab, comma, semicolon, space or "
                          "one character other than a quote)", optarg);
                return 2;
            }
            break;
        case 'a':
            if (strcmp(optarg, "deg") == 0) o.angle = DL_ANGLE_DEG;
            else if (strcmp(optarg, "rad") == 0) o.angle = DL_ANGLE_RAD;
            else {
                cli_error("observe", "--angle-unit: '%s' (allowed deg, rad)", optarg);
                return 2;
            }
            break;
        case 'u':
            if (strcmp(optarg, "mm") == 0) o.length = DL_LEN_MM;
            else if (strcmp(optarg, "cm") == 0) o.length = DL_LEN_CM;
            else if (strcmp(optarg, "m") == 0) o.length = DL_LEN_M;
            else if (strcmp(optarg, "px") == 0) o.length = DL_LEN_PX;
            else {
                cli_error("observe", "--length-unit: '%s' (allowed mm, cm, m, px)", optarg);
                return 2;
            }
            break;
        case 'p':
            if (cli_double("observe", "--px-per-mm", optarg, 1e-6, 1e6, &o.px_per_mm))
                return 2;
            break;
        case 'c':
            if (cli_centre("observe", optarg, &o.centre_x, &o.centre_y))
                return 2;
            o.have_centre = 1;
            break;
        case 'r':
            if (cli_double("observe", "--radius", optarg, 1e-3, 1e5, &radius))
                return 2;
            break;
        case 'f':
            if (cli_double("observe", "--fps", optarg, 1e-3, 1e7, &o.fps))
                return 2;
            break;
        case 'T':
            if (cli_text("observe", "--track", optarg, o.track, sizeof o.track))
                return 2;
            break;
        case 'P':
            if (cli_double("observe", "--particle", optarg, -1e15, 1e15, &o.particle))
                return 2;
            o.have_particle = 1;
            break;
        case 'l': lab = optarg; break;
        case 'o': out = optarg; break;
        case 'h': help(); return 0;
        default: return cli_usage_error(argv[0]);
        }
    }
    if (optind + 1 != argc) {
        cli_error("observe", optind >= argc ? "FILE (the track to read) is required"
                                            : "one FILE only (unexpected '%s')",
                  optind < argc ? argv[optind + 1] : "");
        return 2;
    }
    const char *path = argv[optind];
    dl_params p;
    if (cli_params("observe", lab, NULL, &p))
        return 1;
    o.radius_mm = radius > 0 ? radius : p.channel_radius_mm;
    o.wavelength_mm = p.wavelength_mm;
    dl_obs obs;
    dl_err err;
    if (dl_obs_read(path, &o, &obs, &err) != DL_OK) {
        cli_error("observe", "%s", err.msg);
        return 1;
    }
    dl_out f;
    if (dl_out_open(&f, out, &err) != DL_OK) {
        dl_obs_free(&obs);
        cli_error("observe", "--out %s", err.msg);
        return 1;
    }
    char what[1200];
    snprintf(what, sizeof what, "observe %s", path);
    dl_write_header(f.fp, what, &p);
    fprintf(f.fp, "# %s\n", obs.how);
    fprintf(f.fp, "# %zu marked frames, median frame rate %.6g Hz\n", obs.n, obs.frame_rate_hz);
    fprintf(f.fp, "t_s,x_mm,x_lambda\n");
    char a[32], b[32], d[32];
    for (size_t i = 0; i < obs.n; i++)
        fprintf(f.fp, "%s,%s,%s\n", dl_format_double(a, sizeof a, obs.t_s[i]),
                dl_format_double(b, sizeof b, obs.x_mm[i]),
                dl_format_double(d, sizeof d, obs.x_mm[i] / p.wavelength_mm));
    int rc = 0;
    if (dl_out_commit(&f, &err) != DL_OK) {
        cli_error("observe", "%s", err.msg);
        rc = 1;
    } else {
        FILE *sum = f.is_stdout ? stderr : stdout;
        fprintf(sum, "droplab observe: %s: %zu frames over %.4g s (%.4g Hz); %s\n", path, obs.n,
                obs.t_s[obs.n - 1] - obs.t_s[0], obs.frame_rate_hz, obs.how);
    }
    dl_obs_free(&obs);
    return rc;
}

const cli_command cmd_observe = {"observe", "import a tracked droplet (Tracker, trackpy, CSV)", run};
