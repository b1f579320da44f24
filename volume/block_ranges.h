// Per-field value ranges over 8^3 blocks of index space (the leaf nodes of OpenVDB's
// trees, tiles split into leaf-sized blocks), computed once per volume at load. They feed
// empty-space skipping (opacity_bound.h): a block whose decoded opacity is bounded by zero
// is never integrated. Ranges cover every stored voxel value of the block, active or not,
// because interpolation reads inactive voxels too.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/math.h"

namespace mfrt::volume {

class Volume;

/// Value ranges of every field over the volume's occupied blocks. Immutable; shareable.
struct BlockRanges {
  static constexpr int kBlockSize = 8;  ///< voxels per block edge (the OpenVDB leaf size)

  std::size_t fieldCount = 0;
  std::vector<IVec3> origins;  ///< block origins, index space, multiples of kBlockSize
  /// ranges[b * fieldCount + f] = [min, max] of field f over block b's voxels; a field
  /// without data in the block holds its background there.
  std::vector<Vec2> ranges;
  /// labelSets[b * fieldCount + f]: bit v set when some voxel of the block holds exactly the
  /// value v in [0, 63] (segmentation labels); 0 when a value is not such an integer. Exact
  /// sets keep a block with labels {0, 2} from looking like it could hold label 1.
  std::vector<std::uint64_t> labelSets;
  std::vector<float> background;  ///< per field: the value of voxels outside every block
  /// True when a field has tiles too large to enumerate as blocks (> 128^3 voxels): the
  /// ranges are then incomplete and skipping must fall back to the volume's bounds.
  bool incomplete = false;
  DMat4 indexToWorld{1.0};  ///< the volume's affine transform, column vectors
};

/// The label-set bit of value `v`, or 0 when v is not an integer in [0, 63].
inline std::uint64_t labelBit(float v) {
  return (v >= 0.0f && v <= 63.0f && v == float(int(v))) ? std::uint64_t{1} << int(v) : 0u;
}

/// Walks every field's tree (leaves and active tiles). Cost: one pass over the voxels.
std::shared_ptr<const BlockRanges> computeBlockRanges(const Volume& volume);

}  // namespace mfrt::volume
