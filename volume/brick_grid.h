// Dense bricks of a sparse float grid, for the single-field sampler's hot loop. Every 8^3
// block of voxels that holds a leaf, or borders one, is stored as a 9^3 brick: the block
// plus a one-voxel apron on its +x, +y and +z faces, which is all a trilinear cell needs.
// Blocks are found through a dense table over the blocks' bounding box; blocks whose 9^3
// voxels all share one value (tiles, background) store only that value. A trilinear sample
// is then one table load and eight brick loads, no tree descent and no accessor cache.
// The arithmetic is NanoVDB's cached trilinear sampler's, operation for operation (double
// floor and fraction, float lerps along z, then y, then x), so both give the same bits.
// Private to volume/*.cpp (the builder reads OpenVDB); immutable and shareable across threads.
#pragma once

#include <openvdb/openvdb.h>

#include "volume/masked_field.h"
#include "volume/packet_march.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace mfrt::volume {

class BrickGrid {
 public:
  static constexpr int kBlock = 8;            ///< voxels per block edge (an OpenVDB leaf)
  static constexpr int kEdge = kBlock + 1;    ///< brick edge: the block and its +apron
  static constexpr int kBrickValues = kEdge * kEdge * kEdge;

  /// Bricks of `grid`, or null when they would need more than `maxBytes` (the caller then
  /// samples the grid another way). Reads the grid with OpenVDB accessors, in parallel.
  static std::shared_ptr<const BrickGrid> build(const openvdb::FloatGrid& grid,
                                                std::size_t maxBytes);
  /// Bricks of an integer field: each voxel stored as the float its reads give (the masked
  /// sub-field value, volume_impl.h integerFieldValue), so cells read the same values.
  static std::shared_ptr<const BrickGrid> build(const openvdb::Int64Grid& grid,
                                                const std::optional<MaskedField>& mask,
                                                std::size_t maxBytes);

  /// Upper bound of the bytes build() allocates for `grid` (the same arguments), computed
  /// without allocating, for the memory check before a volume is built (issue 19).
  static double estimateBytes(const openvdb::FloatGrid& grid, std::size_t maxBytes);
  static double estimateBytes(const openvdb::Int64Grid& grid, const std::optional<MaskedField>& mask,
                              std::size_t maxBytes);

  /// Trilinear value at index-space point (x, y, z); the grid's background outside.
  float sample(double x, double y, double z) const noexcept {
    const Cell c = locate(x, y, z);
    if (!c.voxels) return c.constant;  // all eight corners equal
    const float* v = c.voxels;
    const double u = x - c.floor[0], w1 = y - c.floor[1], w2 = z - c.floor[2];
    const auto lerp = [](float a, float b, double t) { return a + float(t) * (b - a); };
    constexpr int dz = 1, dy = kEdge, dx = kEdge * kEdge;
    return lerp(lerp(lerp(v[0], v[dz], w2), lerp(v[dy], v[dy + dz], w2), w1),
                lerp(lerp(v[dx], v[dx + dz], w2), lerp(v[dx + dy], v[dx + dy + dz], w2), w1), u);
  }

  /// The eight voxel values of the cell whose lower corner is floor(x, y, z), x fastest:
  /// (0,0,0), (1,0,0), (0,1,0), (1,1,0), (0,0,1), (1,0,1), (0,1,1), (1,1,1); the same values
  /// an accessor reads there (the background outside). For gradients of the interpolant.
  void cellCorners(double x, double y, double z, float out[8]) const noexcept {
    const Cell c = locate(x, y, z);
    for (int k = 0; k < 8; ++k)
      out[k] = c.voxels ? c.voxels[(k & 1) * kEdge * kEdge + ((k >> 1) & 1) * kEdge + (k >> 2)]
                        : c.constant;
  }

  /// [min, max] of the 5^3 voxels [o, o + 4]^3 that the cells with lower corners in the
  /// 4^3 sub-block at voxel o (a multiple of 4) read: all inside the brick of o's block
  /// (its apron included), or one value where that block is constant or outside the table.
  /// False (lo, hi unset) when a value is not finite: the caller keeps a coarser bound.
  /// For the error-controlled rule's sub-block bounds (extinction_bounds.h).
  bool subBlockRange(int ox, int oy, int oz, float& lo, float& hi) const noexcept {
    const Cell c = locate(double(ox), double(oy), double(oz));
    if (!c.voxels) {
      lo = hi = c.constant;
      return std::isfinite(c.constant);
    }
    float l = c.voxels[0], h = c.voxels[0];
    bool finite = true;
    for (int a = 0; a <= 4; ++a)
      for (int b = 0; b <= 4; ++b) {
        const float* row = c.voxels + (a * kEdge + b) * kEdge;
        for (int k = 0; k <= 4; ++k) {
          finite = finite && std::isfinite(row[k]);
          l = std::min(l, row[k]);
          h = std::max(h, row[k]);
        }
      }
    lo = l;
    hi = h;
    return finite;
  }

  /// floor(v) for |v| < 2^31: truncation and a correction, exactly std::floor's value there,
  /// without a libm call on CPUs whose baseline (SSE2) has no rounding instruction.
  static double floorInRange(double v) noexcept {
    const double t = double(static_cast<std::int32_t>(v));
    return t == v ? v : (t > v ? t - 1.0 : t);  // integral v (also -0.0) is its own floor
  }

  /// The storage as raw arrays, for the packet kernel's gathers (valid while this lives).
  BrickView view() const noexcept {
    BrickView v;
    v.bricks = m_bricks.empty() ? nullptr : m_bricks.data();
    v.slots = m_slots.empty() ? nullptr : m_slots.data();
    v.constants = m_constants.empty() ? nullptr : m_constants.data();
    v.background = m_background;
    for (int a = 0; a < 3; ++a) {
      v.voxelOrigin[a] = m_voxelOrigin[a];
      v.blocks[a] = std::int64_t(m_blocks[a]);
      v.cellLo[a] = m_cellLo[a];
      v.cellHi[a] = m_cellHi[a];
    }
    return v;
  }

  /// Bricks stored (blocks holding or bordering a leaf, or straddling two tile values).
  std::size_t brickCount() const { return m_bricks.size() / kBrickValues; }
  /// Memory held, bytes.
  std::size_t bytes() const {
    return m_bricks.size() * sizeof(float) + m_slots.size() * sizeof(std::int32_t);
  }

 private:
  /// The cell containing a point: its lower corner's voxel in its brick, or (voxels null)
  /// the one value all its corners share.
  struct Cell {
    const float* voxels = nullptr;
    float constant = 0.0f;
    double floor[3] = {0, 0, 0};  ///< floor(x, y, z) (when voxels is set)
  };

  Cell locate(double x, double y, double z) const noexcept {
    Cell c;
    // Range check in double before any integer conversion: far or NaN points are outside.
    // The bounds are integers, so floor(x) >= lo is x >= lo and floor(x) < hi is x < hi.
    if (!(x >= m_cellLo[0] && x < m_cellHi[0] && y >= m_cellLo[1] && y < m_cellHi[1] &&
          z >= m_cellLo[2] && z < m_cellHi[2])) {
      c.constant = m_background;
      return c;
    }
    c.floor[0] = floorInRange(x);
    c.floor[1] = floorInRange(y);
    c.floor[2] = floorInRange(z);
    const int i = int(c.floor[0]) - m_voxelOrigin[0], j = int(c.floor[1]) - m_voxelOrigin[1],
              k = int(c.floor[2]) - m_voxelOrigin[2];
    const std::int32_t slot = m_slots[(std::size_t(k >> 3) * m_blocks[1] + std::size_t(j >> 3)) *
                                          m_blocks[0] +
                                      std::size_t(i >> 3)];
    if (slot < 0) {
      c.constant = m_constants[std::size_t(-1 - slot)];
      return c;
    }
    c.voxels = m_bricks.data() + std::size_t(slot) * kBrickValues +
               ((i & 7) * kEdge + (j & 7)) * kEdge + (k & 7);
    return c;
  }

  BrickGrid() = default;
  template <class GridT, class Value>
  static std::shared_ptr<const BrickGrid> buildFrom(const GridT& grid, const Value& value,
                                                    std::size_t maxBytes);
  template <class GridT, class Value>
  static double estimateFrom(const GridT& grid, const Value& value, std::size_t maxBytes);

  float m_background = 0.0f;
  int m_voxelOrigin[3] = {0, 0, 0};  ///< first voxel of the table (a block corner)
  std::size_t m_blocks[3] = {0, 0, 0};  ///< table size in blocks
  double m_cellLo[3] = {0, 0, 0}, m_cellHi[3] = {0, 0, 0};  ///< cells covered: [lo, hi)
  std::vector<std::int32_t> m_slots;    ///< >= 0: brick index; < 0: -1 - constant index
  std::vector<float> m_constants;
  std::vector<float> m_bricks;          ///< kBrickValues per brick, z fastest, then y, x
};

}  // namespace mfrt::volume
