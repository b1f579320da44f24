// Building the bricks of brick_grid.h from an OpenVDB float grid: find the region whose
// values differ from the background (leaves and non-background tiles), lay a block table over
// it widened by one block on the low side (a cell just below the region reads its first
// voxels), decide per block whether its 9^3 values can differ, and copy those that can.
#include "volume/brick_grid.h"

#include <algorithm>
#include <cstring>
#include <map>

#include "core/parallel.h"
#include "volume/volume_impl.h"

namespace mfrt::volume {
namespace {

std::int64_t floorDiv8(std::int64_t v) { return v >= 0 ? v / 8 : -((-v + 7) / 8); }

std::uint32_t bitsOf(float v) {
  std::uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

/// The region where a read can differ from the background: leaves and other-valued tiles
/// (`tiles` set when there are such tiles).
template <class TreeT, class Value>
openvdb::CoordBBox occupiedRegion(const TreeT& tree, const Value& value, float background,
                                  bool* tiles = nullptr) {
  openvdb::CoordBBox region;
  openvdb::CoordBBox leaves;
  if (tree.evalLeafBoundingBox(leaves)) region.expand(leaves);
  auto it = tree.cbeginValueAll();
  it.setMaxDepth(TreeT::ValueAllCIter::LEAF_DEPTH - 1);  // tiles only, not voxels
  for (; it; ++it) {
    if (it.isVoxelValue()) continue;
    if (bitsOf(value(*it)) == bitsOf(background)) continue;
    openvdb::CoordBBox box;
    it.getBoundingBox(box);
    region.expand(box);
    if (tiles) *tiles = true;
  }
  return region;
}

}  // namespace

/// The builder for any grid whose voxels `value` turns into the float a read gives.
template <class GridT, class Value>
std::shared_ptr<const BrickGrid> BrickGrid::buildFrom(const GridT& grid, const Value& value,
                                                      std::size_t maxBytes) {
  using openvdb::Coord;
  using TreeT = typename GridT::TreeType;
  const TreeT& tree = grid.tree();
  const float background = value(tree.background());

  const openvdb::CoordBBox region = occupiedRegion(tree, value, background);

  auto out = std::shared_ptr<BrickGrid>(new BrickGrid());
  out->m_background = background;
  if (region.empty()) return out;  // every read is the background

  std::int64_t lo[3], count[3];
  std::size_t blocks = 1;
  for (int a = 0; a < 3; ++a) {
    lo[a] = floorDiv8(region.min()[a]) - 1;
    count[a] = floorDiv8(region.max()[a]) - lo[a] + 1;
    if (count[a] > std::int64_t(maxBytes / sizeof(std::int32_t))) return nullptr;
    blocks *= std::size_t(count[a]);
    if (blocks * sizeof(std::int32_t) > maxBytes) return nullptr;
  }
  for (int a = 0; a < 3; ++a) {
    out->m_voxelOrigin[a] = int(lo[a] * 8);
    out->m_blocks[a] = std::size_t(count[a]);
    out->m_cellLo[a] = double(lo[a] * 8);
    out->m_cellHi[a] = double((lo[a] + count[a]) * 8);
  }
  const std::size_t nx = out->m_blocks[0], ny = out->m_blocks[1], nz = out->m_blocks[2];
  const auto blockIndex = [&](std::size_t x, std::size_t y, std::size_t z) {
    return (z * ny + y) * nx + x;
  };

  std::vector<std::uint8_t> hasLeaf(blocks, 0);
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
    const Coord o = leaf->origin();
    hasLeaf[blockIndex(std::size_t(floorDiv8(o.x()) - lo[0]), std::size_t(floorDiv8(o.y()) - lo[1]),
                       std::size_t(floorDiv8(o.z()) - lo[2]))] = 1;
  }

  // Per block: a brick when it or a +neighbour (whose first voxels are its apron) holds a
  // leaf, or when the tile values of those blocks differ; else the one value it reads.
  std::vector<std::int32_t>& slots = out->m_slots;
  slots.assign(blocks, 0);
  std::vector<Coord> brickOrigins;
  std::map<std::uint32_t, std::int32_t> constantIndex;
  auto acc = grid.getConstAccessor();
  for (std::size_t z = 0; z < nz; ++z)
    for (std::size_t y = 0; y < ny; ++y)
      for (std::size_t x = 0; x < nx; ++x) {
        const Coord origin(out->m_voxelOrigin[0] + int(x) * 8, out->m_voxelOrigin[1] + int(y) * 8,
                           out->m_voxelOrigin[2] + int(z) * 8);
        bool brick = false;
        const float here = value(acc.getValue(origin));
        for (int d = 0; d < 8 && !brick; ++d) {
          const std::size_t bx = x + (d & 1), by = y + ((d >> 1) & 1), bz = z + ((d >> 2) & 1);
          if (bx < nx && by < ny && bz < nz && hasLeaf[blockIndex(bx, by, bz)]) brick = true;
          else if (d && bitsOf(value(acc.getValue(origin.offsetBy(8 * (d & 1), 8 * ((d >> 1) & 1),
                                                                      8 * ((d >> 2) & 1))))) != bitsOf(here))
            brick = true;
        }
        std::int32_t& slot = slots[blockIndex(x, y, z)];
        if (brick) {
          if (brickOrigins.size() >= std::size_t(INT32_MAX)) return nullptr;
          slot = std::int32_t(brickOrigins.size());
          brickOrigins.push_back(origin);
        } else {
          auto [found, inserted] = constantIndex.emplace(bitsOf(here), std::int32_t(out->m_constants.size()));
          if (inserted) out->m_constants.push_back(here);
          slot = -1 - found->second;
        }
      }

  const std::size_t brickBytes = brickOrigins.size() * kBrickValues * sizeof(float);
  if (brickBytes + blocks * sizeof(std::int32_t) > maxBytes) return nullptr;
  out->m_bricks.resize(brickOrigins.size() * kBrickValues);
  float* bricks = out->m_bricks.data();
  const int brickCount = int(std::min<std::size_t>(brickOrigins.size(), INT32_MAX));
  core::parallelForTiles(brickCount, 1, 64, 0, [&](const core::TileRect& r) {
    auto reader = grid.getConstAccessor();  // accessors cache, so one per task
    for (int b = r.x0; b < r.x1; ++b) {
      float* v = bricks + std::size_t(b) * kBrickValues;
      const Coord o = brickOrigins[std::size_t(b)];
      for (int i = 0; i < kEdge; ++i)
        for (int j = 0; j < kEdge; ++j)
          for (int k = 0; k < kEdge; ++k) *v++ = value(reader.getValue(o.offsetBy(i, j, k)));
    }
  });
  return out;
}

/// An upper bound of what buildFrom allocates, without allocating: the block table and leaf
/// flags, and a brick for each block that holds or borders a leaf (at most 8 per leaf; every
/// block when tiles of other values may straddle blocks); when those exceed `maxBytes` the
/// builder gives up after the table and the brick list.
template <class GridT, class Value>
double BrickGrid::estimateFrom(const GridT& grid, const Value& value, std::size_t maxBytes) {
  const auto& tree = grid.tree();
  bool tiles = false;
  const openvdb::CoordBBox region = occupiedRegion(tree, value, value(tree.background()), &tiles);
  if (region.empty()) return 0.0;
  double blocks = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double count = double(floorDiv8(region.max()[a]) - (floorDiv8(region.min()[a]) - 1) + 1);
    if (count > double(maxBytes / sizeof(std::int32_t))) return 0.0;
    blocks *= count;
  }
  const double table = blocks * sizeof(std::int32_t);
  if (table > double(maxBytes)) return 0.0;  // refused before anything is allocated
  const double bricks = std::min(blocks, tiles ? blocks : 8.0 * double(tree.leafCount()));
  const double list = table + blocks + bricks * sizeof(openvdb::Coord);  // slots, flags, origins
  const double brickBytes = bricks * kBrickValues * sizeof(float);
  return table + brickBytes > double(maxBytes) ? list : list + brickBytes;
}

double BrickGrid::estimateBytes(const openvdb::FloatGrid& grid, std::size_t maxBytes) {
  return estimateFrom(grid, [](float v) { return v; }, maxBytes);
}

double BrickGrid::estimateBytes(const openvdb::Int64Grid& grid, const std::optional<MaskedField>& mask,
                                std::size_t maxBytes) {
  return estimateFrom(grid, [&mask](std::int64_t v) { return integerFieldValue(v, mask); }, maxBytes);
}

std::shared_ptr<const BrickGrid> BrickGrid::build(const openvdb::FloatGrid& grid,
                                                  std::size_t maxBytes) {
  return buildFrom(grid, [](float v) { return v; }, maxBytes);
}

std::shared_ptr<const BrickGrid> BrickGrid::build(const openvdb::Int64Grid& grid,
                                                  const std::optional<MaskedField>& mask,
                                                  std::size_t maxBytes) {
  return buildFrom(grid, [&mask](std::int64_t v) { return integerFieldValue(v, mask); }, maxBytes);
}

}  // namespace mfrt::volume
