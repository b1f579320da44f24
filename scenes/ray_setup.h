// Ray setup: where a ray meets occupied volume. Embree gives the occupied intervals
// (accel/region_scene.h); here they are widened to whole steps of the ray's sample grid and
// cut by the scene's clip planes and closed clip meshes. Kept apart from the integrator so
// that a host bringing its own rays (tNear, tFar) reuses it; scratch is passed in, not hidden.
#pragma once

#include <vector>

#include "core/interval.h"
#include "core/ray.h"
#include "scenes/scene.h"

namespace mfrt::accel {
class RegionScene;
class SurfaceScene;
}  // namespace mfrt::accel

namespace mfrt::scenes {

/// [lo, hi] of the ray parameter kept by all clip planes (empty when lo > hi).
core::Interval clipRange(const core::Ray& ray, const std::vector<ClipPlane>& planes);

/// Buffers ray setup reuses between rays, so clipping allocates only while they grow. One
/// per thread (a RayTracer or a shadow-grid task owns one).
struct RaySetupScratch {
  std::vector<core::Interval> kept;    ///< stretches kept by the clip meshes
  std::vector<core::Interval> result;  ///< intervals cut to them
};

/// The frame's ray setup: immutable after construction and shared by all threads; every
/// call writes only its `out` and `scratch`.
class RaySetup {
 public:
  RaySetup() = default;
  /// `regions` are the occupied boxes (null without a volume), `clipSurfaces` the closed
  /// clip meshes (may be null); `step` is the sample grid's step and `surfaceEpsilon` the
  /// re-trace offset past a clip-mesh crossing, world units.
  RaySetup(const Scene& scene, const accel::RegionScene* regions,
           const accel::SurfaceScene* clipSurfaces, double step, double surfaceEpsilon);

  /// The ray's occupied intervals in [tLo, tHi], each widened to whole steps of the global
  /// sample grid (k * step from the ray origin) and merged, then cut to the clip planes and
  /// meshes (world-space ray, t in world units).
  void intervals(const core::Ray& ray, double tLo, double tHi, std::vector<core::Interval>& out,
                 RaySetupScratch& scratch) const;
  /// As above on the grid k * `step` from the ray origin (the shadow grid's rays: the shadow
  /// march's step).
  void intervals(const core::Ray& ray, double tLo, double tHi, double step, std::vector<core::Interval>& out,
                 RaySetupScratch& scratch) const;
  /// The ray's occupied intervals in [tLo, tHi] as Embree gives them, cut to the clip planes
  /// and meshes, without grid alignment (shadow rays).
  void occupied(const core::Ray& ray, double tLo, double tHi, std::vector<core::Interval>& out,
                RaySetupScratch& scratch) const;

 private:
  bool clips() const;
  void clip(const core::Ray& ray, std::vector<core::Interval>& out, RaySetupScratch& scratch) const;
  void clipByMeshes(const core::Ray& ray, std::vector<core::Interval>& out,
                    RaySetupScratch& scratch) const;

  const Scene* m_scene = nullptr;
  const accel::RegionScene* m_regions = nullptr;
  const accel::SurfaceScene* m_clipSurfaces = nullptr;
  double m_step = 1.0;
  double m_surfaceEpsilon = 1e-6;
};

}  // namespace mfrt::scenes
