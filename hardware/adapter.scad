// SPDX-License-Identifier: MIT
// SPDX-FileCopyrightText: 2026 droplab contributors
//
// The speaker adapter: glued to the cone around the dust cap; the dish is
// screwed onto its plate from above with three M3 x 10 self-tapping screws.
// Modelled as assembled; print it upside down, plate on the bed (README.md).
// Export: openscad -o adapter.stl adapter.scad
include <params.scad>
include <droplab.scad>

$fa = 1;
$fs = 0.4;

adapter();
