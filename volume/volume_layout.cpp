// See volume_layout.h. Leaves give their onVoxelCount(); active tiles give 512 per block.
#include "volume/volume_layout.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <tuple>

#include "volume/vdb_file_impl.h"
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
  // Tiles only: stopping above the leaves leaves their (possibly not yet loaded) values alone.
  auto it = grid.tree().cbeginValueOn();
  it.setMaxDepth(GridT::TreeType::RootNodeType::LEVEL - 1);
  for (; it; ++it) {
    if (!it.isTileValue()) continue;
    const openvdb::CoordBBox box = it.getBoundingBox();
    const openvdb::Coord dim = box.dim();
    if (dim.x() > 128 || dim.y() > 128 || dim.z() > 128) continue;
    for (int z = box.min().z(); z <= box.max().z(); z += kB)
      for (int y = box.min().y(); y <= box.max().y(); y += kB)
        for (int x = box.min().x(); x <= box.max().x(); x += kB) weights[Key(x, y, z)] += kB * kB * kB;
  }
}

OccupiedLayout layoutOf(const std::map<Key, std::uint64_t>& weights, const openvdb::math::Transform& xform) {
  OccupiedLayout out;
  out.blocks.reserve(weights.size());
  for (const auto& [key, w] : weights)
    out.blocks.push_back({IVec3(std::get<0>(key), std::get<1>(key), std::get<2>(key)), w});
  // OpenVDB matrices are row-vector (p' = p M); store the column-vector transpose.
  const openvdb::Mat4d m = xform.baseMap()->getAffineMap()->getMat4();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out.indexToWorld[r][c] = m(r, c);
  return out;
}

}  // namespace

OccupiedLayout occupiedLayout(const Volume& volume) {
  const Volume::Impl& impl = volume.impl();
  std::map<Key, std::uint64_t> weights;
  for (const FieldStorage& s : impl.fields) {
    if (s.floatGrid) addGrid(*s.floatGrid, weights);
    else if (s.intGrid) addGrid(*s.intGrid, weights);
  }
  return layoutOf(weights, *impl.transform);
}

OccupiedLayout sourceLayout(const std::vector<FieldDesc>& sources) {
  initializeOpenVdb();
  using Types = openvdb::TypeList<openvdb::FloatGrid, openvdb::DoubleGrid, openvdb::Int32Grid,
                                  openvdb::Int64Grid, openvdb::BoolGrid, openvdb::MaskGrid,
                                  openvdb::Vec3SGrid, openvdb::Vec3DGrid>;
  std::map<std::string, std::vector<openvdb::GridBase::Ptr>> files;
  std::map<Key, std::uint64_t> weights;
  openvdb::math::Transform::ConstPtr xform;
  for (const FieldDesc& d : sources) {
    openvdb::GridBase::ConstPtr grid;
    if (d.procedural) {
      grid = buildProceduralGrid(*d.procedural);
    } else if (!d.file.empty()) {
      std::error_code ec;
      if (!std::filesystem::is_regular_file(d.file, ec)) continue;
      auto f = files.find(d.file);
      if (f == files.end()) f = files.emplace(d.file, readVdbTopology(d.file)).first;
      const std::vector<openvdb::GridBase::Ptr>& grids = f->second;
      if (d.gridIndex) {
        if (*d.gridIndex >= 0 && std::size_t(*d.gridIndex) < grids.size()) grid = grids[std::size_t(*d.gridIndex)];
      } else {
        for (const auto& g : grids)
          if (g->getName() == d.grid) {
            grid = g;
            break;
          }
      }
    }
    if (!grid || !grid->transform().isLinear()) continue;
    if (!xform) xform = grid->transform().copy();
    grid->apply<Types>([&](const auto& typed) { addGrid(typed, weights); });
  }
  if (!xform) xform = openvdb::math::Transform::createLinearTransform(1.0);
  return layoutOf(weights, *xform);
}

std::uint64_t loadedActiveVoxels(const Volume& volume) {
  std::uint64_t n = 0;
  for (const FieldStorage& s : volume.impl().fields)
    n += s.floatGrid ? s.floatGrid->activeVoxelCount() : s.intGrid ? s.intGrid->activeVoxelCount() : 0;
  return n;
}

}  // namespace mfrt::volume
