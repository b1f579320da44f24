// The embedded triangle meshes as one Embree scene (robust mode), answering "where is
// the first surface along this ray". The volume integral is clipped at that distance.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "core/math.h"
#include "core/ray.h"
#include "core/triangle_mesh.h"

namespace mfrt::accel {

class Device;

/// Closest surface hit along a ray.
struct SurfaceHit {
  double t = std::numeric_limits<double>::infinity();  ///< world units; inf = miss
  std::uint32_t meshId = 0;   ///< index into the meshes given to SurfaceScene
  std::uint32_t primId = 0;   ///< triangle index within the mesh
  Vec3 geometricNormal{0.0f};  ///< world space, unnormalised, Embree's convention
  float u = 0.0f, v = 0.0f;    ///< barycentric coordinates of the hit (vertex 1 and 2 weights)
  bool hit() const { return t < std::numeric_limits<double>::infinity(); }
};

/// Immutable after construction; intersect() is thread-safe.
class SurfaceScene {
 public:
  /// Copies the meshes into Embree buffers. Meshes must have passed core::validateMesh.
  SurfaceScene(const Device& device, const std::vector<const core::TriangleMesh*>& meshes);
  ~SurfaceScene();
  SurfaceScene(const SurfaceScene&) = delete;
  SurfaceScene& operator=(const SurfaceScene&) = delete;

  /// First hit with t in [tMin, tMax] (world units along the unit-direction ray).
  SurfaceHit intersect(const core::Ray& ray, double tMin, double tMax) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace mfrt::accel
