// Light visibility for the renderer: how much of a light reaches a point through the scene's
// surfaces (Embree shadow rays; opaque ones block, semi-transparent ones pass 1 - opacity)
// and its volume (a march at the coarse shadow step, or a lookup in the light's shadow grid).
// The shadow grid is the renderer's cache of shadows.method "field"; it is not the decoder's
// shadow field (volume/shadow_field.h), which is a field of the volume the decoder reads.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "core/interval.h"
#include "core/math.h"
#include "core/ray.h"
#include "scenes/brick_clip.h"
#include "scenes/ray_setup.h"
#include "volume/shading.h"

namespace mfrt::volume {
class VolumeIntegrator;
}

namespace mfrt::scenes {

class FrameSetup;

/// Shadow rays skip hits closer than kShadowTMin x |p| (2 float ulps at p, which may be a
/// volume sample).
constexpr double kShadowTMin = 0x1p-22;

/// One light's shadow grid: the volume's transparency towards the light (1 - s, s the opacity
/// accumulated from the light, section 2) at regular grid points over the volume's world box.
/// Immutable once built; lookups are thread-safe.
struct ShadowGrid {
  Box3 box;                      ///< world box the grid spans (the volume's)
  std::array<int, 3> n{0, 0, 0};  ///< grid points per axis, >= 2
  DVec3 spacing{1.0};            ///< world units between grid points
  std::vector<float> transparency;

  bool contains(const DVec3& p) const {
    return p.x >= box.lower.x && p.y >= box.lower.y && p.z >= box.lower.z &&
           p.x <= box.upper.x && p.y <= box.upper.y && p.z <= box.upper.z;
  }
  float at(int x, int y, int z) const {
    return transparency[(std::size_t(z) * n[1] + y) * n[0] + x];
  }
  /// Trilinear transparency at world point p (inside the box).
  double lookup(const DVec3& p) const;
};

/// Per light, the shadow grid of `frame`'s volume over its world box at
/// shadows.fieldResolution points along the longest edge (parallel over TBB). With a
/// process-wide volume partition (volume/volume_partition.h, data-parallel rendering) each
/// process marches every grid point's ray through its own brick (shadowOpticalDepth with the
/// brick), the optical depths are summed over the processes (VolumePartition::sumDoubles,
/// collective) and every process holds the whole grid.
std::vector<ShadowGrid> buildShadowGrids(const FrameSetup& frame);

/// The optical depths of light `light`'s grid points (grid.n, x fastest; the box and counts
/// of `grid` set), each ray marched through `brick` alone when non-null (shadowOpticalDepth).
std::vector<double> shadowGridDepths(const FrameSetup& frame, std::size_t light, const ShadowGrid& grid,
                                     const BrickClip* brick);

/// A shadow grid's box and point counts for `frame`'s volume (no values).
ShadowGrid shadowGridLayout(const FrameSetup& frame);

/// The optical depth of the volume alone over [tNear, tFar] of world-space `ray` (unit
/// direction), as the shadow grid marches it: the occupied intervals widened to whole steps of
/// the shadow march's grid anchored at the ray origin (every sample a grid point, so spans
/// outside the occupied boxes contribute exactly 0), cut to `brick`'s grid range
/// (brick_clip.h) when non-null, so that the pieces of the bricks are the one march's spans.
/// +inf when the march terminated (the depth passed -ln of frame.shadowMarch's cut-off).
double shadowOpticalDepth(const FrameSetup& frame, volume::VolumeIntegrator& shadow, const core::Ray& ray,
                          double tNear, double tFar, const BrickClip* brick,
                          std::vector<core::Interval>& intervals, RaySetupScratch& scratch);

/// The transparency of a shadow ray of optical depth `depth` (summed over its pieces): 0 when
/// T = exp(-depth) is below frame.shadowMarch's cut-off (the one march would have terminated:
/// T only falls along a ray), else T.
double transparencyOfDepth(const FrameSetup& frame, double depth);

/// The transparency of the frame's surfaces alone between p and a light `distance` away along
/// unit `toLight` (Embree shadow rays: opaque surfaces block, semi-transparent ones pass
/// 1 - opacity); 1 without surfaces.
double surfaceTransparency(const FrameSetup& frame, const DVec3& p, const DVec3& toLight, double distance);

/// Transparency of the volume alone from world point p towards a light `distance` away along
/// unit `toLight`, marched at the frame's shadow step by the unlit integrator `shadow`.
double volumeTransparency(const FrameSetup& frame, volume::VolumeIntegrator& shadow, const DVec3& p,
                          const DVec3& toLight, double distance,
                          std::vector<core::Interval>& intervals, RaySetupScratch& scratch);

/// Transparency of the volume alone over [tNear, tFar] of world-space `ray` (unit direction),
/// marched as above: the occupied intervals without grid alignment, one exp per ray.
double volumeTransparency(const FrameSetup& frame, volume::VolumeIntegrator& shadow,
                          const core::Ray& ray, double tNear, double tFar,
                          std::vector<core::Interval>& intervals, RaySetupScratch& scratch);

/// Per-thread light visibility of a frame (volume::LightVisibility for the lit integrator and
/// surface shading). Owns its unlit integrator, since the primary one is mid-ray when asked,
/// and its scratch. Not thread-safe: one per RayTracer.
class LightVisibilityTracer final : public volume::LightVisibility {
 public:
  explicit LightVisibilityTracer(const FrameSetup& frame);
  ~LightVisibilityTracer() override;

  /// Transparency between world point p and light `light` (unit `toLight`, `distance` away).
  /// With the shadow grid (shadows.method field), a point outside the grid's box marches the
  /// volume by shadowOpticalDepth; under a volume partition (data-parallel) no process holds
  /// that ray's volume, so such a point throws UnsupportedError (a lit volume sample outside the
  /// volume's box: its opacity is not zero there).
  double visibility(const DVec3& p, std::size_t light, const DVec3& toLight,
                    double distance) override;

  /// Shadow rays asked so far.
  std::uint64_t rays() const { return m_rays; }

 private:
  const FrameSetup& m_frame;
  std::unique_ptr<volume::VolumeIntegrator> m_volume;
  std::vector<core::Interval> m_intervals;
  RaySetupScratch m_scratch;
  std::uint64_t m_rays = 0;
};

}  // namespace mfrt::scenes
