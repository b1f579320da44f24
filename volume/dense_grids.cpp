// Dense fields to one .vdb (dense_grids.h): OpenVDB's copyFromDense does the sparse
// conversion (threaded, exact-background voxels left inactive), io::Stream the writing.
#include "volume/dense_grids.h"

#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Dense.h>

#include <cmath>
#include <set>
#include <sstream>

#include "core/errors.h"
#include "core/output_file.h"

namespace mfrt::volume {
namespace {

template <typename GridT, typename T>
typename GridT::Ptr denseToGrid(const T* data, IVec3 dims, T background) {
  const openvdb::CoordBBox box(openvdb::Coord(0), openvdb::Coord(dims.x - 1, dims.y - 1, dims.z - 1));
  // LayoutZYX: z fastest, the C order of [x][y][z]. Dense wants a mutable pointer; copyFromDense
  // only reads through it.
  openvdb::tools::Dense<T, openvdb::tools::LayoutZYX> dense(box, const_cast<T*>(data));
  typename GridT::Ptr grid = GridT::create(background);
  openvdb::tools::copyFromDense(dense, *grid, T(0));
  return grid;
}

}  // namespace

std::vector<std::uint64_t> writeDenseFieldsVdb(const std::vector<DenseField>& fields, IVec3 dims,
                                               DVec3 spacing, DVec3 origin, double background,
                                               const std::string& path, const std::string& creator) {
  if (fields.empty()) throw SceneError(path + ": no fields to write");
  if (dims.x < 1 || dims.y < 1 || dims.z < 1)
    throw SceneError(path + ": every axis needs at least one voxel");
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(spacing[a]) || spacing[a] <= 0.0 || !std::isfinite(origin[a]))
      throw SceneError(path + ": spacing must be finite and > 0, origin finite");
  }
  if (!std::isfinite(background)) throw SceneError(path + ": the background must be finite");
  openvdb::initialize();
  openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
  m.preScale(openvdb::Vec3d(spacing.x, spacing.y, spacing.z));
  m.postTranslate(openvdb::Vec3d(origin.x, origin.y, origin.z));
  const double voxelVolume = spacing.x * spacing.y * spacing.z;  // the matrix's determinant
  if (!std::isfinite(voxelVolume) || voxelVolume < 1e-300) {  // OpenVDB cannot invert it (1e308)
    std::ostringstream msg;
    msg << path << ": spacing (" << spacing.x << ", " << spacing.y << ", " << spacing.z
        << ") gives a voxel volume of " << voxelVolume
        << ", which OpenVDB cannot invert; expected a product of the spacings in [1e-300, 1e308]";
    throw SceneError(msg.str());
  }
  openvdb::math::Transform::Ptr xform;
  try {  // OpenVDB refuses scales it rounds to zero (spacing 5e-324: found by fuzzing, issue 19)
    xform = openvdb::math::Transform::createLinearTransform(m);
  } catch (const openvdb::Exception& e) {
    std::ostringstream msg;
    msg << path << ": spacing (" << spacing.x << ", " << spacing.y << ", " << spacing.z
        << ") gives no usable index-to-world transform (" << e.what() << ")";
    throw SceneError(msg.str());
  }

  openvdb::GridPtrVec grids;
  std::vector<std::uint64_t> active;
  std::set<std::string> names;
  for (const DenseField& f : fields) {
    if (f.name.empty() || !names.insert(f.name).second)
      throw SceneError(path + ": field name '" + f.name + "' is empty or given twice");
    if ((f.floats == nullptr) == (f.ints == nullptr))
      throw SceneError(path + ": field '" + f.name + "' needs exactly one of float or int32 data");
    openvdb::GridBase::Ptr grid;
    if (f.floats) {
      grid = denseToGrid<openvdb::FloatGrid>(f.floats, dims, float(background));
    } else {
      if (background != std::floor(background) || std::abs(background) > 2147483647.0)
        throw SceneError(path + ": field '" + f.name + "' is int32 and needs an integer background");
      grid = denseToGrid<openvdb::Int32Grid>(f.ints, dims, std::int32_t(background));
    }
    grid->setTransform(xform->copy());
    grid->setName(f.name);
    grid->insertMeta("creator", openvdb::StringMetadata(creator));
    active.push_back(grid->activeVoxelCount());
    grids.push_back(grid);
  }
  std::ostringstream bytes(std::ios::binary);
  openvdb::MetaMap meta;
  meta.insertMeta("creator", openvdb::StringMetadata(creator));
  try {
    openvdb::io::Stream(bytes).write(grids, meta);
  } catch (const std::exception& e) {
    throw IoError(path + ": writing the grids failed: " + e.what());
  }
  core::writeFileSafely(path, bytes.str(), "volume");
  return active;
}

}  // namespace mfrt::volume
