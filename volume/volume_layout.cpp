// See volume_layout.h. Leaves give their onVoxelCount(); active tiles give 512 per block.
#include "volume/volume_layout.h"

#include <algorithm>
#include <map>
#include <tuple>

#include "volume/volume_impl.h"

namespace mfrt::volume {
namespace {

using Key = std::tuple<int, int, int>;

template <class GridT>
void addGrid(const GridT& grid, std::map<Key, std::uint64_t>& weights) {
  for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf) {
    const openvdb::Coord o = leaf->origin();
    weights[Key(o.x(), o.y(), o.z())] += leaf->onVoxelCount();
  }
  constexpr int kB = OccupiedLayout::kBlockSize;
  for (auto it = grid.tree().cbeginValueOn(); it; ++it) {
    if (!it.isTileValue()) continue;
    const openvdb::CoordBBox box = it.getBoundingBox();
    const openvdb::Coord dim = box.dim();
    if (dim.x() > 128 || dim.y() > 128 || dim.z() > 128) continue;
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
    if (s.floatGrid) addGrid(*s.floatGrid, weights);
    else if (s.intGrid) addGrid(*s.intGrid, weights);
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
