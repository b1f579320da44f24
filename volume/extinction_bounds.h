// Upper bounds of the extinction kappa a sample can have, per 8^3 block of index space, from
// the decoder-aware opacity bounds of empty-space skipping (opacity_bound.h) through the
// optical model, and, where every field the decoder reads has bricks on the reference lattice,
// per 4^3 sub-block from the sub-block's own voxel ranges (tighter: a thin feature marks the
// sub-blocks it crosses, not whole blocks). The error-controlled adaptive rule (core/ray_marcher.h) uses them to leave a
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
class Volume;
class VolumeClassifier;

/// Dense per-block extinction bounds over the blocks' bounding box. Immutable; shareable.
class ExtinctionBounds {
 public:
  /// Null when the opacity bounds fell back (ranges incomplete, background visible) or the
  /// box of blocks is too large to hold densely. With `volume` (the one `ranges` describe),
  /// sub-block bounds too, where its fields allow (see above) and the box of sub-blocks fits.
  static std::shared_ptr<const ExtinctionBounds> build(const BlockRanges& ranges,
                                                       const VolumeClassifier& classifier,
                                                       const OpticalModel& model,
                                                       const Volume* volume = nullptr);

  /// Largest extinction (per world unit) of any sample whose cell corner floor(p) lies in the
  /// index box [lo, hi] (inclusive, voxels); +inf where a bound is infinite (opacity 1).
  /// `oneBlock`: the box lies in one block (one sub-block, with sub-block bounds), so every
  /// box inside it has the same bound. Inline: the error-controlled march asks once per span.
  float maxOverCells(const IVec3& lo, const IVec3& hi, bool& oneBlock) const {
    if (!m_subKappa.empty()) return maxOver(m_subKappa, m_lowBlock * 2, m_dims * 2, shift(lo, 2), shift(hi, 2), oneBlock);
    return maxOver(m_kappa, m_lowBlock, m_dims, shift(lo, 3), shift(hi, 3), oneBlock);
  }

  /// Whether build() with `volume` makes sub-block bounds for `classifier`: every field a
  /// decoder slot reads has bricks on the reference lattice.
  static bool subBlocksPossible(const Volume& volume, const VolumeClassifier& classifier);

  /// True when the 4^3 sub-block bounds were built.
  bool hasSubBlocks() const { return !m_subKappa.empty(); }

  /// Bytes held (memory accounting).
  std::size_t bytes() const { return (m_kappa.size() + m_subKappa.size()) * sizeof(float); }

  /// The bytes build() will hold for these ranges, before anything is allocated (the memory
  /// estimate at load, issue 19): the dense box of the blocks and their - neighbours, 4 bytes
  /// per block, and with `subBlocks` 8 more per block for the sub-block bounds; 0 when the box
  /// is beyond the cap (no bounds are built) or the ranges are incomplete. Exact unless the
  /// background is visible (then nothing is built: an over-estimate) or the fields allow no
  /// sub-block bounds (an over-estimate too).
  static double estimateBytes(const BlockRanges& ranges, bool subBlocks = false);

 private:
  /// floor(v / 2^bits) per component (arithmetic shift: negative coordinates too).
  static IVec3 shift(const IVec3& v, int bits) { return IVec3(v.x >> bits, v.y >> bits, v.z >> bits); }

  /// The largest of `kappa` (a dense box at `low`, `dims`) over cells [l, h] of its units.
  static float maxOver(const std::vector<float>& kappa, const IVec3& low, const IVec3& dims, const IVec3& l,
                       const IVec3& h, bool& one) {
    one = l == h;
    const IVec3 bl = glm::max(l - low, IVec3(0));
    const IVec3 bh = glm::min(h - low, dims - IVec3(1));
    float m = 0.0f;  // outside the box every voxel is background, whose bound is 0 here
    for (int z = bl.z; z <= bh.z; ++z)
      for (int y = bl.y; y <= bh.y; ++y) {
        const float* row = &kappa[(std::size_t(z) * dims.y + y) * dims.x];
        for (int x = bl.x; x <= bh.x; ++x) m = std::max(m, row[x]);
      }
    return m;
  }

  IVec3 m_lowBlock{0};  ///< block coordinates (index / 8) of m_kappa[0]
  IVec3 m_dims{0};      ///< blocks along x, y, z
  std::vector<float> m_kappa;     ///< per block, x fastest; outside the box the background's bound, 0
  std::vector<float> m_subKappa;  ///< per 4^3 sub-block over the same box (2 m_dims), or empty
};

}  // namespace mfrt::volume
