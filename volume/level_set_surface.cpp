// See level_set_surface.h.
#include "volume/level_set_surface.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <cmath>

#include "core/errors.h"
#include "volume/volume_impl.h"

namespace mfrt::volume {

bool isLevelSet(const Volume& volume, std::size_t field) {
  const FieldStorage& fs = volume.impl().fields.at(field);
  return fs.floatGrid && fs.floatGrid->getGridClass() == openvdb::GRID_LEVEL_SET;
}

core::TriangleMesh levelSetSurface(const Volume& volume, std::size_t field) {
  const FieldStorage& fs = volume.impl().fields.at(field);
  const std::string name = volume.field(field).name;
  if (!fs.floatGrid) throw SceneError("field '" + name + "': a level set must be a float grid");
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*fs.floatGrid, points, triangles, quads, 0.0, 0.0);
  if (points.empty() || (triangles.empty() && quads.empty()))
    throw SceneError("field '" + name + "': the level set has no zero crossing (no surface to draw)");
  core::TriangleMesh mesh;
  mesh.positions.reserve(points.size());
  for (const openvdb::Vec3s& p : points) mesh.positions.push_back(Vec3(p.x(), p.y(), p.z()));
  mesh.indices.reserve(3 * triangles.size() + 6 * quads.size());
  for (const openvdb::Vec3I& t : triangles)
    for (int k = 0; k < 3; ++k) mesh.indices.push_back(t[k]);
  for (const openvdb::Vec4I& q : quads)
    for (int k : {0, 1, 2, 0, 2, 3}) mesh.indices.push_back(q[k]);
  // Normals: the world gradient of the distance, central differences one voxel apart.
  const openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(*fs.floatGrid);
  const openvdb::Vec3d voxel = fs.floatGrid->transform().voxelSize();
  mesh.normals.reserve(points.size());
  for (const openvdb::Vec3s& p : points) {
    openvdb::Vec3d g;
    for (int a = 0; a < 3; ++a) {
      openvdb::Vec3d e(0.0);
      e[a] = voxel[a];
      g[a] = (sampler.wsSample(openvdb::Vec3d(p) + e) - sampler.wsSample(openvdb::Vec3d(p) - e)) / (2.0 * voxel[a]);
    }
    const double len = g.length();
    mesh.normals.push_back(len > 0.0 && std::isfinite(len) ? Vec3(g.x() / len, g.y() / len, g.z() / len)
                                                           : Vec3(0.0f, 0.0f, 1.0f));
  }
  return mesh;
}

}  // namespace mfrt::volume
