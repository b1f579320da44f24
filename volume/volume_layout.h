// Where a volume's data lies, as data-parallel rendering splits it (issue 21): its occupied
// 8^3 blocks (OpenVDB leaf nodes; active tiles split into blocks) weighted by their active
// voxels over all fields, for the k-d decomposition of core/kd_decomposition.h. One pass
// over the trees' nodes (leaf voxel masks counted, no voxel values read).
#pragma once

#include <cstdint>
#include <vector>

#include "core/kd_decomposition.h"
#include "core/math.h"
#include "volume/field.h"

namespace mfrt::volume {

class Volume;

/// A volume's occupied blocks and its index-to-world transform.
struct OccupiedLayout {
  static constexpr int kBlockSize = 8;      ///< voxels per block edge (the OpenVDB leaf size)
  std::vector<core::WeightedBlock> blocks;  ///< sorted by origin; weight = active voxels summed over fields
  DMat4 indexToWorld{1.0};                  ///< column vectors, as BlockRanges::indexToWorld
};

/// The occupied blocks of every field of `volume`. Tiles larger than 128^3 voxels are counted
/// as one block per 8^3 up to that size (as block_ranges.h does).
OccupiedLayout occupiedLayout(const Volume& volume);

/// The same layout for the volume the fields `sources` describe, before any voxel is read:
/// .vdb grids through their topology alone (io::File's delayed loading: masks and tiles, no
/// values), procedural fields generated. So that every process of a data-parallel render can
/// split the volume and then read only its brick (volume_partition.h). Sources that cannot be
/// resolved (a missing file or grid, 'from' fields) are left out: loading the scene reports them
/// where they are. Throws IoError for a file that exists but cannot be read.
OccupiedLayout sourceLayout(const std::vector<FieldDesc>& sources);

/// Active voxels this process holds, summed over the fields' grids as occupiedLayout weighs
/// them: with a partition (volume_partition.h) its brick's and the ghosts', else the whole
/// volume's.
std::uint64_t loadedActiveVoxels(const Volume& volume);

}  // namespace mfrt::volume
