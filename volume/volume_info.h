// `mfrt info`: a summary of every grid in a .vdb file, read through OpenVDB but returned in
// mfrt types so the tool needs no OpenVDB headers. Grids are listed in file order with their
// index, because a file may hold several grids of one name (OpenVDB keeps them apart).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/math.h"

namespace mfrt::volume {

/// What `mfrt info` prints about one grid.
struct GridSummary {
  int index = 0;                ///< position in the file, from 0
  std::string name;
  bool duplicateName = false;   ///< another grid of the file has the same name
  std::string valueType;        ///< OpenVDB's type name: "float", "int32", "vec3s", "bool", ...
  std::string gridClass;        ///< "unknown", "level set", "fog volume", "staggered"
  std::uint64_t activeVoxels = 0;
  bool empty = true;            ///< no active voxels: the bounds and range below are unset
  IVec3 indexMin{0}, indexMax{0};  ///< inclusive index box of the active voxels
  Box3 worldBounds;             ///< world box of the active voxels' cells (centres +- half a voxel)
  DVec3 voxelSize{0.0};         ///< world length of a voxel edge along i, j, k
  bool hasRange = false;        ///< false for types without an order (bool, mask, unknown)
  double minValue = 0.0, maxValue = 0.0;  ///< over active values; vec3 grids: their magnitude
  std::vector<std::pair<std::string, std::string>> metadata;  ///< other grid metadata as text
};

/// Reads all grids of `path` and summarises them. Throws IoError (missing or unreadable file,
/// not a .vdb).
std::vector<GridSummary> readVdbInfo(const std::string& path);

/// Formats summaries as the text `mfrt info` prints: one block per grid, duplicates marked.
std::string formatVdbInfo(const std::string& path, const std::vector<GridSummary>& grids);

}  // namespace mfrt::volume
