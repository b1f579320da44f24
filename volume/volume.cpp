// Loading a multi-field Volume: .vdb files are read once each with all their grids (so two
// grids of one name stay two grids, addressed by index), every grid is converted to the
// two storage types the sampler knows (float, int64), and the shared transform is checked.
// The only place volume data enters the renderer; OpenVDB errors become mfrt errors here.
#include "volume/volume.h"

#include <nanovdb/util/OpenToNanoVDB.h>

#include <openvdb/openvdb.h>
#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/Count.h>
#include <openvdb/tools/Prune.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>

#include "core/errors.h"
#include "core/memory_budget.h"
#include "volume/vdb_file_impl.h"
#include "volume/volume_impl.h"
#include "volume/volume_partition.h"

namespace mfrt::volume {
namespace {

/// Copies active voxels and tiles of `in` into a new grid of OutGrid through `f`.
template <class OutGrid, class InGrid, class F>
typename OutGrid::Ptr convertGrid(const InGrid& in, F f) {
  auto out = OutGrid::create(f(in.background()));
  out->setTransform(in.transform().copy());
  out->setName(in.getName());
  auto acc = out->getAccessor();
  for (auto it = in.cbeginValueOn(); it; ++it) {
    if (it.isVoxelValue())
      acc.setValue(it.getCoord(), f(*it));
    else
      out->tree().addTile(it.getLevel(), it.getCoord(), f(*it), true);
  }
  return out;
}

/// Policy for NaN/Inf voxel values (docs/scene-format.md): replaced by the background and
/// made inactive, counted. Done once at load so the sampler and the value range stay finite.
/// Returns the grid to use: `grid` itself when every value is finite, else a sanitized copy
/// (the file's grid may be shared with other fields). A non-finite background becomes 0.
openvdb::FloatGrid::ConstPtr replaceNonFinite(const openvdb::FloatGrid::ConstPtr& grid,
                                              std::uint64_t& count) {
  count = 0;
  for (auto it = grid->cbeginValueAll(); it; ++it)
    if (!std::isfinite(*it)) count += it.isVoxelValue() ? 1 : it.getVoxelCount();
  const bool badBackground = !std::isfinite(grid->background());
  if (count == 0 && !badBackground) return grid;
  openvdb::FloatGrid::Ptr copy = grid->deepCopy();
  const float background = badBackground ? 0.0f : grid->background();
  if (badBackground) {
    // Replaces the stored background (inactive values equal to the old one) too.
    openvdb::tools::changeBackground(copy->tree(), background);
  }
  for (auto it = copy->beginValueAll(); it; ++it)
    if (!std::isfinite(*it)) {
      it.setValue(background);
      it.setValueOff();
    }
  copy->pruneGrid(0.0f);
  return copy;
}

const char* componentName(FieldComponent c) {
  switch (c) {
    case FieldComponent::Value: return "value";
    case FieldComponent::X: return "x";
    case FieldComponent::Y: return "y";
    case FieldComponent::Z: return "z";
    case FieldComponent::Magnitude: return "magnitude";
  }
  return "?";
}

template <class V>
float vecComponent(const V& v, FieldComponent c) {
  switch (c) {
    case FieldComponent::X: return float(v.x());
    case FieldComponent::Y: return float(v.y());
    case FieldComponent::Z: return float(v.z());
    default: return float(v.length());
  }
}

Box3 worldBoxOfActive(openvdb::CoordBBox box, const openvdb::math::Transform& xform,
                      const std::string& what) {
  Box3 b;
  if (box.empty()) {
    b.lower = DVec3(0.0);
    b.upper = DVec3(0.0);
    return b;
  }
  // An absurd box (a corrupt or hostile file: tiles near the int32 index limit) would
  // overflow expand(1) and the renderer's grid arithmetic; refuse it with a message.
  constexpr int kMaxIndex = 1 << 30;
  for (int a = 0; a < 3; ++a)
    if (box.min()[a] < -kMaxIndex || box.max()[a] > kMaxIndex)
      throw IoError(what + ": active voxels span an absurd index box [" +
                    std::to_string(box.min()[a]) + ", " + std::to_string(box.max()[a]) +
                    "] on axis " + std::to_string(a) + " (limit +-2^30)");
  box.expand(1);  // trilinear support reaches one voxel beyond the active ones
  b.lower = DVec3(std::numeric_limits<double>::max());
  b.upper = -b.lower;
  for (int c = 0; c < 8; ++c) {
    const openvdb::Vec3d corner((c & 1) ? box.max().x() : box.min().x(),
                                (c & 2) ? box.max().y() : box.min().y(),
                                (c & 4) ? box.max().z() : box.min().z());
    const openvdb::Vec3d w = xform.indexToWorld(corner);
    b.lower = glm::min(b.lower, DVec3(w.x(), w.y(), w.z()));
    b.upper = glm::max(b.upper, DVec3(w.x(), w.y(), w.z()));
  }
  if (!std::isfinite(b.lower.x + b.lower.y + b.lower.z + b.upper.x + b.upper.y + b.upper.z))
    throw IoError(what + ": the world bounding box is not finite (absurd voxel size)");
  return b;
}

Box3 worldBoxOf(const openvdb::GridBase& grid, const openvdb::math::Transform& xform,
                const std::string& what) {
  return worldBoxOfActive(grid.evalActiveVoxelBoundingBox(), xform, what);
}

// --- Partitioned loads (volume_partition.h) --------------------------------------------

openvdb::Coord toCoord(const IVec3& v) { return openvdb::Coord(v.x, v.y, v.z); }

/// The voxels a partitioned process reads, inclusive.
openvdb::CoordBBox readBox(const VolumePartition& p) {
  return openvdb::CoordBBox(toCoord(p.readLower()), toCoord(p.readUpper()));
}

/// The brick's own voxels, inclusive (at least one voxel per axis).
openvdb::CoordBBox brickBox(const VolumePartition& p) {
  return openvdb::CoordBBox(toCoord(p.lower), toCoord(p.upper - IVec3(1)));
}

/// The field's totals over the brick's own voxels: active values through `value` (after
/// conversion and mask), their count and index box. Min/max start at +-inf, the box empty, so
/// that the reduction over processes needs no flag.
template <class GridT, class F>
FieldTotals brickTotals(const GridT& grid, const VolumePartition& p, F value) {
  FieldTotals t;
  t.minValue = std::numeric_limits<double>::infinity();
  t.maxValue = -t.minValue;
  t.activeLower = IVec3(std::numeric_limits<int>::max());
  t.activeUpper = IVec3(std::numeric_limits<int>::min());
  const openvdb::CoordBBox brick = brickBox(p);
  for (auto it = grid.cbeginValueOn(); it; ++it) {
    openvdb::CoordBBox box;
    if (it.isVoxelValue()) {
      if (!brick.isInside(it.getCoord())) continue;
      box = openvdb::CoordBBox(it.getCoord(), it.getCoord());
    } else {
      box = it.getBoundingBox();
      box.intersect(brick);
      if (box.empty()) continue;
    }
    t.activeVoxels += box.volume();
    const double v = value(*it);
    t.minValue = std::min(t.minValue, v);
    t.maxValue = std::max(t.maxValue, v);
    for (int a = 0; a < 3; ++a) {
      t.activeLower[a] = std::min(t.activeLower[a], box.min()[a]);
      t.activeUpper[a] = std::max(t.activeUpper[a], box.max()[a]);
    }
  }
  return t;
}

/// NaN/Inf values of `grid` in the brick's own voxels, active or not (as replaceNonFinite counts).
std::uint64_t brickNonFinite(const openvdb::FloatGrid& grid, const VolumePartition& p) {
  const openvdb::CoordBBox brick = brickBox(p);
  std::uint64_t count = 0;
  for (auto it = grid.cbeginValueAll(); it; ++it) {
    if (std::isfinite(*it)) continue;
    if (it.isVoxelValue()) {
      count += brick.isInside(it.getCoord()) ? 1 : 0;
    } else {
      openvdb::CoordBBox box = it.getBoundingBox();
      box.intersect(brick);
      if (!box.empty()) count += box.volume();
    }
  }
  return count;
}

struct LoadedFile {
  std::vector<openvdb::GridBase::Ptr> grids;  // file order, duplicates kept
  std::map<std::size_t, openvdb::Int64Grid::Ptr> asInt;  // shared by masked sub-fields
};

std::string describeGrids(const LoadedFile& f) {
  std::string s;
  for (std::size_t i = 0; i < f.grids.size(); ++i)
    s += (i ? ", " : "") + std::to_string(i) + ": '" + f.grids[i]->getName() + "' (" +
         f.grids[i]->valueType() + ")";
  return s.empty() ? std::string("no grids") : s;
}

}  // namespace

void initializeOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

// ---------------------------------------------------------------------------------------

Volume::Volume(std::unique_ptr<Impl> impl, std::vector<FieldInfo> fields)
    : m_impl(std::move(impl)), m_fields(std::move(fields)) {
  const openvdb::Vec3d vs = m_impl->transform->voxelSize();
  m_voxelSize = std::cbrt(vs.x() * vs.y() * vs.z());
  bool any = false;
  for (std::size_t i = 0; i < m_fields.size(); ++i) {
    if (m_fields[i].activeVoxels == 0) continue;
    const Box3& b = m_impl->fields[i].worldBounds;
    m_worldBounds.lower = any ? glm::min(m_worldBounds.lower, b.lower) : b.lower;
    m_worldBounds.upper = any ? glm::max(m_worldBounds.upper, b.upper) : b.upper;
    any = true;
  }
}

Volume::~Volume() = default;

std::optional<std::size_t> Volume::findField(const std::string& name) const {
  for (std::size_t i = 0; i < m_fields.size(); ++i)
    if (m_fields[i].name == name) return i;
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------

struct VolumeBuilder::State {
  std::map<std::string, LoadedFile> files;
  std::unique_ptr<Volume::Impl> impl = std::make_unique<Volume::Impl>();
  std::vector<FieldInfo> fields;

  LoadedFile& file(const std::string& path) {
    auto it = files.find(path);
    if (it != files.end()) return it->second;
    initializeOpenVdb();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) throw IoError(path + ": volume file not found");
    LoadedFile loaded;
    // structure-checked; errors are IoError. A partitioned process reads its brick and ghosts.
    const std::shared_ptr<const VolumePartition> part = volumePartition();
    loaded.grids = part ? readVdbGridsClipped(path, readBox(*part)) : readVdbGrids(path);
    return files.emplace(path, std::move(loaded)).first->second;
  }
};

VolumeBuilder::VolumeBuilder() : m_state(std::make_unique<State>()) {}
VolumeBuilder::~VolumeBuilder() = default;

std::vector<std::string> VolumeBuilder::gridNames(const std::string& path) {
  State s;
  std::vector<std::string> names;
  for (const auto& g : s.file(path).grids) names.push_back(g->getName());
  return names;
}

std::size_t VolumeBuilder::add(const FieldDesc& desc) {
  State& st = *m_state;
  if (desc.name.empty()) throw SceneError("a field needs a non-empty name");
  for (const FieldInfo& f : st.fields)
    if (f.name == desc.name) throw SceneError("two fields are named '" + desc.name + "'");
  const std::string what = "field '" + desc.name + "'";
  if (int(!desc.file.empty()) + int(desc.procedural.has_value()) + int(!desc.from.empty()) != 1)
    throw SceneError(what + ": expected exactly one source: a file grid, a procedural field or "
                            "an earlier field's grid");

  FieldInfo info;
  info.name = desc.name;
  info.label = desc.label;
  info.interpolation = desc.interpolation.value_or(desc.label ? Interpolation::Nearest
                                                              : Interpolation::Trilinear);
  FieldStorage storage;
  storage.mask = desc.mask;
  openvdb::GridBase::ConstPtr base;
  if (!desc.from.empty()) {
    std::size_t j = 0;
    while (j < st.fields.size() && st.fields[j].name != desc.from) ++j;
    if (j == st.fields.size())
      throw SceneError(what + ": 'from' names no earlier field '" + desc.from + "'");
    const FieldStorage& other = st.impl->fields[j];
    storage.floatGrid = other.floatGrid;
    storage.intGrid = other.intGrid;
    info.source = st.fields[j].source;
    info.valueType = st.fields[j].valueType;
    if (other.floatGrid) base = other.floatGrid;
    else base = other.intGrid;
    if (desc.component != FieldComponent::Value)
      throw SceneError(what + ": 'component' applies to vec3 file grids; '" + desc.from + "' is scalar");
  } else if (desc.procedural) {
    const openvdb::GridBase::Ptr g = buildProceduralGrid(*desc.procedural);
    // Generated whole, then cut to the brick and its ghosts (the values are the same).
    if (const std::shared_ptr<const VolumePartition> part = volumePartition()) clipGridToBox(*g, readBox(*part));
    if (auto ig = openvdb::gridPtrCast<openvdb::Int64Grid>(g)) storage.intGrid = ig;
    else storage.floatGrid = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
    info.source = std::string("procedural:") + desc.procedural->kindName();
    info.valueType = storage.intGrid ? "int64" : "float";
    base = g;
    if (desc.component != FieldComponent::Value)
      throw SceneError(what + ": 'component' needs a vec3 grid; procedural fields are scalar");
  } else {
    LoadedFile& f = st.file(desc.file);
    std::size_t index = 0;
    if (desc.gridIndex) {
      if (*desc.gridIndex < 0 || std::size_t(*desc.gridIndex) >= f.grids.size())
        throw SceneError(desc.file + ": no grid at index " + std::to_string(*desc.gridIndex) +
                         " (the file has " + describeGrids(f) + ")");
      index = std::size_t(*desc.gridIndex);
      if (!desc.grid.empty() && f.grids[index]->getName() != desc.grid)
        throw SceneError(desc.file + ": grid " + std::to_string(index) + " is named '" +
                         f.grids[index]->getName() + "', not '" + desc.grid + "'");
    } else {
      std::vector<std::size_t> hits;
      for (std::size_t i = 0; i < f.grids.size(); ++i)
        if (f.grids[i]->getName() == desc.grid) hits.push_back(i);
      if (hits.empty())
        throw SceneError(desc.file + ": no grid named '" + desc.grid + "' (the file has " +
                         describeGrids(f) + ")");
      if (hits.size() > 1) {
        std::string list;
        for (std::size_t h : hits) list += (list.empty() ? "" : ", ") + std::to_string(h);
        throw SceneError(desc.file + ": " + std::to_string(hits.size()) + " grids are named '" +
                         desc.grid + "' (indices " + list + "); give 'gridIndex' to pick one");
      }
      index = hits[0];
    }
    const openvdb::GridBase::Ptr g = f.grids[index];
    info.source = desc.file + ":" + g->getName() + "#" + std::to_string(index);
    info.valueType = g->valueType();
    if (!g->transform().isLinear())
      throw UnsupportedError(what + " (" + info.source +
                             "): only affine (linear) transforms are supported");
    const bool isVec = g->isType<openvdb::Vec3SGrid>() || g->isType<openvdb::Vec3DGrid>();
    if (isVec != (desc.component != FieldComponent::Value))
      throw SceneError(what + " (" + info.source + ", " + info.valueType + "): " +
                       (isVec ? "a vec3 grid needs 'component' (x, y, z or magnitude)"
                              : std::string("'component' ") + componentName(desc.component) +
                                    " needs a vec3 grid"));
    if (auto fg = openvdb::gridPtrCast<openvdb::FloatGrid>(g)) {
      storage.floatGrid = fg;
    } else if (auto dg = openvdb::gridPtrCast<openvdb::DoubleGrid>(g)) {
      storage.floatGrid = convertGrid<openvdb::FloatGrid>(*dg, [](double v) { return float(v); });
    } else if (auto v3 = openvdb::gridPtrCast<openvdb::Vec3SGrid>(g)) {
      const FieldComponent c = desc.component;
      storage.floatGrid = convertGrid<openvdb::FloatGrid>(
          *v3, [c](const openvdb::Vec3s& v) { return vecComponent(v, c); });
    } else if (auto v3d = openvdb::gridPtrCast<openvdb::Vec3DGrid>(g)) {
      const FieldComponent c = desc.component;
      storage.floatGrid = convertGrid<openvdb::FloatGrid>(
          *v3d, [c](const openvdb::Vec3d& v) { return vecComponent(v, c); });
    } else {
      auto cached = f.asInt.find(index);
      if (cached != f.asInt.end()) {
        storage.intGrid = cached->second;
      } else {
        openvdb::Int64Grid::Ptr ig;
        if (auto i64 = openvdb::gridPtrCast<openvdb::Int64Grid>(g)) ig = i64;
        else if (auto i32 = openvdb::gridPtrCast<openvdb::Int32Grid>(g))
          ig = convertGrid<openvdb::Int64Grid>(*i32, [](std::int32_t v) { return std::int64_t(v); });
        else if (auto bg = openvdb::gridPtrCast<openvdb::BoolGrid>(g))
          ig = convertGrid<openvdb::Int64Grid>(*bg, [](bool v) { return std::int64_t(v ? 1 : 0); });
        else if (auto mg = openvdb::gridPtrCast<openvdb::MaskGrid>(g))
          ig = convertGrid<openvdb::Int64Grid>(*mg, [](bool v) { return std::int64_t(v ? 1 : 0); });
        else
          throw UnsupportedError(what + " (" + info.source + ") has value type '" +
                                 info.valueType +
                                 "'; expected float, double, int32, int64, bool, mask or vec3s/vec3d");
        f.asInt[index] = ig;
        storage.intGrid = ig;
      }
    }
    base = g;
  }
  if (desc.mask) {
    if (!storage.intGrid)
      throw SceneError(what + " (" + info.source + ", " + info.valueType +
                       "): 'mask' needs an integer grid");
    try {
      desc.mask->validate();
    } catch (const std::invalid_argument& e) {
      throw SceneError(what + ": " + e.what());
    }
  }
  info.integer = storage.intGrid != nullptr;

  // The first field's transform is the reference lattice; a field whose transform differs
  // keeps its own and is sampled in its own index space (field_lattice.h, issue 18).
  const openvdb::math::Transform& xform = base->transform();
  if (!xform.isLinear())
    throw UnsupportedError(what + ": only affine (linear) transforms are supported");
  const bool reference = st.impl->transform && xform == *st.impl->transform;
  if (!reference) {
    // OpenVDB's affine map (NanoVDB conversion, world boxes) throws on |det| < 3e-15: a
    // corrupt file's scale, or voxels smaller than ~1.4e-5 world units. Refuse it here.
    try {
      xform.baseMap()->getAffineMap();
    } catch (const openvdb::ArithmeticError&) {
      std::ostringstream vs;
      vs << xform.voxelSize();
      throw UnsupportedError(what + " (" + info.source + "): the index-to-world transform is "
                             "singular or nearly so (voxel size " + vs.str() +
                             "; OpenVDB needs |det| >= 3e-15, e.g. voxels of at least 1.5e-5)");
    }
  }
  if (!st.impl->transform) st.impl->transform = xform.copy();
  storage.onReferenceLattice = xform == *st.impl->transform;
  storage.transform = storage.onReferenceLattice ? st.impl->transform : xform.copy();

  // Value range of the field itself (after conversion, mask and shift).
  const std::shared_ptr<const VolumePartition> part = volumePartition();
  // A rank's brick is a box of the reference lattice; the file was clipped to it, which is
  // the wrong box for a field on another lattice. Refuse rather than render a different image.
  if (part && !storage.onReferenceLattice)
    throw UnsupportedError(what + " (" + info.source + "): data-parallel rendering (--distribute data) "
                           "needs every field on the first field's lattice; this field's "
                           "index-to-world transform differs. Render it in one process or with "
                           "--distribute image");
  std::uint64_t brickNonFiniteValues = 0;
  if (part && storage.floatGrid && desc.from.empty())
    brickNonFiniteValues = brickNonFinite(*storage.floatGrid, *part);
  if (storage.floatGrid && desc.from.empty())
    storage.floatGrid = replaceNonFinite(storage.floatGrid, info.nonFiniteValues);
  if (storage.floatGrid) {
    info.activeVoxels = storage.floatGrid->activeVoxelCount();
    info.background = storage.floatGrid->background();
    if (info.activeVoxels > 0) {
      const auto mm = openvdb::tools::minMax(storage.floatGrid->tree());
      info.minValue = mm.min();
      info.maxValue = mm.max();
    }
    storage.worldBounds = worldBoxOf(*storage.floatGrid, xform, what + " (" + info.source + ")");
  } else {
    info.activeVoxels = storage.intGrid->activeVoxelCount();
    info.background = integerFieldValue(storage.intGrid->background(), storage.mask);
    bool first = true;
    for (auto it = storage.intGrid->cbeginValueOn(); it; ++it) {
      const double v = integerFieldValue(*it, storage.mask);
      info.minValue = first ? v : std::min(info.minValue, v);
      info.maxValue = first ? v : std::max(info.maxValue, v);
      first = false;
    }
    storage.worldBounds = worldBoxOf(*storage.intGrid, xform, what + " (" + info.source + ")");
  }
  if (part) {
    // A brick of the volume: the figures above are the whole volume's, combined over the
    // processes from each one's own voxels (ghosts excluded, so nothing counts twice).
    FieldTotals t = storage.floatGrid
                        ? brickTotals(*storage.floatGrid, *part, [](float v) { return double(v); })
                        : brickTotals(*storage.intGrid, *part,
                                      [&](std::int64_t v) { return double(integerFieldValue(v, storage.mask)); });
    t.nonFiniteValues = brickNonFiniteValues;
    if (part->reduce) part->reduce(t);
    info.activeVoxels = t.activeVoxels;
    if (desc.from.empty()) info.nonFiniteValues = t.nonFiniteValues;
    info.minValue = t.activeVoxels > 0 ? t.minValue : 0.0;
    info.maxValue = t.activeVoxels > 0 ? t.maxValue : 0.0;
    const openvdb::CoordBBox active = t.activeVoxels > 0
                                          ? openvdb::CoordBBox(toCoord(t.activeLower), toCoord(t.activeUpper))
                                          : openvdb::CoordBBox();
    storage.worldBounds = worldBoxOfActive(active, xform, what + " (" + info.source + ")");
  }
  st.impl->fields.push_back(std::move(storage));
  st.fields.push_back(std::move(info));
  return st.fields.size() - 1;
}

void VolumeBuilderAccess::registerGrids(VolumeBuilder& builder, const std::string& key,
                                        std::vector<openvdb::GridBase::Ptr> grids) {
  LoadedFile loaded;
  loaded.grids = std::move(grids);
  builder.m_state->files[key] = std::move(loaded);
}

namespace {

/// Bytes of openToNanoVDB's copy of `grid`: grid, tree and root headers, the root's tile
/// table, and each upper, lower and leaf node at NanoVDB's fixed node sizes.
double nanoVdbBytes(const openvdb::FloatGrid& grid) {
  const std::vector<openvdb::Index32> nodes = grid.tree().nodeCount();  // [0] leaves .. [3] root
  const double tiles = double(grid.tree().root().getTableSize());
  return double(nanovdb::NanoGrid<float>::memUsage()) + double(nanovdb::NanoTree<float>::memUsage()) +
         double(nanovdb::NanoRoot<float>::memUsage(std::uint32_t(std::min(tiles, 4e9)))) +
         double(nodes[2]) * double(nanovdb::NanoUpper<float>::memUsage()) +
         double(nodes[1]) * double(nanovdb::NanoLower<float>::memUsage()) +
         double(nodes[0]) * double(sizeof(nanovdb::NanoLeaf<float>)) + 4096.0;  // names, blind data
}

/// The storage of float grid `grid` as field `info` (same transform as `old`, checked); fills
/// the info's source, type and value range from the grid.
FieldStorage floatFieldStorage(const Volume::Impl& old, FieldInfo& info, openvdb::FloatGrid::Ptr grid,
                               const std::string& source) {
  if (!(grid->transform() == *old.transform))
    throw SceneError("field '" + info.name + "': the new grid's transform differs from the volume's");
  core::requireMemory(nanoVdbBytes(*grid) + BrickGrid::estimateBytes(*grid, kMaxBrickBytes),
                      "field '" + info.name + "' (" + source + "): its NanoVDB copy and bricks");
  FieldStorage storage;
  storage.floatGrid = grid;
  storage.nanoGrid = std::make_shared<const nanovdb::GridHandle<nanovdb::HostBuffer>>(
      nanovdb::openToNanoVDB(*grid));
  storage.bricks = BrickGrid::build(*grid, kMaxBrickBytes);
  storage.worldBounds = worldBoxOf(*grid, *old.transform, "field '" + info.name + "'");
  storage.transform = old.transform;
  info.source = source;
  info.valueType = "float";
  info.integer = false;
  info.nonFiniteValues = 0;
  info.activeVoxels = grid->activeVoxelCount();
  info.background = grid->background();
  info.minValue = info.maxValue = 0.0;
  if (const std::shared_ptr<const VolumePartition> part = volumePartition()) {
    // A brick of a derived field (a decoder shadow field): its figures are the whole field's,
    // combined over the processes from each one's own voxels, as VolumeBuilder::add does.
    FieldTotals t = brickTotals(*grid, *part, [](float v) { return double(v); });
    t.nonFiniteValues = 0;
    if (part->reduce) part->reduce(t);
    info.activeVoxels = t.activeVoxels;
    info.minValue = t.activeVoxels > 0 ? t.minValue : 0.0;
    info.maxValue = t.activeVoxels > 0 ? t.maxValue : 0.0;
    const openvdb::CoordBBox active = t.activeVoxels > 0
                                          ? openvdb::CoordBBox(toCoord(t.activeLower), toCoord(t.activeUpper))
                                          : openvdb::CoordBBox();
    storage.worldBounds = worldBoxOfActive(active, *old.transform, "field '" + info.name + "'");
  } else if (info.activeVoxels > 0) {
    const auto mm = openvdb::tools::minMax(grid->tree());
    info.minValue = mm.min();
    info.maxValue = mm.max();
  }
  return storage;
}

}  // namespace

std::shared_ptr<const Volume> VolumeBuilderAccess::withFloatField(const Volume& volume,
                                                                  std::size_t index,
                                                                  openvdb::FloatGrid::Ptr grid,
                                                                  const std::string& source) {
  const Volume::Impl& old = volume.impl();
  if (index >= old.fields.size() || !grid)
    throw SceneError("withFloatField: no field " + std::to_string(index));
  std::vector<FieldInfo> fields(volume.m_fields);
  auto impl = std::make_unique<Volume::Impl>(old);  // shares every other field's grids
  impl->fields[index] = floatFieldStorage(old, fields[index], grid, source);
  return std::shared_ptr<const Volume>(new Volume(std::move(impl), std::move(fields)));
}

std::shared_ptr<const Volume> VolumeBuilderAccess::withInsertedFloatField(
    const Volume& volume, std::size_t index, const std::string& name, openvdb::FloatGrid::Ptr grid,
    const std::string& source) {
  const Volume::Impl& old = volume.impl();
  if (index > old.fields.size() || !grid)
    throw SceneError("withInsertedFloatField: no position " + std::to_string(index));
  for (const FieldInfo& f : volume.m_fields)
    if (f.name == name) throw SceneError("two fields are named '" + name + "'");
  std::vector<FieldInfo> fields(volume.m_fields);
  FieldInfo info;
  info.name = name;
  auto impl = std::make_unique<Volume::Impl>(old);  // shares every other field's grids
  FieldStorage storage = floatFieldStorage(old, info, grid, source);
  impl->fields.insert(impl->fields.begin() + std::ptrdiff_t(index), std::move(storage));
  fields.insert(fields.begin() + std::ptrdiff_t(index), std::move(info));
  return std::shared_ptr<const Volume>(new Volume(std::move(impl), std::move(fields)));
}

VolumeBuilderAccess::MemoryEstimate VolumeBuilderAccess::estimateBuildMemory(const VolumeBuilder& builder) {
  MemoryEstimate m;
  const VolumeBuilder::State& st = *builder.m_state;
  std::vector<const void*> seen;  // fields sharing a grid share its copies
  double leaves = 0.0;
  for (const FieldStorage& f : st.impl->fields) {
    const void* key = f.floatGrid ? static_cast<const void*>(f.floatGrid.get()) : static_cast<const void*>(&f);
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) continue;
    seen.push_back(key);
    if (f.intGrid) {
      if (!f.bricks) m.bricks += BrickGrid::estimateBytes(*f.intGrid, f.mask, kMaxBrickBytes);
      leaves += double(f.intGrid->tree().leafCount());
    } else if (f.floatGrid) {
      if (!f.nanoGrid) {
        m.nanoVdb += nanoVdbBytes(*f.floatGrid);
        m.bricks += BrickGrid::estimateBytes(*f.floatGrid, kMaxBrickBytes);
      }
      leaves += double(f.floatGrid->tree().leafCount());
    }
  }
  // computeBlockRanges (block_ranges.h) at load: per occupied block an origin and, per field,
  // a range and a label set; at most one block per leaf of any field (tiles not counted).
  m.blockRanges = leaves * (sizeof(IVec3) + st.impl->fields.size() * (sizeof(Vec2) + sizeof(std::uint64_t)));
  return m;
}

std::shared_ptr<const Volume> VolumeBuilder::build() {
  State& st = *m_state;
  if (st.fields.empty()) throw SceneError("a volume needs at least one field");
  {
    // Before the NanoVDB copies and bricks are allocated (issue 19): they are about twice the
    // grids' size, and a scene or Python volume near the memory limit ended in bad_alloc.
    const VolumeBuilderAccess::MemoryEstimate m = VolumeBuilderAccess::estimateBuildMemory(*this);
    std::string names;
    for (std::size_t i = 0; i < st.fields.size() && i < 4; ++i)
      names += (i ? ", '" : "'") + st.fields[i].name + "'";
    if (st.fields.size() > 4) names += ", ...";
    core::requireMemory(m.total(), "the volume's render copies of " + std::to_string(st.fields.size()) +
                                       " field(s) (" + names + "): NanoVDB " + core::formatBytes(m.nanoVdb) +
                                       ", bricks " + core::formatBytes(m.bricks) + ", block ranges " +
                                       core::formatBytes(m.blockRanges));
  }
  // NanoVDB copies of the float grids for sampling; fields sharing a grid share the copy.
  for (std::size_t i = 0; i < st.impl->fields.size(); ++i) {
    FieldStorage& f = st.impl->fields[i];
    // Integer fields (each masked sub-field its own values) get bricks of their float reads.
    if (f.intGrid && !f.bricks) f.bricks = BrickGrid::build(*f.intGrid, f.mask, kMaxBrickBytes);
    if (!f.floatGrid || f.nanoGrid) continue;
    try {
      f.nanoGrid = std::make_shared<const nanovdb::GridHandle<nanovdb::HostBuffer>>(
          nanovdb::openToNanoVDB(*f.floatGrid));
      f.bricks = BrickGrid::build(*f.floatGrid, kMaxBrickBytes);
    } catch (const openvdb::Exception& e) {
      throw UnsupportedError("field '" + st.fields[i].name + "' (" + st.fields[i].source +
                             "): cannot convert to NanoVDB: " + e.what());
    }
    for (std::size_t j = i + 1; j < st.impl->fields.size(); ++j)
      if (st.impl->fields[j].floatGrid == f.floatGrid) {
        st.impl->fields[j].nanoGrid = f.nanoGrid;
        st.impl->fields[j].bricks = f.bricks;
      }
  }
  std::shared_ptr<const Volume> v(new Volume(std::move(st.impl), std::move(st.fields)));
  m_state = std::make_unique<State>();
  return v;
}

std::shared_ptr<const Volume> makeSingleFieldVolume(const FieldDesc& desc) {
  VolumeBuilder b;
  b.add(desc);
  return b.build();
}

}  // namespace mfrt::volume
