// SPDX-License-Identifier: MIT
// SPDX-FileCopyrightText: 2026 droplab contributors
//
// The droplab kit's parts.  Every dimension comes from params.scad, which
// `droplab hardware --lab FILE --out params.scad` writes from the lab file
// (common/dl_hardware.c derives and checks them): this file only draws, so
// the printed channel and the simulated ring cannot disagree.  Include it
// after params.scad; dish.scad and adapter.scad show how.
//
// Frame: z up from each part's underside, mm.  Both parts are solids of
// revolution with their holes away from the +x half-plane, where
// tests/test_hardware.c measures the printed profile.

assert(!is_undef(r_dish) && !is_undef(a_height),
       "params.scad is missing: run droplab hardware --out params.scad");

// Half cross-section of the dish, r >= 0: from the axis outward the centre
// island, the inner shelf, the channel, the outer shelf and the rim with
// the lid seat (a rebate in its top).  The channel's edges are sharp: the
// oil's meniscus pins there and keeps the droplet over the channel.
module dish_profile() {
    polygon([
        [0, 0], [r_dish, 0], [r_dish, z_rim], [r_lid_seat, z_rim],
        [r_lid_seat, z_ledge], [r_shelf_out, z_ledge], [r_shelf_out, z_shelf],
        [r_channel_out, z_shelf], [r_channel_out, z_floor], [r_channel_in, z_floor],
        [r_channel_in, z_shelf], [r_island, z_shelf], [r_island, z_island],
        [0, z_island]]);
}

// The lid seat's finger notch: the rim beside the lid cut down to the
// ledge over notch_w, so that a fingernail lifts the cover.
module lid_notch() {
    rotate([0, 0, notch_angle])
        translate([r_lid_seat - 1, -notch_w / 2, z_ledge])
            cube([r_dish - r_lid_seat + 2, notch_w, z_rim - z_ledge + 1]);
}

module dish() {
    difference() {
        rotate_extrude() dish_profile();
        // M3 screws down through the island into the adapter's plate
        for (a = screw_angles)
            rotate([0, 0, a]) translate([r_screw, 0, 0]) {
                translate([0, 0, -1]) cylinder(d = clear_d, h = z_island + 2);
                translate([0, 0, z_cbore]) cylinder(r = r_cbore, h = z_island);
            }
        lid_notch();
    }
}

// Half cross-section of the adapter: a tube over the dust cap whose
// underside follows the cone (the glue flange, a 45-degree gusset above
// it), closed by the plate that carries the dish.  Prints plate-down.
module adapter_profile() {
    z0 = (a_r_flange - a_r_bore) * a_tan_slope;
    polygon([
        [a_r_bore, 0], [a_r_flange, z0], [a_r_flange, a_z_flange],
        [a_r_tube, a_z_gusset], [a_r_tube, a_z_plate], [a_r_plate, a_z_plate],
        [a_r_plate, a_height], [0, a_height], [0, a_z_plate], [a_r_bore, a_z_plate]]);
}

module adapter() {
    difference() {
        rotate_extrude() adapter_profile();
        for (a = screw_angles)
            rotate([0, 0, a]) translate([r_screw, 0, a_z_plate - 1])
                cylinder(d = pilot_d, h = a_height - a_z_plate + 2);
        // vents: the dust cap pumps the air inside the tube
        for (a = vent_angles)
            rotate([0, 0, a]) translate([a_r_bore - 1, 0, a_z_vent]) rotate([0, 90, 0])
                cylinder(d = vent_d, h = a_r_tube - a_r_bore + 2);
    }
}
