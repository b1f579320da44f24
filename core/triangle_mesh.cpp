// Mesh validation and transforms; see triangle_mesh.h.
#include "core/triangle_mesh.h"

#include <cmath>

#include "core/errors.h"

namespace mfrt::core {

void validateMesh(const TriangleMesh& mesh, const std::string& what) {
  if (mesh.indices.size() % 3 != 0)
    throw SceneError(what + ": index count " + std::to_string(mesh.indices.size()) +
                     " is not a multiple of 3");
  if (mesh.indices.empty()) throw SceneError(what + ": mesh has no triangles");
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3& p = mesh.positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw SceneError(what + ": vertex " + std::to_string(i) + " is not finite (NaN or Inf)");
  }
  const std::size_t n = mesh.positions.size();
  for (std::size_t i = 0; i < mesh.indices.size(); ++i)
    if (mesh.indices[i] >= n)
      throw SceneError(what + ": triangle " + std::to_string(i / 3) + " uses vertex index " +
                       std::to_string(mesh.indices[i]) + " but the mesh has " +
                       std::to_string(n) + " vertices");
  if (!mesh.normals.empty() && mesh.normals.size() != n)
    throw SceneError(what + ": normal count differs from vertex count");
}

void transformMesh(TriangleMesh& mesh, const Mat4& transform) {
  const Mat3 normalMatrix = glm::transpose(glm::inverse(Mat3(transform)));
  for (Vec3& p : mesh.positions) p = Vec3(transform * Vec4(p, 1.0f));
  for (Vec3& n : mesh.normals) {
    const Vec3 m = normalMatrix * n;
    const float len = glm::length(m);
    n = len > 0.0f ? m / len : m;
  }
}

Box3 meshBounds(const TriangleMesh& mesh) {
  Box3 box;
  if (mesh.positions.empty()) return box;
  box.lower = box.upper = DVec3(mesh.positions.front());
  for (const Vec3& p : mesh.positions) {
    box.lower = glm::min(box.lower, DVec3(p));
    box.upper = glm::max(box.upper, DVec3(p));
  }
  return box;
}

}  // namespace mfrt::core
