// SPDX-License-Identifier: MIT
// SPDX-FileCopyrightText: 2026 droplab contributors
//
// The dish: annular channel, thin-layer shelves, centre island and the seat
// of a transparent lid.  Print flat, underside on the bed (see README.md).
// Export: openscad -o dish.stl dish.scad
include <params.scad>
include <droplab.scad>

// Print resolution: 1-degree facets, 0.4 mm at most (the tests render with
// a coarser -D '$fn=...').
$fa = 1;
$fs = 0.4;

dish();
