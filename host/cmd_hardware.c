/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "dl_hardware.h"
#include "dl_out.h"
#include "dl_params.h"
#include "dl_stl.h"

static void help(void)
{
    printf("usage: droplab hardware [--lab FILE] [--out FILE] [--adjust radius|none]\n"
           "       droplab hardware --check FILE.stl\n\n"
           "Writes the OpenSCAD parameter file of the printed kit (hardware/*.scad\n"
           "include it as params.scad) from the lab file's [channel], [dish] and\n"
           "[speaker] sections, after checking that every part can be printed.\n"
           "Warns when the channel's centreline does not hold a whole number of\n"
           "Faraday wavelengths (2 pi R_c / lambda_F).\n\n%s"
           "  --out FILE       the parameter file (default '-', standard output)\n"
           "  --adjust radius  set R_c = N lambda_F / (2 pi) for the nearest whole N\n"
           "  --adjust none    keep R_c and only warn (default)\n"
           "  --check FILE.stl measure a printable part (binary or ASCII STL): its size,\n"
           "                   volume and whether its surface is closed (exit 1 if not)\n"
           "  --help           this text\n",
           cli_help_params);
}

/* What a user checks before printing: the part's size and volume, and that
 * the slicer gets a closed surface. */
static int check_stl(const char *path)
{
    dl_mesh m;
    dl_err err;
    if (dl_stl_read(path, &m, &err) != DL_OK) {
        cli_error("hardware", "--check %s", err.msg);
        return 1;
    }
    dl_box b = dl_mesh_box(&m);
    double v = dl_mesh_volume(&m);
    size_t open = dl_mesh_open_edges(&m);
    printf("%s: %zu triangles; x %.3f to %.3f mm, y %.3f to %.3f mm, z %.3f to %.3f mm "
           "(%.3f mm from the axis at most); volume %.6g mm^3 = %.4g mL\n",
           path, m.n, b.lo[0], b.hi[0], b.lo[1], b.hi[1], b.lo[2], b.hi[2], b.r_max, v, v / 1e3);
    dl_mesh_free(&m);
    if (open) {
        printf("%s: not a closed surface: %zu edge(s) without their opposite; a slicer may "
               "print it wrong: re-export it from OpenSCAD (make stl)\n", path, open);
        return 1;
    }
    if (!(v > 0.0)) {
        printf("%s: the volume is not positive: the triangles face inwards\n", path);
        return 1;
    }
    printf("%s: a closed surface, faces outward: ready to slice\n", path);
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct option opts[] = {
        {"lab", required_argument, 0, 'l'},    {"gamma", required_argument, 0, 'g'},
        {"out", required_argument, 0, 'o'},    {"adjust", required_argument, 0, 'a'},
        {"check", required_argument, 0, 'c'},  {"help", no_argument, 0, 'h'},
        {0, 0, 0, 0}};
    const char *lab = NULL, *gamma = NULL, *out = "-", *adjust = "none", *check = NULL;
    int c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'l': lab = optarg; break;
        case 'g': gamma = optarg; break;
        case 'o': out = optarg; break;
        case 'a': adjust = optarg; break;
        case 'c': check = optarg; break;
        case 'h': help(); return 0;
        default: help(); return 2;
        }
    }
    if (optind < argc) {
        cli_error("hardware", "unexpected argument '%s'", argv[optind]);
        return 2;
    }
    if (check)
        return check_stl(check);
    int adjust_radius = strcmp(adjust, "radius") == 0;
    if (!adjust_radius && strcmp(adjust, "none") != 0) {
        cli_error("hardware", "--adjust: unknown value '%s' (allowed: radius, none)", adjust);
        return 2;
    }
    dl_params p;
    if (cli_params("hardware", lab, gamma, &p))
        return 1;
    /* Messages go to stderr when the file itself goes to stdout. */
    FILE *msg = strcmp(out, "-") == 0 ? stderr : stdout;

    dl_ring ring;
    dl_hardware_ring(&p, &ring);
    if (!ring.whole && adjust_radius) {
        double old = p.channel_radius_mm;
        p.channel_radius_mm = ring.radius_for_n_mm;
        fprintf(msg,
                "droplab hardware: adjusted the ring to N = %ld wavelengths of lambda_F = %g mm: "
                "[channel] channel_radius_mm %.10g -> %.10g mm (the original radius holds "
                "%.4f wavelengths and would need lambda_F = %.6g mm); put channel_radius_mm = "
                "%.10g in the lab file too, so that the model uses the printed ring\n",
                ring.n, p.wavelength_mm, old, p.channel_radius_mm, ring.wavelengths,
                ring.wavelength_for_n_mm, p.channel_radius_mm);
    } else if (adjust_radius) {
        fprintf(msg, "droplab hardware: the ring already holds N = %ld wavelengths: radius kept\n",
                ring.n);
    } else if (!ring.whole) {
        fprintf(stderr,
                "droplab hardware: warning: the channel centreline (channel_radius_mm = %g mm) "
                "holds 2 pi R_c / lambda_F = %.4f wavelengths of %g mm, not a whole number: a "
                "ring of N = %ld needs R_c = %.10g mm (--adjust radius) or, for this radius, "
                "lambda_F = %.6g mm\n",
                p.channel_radius_mm, ring.wavelengths, p.wavelength_mm, ring.n,
                ring.radius_for_n_mm, ring.wavelength_for_n_mm);
    }

    dl_dish g;
    dl_err err;
    if (dl_hardware_geometry(&p, &g, &err) != DL_OK) {
        cli_error("hardware", "%s%s%s", lab ? lab : "", lab ? ": " : "", err.msg);
        return 1;
    }
    char what[1400];
    snprintf(what, sizeof what, "hardware parameters (lab file: %s; --adjust %s)",
             lab ? lab : "none, defaults", adjust);
    dl_out o;
    if (dl_out_open(&o, out, &err) != DL_OK) {
        cli_error("hardware", "--out %s", err.msg);
        return 1;
    }
    if (dl_hardware_write_scad(o.fp, what, &p, &g, &err) != DL_OK) {
        dl_out_abort(&o);
        cli_error("hardware", "%s: %s", out, err.msg);
        return 1;
    }
    if (dl_out_commit(&o, &err) != DL_OK) {
        cli_error("hardware", "%s", err.msg);
        return 1;
    }
    fprintf(msg,
            "droplab hardware: %s: dish %g mm across, %g mm high, channel R_c = %.6g mm "
            "(%.4f wavelengths); fill with %.1f mL of oil to %g mm above the shelves; "
            "adapter %g mm high; dish amplitude %.3g mm at gamma/gamma_F = %g\n",
            strcmp(out, "-") == 0 ? "(standard output)" : out, p.dish_diameter_mm, g.z_rim,
            p.channel_radius_mm, g.ring_wavelengths, g.oil_ml, p.shelf_depth_mm,
            g.a_height, g.peak_displacement_mm, p.gamma_ratio);
    return 0;
}

const cli_command cmd_hardware = {"hardware", "write the OpenSCAD parameters of the printed kit",
                                 run};
