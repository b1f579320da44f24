// Upper bounds of the extinction kappa a sample can have, per 8^3 block of index space, from
// the decoder-aware opacity bounds of empty-space skipping (opacity_bound.h) through the
// optical model. The error-controlled adaptive rule (core/ray_marcher.h) uses them to leave a
// span unrefined, without sampling its midpoint, when even its largest possible extinction
// could not make its error exceed its share of the ray's tolerance: thin and empty stretches
// of a visible block cost their base samples only. Unlit kernels only: lighting modulates
// opacity (eq. 14) and is not bounded here.
#pragma once

#include <algorithm>
#include <memory>
#include <vector>

#include "core/math.h"

namespace mfrt::volume {

struct BlockRanges;
struct OpticalModel;
class VolumeClassifier;

/// Dense per-block extinction bounds over the blocks' bounding box. Immutable; shareable.
class ExtinctionBounds {
 public:
  /// Null when the opacity bounds fell back (ranges incomplete, background visible) or the
  /// box of blocks is too large to hold densely.
  static std::shared_ptr<const ExtinctionBounds> build(const BlockRanges& ranges,
                                                       const VolumeClassifier& classifier,
                                                       const OpticalModel& model);

  /// Largest extinction (per world unit) of any sample whose cell corner floor(p) lies in the
  /// index box [lo, hi] (inclusive, voxels); +inf where a bound is infinite (opacity 1).
  /// `oneBlock`: the box lies in one block, so every box inside it has the same bound.
  /// Inline: the error-controlled march asks once per span.
  float maxOverCells(const IVec3& lo, const IVec3& hi, bool& oneBlock) const {
    const IVec3 l = blockOf(lo), h = blockOf(hi);
    oneBlock = l == h;
    const IVec3 bl = glm::max(l - m_lowBlock, IVec3(0));
    const IVec3 bh = glm::min(h - m_lowBlock, m_dims - IVec3(1));
    float m = 0.0f;  // outside the box every voxel is background, whose bound is 0 here
    for (int z = bl.z; z <= bh.z; ++z)
      for (int y = bl.y; y <= bh.y; ++y) {
        const float* row = &m_kappa[(std::size_t(z) * m_dims.y + y) * m_dims.x];
        for (int x = bl.x; x <= bh.x; ++x) m = std::max(m, row[x]);
      }
    return m;
  }

  /// Bytes held (memory accounting).
  std::size_t bytes() const { return m_kappa.size() * sizeof(float); }

  /// The bytes build() will hold for these ranges, before anything is allocated (the memory
  /// estimate at load, issue 19): the dense box of the blocks and their - neighbours, 4 bytes
  /// per block; 0 when the box is beyond the cap (no bounds are built) or the ranges are
  /// incomplete. Exact unless the background is visible (then nothing is built: an over-estimate).
  static double estimateBytes(const BlockRanges& ranges);

 private:
  /// floor(v / 8) per component (arithmetic shift: negative coordinates too).
  static IVec3 blockOf(const IVec3& v) { return IVec3(v.x >> 3, v.y >> 3, v.z >> 3); }

  IVec3 m_lowBlock{0};  ///< block coordinates (index / 8) of m_kappa[0]
  IVec3 m_dims{0};      ///< blocks along x, y, z
  std::vector<float> m_kappa;  ///< x fastest; outside the box the background's bound, 0
};

}  // namespace mfrt::volume
