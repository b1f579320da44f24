// See volume_layout.h. Leaves give their onVoxelCount(); active tiles give 512 per block.
#include "volume/volume_layout.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <optional>
#include <tuple>

#include "volume/vdb_file_impl.h"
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
  // Tiles only: stopping above the leaves leaves their (possibly not yet loaded) values alone.
  auto it = grid.tree().cbeginValueOn();
  it.setMaxDepth(GridT::TreeType::RootNodeType::LEVEL - 1);
  for (; it; ++it) {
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
    std::optional<LatticeMap> toReference;
    if (!s.onReferenceLattice) toReference.emplace(*s.transform, *impl.transform);
    const LatticeMap* map = toReference ? &*toReference : nullptr;
    if (s.floatGrid) addGrid(*s.floatGrid, weights, map);
    else if (s.intGrid) addGrid(*s.intGrid, weights, map);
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
    // A field on another lattice than the first (issue 18) is weighed in the first's cells.
    const LatticeMap toReference(grid->transform(), *xform);
    const LatticeMap* map = toReference.identity() ? nullptr : &toReference;
    grid->apply<Types>([&](const auto& typed) { addGrid(typed, weights, map); });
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
