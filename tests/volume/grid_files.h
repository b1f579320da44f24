// Writes small .vdb files with known voxels for the volume tests, so they need no
// downloaded data. The only volume-test translation unit that includes OpenVDB.
#pragma once

#include <string>

namespace mfrt::testing {

/// Voxel size 0.5, voxels (0..3)^3 active unless noted, grids in this order:
///  0 "density"     float  2.0
///  1 "temperature" double 0.25
///  2 "labels"      int32  x + 1 (1..4)
///  3 "packed"      int64  0xABCD
///  4 "flag"        bool   true
///  5 "velocity"    vec3s  (3, -4, 0) (magnitude 5)
///  6 "dup"         float  1.0
///  7 "dup"         float  3.0
void writeMultiGridVdb(const std::string& path);

/// Voxel size 1: "ramp" float = 10 x on x in [0, 3], y, z in [-1, 2]; "edge" float: 0 at
/// x = 0 and 100 at x = 1 (section 5's boundary), y, z in [-1, 2]; "label" int32: 1 at
/// x = 0 and 2 at x = 1 on the same y, z.
void writeSamplingVdb(const std::string& path);

/// Two float grids "a" (voxel size 1) and "b" (voxel size 2).
void writeMismatchedVdb(const std::string& path);

/// Files of one grid each for the lattice tests (tests/scenes/field_lattices_test.cpp), in `dir`:
///  colour.vdb          "c": 0.5 + 0.09 x + 0.07 y - 0.06 z at voxel size 0.05, on [-1.3, 1.3]^3
///  colour_shifted.vdb  "c": the same function, lattice shifted by half a voxel (0.025)
///  density_coarse.vdb  "d": a Gaussian blob at voxel size 0.1 (active above 0.01)
///  density_fine.vdb    "d": the coarse grid's trilinear interpolant at the voxel centres of 0.05
void writeLatticeVdbs(const std::string& dir);

}  // namespace mfrt::testing
