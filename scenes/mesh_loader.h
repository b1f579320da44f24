// Imports triangle meshes from files (OBJ, PLY and the other formats assimp reads) and
// builds procedural ones (torus, sphere, quad) for scenes that need no data. Every mesh
// leaves here validated: Embree would silently drop triangles with NaN vertices.
#pragma once

#include <cstdint>
#include <string>

#include "core/triangle_mesh.h"

namespace mfrt::scenes {

/// Largest mesh file read (bytes); larger ones are refused before assimp sees them.
constexpr std::uintmax_t kMaxMeshFileBytes = std::uintmax_t(4) << 30;

/// Reads every mesh in `path` into one triangle mesh (polygons triangulated).
/// Throws IoError (missing/unreadable) or SceneError (malformed geometry).
core::TriangleMesh loadMeshFile(const std::string& path);

/// Torus around the y axis, centred at the origin.
core::TriangleMesh makeTorus(double majorRadius, double minorRadius, int majorSegments,
                             int minorSegments);
/// UV sphere centred at the origin.
core::TriangleMesh makeSphere(double radius, int segments);
/// Square in the z = 0 plane, [-size/2, size/2]^2, normal +z.
core::TriangleMesh makeQuad(double size);

}  // namespace mfrt::scenes
