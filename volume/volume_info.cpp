// Grid summaries for `mfrt info`. Value ranges come from OpenVDB's tools::minMax for ordered
// scalar types and from the magnitude for vec3 grids; types without an order get none.
#include "volume/volume_info.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "core/errors.h"
#include "volume/vdb_file_impl.h"

namespace mfrt::volume {
namespace {

template <typename GridT>
bool scalarRange(const openvdb::GridBase& base, GridSummary& s) {
  if (!base.isType<GridT>()) return false;
  if (s.activeVoxels == 0) return true;
  const auto mm = openvdb::tools::minMax(static_cast<const GridT&>(base).tree());
  s.minValue = double(mm.min());
  s.maxValue = double(mm.max());
  s.hasRange = true;
  return true;
}

template <typename GridT>
bool magnitudeRange(const openvdb::GridBase& base, GridSummary& s) {
  if (!base.isType<GridT>()) return false;
  double lo = std::numeric_limits<double>::max(), hi = -lo;
  for (auto it = static_cast<const GridT&>(base).cbeginValueOn(); it; ++it) {
    const double m = double(it->length());
    lo = std::min(lo, m);
    hi = std::max(hi, m);
  }
  if (s.activeVoxels > 0) {
    s.minValue = lo;
    s.maxValue = hi;
    s.hasRange = true;
  }
  return true;
}

void valueRange(const openvdb::GridBase& grid, GridSummary& s) {
  scalarRange<openvdb::FloatGrid>(grid, s) || scalarRange<openvdb::DoubleGrid>(grid, s) ||
      scalarRange<openvdb::Int32Grid>(grid, s) || scalarRange<openvdb::Int64Grid>(grid, s) ||
      magnitudeRange<openvdb::Vec3SGrid>(grid, s) || magnitudeRange<openvdb::Vec3DGrid>(grid, s) ||
      magnitudeRange<openvdb::Vec3IGrid>(grid, s);
}

bool isBookkeeping(const std::string& key) {
  // Written by OpenVDB itself or shown in their own line already.
  return key == openvdb::GridBase::META_GRID_NAME || key == openvdb::GridBase::META_GRID_CLASS ||
         key.rfind("file_", 0) == 0 || key == openvdb::GridBase::META_IS_LOCAL_SPACE ||
         key == openvdb::GridBase::META_SAVE_HALF_FLOAT;
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

std::vector<GridSummary> readVdbInfo(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw IoError(path + ": no such file");
  openvdb::initialize();
  const std::vector<openvdb::GridBase::Ptr> grids = readVdbGrids(path);  // errors: IoError

  std::vector<GridSummary> out;
  std::map<std::string, int> nameCount;
  for (const auto& g : grids) ++nameCount[g->getName()];
  int index = 0;
  for (const openvdb::GridBase::Ptr& grid : grids) {
    GridSummary s;
    s.index = index++;
    s.name = grid->getName();
    s.duplicateName = nameCount[s.name] > 1;
    s.valueType = grid->valueType();
    s.gridClass = openvdb::GridBase::gridClassToString(grid->getGridClass());
    s.activeVoxels = grid->activeVoxelCount();
    const openvdb::Vec3d vs = grid->voxelSize();
    s.voxelSize = DVec3(vs.x(), vs.y(), vs.z());
    if (s.activeVoxels > 0) {
      const openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
      s.empty = false;
      s.indexMin = IVec3(box.min().x(), box.min().y(), box.min().z());
      s.indexMax = IVec3(box.max().x(), box.max().y(), box.max().z());
      s.worldBounds.lower = DVec3(std::numeric_limits<double>::max());
      s.worldBounds.upper = -s.worldBounds.lower;
      for (int c = 0; c < 8; ++c) {
        const openvdb::Vec3d corner((c & 1) ? box.max().x() + 0.5 : box.min().x() - 0.5,
                                    (c & 2) ? box.max().y() + 0.5 : box.min().y() - 0.5,
                                    (c & 4) ? box.max().z() + 0.5 : box.min().z() - 0.5);
        const openvdb::Vec3d w = grid->indexToWorld(corner);
        const DVec3 p(w.x(), w.y(), w.z());
        s.worldBounds.lower = glm::min(s.worldBounds.lower, p);
        s.worldBounds.upper = glm::max(s.worldBounds.upper, p);
      }
    }
    valueRange(*grid, s);
    for (auto it = grid->beginMeta(); it != grid->endMeta(); ++it)
      if (it->second && !isBookkeeping(it->first)) s.metadata.emplace_back(it->first, it->second->str());
    out.push_back(std::move(s));
  }
  return out;
}

std::string formatVdbInfo(const std::string& path, const std::vector<GridSummary>& grids) {
  std::ostringstream out;
  out << path << ": " << grids.size() << (grids.size() == 1 ? " grid\n" : " grids\n");
  for (const GridSummary& g : grids) {
    out << "[" << g.index << "] " << g.name;
    if (g.duplicateName) {
      out << "  (duplicate name, also";
      for (const GridSummary& o : grids)
        if (o.name == g.name && o.index != g.index) out << " [" << o.index << "]";
      out << "; address by index)";
    }
    out << "\n    type " << g.valueType << ", class " << g.gridClass << ", " << g.activeVoxels
        << " active voxels\n";
    out << "    voxel size " << num(g.voxelSize.x) << " x " << num(g.voxelSize.y) << " x "
        << num(g.voxelSize.z) << "\n";
    if (g.empty) {
      out << "    no active voxels\n";
    } else {
      out << "    index bounds (" << g.indexMin.x << "," << g.indexMin.y << "," << g.indexMin.z
          << ")-(" << g.indexMax.x << "," << g.indexMax.y << "," << g.indexMax.z << ")  "
          << (g.indexMax.x - g.indexMin.x + 1) << "x" << (g.indexMax.y - g.indexMin.y + 1) << "x"
          << (g.indexMax.z - g.indexMin.z + 1) << "\n";
      const Box3& w = g.worldBounds;
      out << "    world bounds (" << num(w.lower.x) << "," << num(w.lower.y) << ","
          << num(w.lower.z) << ")-(" << num(w.upper.x) << "," << num(w.upper.y) << ","
          << num(w.upper.z) << ")\n";
    }
    if (g.hasRange)
      out << "    values " << num(g.minValue) << " .. " << num(g.maxValue)
          << (g.valueType.rfind("vec3", 0) == 0 ? " (magnitude)" : "") << "\n";
    for (const auto& [key, value] : g.metadata) out << "    " << key << ": " << value << "\n";
  }
  return out.str();
}

}  // namespace mfrt::volume
