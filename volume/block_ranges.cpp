// See block_ranges.h. Leaves are read through their value buffers (all 512 values), tiles
// of the leaf-parent level (128^3) are split into 8^3 blocks; larger tiles mark the
// ranges incomplete rather than enumerating millions of blocks.
#include "volume/block_ranges.h"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <limits>
#include <optional>
#include <unordered_map>

#include "volume/field_lattice.h"
#include "volume/volume_impl.h"

namespace mfrt::volume {
namespace {

struct BlockKey {
  std::size_t operator()(const openvdb::Coord& c) const {
    return std::size_t(c.x()) * 73856093u ^ std::size_t(c.y()) * 19349663u ^
           std::size_t(c.z()) * 83492791u;
  }
};

constexpr float kUnset = std::numeric_limits<float>::quiet_NaN();
/// Reference blocks one node (leaf or tile) of a field on another lattice may fill: beyond,
/// the ranges are marked incomplete and skipping falls back to the volume's box.
constexpr double kMaxMappedBlocks = 1 << 16;
// Label-set states while collecting (the finished sets use 0 for "not labels").
constexpr std::uint64_t kUnsetLabels = 0;
constexpr std::uint64_t kNotLabels = ~std::uint64_t{0};

class Collector {
 public:
  explicit Collector(std::size_t fields) : m_fields(fields) {}

  /// Widens field f's range in the block at `origin` by [lo, hi] and its label set by `labels`
  /// (kNotLabels when some value is not a small integer).
  void add(const openvdb::Coord& origin, std::size_t f, float lo, float hi, std::uint64_t labels) {
    auto [it, fresh] = m_index.try_emplace(origin, m_origins.size());
    if (fresh) {
      m_origins.push_back(origin);
      m_ranges.resize(m_ranges.size() + m_fields, Vec2(kUnset));
      m_labels.resize(m_labels.size() + m_fields, kUnsetLabels);
    }
    std::uint64_t& set = m_labels[it->second * m_fields + f];
    set = (set == kUnsetLabels) ? labels : ((set == kNotLabels || labels == kNotLabels) ? kNotLabels : set | labels);
    Vec2& r = m_ranges[it->second * m_fields + f];
    if (std::isnan(r.x)) {
      r = Vec2(lo, hi);
    } else {
      r.x = std::min(r.x, lo);
      r.y = std::max(r.y, hi);
    }
  }

  /// Widens field f's range by [lo, hi] (and its background `bg`: the field's reads near its
  /// data's edge mix in background voxels) in every reference block holding a cell whose
  /// samples can read a voxel of `voxels`, a box of the field's own lattice (field_lattice.h).
  /// Returns false, adding nothing, when the box covers more reference blocks than
  /// kMaxMappedBlocks (a field far coarser than the reference): the ranges are then incomplete.
  bool addMapped(const openvdb::CoordBBox& voxels, const LatticeMap& toReference, std::size_t f, float lo,
                 float hi, std::uint64_t labels, float bg) {
    const std::uint64_t bgBit = labelBit(bg);
    const std::uint64_t l = (labels == kNotLabels || bgBit == 0) ? kNotLabels : labels | bgBit;
    const openvdb::CoordBBox cells = referenceCellsReading(voxels, toReference);
    constexpr int B = BlockRanges::kBlockSize;
    const auto block = [](int v) { return (v >> 3) * B; };
    double blocks = 1.0;
    for (int a = 0; a < 3; ++a) blocks *= double((cells.max()[a] >> 3) - (cells.min()[a] >> 3) + 1);
    if (blocks > kMaxMappedBlocks) return false;
    for (int z = block(cells.min().z()); z <= cells.max().z(); z += B)
      for (int y = block(cells.min().y()); y <= cells.max().y(); y += B)
        for (int x = block(cells.min().x()); x <= cells.max().x(); x += B)
          add(openvdb::Coord(x, y, z), f, std::min(lo, bg), std::max(hi, bg), l);
    return true;
  }

  /// `toReference`: null when the grid is on the reference lattice (its blocks are the
  /// reference's); else the map of its index space to the reference's.
  template <class Grid, class ToField>
  void addGrid(const Grid& grid, std::size_t f, const ToField& toField, bool& incomplete,
               const LatticeMap* toReference = nullptr, float bg = 0.0f) {
    using TreeT = typename Grid::TreeType;
    for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf) {
      float lo = std::numeric_limits<float>::infinity(), hi = -lo;
      std::uint64_t labels = 0;
      bool allLabels = true;
      for (openvdb::Index i = 0; i < TreeT::LeafNodeType::SIZE; ++i) {
        const float v = toField(leaf->getValue(i));
        const std::uint64_t bit = labelBit(v);
        labels |= bit;
        allLabels = allLabels && bit != 0;
        if (std::isnan(v)) {  // a table maps NaN like a value below its range
          lo = -std::numeric_limits<float>::infinity();
          continue;
        }
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      if (hi < lo) hi = lo;  // all NaN
      if (toReference) {
        if (!addMapped(leaf->getNodeBoundingBox(), *toReference, f, lo, hi, allLabels ? labels : kNotLabels, bg))
          incomplete = true;
      } else {
        add(leaf->origin(), f, lo, hi, allLabels ? labels : kNotLabels);
      }
    }
    for (auto it = grid.tree().cbeginValueOn(); it; ++it) {
      if (!it.isTileValue()) continue;
      const openvdb::CoordBBox box = it.getBoundingBox();
      const openvdb::Coord dim = box.dim();
      if (dim.x() > 128 || dim.y() > 128 || dim.z() > 128) {
        incomplete = true;
        continue;
      }
      const float v = toField(*it);
      const std::uint64_t labels = labelBit(v) ? labelBit(v) : kNotLabels;
      if (toReference) {
        if (!addMapped(box, *toReference, f, v, v, labels, bg)) incomplete = true;
        continue;
      }
      for (int z = box.min().z(); z <= box.max().z(); z += BlockRanges::kBlockSize)
        for (int y = box.min().y(); y <= box.max().y(); y += BlockRanges::kBlockSize)
          for (int x = box.min().x(); x <= box.max().x(); x += BlockRanges::kBlockSize)
            add(openvdb::Coord(x, y, z), f, v, v, labels);
    }
  }

  std::shared_ptr<BlockRanges> finish(const std::vector<float>& background) {
    auto out = std::make_shared<BlockRanges>();
    out->fieldCount = m_fields;
    out->background = background;
    // Deterministic order (the map's order depends on hashing): sort by origin.
    std::vector<std::size_t> order(m_origins.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      const openvdb::Coord &ca = m_origins[a], &cb = m_origins[b];
      return std::make_tuple(ca.z(), ca.y(), ca.x()) < std::make_tuple(cb.z(), cb.y(), cb.x());
    });
    for (std::size_t i : order) {
      const openvdb::Coord& c = m_origins[i];
      out->origins.emplace_back(c.x(), c.y(), c.z());
      for (std::size_t f = 0; f < m_fields; ++f) {
        const Vec2 r = m_ranges[i * m_fields + f];
        const std::uint64_t set = m_labels[i * m_fields + f];
        const bool unset = std::isnan(r.x);
        out->ranges.push_back(unset ? Vec2(background[f]) : r);
        out->labelSets.push_back(unset ? labelBit(background[f]) : (set == kNotLabels ? 0 : set));
      }
    }
    return out;
  }

 private:
  std::size_t m_fields;
  std::unordered_map<openvdb::Coord, std::size_t, BlockKey> m_index;
  std::vector<openvdb::Coord> m_origins;
  std::vector<Vec2> m_ranges;
  std::vector<std::uint64_t> m_labels;
};

}  // namespace

std::shared_ptr<const BlockRanges> computeBlockRanges(const Volume& volume) {
  const Volume::Impl& impl = volume.impl();
  Collector collector(volume.fieldCount());
  std::vector<float> background;
  bool incomplete = false;
  for (std::size_t f = 0; f < volume.fieldCount(); ++f) {
    const FieldStorage& s = impl.fields[f];
    background.push_back(float(volume.field(f).background));
    // A field on another lattice lands in every reference block whose samples can read it.
    std::optional<LatticeMap> toReference;
    if (!s.onReferenceLattice) toReference.emplace(*s.transform, *impl.transform);
    const LatticeMap* map = toReference ? &*toReference : nullptr;
    if (s.floatGrid) {
      collector.addGrid(*s.floatGrid, f, [](float v) { return v; }, incomplete, map, background.back());
    } else if (s.intGrid) {
      const auto& mask = s.mask;
      collector.addGrid(*s.intGrid, f, [&mask](std::int64_t v) { return integerFieldValue(v, mask); },
                        incomplete, map, background.back());
    }
  }
  std::shared_ptr<BlockRanges> out = collector.finish(background);
  out->incomplete = incomplete;
  // OpenVDB matrices are row-vector (p' = p M); store the column-vector transpose.
  const openvdb::Mat4d m = impl.transform->baseMap()->getAffineMap()->getMat4();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out->indexToWorld[r][c] = m(r, c);
  return out;
}

}  // namespace mfrt::volume
