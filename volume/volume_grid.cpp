// Loading and building OpenVDB float grids for VolumeGrid; the only place volume data
// enters the renderer. OpenVDB errors become mfrt errors here, with the file named.
#include "volume/volume_grid.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>

#include <cmath>
#include <filesystem>
#include <mutex>

#include "core/errors.h"
#include "volume/procedural_volume.h"
#include "volume/volume_grid_impl.h"

namespace mfrt::volume {
namespace {

openvdb::FloatGrid::Ptr toFloatGrid(const openvdb::DoubleGrid& in) {
  auto out = openvdb::FloatGrid::create(float(in.background()));
  out->setTransform(in.transform().copy());
  auto acc = out->getAccessor();
  for (auto it = in.cbeginValueOn(); it; ++it) {
    if (it.isVoxelValue())
      acc.setValue(it.getCoord(), float(*it));
    else
      out->tree().addTile(it.getLevel(), it.getCoord(), float(*it), true);
  }
  return out;
}

double marschnerLobb(const DVec3& p) {
  // Marschner & Lobb 1994, alpha = 0.25, f_M = 6: values in [0, 1].
  constexpr double kAlpha = 0.25, kFm = 6.0, kPi = 3.14159265358979323846;
  const double r = std::sqrt(p.x * p.x + p.y * p.y);
  const double rho = std::cos(2.0 * kPi * kFm * std::cos(kPi * r * 0.5));
  return (1.0 - std::sin(kPi * p.z * 0.5) + kAlpha * (1.0 + rho)) / (2.0 * (1.0 + kAlpha));
}

openvdb::FloatGrid::Ptr buildProcedural(const ProceduralDesc& desc) {
  if (!(desc.voxelSize > 0.0)) throw SceneError("procedural volume: voxelSize must be > 0");
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setTransform(openvdb::math::Transform::createLinearTransform(desc.voxelSize));
  auto acc = grid->getAccessor();
  DVec3 lo = desc.lower, hi = desc.upper;
  if (desc.kind == ProceduralDesc::Kind::Blobs) {
    if (desc.blobs.empty()) throw SceneError("procedural blobs: no blobs given");
    lo = DVec3(std::numeric_limits<double>::max());
    hi = -lo;
    for (const Blob& b : desc.blobs) {
      if (!(b.radius > 0.0)) throw SceneError("procedural blobs: radius must be > 0");
      // Beyond 3 radii exp(-9) ~ 1e-4 of the peak: below any sensible cut-off.
      lo = glm::min(lo, b.center - 3.0 * b.radius);
      hi = glm::max(hi, b.center + 3.0 * b.radius);
    }
  }
  if (!(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z))
    throw SceneError("procedural volume: empty box (lower must be below upper)");
  const IVec3 i0(glm::ceil(lo / desc.voxelSize)), i1(glm::floor(hi / desc.voxelSize));
  const double voxels = double(i1.x - i0.x + 1) * (i1.y - i0.y + 1) * (i1.z - i0.z + 1);
  if (voxels > 2.0e9)
    throw SceneError("procedural volume: " + std::to_string(voxels) +
                     " voxels is too many; raise voxelSize");
  for (int z = i0.z; z <= i1.z; ++z)
    for (int y = i0.y; y <= i1.y; ++y)
      for (int x = i0.x; x <= i1.x; ++x) {
        const DVec3 p = DVec3(x, y, z) * desc.voxelSize;
        double v = 0.0;
        switch (desc.kind) {
          case ProceduralDesc::Kind::Blobs:
            for (const Blob& b : desc.blobs) {
              const DVec3 d = p - b.center;
              v += b.density * std::exp(-glm::dot(d, d) / (b.radius * b.radius));
            }
            if (v < desc.cutoff) continue;
            break;
          case ProceduralDesc::Kind::Box:
            v = desc.value;
            break;
          case ProceduralDesc::Kind::MarschnerLobb:
            v = marschnerLobb(2.0 * (p - lo) / (hi - lo) - 1.0);
            break;
        }
        acc.setValue(openvdb::Coord(x, y, z), float(v));
      }
  grid->pruneGrid();
  return grid;
}

}  // namespace

void initializeOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

VolumeGrid::VolumeGrid(std::unique_ptr<Impl> impl, std::string name)
    : m_impl(std::move(impl)), m_name(std::move(name)) {
  const openvdb::FloatGrid& grid = *m_impl->grid;
  const openvdb::math::Transform& xform = grid.transform();
  if (!xform.isLinear())
    throw UnsupportedError("grid '" + m_name + "': only affine (linear) transforms are supported");
  const openvdb::Vec3d vs = xform.voxelSize();
  m_voxelSize = std::cbrt(vs.x() * vs.y() * vs.z());
  m_activeVoxels = grid.activeVoxelCount();
  if (m_activeVoxels > 0) {
    const auto mm = openvdb::tools::minMax(grid.tree());
    m_minValue = mm.min();
    m_maxValue = mm.max();
    openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
    box.expand(1);  // trilinear support reaches one voxel beyond the active ones
    m_worldBounds.lower = DVec3(std::numeric_limits<double>::max());
    m_worldBounds.upper = -m_worldBounds.lower;
    for (int c = 0; c < 8; ++c) {
      const openvdb::Vec3d corner((c & 1) ? box.max().x() : box.min().x(),
                                  (c & 2) ? box.max().y() : box.min().y(),
                                  (c & 4) ? box.max().z() : box.min().z());
      const openvdb::Vec3d w = xform.indexToWorld(corner);
      m_worldBounds.lower = glm::min(m_worldBounds.lower, DVec3(w.x(), w.y(), w.z()));
      m_worldBounds.upper = glm::max(m_worldBounds.upper, DVec3(w.x(), w.y(), w.z()));
    }
  }
}

VolumeGrid::~VolumeGrid() = default;

std::shared_ptr<const VolumeGrid> VolumeGrid::fromFile(const std::string& path,
                                                       const std::string& gridName) {
  initializeOpenVdb();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw IoError(path + ": volume file not found");
  openvdb::GridBase::Ptr base;
  std::string available;
  try {
    openvdb::io::File file(path);
    file.open(/*delayLoad=*/false);
    for (auto it = file.beginName(); it != file.endName(); ++it)
      available += (available.empty() ? "" : ", ") + ("'" + it.gridName() + "'");
    if (!file.hasGrid(gridName)) {
      file.close();
      throw SceneError(path + ": no grid named '" + gridName + "' (the file has " +
                       (available.empty() ? std::string("no grids") : available) + ")");
    }
    base = file.readGrid(gridName);
    file.close();
  } catch (const openvdb::Exception& e) {
    throw IoError(path + ": cannot read OpenVDB file: " + e.what());
  } catch (const std::ios_base::failure& e) {
    throw IoError(path + ": cannot read OpenVDB file: " + e.what());
  }
  auto impl = std::make_unique<Impl>();
  if (auto fg = openvdb::gridPtrCast<openvdb::FloatGrid>(base)) {
    impl->grid = fg;
  } else if (auto dg = openvdb::gridPtrCast<openvdb::DoubleGrid>(base)) {
    impl->grid = toFloatGrid(*dg);
  } else {
    throw UnsupportedError(path + ": grid '" + gridName + "' has value type '" + base->valueType() +
                           "'; expected a float or double grid");
  }
  return std::shared_ptr<const VolumeGrid>(new VolumeGrid(std::move(impl), gridName));
}

std::shared_ptr<const VolumeGrid> VolumeGrid::fromProcedural(const ProceduralDesc& desc) {
  initializeOpenVdb();
  auto impl = std::make_unique<Impl>();
  impl->grid = buildProcedural(desc);
  return std::shared_ptr<const VolumeGrid>(new VolumeGrid(std::move(impl), desc.name));
}

}  // namespace mfrt::volume
