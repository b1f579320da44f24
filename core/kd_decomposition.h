// The brick decomposition of data-parallel rendering (issue 21, docs/distributed.md): a k-d
// tree over a volume's occupied blocks (OpenVDB leaf nodes, 8^3 voxels), split until there is
// one brick per rank, each split on a block boundary of the longest axis where the active
// voxel counts of the two sides are closest to the ranks they go to. Leaves cover all of index
// space (the outermost sides are unbounded), so every sample position has exactly one brick.
// Pure geometry on integer blocks: no OpenVDB here (volume/ lists the blocks).
#pragma once

#include <cstdint>
#include <vector>

#include "core/math.h"

namespace mfrt::core {

/// One occupied block: its origin (index space, a multiple of the block size) and its weight
/// (active voxels).
struct WeightedBlock {
  IVec3 origin{0};
  std::uint64_t weight = 0;
};

/// One brick: the voxels with lower <= index < upper per axis (kUnbounded on an outer side),
/// and the tight box of its blocks.
struct KdBrick {
  static constexpr int kUnbounded = 1 << 30;  ///< |bound| this large: no plane on that side
  IVec3 lower{-kUnbounded}, upper{kUnbounded};
  IVec3 blocksLower{0}, blocksUpper{0};  ///< voxels [blocksLower, blocksUpper) of its blocks (empty: equal)
  std::uint64_t weight = 0;              ///< active voxels
  std::uint64_t blocks = 0;              ///< occupied blocks
};

/// A k-d tree of bricks. Immutable after build; any thread may read it.
class KdDecomposition {
 public:
  /// Splits `blocks` (block edge `blockSize` voxels) into `parts` >= 1 bricks. Deterministic:
  /// the same blocks in any order give the same tree.
  static KdDecomposition build(std::vector<WeightedBlock> blocks, int blockSize, int parts);

  const std::vector<KdBrick>& bricks() const { return m_bricks; }
  /// Bricks front to back along every ray leaving `eye` (index space): at each split the
  /// side holding the eye first. Valid for all rays of a pinhole camera at `eye`.
  std::vector<int> orderFromPoint(const DVec3& eye) const;
  /// Bricks front to back along every ray of direction `direction` (index space): parallel
  /// rays (an orthographic camera).
  std::vector<int> orderAlong(const DVec3& direction) const;
  /// The largest brick weight over the mean (1 = perfect balance).
  double imbalance() const;

 private:
  struct Node {
    int axis = -1;   ///< -1: leaf
    int split = 0;   ///< voxels with index < split on `axis` go to `left`
    int left = -1, right = -1;
    int brick = -1;  ///< leaf: index into m_bricks
  };
  int buildNode(std::vector<WeightedBlock>& blocks, std::size_t begin, std::size_t end, int parts,
                KdBrick cell, int blockSize);
  template <class Front>
  void order(int node, const Front& leftFirst, std::vector<int>& out) const;
  std::vector<Node> m_nodes;
  std::vector<KdBrick> m_bricks;
};

}  // namespace mfrt::core
