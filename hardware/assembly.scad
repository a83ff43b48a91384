// SPDX-License-Identifier: MIT
// SPDX-FileCopyrightText: 2026 droplab contributors
//
// The kit as assembled, to look at (F5 in OpenSCAD): the dish screwed on
// the adapter's plate, the cover in its seat and the oil (transparent, not
// exported) and the speaker's frame plane.  Not a part to print: export
// dish.scad and adapter.scad.
include <params.scad>
include <droplab.scad>

$fa = 2;
$fs = 1;

adapter();
translate([0, 0, a_height]) {
    dish();
    // the cover and the oil, as transparent background objects
    %translate([0, 0, z_ledge]) cylinder(d = lid_diameter_mm, h = lid_thickness_mm);
    %difference() {
        translate([0, 0, z_floor]) cylinder(r = r_shelf_out, h = z_oil - z_floor);
        translate([0, 0, -1]) cylinder(r = r_island, h = z_oil + 2);
    }
}
// the speaker frame's top face, frame_clearance_mm under the dish
%translate([0, 0, cone_depth_mm]) difference() {
    cylinder(r = r_dish, h = 1);
    translate([0, 0, -1]) cylinder(r = a_r_flange + 10, h = 3);
}
