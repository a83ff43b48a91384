/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include "dl_hardware.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dl_text.h"
#include "dl_params.h"

static double sq(double x) { return x * x; }

/* Dish: from the axis outward, the centre island, the inner shelf, the
 * channel, the outer shelf, the rim with the lid seat cut into its top. */
static dl_status dish_geometry(const dl_params *p, dl_dish *g, dl_err *err)
{
    const double wmin = p->min_wall_mm, clr = p->fit_clearance_mm;
    g->r_dish = 0.5 * p->dish_diameter_mm;
    g->r_channel_in = p->channel_radius_mm - 0.5 * p->channel_width_mm;
    g->r_channel_out = p->channel_radius_mm + 0.5 * p->channel_width_mm;
    g->r_island = g->r_channel_in - p->shelf_width_mm;
    g->r_shelf_out = g->r_channel_out + p->shelf_width_mm;
    g->r_lid_seat = 0.5 * p->lid_diameter_mm + clr;

    if (g->r_island <= 0.0)
        return dl_fail(err, DL_EINVAL,
                       "[dish] shelf_width_mm = %g mm leaves no centre island: with [channel] "
                       "channel_radius_mm = %g mm and channel_width_mm = %g mm it must be "
                       "below %g mm",
                       p->shelf_width_mm, p->channel_radius_mm, p->channel_width_mm,
                       g->r_channel_in);
    /* Outside the outer shelf the rim needs a ledge for the lid and a wall
     * beside the lid, each at least min_wall_mm. */
    if (g->r_shelf_out + 2.0 * wmin > g->r_dish) {
        double room = g->r_dish - 2.0 * wmin - p->channel_radius_mm;
        double wmax = 2.0 * (room - p->shelf_width_mm);
        double smax = room - 0.5 * p->channel_width_mm;
        return dl_fail(err, DL_EINVAL,
                       "[channel] channel_width_mm = %g mm is too wide for the dish: with "
                       "channel_radius_mm = %g mm and [dish] shelf_width_mm = %g mm the outer "
                       "shelf ends at radius %g mm, and dish_diameter_mm = %g mm leaves no rim of "
                       "2 x [dish] min_wall_mm = %g mm (lid ledge and wall); allowed "
                       "channel_width_mm up to %.4g mm, or shelf_width_mm up to %.4g mm",
                       p->channel_width_mm, p->channel_radius_mm, p->shelf_width_mm,
                       g->r_shelf_out, p->dish_diameter_mm, 2.0 * wmin, fmax(wmax, 0.0),
                       fmax(smax, 0.0));
    }
    double lid_lo = 2.0 * (g->r_shelf_out + wmin - clr), lid_hi = 2.0 * (g->r_dish - wmin - clr);
    if (g->r_lid_seat < g->r_shelf_out + wmin || g->r_lid_seat > g->r_dish - wmin)
        return dl_fail(err, DL_EINVAL,
                       "[dish] lid_diameter_mm = %g mm does not fit the rim: the lid must rest "
                       "on a ledge of at least min_wall_mm = %g mm beyond the outer shelf "
                       "(radius %g mm) and leave a wall of min_wall_mm inside the dish's edge; "
                       "allowed %.4g to %.4g mm",
                       p->lid_diameter_mm, wmin, g->r_shelf_out, lid_lo, lid_hi);
    g->wall_mm = g->r_dish - g->r_shelf_out;
    g->seat_wall_mm = g->r_dish - g->r_lid_seat;
    g->ledge_mm = g->r_lid_seat - g->r_shelf_out;

    g->z_floor = p->floor_thickness_mm;
    g->z_shelf = g->z_floor + p->channel_depth_mm;
    g->z_oil = g->z_shelf + p->shelf_depth_mm;
    g->z_island = g->z_shelf + p->island_height_mm;
    g->z_rim = g->z_shelf + p->rim_height_mm;
    g->z_ledge = g->z_rim - p->lid_thickness_mm;
    if (p->island_height_mm <= p->shelf_depth_mm)
        return dl_fail(err, DL_EINVAL,
                       "[dish] island_height_mm = %g mm must exceed shelf_depth_mm = %g mm: the "
                       "centre island stands out of the oil",
                       p->island_height_mm, p->shelf_depth_mm);
    double under_lid = p->rim_height_mm - p->lid_thickness_mm;
    double need = fmax(p->shelf_depth_mm + DL_HW_LID_AIR_MM, p->island_height_mm);
    if (under_lid < need)
        return dl_fail(err, DL_EINVAL,
                       "[dish] rim_height_mm = %g mm with lid_thickness_mm = %g mm puts the lid "
                       "%g mm above the shelves: it must clear the oil (shelf_depth_mm = %g mm) "
                       "by %g mm and the island (island_height_mm = %g mm); allowed "
                       "rim_height_mm from %g mm",
                       p->rim_height_mm, p->lid_thickness_mm, under_lid, p->shelf_depth_mm,
                       DL_HW_LID_AIR_MM, p->island_height_mm, need + p->lid_thickness_mm);

    /* Oil to the fill level: the shelves' layer plus the channel below it. */
    g->oil_ml = 1e-3 * M_PI *
                ((sq(g->r_shelf_out) - sq(g->r_island)) * p->shelf_depth_mm +
                 (sq(g->r_channel_out) - sq(g->r_channel_in)) * p->channel_depth_mm);
    return DL_OK;
}

/* Adapter: a tube over the dust cap whose underside follows the cone (the
 * glue flange), closed at the top by the plate that carries the dish. */
static dl_status adapter_geometry(const dl_params *p, dl_dish *g, dl_err *err)
{
    const double wmin = p->min_wall_mm, clr = p->fit_clearance_mm;
    g->a_r_bore = 0.5 * p->dust_cap_diameter_mm + clr;
    g->a_r_tube = g->a_r_bore + p->adapter_wall_mm;
    g->a_r_flange = g->a_r_tube + p->glue_land_mm;
    g->a_r_plate = 0.5 * p->plate_diameter_mm;
    g->a_tan_slope = tan(p->cone_slope_deg * M_PI / 180.0);
    g->a_height = p->cone_depth_mm + p->frame_clearance_mm;
    g->a_z_plate = g->a_height - DL_HW_PLATE_T_MM;
    if (p->plate_diameter_mm < 2.0 * g->a_r_tube || g->a_r_plate > g->r_dish)
        return dl_fail(err, DL_EINVAL,
                       "[speaker] plate_diameter_mm = %g mm: the plate must close the tube "
                       "(dust_cap_diameter_mm = %g mm, adapter_wall_mm = %g mm, fit_clearance_mm "
                       "= %g mm) and stay under the dish (dish_diameter_mm = %g mm); allowed "
                       "%.4g to %g mm",
                       p->plate_diameter_mm, p->dust_cap_diameter_mm, p->adapter_wall_mm, clr,
                       p->dish_diameter_mm, 2.0 * g->a_r_tube, p->dish_diameter_mm);
    /* The screws go into the plate inside the tube, next to its wall. */
    g->r_screw = g->a_r_bore - 0.5 * DL_HW_PILOT_D_MM - wmin;
    g->r_cbore = 0.5 * DL_HW_HEAD_D_MM + clr;
    /* three holes 120 degrees apart: chord r sqrt(3) between pilot holes */
    double r_min = (DL_HW_PILOT_D_MM + wmin) / sqrt(3.0);
    if (g->r_screw < r_min)
        return dl_fail(err, DL_EINVAL,
                       "[speaker] dust_cap_diameter_mm = %g mm is too small for the three screws "
                       "in the adapter's plate; allowed from %.4g mm",
                       p->dust_cap_diameter_mm,
                       2.0 * (r_min + 0.5 * DL_HW_PILOT_D_MM + wmin - clr));
    if (g->r_screw + g->r_cbore + wmin > g->r_island)
        return dl_fail(err, DL_EINVAL,
                       "[speaker] dust_cap_diameter_mm = %g mm puts the screws at radius %.4g mm, "
                       "outside the dish's centre island (radius %.4g mm: [dish] shelf_width_mm "
                       "= %g mm); allowed dust_cap_diameter_mm up to %.4g mm",
                       p->dust_cap_diameter_mm, g->r_screw, g->r_island, p->shelf_width_mm,
                       2.0 * (g->r_island - g->r_cbore + 0.5 * DL_HW_PILOT_D_MM - clr));
    g->z_cbore = DL_HW_SCREW_LEN_MM - DL_HW_PLATE_T_MM;
    if (g->z_island < g->z_cbore + DL_HW_HEAD_H_MM)
        return dl_fail(err, DL_EINVAL,
                       "[dish] the centre island is %g mm thick (floor_thickness_mm + "
                       "channel_depth_mm + island_height_mm): the M3 x %g screws need %g mm "
                       "under their heads and %g mm for the heads; raise island_height_mm to at "
                       "least %g mm",
                       g->z_island, DL_HW_SCREW_LEN_MM, g->z_cbore, DL_HW_HEAD_H_MM,
                       g->z_cbore + DL_HW_HEAD_H_MM - g->z_shelf + p->island_height_mm);

    if (g->a_z_plate - p->dust_cap_height_mm < DL_HW_DOME_AIR_MM)
        return dl_fail(err, DL_EINVAL,
                       "[speaker] cone_depth_mm + frame_clearance_mm = %g mm: the adapter's plate "
                       "(%g mm thick) must clear the dust cap dome (dust_cap_height_mm = %g mm) "
                       "by %g mm; allowed cone_depth_mm + frame_clearance_mm from %g mm",
                       g->a_height, DL_HW_PLATE_T_MM, p->dust_cap_height_mm, DL_HW_DOME_AIR_MM,
                       p->dust_cap_height_mm + DL_HW_DOME_AIR_MM + DL_HW_PLATE_T_MM);
    /* The flange's upper face is a 45-degree gusset up to the tube, so that
     * the adapter prints plate-down without supports; its top must leave
     * room for the vents below the plate. */
    g->a_z_flange = (g->a_r_flange - g->a_r_bore) * g->a_tan_slope + p->adapter_wall_mm;
    g->a_z_gusset = g->a_z_flange + p->glue_land_mm;
    double room = g->a_z_plate - g->a_z_gusset;
    if (room < DL_HW_VENT_D_MM + 2.0 * wmin)
        return dl_fail(err, DL_EINVAL,
                       "[speaker] the adapter is too short for its flange (cone_slope_deg = %g, "
                       "glue_land_mm = %g mm): %g mm between the flange and the plate, %g mm "
                       "needed; raise cone_depth_mm + frame_clearance_mm (now %g mm) or lower "
                       "cone_slope_deg or glue_land_mm",
                       p->cone_slope_deg, p->glue_land_mm, room, DL_HW_VENT_D_MM + 2.0 * wmin,
                       g->a_height);
    g->a_z_vent = 0.5 * (g->a_z_gusset + g->a_z_plate);
    return DL_OK;
}

dl_status dl_hardware_geometry(const dl_params *p, dl_dish *g, dl_err *err)
{
    memset(g, 0, sizeof *g);
    dl_status s = dl_params_validate(p, err);
    if (s == DL_OK)
        s = dish_geometry(p, g, err);
    if (s == DL_OK)
        s = adapter_geometry(p, g, err);
    if (s != DL_OK)
        return s;
    dl_ring ring;
    dl_hardware_ring(p, &ring);
    g->ring_wavelengths = ring.wavelengths;
    dl_derived d;
    dl_params_derive(p, &d);
    g->peak_displacement_mm = d.gamma_star * d.Y_mm;
    return DL_OK;
}

void dl_hardware_ring(const dl_params *p, dl_ring *ring)
{
    ring->wavelengths = 2.0 * M_PI * p->channel_radius_mm / p->wavelength_mm;
    double n = floor(ring->wavelengths + 0.5);
    ring->n = n < 1.0 ? 1 : (long)n;
    ring->whole = fabs(ring->wavelengths - (double)ring->n) <= DL_HW_RING_TOL;
    ring->radius_for_n_mm = (double)ring->n * p->wavelength_mm / (2.0 * M_PI);
    ring->wavelength_for_n_mm = 2.0 * M_PI * p->channel_radius_mm / (double)ring->n;
}

/* The lab's parameters as '//' lines: dl_write_header's text with its '#'
 * turned into OpenSCAD comments, so that the provenance is the same as in
 * every other droplab output. */
static void write_header(FILE *fp, const char *what, const dl_params *p)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *mem = open_memstream(&buf, &len);
    if (mem) {
        dl_write_header(mem, what, p);
        if (fclose(mem) == 0 && buf) {
            for (char *line = buf, *next; *line; line = next) {
                next = strchr(line, '\n');
                next = next ? next + 1 : line + strlen(line);
                if (*line == '#')
                    line++;
                fprintf(fp, "//%.*s", (int)(next - line), line);
            }
        }
        free(buf);
    } else {
        fprintf(fp, "// droplab %s (%s): %s\n", DROPLAB_VERSION, DROPLAB_GIT, what);
    }
}

static void put(FILE *fp, const char *name, double v, const char *doc)
{
    fprintf(fp, "%-22s = %.10g; // %s\n", name, v, doc);
}

dl_status dl_hardware_write_scad(FILE *fp, const char *what, const dl_params *p,
                                 const dl_dish *g, dl_err *err)
{
    write_header(fp, what, p);
    fprintf(fp, "//\n// Generated by `droplab hardware`: change the lab file and run it again\n"
                "// rather than editing here; the hardware/ models include this file.\n\n"
                "// lab-file keys, mm unless named\n");
    size_t n;
    const dl_field *f = dl_fields(&n);
    for (size_t i = 0; i < n; i++) {
        if (strcmp(f[i].section, "channel") && strcmp(f[i].section, "dish") &&
            strcmp(f[i].section, "speaker"))
            continue;
        fprintf(fp, "%-22s = %.10g; // [%s] %s, %s\n", f[i].key, dl_field_get(p, &f[i]),
                f[i].section, f[i].doc, f[i].unit);
    }
    fprintf(fp, "\n// the ring: 2 pi channel_radius_mm / lambda_F (the model's wavelength)\n");
    put(fp, "wavelength_mm", p->wavelength_mm, "[bath] Faraday wavelength lambda_F, mm");
    put(fp, "ring_wavelengths", g->ring_wavelengths, "wavelengths along the centreline");
    put(fp, "oil_ml", g->oil_ml, "oil to the fill level z_oil, mL (meniscus neglected)");
    put(fp, "peak_displacement_mm", g->peak_displacement_mm,
        "dish amplitude at the lab's gamma, mm");

    fprintf(fp, "\n// dish profile (dl_hardware.c): r from the axis, z from the underside, mm\n");
    put(fp, "r_dish", g->r_dish, "outer radius");
    put(fp, "r_island", g->r_island, "centre island edge");
    put(fp, "r_channel_in", g->r_channel_in, "channel inner wall");
    put(fp, "r_channel_out", g->r_channel_out, "channel outer wall");
    put(fp, "r_shelf_out", g->r_shelf_out, "outer shelf edge, rim inner face");
    put(fp, "r_lid_seat", g->r_lid_seat, "lid seat wall");
    put(fp, "r_screw", g->r_screw, "screw circle");
    put(fp, "r_cbore", g->r_cbore, "counterbore for the screw heads");
    put(fp, "z_floor", g->z_floor, "channel floor");
    put(fp, "z_shelf", g->z_shelf, "shelf top");
    put(fp, "z_oil", g->z_oil, "oil fill level");
    put(fp, "z_island", g->z_island, "centre island top");
    put(fp, "z_ledge", g->z_ledge, "lid ledge");
    put(fp, "z_rim", g->z_rim, "rim top, overall height");
    put(fp, "z_cbore", g->z_cbore, "counterbore floor");
    fprintf(fp, "\n// adapter profile: z from the tube's lowest point, mm\n");
    put(fp, "a_r_bore", g->a_r_bore, "tube inner radius");
    put(fp, "a_r_tube", g->a_r_tube, "tube outer radius");
    put(fp, "a_r_flange", g->a_r_flange, "glue flange outer radius");
    put(fp, "a_r_plate", g->a_r_plate, "top plate radius");
    put(fp, "a_tan_slope", g->a_tan_slope, "flange underside rise per mm of radius");
    put(fp, "a_z_flange", g->a_z_flange, "glue flange's outer top edge");
    put(fp, "a_z_gusset", g->a_z_gusset, "45-degree gusset meets the tube");
    put(fp, "a_z_plate", g->a_z_plate, "plate underside");
    put(fp, "a_height", g->a_height, "plate top = dish underside, overall height");
    put(fp, "a_z_vent", g->a_z_vent, "vent hole axis");
    fprintf(fp, "\n// fixed hardware (dl_hardware.h)\n");
    put(fp, "pilot_d", DL_HW_PILOT_D_MM, "M3 self-tapping pilot hole in the plate");
    put(fp, "clear_d", DL_HW_CLEAR_D_MM, "M3 clearance hole in the island");
    put(fp, "vent_d", DL_HW_VENT_D_MM, "tube vent holes");
    put(fp, "notch_w", DL_HW_NOTCH_W_MM, "finger notch width");
    put(fp, "notch_angle", DL_HW_NOTCH_ANGLE_DEG, "finger notch direction, deg");
    static const double screws[] = DL_HW_SCREW_ANGLES_DEG, vents[] = DL_HW_VENT_ANGLES_DEG;
    fprintf(fp, "%-22s = [%g, %g, %g]; // deg\n", "screw_angles", screws[0], screws[1], screws[2]);
    fprintf(fp, "%-22s = [%g, %g, %g, %g]; // deg\n", "vent_angles", vents[0], vents[1], vents[2],
            vents[3]);
    if (ferror(fp))
        return dl_fail(err, DL_EIO, "write error");
    return DL_OK;
}
