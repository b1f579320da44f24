// Triangle mesh as plain arrays: the common currency between the mesh importer
// (scenes/), procedural generators and Embree (accel/). Validated once at load by
// validateMesh, because Embree silently drops triangles with NaN vertices.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/math.h"

namespace mfrt::core {

/// Indexed triangle mesh in world space.
struct TriangleMesh {
  std::vector<Vec3> positions;          ///< world space
  std::vector<Vec3> normals;            ///< optional, per vertex (empty when absent)
  std::vector<std::uint32_t> indices;   ///< three per triangle
  std::size_t triangleCount() const { return indices.size() / 3; }
};

/// Throws SceneError naming `what` (e.g. the file) on non-finite vertices, indices out
/// of range, or an index count that is not a multiple of three.
void validateMesh(const TriangleMesh& mesh, const std::string& what);

/// Applies a 4x4 affine transform to positions (and the inverse transpose to normals).
void transformMesh(TriangleMesh& mesh, const Mat4& transform);

/// World-space bounds of the positions.
Box3 meshBounds(const TriangleMesh& mesh);

}  // namespace mfrt::core
