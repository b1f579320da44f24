// Whether a triangle mesh bounds a solid: its boundary edges after welding coincident
// vertices. Clip meshes need it (the kept side follows the parity of a ray's crossings, which
// only a closed mesh has); welding with a tolerance relative to the mesh's extent lets UV
// spheres (seam and pole vertices repeated) and unindexed STL files count as closed.
#pragma once

#include <cstddef>

#include "core/math.h"
#include "core/triangle_mesh.h"

namespace mfrt::core {

/// Edges of a mesh that no closed surface has: after welding vertices closer than 1e-6 of the
/// mesh's extent (max norm) and dropping triangles that collapse, an edge used by an odd
/// number of triangles. Zero for a closed mesh (every edge shared by an even number of
/// triangles, which is what a parity inside test needs). Positions in world space.
struct BoundaryEdges {
  std::size_t count = 0;
  Vec3 exampleFrom{0.0f}, exampleTo{0.0f};  ///< the edge of lowest vertex indices, when count > 0
};
BoundaryEdges findBoundaryEdges(const TriangleMesh& mesh);

}  // namespace mfrt::core
