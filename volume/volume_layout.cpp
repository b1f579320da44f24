// See volume_layout.h. Leaves give their onVoxelCount(); active tiles give 512 per block.
#include "volume/volume_layout.h"

#include <algorithm>
#include <map>
#include <optional>
#include <tuple>

#include "volume/field_lattice.h"
#include "volume/volume_impl.h"

namespace mfrt::volume {
namespace {

using Key = std::tuple<int, int, int>;

/// Adds `weight` to every reference block whose samples can read a voxel of `voxels`, a box of
/// a field on another lattice (field_lattice.h): so a brick's ghost region covers it.
void addMapped(const openvdb::CoordBBox& voxels, const LatticeMap& toReference, std::uint64_t weight,
               std::map<Key, std::uint64_t>& weights) {
  const openvdb::CoordBBox cells = referenceCellsReading(voxels, toReference);
  constexpr int kB = OccupiedLayout::kBlockSize;
  const auto block = [](int v) { return (v >> 3) * kB; };
  double blocks = 1.0;
  for (int a = 0; a < 3; ++a) blocks *= double((cells.max()[a] >> 3) - (cells.min()[a] >> 3) + 1);
  if (blocks > double(1 << 16)) return;  // weights only balance the bricks: a far coarser field is left out
  for (int z = block(cells.min().z()); z <= cells.max().z(); z += kB)
    for (int y = block(cells.min().y()); y <= cells.max().y(); y += kB)
      for (int x = block(cells.min().x()); x <= cells.max().x(); x += kB) weights[Key(x, y, z)] += weight;
}

/// `toReference`: null on the reference lattice, else the map of the grid's index space to it.
template <class GridT>
void addGrid(const GridT& grid, std::map<Key, std::uint64_t>& weights, const LatticeMap* toReference) {
  for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf) {
    const openvdb::Coord o = leaf->origin();
    if (toReference) addMapped(leaf->getNodeBoundingBox(), *toReference, leaf->onVoxelCount(), weights);
    else weights[Key(o.x(), o.y(), o.z())] += leaf->onVoxelCount();
  }
  constexpr int kB = OccupiedLayout::kBlockSize;
  for (auto it = grid.tree().cbeginValueOn(); it; ++it) {
    if (!it.isTileValue()) continue;
    const openvdb::CoordBBox box = it.getBoundingBox();
    const openvdb::Coord dim = box.dim();
    if (dim.x() > 128 || dim.y() > 128 || dim.z() > 128) continue;
    if (toReference) {
      addMapped(box, *toReference, std::uint64_t(box.volume()), weights);
      continue;
    }
    for (int z = box.min().z(); z <= box.max().z(); z += kB)
      for (int y = box.min().y(); y <= box.max().y(); y += kB)
        for (int x = box.min().x(); x <= box.max().x(); x += kB) weights[Key(x, y, z)] += kB * kB * kB;
  }
}

}  // namespace

OccupiedLayout occupiedLayout(const Volume& volume) {
  const Volume::Impl& impl = volume.impl();
  std::map<Key, std::uint64_t> weights;
  for (const FieldStorage& s : impl.fields) {
    std::optional<LatticeMap> toReference;
    if (!s.onReferenceLattice) toReference.emplace(*s.transform, *impl.transform);
    const LatticeMap* map = toReference ? &*toReference : nullptr;
    if (s.floatGrid) addGrid(*s.floatGrid, weights, map);
    else if (s.intGrid) addGrid(*s.intGrid, weights, map);
  }
  OccupiedLayout out;
  out.blocks.reserve(weights.size());
  for (const auto& [key, w] : weights)
    out.blocks.push_back({IVec3(std::get<0>(key), std::get<1>(key), std::get<2>(key)), w});
  // OpenVDB matrices are row-vector (p' = p M); store the column-vector transpose.
  const openvdb::Mat4d m = impl.transform->baseMap()->getAffineMap()->getMat4();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out.indexToWorld[r][c] = m(r, c);
  return out;
}

}  // namespace mfrt::volume
