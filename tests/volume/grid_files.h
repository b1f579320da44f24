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

}  // namespace mfrt::testing
