/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_DL_HARDWARE_H
#define DROPLAB_DL_HARDWARE_H

/* The printed kit: the dish with its annular channel, thin-layer shelves
 * and lid seat, and the adapter that fixes it to a speaker cone.  Every
 * dimension follows from the lab file's [channel], [dish] and [speaker]
 * sections: dl_hardware_geometry() derives the cross-sections and refuses
 * a part that cannot be printed (a wall thinner than [dish] min_wall_mm, a
 * channel wider than the dish allows...), naming the fields and the allowed
 * range; dl_hardware_write_scad() writes them as an OpenSCAD include for
 * hardware/ models.  The OpenSCAD models only draw: no dimension is computed
 * there, so the printed channel and the simulated ring cannot disagree.
 *
 * Frame: z up from the underside of each part, r from its axis, in mm.
 * Both parts are solids of revolution (rotate_extrude of the profile
 * below) with a few holes at the angles listed here; the angle 0 (the +x
 * half-plane) is kept free of holes so that a profile can be measured
 * there (tests/test_hardware.c does). */

#include <stdio.h>

#include "dl_error.h"
#include "dl_params.h"

/* Fixed hardware, not worth a lab key.  Three M3 x 10 pan-head
 * self-tapping screws go down through the dish's centre island (clearance
 * hole, counterbore for the head) into pilot holes in the adapter's top
 * plate, so that the dish comes off from above while the adapter stays
 * glued to the cone; the screws also centre the dish (0.2 mm).  Their tips
 * end flush with the plate's underside, inside the tube. */
#define DL_HW_PILOT_D_MM 2.5        /* M3 self-tapping into PLA/PETG */
#define DL_HW_CLEAR_D_MM 3.4        /* M3 clearance */
#define DL_HW_HEAD_D_MM 5.6         /* M3 pan head */
#define DL_HW_HEAD_H_MM 2.4         /* M3 pan head height */
#define DL_HW_SCREW_LEN_MM 10.0     /* M3 x 10 */
#define DL_HW_PLATE_T_MM 4.0        /* adapter top plate: the screws' bite */
#define DL_HW_VENT_D_MM 4.0         /* the dust cap pumps air: let it out */
#define DL_HW_NOTCH_W_MM 16.0       /* finger notch in the rim to lift the lid */
#define DL_HW_LID_AIR_MM 2.0        /* least air between oil and lid: several bounce heights */
#define DL_HW_DOME_AIR_MM 1.0       /* least gap between dust cap dome and plate */
#define DL_HW_SCREW_ANGLES_DEG {90.0, 210.0, 330.0}
#define DL_HW_VENT_ANGLES_DEG {45.0, 135.0, 225.0, 315.0}
#define DL_HW_NOTCH_ANGLE_DEG 180.0

/* A centreline holds a whole number of wavelengths when it is within this
 * many wavelengths of one.  1e-3 wavelengths is 0.0008 mm of radius with the
 * defaults, far below a printer's accuracy, and it accepts a radius typed to
 * 4 decimals (66.5267 mm). */
#define DL_HW_RING_TOL 1e-3

typedef struct dl_dish {
    /* dish profile: radii from the axis, mm */
    double r_dish;        /* outer radius, dish_diameter_mm / 2 */
    double r_island;      /* centre island edge = inner shelf's inner edge */
    double r_channel_in;  /* channel inner wall */
    double r_channel_out; /* channel outer wall */
    double r_shelf_out;   /* outer shelf edge = rim's inner face */
    double r_lid_seat;    /* wall of the lid seat (lid radius + clearance) */
    double r_screw;       /* screw circle (dish clearance holes = plate pilot holes) */
    double r_cbore;       /* counterbore for the screw heads */
    /* dish heights above its underside, mm */
    double z_floor;       /* channel floor */
    double z_shelf;       /* top of the shelves */
    double z_oil;         /* fill level */
    double z_island;      /* top of the centre island */
    double z_ledge;       /* the lid rests here */
    double z_rim;         /* top of the rim = overall height */
    double z_cbore;       /* floor of the counterbores (screw length - plate) */
    /* derived checks and figures */
    double wall_mm;       /* rim wall beside the shelves */
    double seat_wall_mm;  /* rim wall beside the lid */
    double ledge_mm;      /* width the lid rests on */
    double oil_ml;        /* oil to the fill level (meniscus neglected), mL */
    double ring_wavelengths; /* 2 pi channel_radius_mm / wavelength_mm */
    /* adapter profile: z from the tube's lowest point (at the bore) */
    double a_r_bore;      /* tube inner radius: dust cap + clearance */
    double a_r_tube;      /* tube outer radius */
    double a_r_flange;    /* glue flange outer radius */
    double a_r_plate;     /* top plate radius */
    double a_tan_slope;   /* flange underside rise per mm of radius (cone slope) */
    double a_z_flange;    /* top of the flange's outer edge */
    double a_z_gusset;    /* where its 45-degree upper face meets the tube */
    double a_z_plate;     /* plate underside */
    double a_height;      /* plate top = dish underside = overall height: cone depth + frame clearance */
    double a_z_vent;      /* height of the vent holes' axis */
    double peak_displacement_mm; /* dish amplitude at the lab's gamma: gamma* g/(2 pi f)^2 */
} dl_dish;

/* Validates *p (dl_params_validate) and derives the geometry.  DL_EINVAL
 * with a message naming the section.key fields, their values and the
 * allowed range when a part cannot be made. */
dl_status dl_hardware_geometry(const dl_params *p, dl_dish *g, dl_err *err);

/* The ring test: 2 pi R_c / lambda_F, the nearest whole number N >= 1, and
 * whether the centreline is within DL_HW_RING_TOL of it. */
typedef struct dl_ring {
    double wavelengths;   /* 2 pi R_c / lambda_F */
    long n;               /* nearest whole number, >= 1 */
    int whole;            /* |wavelengths - n| <= DL_HW_RING_TOL */
    double radius_for_n_mm;     /* n lambda_F / (2 pi) */
    double wavelength_for_n_mm; /* 2 pi R_c / n: lambda a ring of R_c needs */
} dl_ring;

void dl_hardware_ring(const dl_params *p, dl_ring *ring);

/* The OpenSCAD include: '//' comments with the droplab version, `what`
 * (the command line) and every lab parameter, then one assignment per
 * [channel]/[dish]/[speaker] key and per derived dimension, each with its
 * unit.  Fails (DL_EIO) on a write error. */
dl_status dl_hardware_write_scad(FILE *fp, const char *what, const dl_params *p,
                                 const dl_dish *g, dl_err *err);

#endif
