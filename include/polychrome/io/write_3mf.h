// polychrome — 3MF export for multi-material printing (write_mesh_regions with a .3mf path).
//
// The package is a zip of [Content_Types].xml, _rels/.rels and 3D/3dmodel.model (3MF core
// 1.2, unit millimetre). Every triangle of label k carries
//   - the Materials extension's pid/p1: index k of one m:colorgroup holding the label colors
//     (generic 3MF viewers show the colors);
//   - PrusaSlicer's slic3rpe:mmu_segmentation and Bambu Studio / OrcaSlicer's paint_color:
//     extruder k+1 as TriangleSelector's serialization of one unsplit triangle of state k+1
//     (mmu_segmentation_code below).
// Triangles without a label (components no scribble reaches) get the extra "none" color and
// no painting: the slicers print them with the object's default extruder (1).
// More than 16 labels is refused (InputError): the slicers paint with at most 16 extruders.
#pragma once

#include <string>

namespace polychrome {

/// The largest number of labels a 3MF export takes.
inline constexpr int kMax3mfLabels = 16;

/// PrusaSlicer's TriangleSelector serialization of one unsplit triangle in state `state`
/// (1..16 = extruder), as the hex string 3mf.cpp stores. The bits, first to last: 2 bits
/// number of split sides (0), then for state < 3 the state in 2 bits, else 0b11 and 4 bits of
/// state − 3; they are grouped by 4 into nibbles (first bit = least significant) and the nibbles
/// are written as upper-case hex digits, last nibble first. So 1 → "4", 2 → "8", 3 → "0C",
/// 4 → "1C", …, 16 → "DC". Throws InputError outside 1..16.
std::string mmu_segmentation_code(int state);

}  // namespace polychrome
