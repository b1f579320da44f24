// The ray level of a frame (pbrt-v4's Li): one world-space ray through the scene, whatever the
// mode -- plain front-to-back compositing, the tensor filter's accumulation over a stencil
// (section 6), or the continuum-limit reference (eq. 18). A ray is a loop over surface
// layers: integrate the volume up to the next surface, then composite it; a semi-transparent
// surface (opacity < 1) continues the ray just past the hit, an opaque one ends it there.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/front_to_back.h"
#include "core/interval.h"
#include "core/ray.h"
#include "core/render_stats.h"
#include "scenes/brick_clip.h"
#include "scenes/light_visibility.h"
#include "scenes/pixel_filtering.h"
#include "scenes/ray_setup.h"
#include "volume/shading.h"

namespace mfrt::volume {
class VolumeIntegrator;
}

namespace mfrt::scenes {

class FrameSetup;

/// Semi-transparent surfaces composited per ray at most (then the next one is opaque).
constexpr int kMaxSurfaceLayers = 64;

/// Adds one ray's marcher counters (core/ray_marcher.h) to the frame counters.
void countRay(core::RenderStats& stats, const core::RayCounters& counters);

/// Where a ray stands when it enters a brick after the bricks in front of it (data-parallel
/// rendering with early termination: bricks marched front to back in turn): their composite
/// and the samples they took (the ray's sample cap counts them). The default: a fresh ray.
struct BrickEntry {
  DVec3 color{0.0};            ///< premultiplied C so far
  double transparency = 1.0;   ///< T so far
  double logTransparency = 0.0;
  std::uint64_t samples = 0;   ///< samples so far
};

/// Per-thread tracer of one frame: owns the volume integrator (with this frame's kernel and,
/// when the volume is lit, its lighting), the light-visibility tracer and the scratch memory
/// of ray setup. Not thread-safe, not movable (the integrator points at its lighting): make
/// one per task.
class RayTracer {
 public:
  /// `referenceTolerance` > 0 integrates every interval by the continuum-limit reference
  /// (RenderOptions::referenceTolerance).
  RayTracer(const FrameSetup& frame, double referenceTolerance);
  ~RayTracer();
  RayTracer(const RayTracer&) = delete;
  RayTracer& operator=(const RayTracer&) = delete;

  /// Traces world-space `ray` from t = 0; with `tensor.compositor` the volume is accumulated
  /// into it over `tensor.stencil` instead (a surface then ends the ray, flagged in the
  /// result). Counts the ray's work in `stats` (not `rays`: the pixel filter counts those).
  TracedRay trace(const core::Ray& ray, const TensorFrame& tensor, core::RenderStats& stats);

  /// The volume alone over [tNear, tFar] of world-space `ray` (unit direction), surfaces not
  /// asked: a host ray (scenes/host_rays.h). The same code as one stretch of trace(), so a
  /// frame's ray with tFar at its first surface gives the frame's volume bits.
  TracedRay traceSegment(const core::Ray& ray, double tNear, double tFar, core::RenderStats& stats);

  /// The volume of world-space `ray` (from t = 0, in front of its first surface) inside
  /// `brick` only: each occupied interval cut to [g0, g1], g0 and g1 the first sample-grid
  /// points (phaseOrigin + k step) at or after the ray's entry into and exit from the brick,
  /// so neighbouring bricks cut at the same grid point and their samples are the single
  /// march's samples. `surface` flags a first surface (its shading is the caller's). Only for
  /// scenes without early termination, error-controlled subdivision, shadows, semi-transparent
  /// meshes or the tensor filter (the caller refuses those). With `entry` (the bricks in front,
  /// marched first) the march continues from their composite, so early termination stops where
  /// one process stops; the result is then the composite so far, and its counters (and those
  /// added to `stats`) are this brick's own.
  TracedRay traceBrick(const core::Ray& ray, const BrickClip& brick, core::RenderStats& stats,
                       const BrickEntry& entry = {});

  /// Transparency of the volume alone over [tNear, tFar] of `ray`, as the frame's shadow rays
  /// march it (volumeTransparency). Counts a shadow ray.
  double transmittance(const core::Ray& ray, double tNear, double tFar);

  /// The depth and normal AOVs of world-space `ray` (unit direction) from t = 0, by their own
  /// pass (scenes/depth_normal_aovs.cpp) that leaves the image's bits alone and runs only when
  /// a scene asks for them: depth in world units (+inf: nothing seen), unit world normal.
  /// Counts its classifications in `stats.aovSamples` (not in `samples`).
  struct DepthNormal {
    double depth = 0.0;
    DVec3 normal{0.0};
  };
  DepthNormal traceDepthNormal(const core::Ray& ray, bool wantNormal, core::RenderStats& stats);

  /// Adds what this tracer counted over its lifetime (gradient evaluations, shadow rays).
  void addTracerCounts(core::RenderStats& stats) const;
  /// The volume sampling kernel in use (kernel_features.h); empty without a volume.
  std::string kernelName() const;

 private:
  /// trace() and traceSegment() with `Accumulator` a core::FrontToBack, or a
  /// core::RichardsonAccumulator when the frame asks for the error AOV.
  template <class Accumulator>
  TracedRay traceWith(const core::Ray& ray, const TensorFrame& tensor, core::RenderStats& stats);
  template <class Accumulator>
  TracedRay traceSegmentWith(const core::Ray& ray, double tNear, double tFar, core::RenderStats& stats);
  /// Integrates the volume over [tLo, tHi] of `ray` into `acc` (or the tensor compositor).
  template <class Accumulator>
  void integrateVolume(const core::Ray& ray, double tLo, double tHi, const TensorFrame& tensor,
                       Accumulator& acc, core::RayCounters& counters, core::RenderStats& stats);

  const FrameSetup& m_frame;
  double m_referenceTolerance = 0.0;
  std::unique_ptr<LightVisibilityTracer> m_visibility;  ///< null: unshadowed
  std::optional<volume::VolumeLighting> m_lighting;     ///< the frame's, with m_visibility
  std::unique_ptr<volume::VolumeIntegrator> m_integrator;  ///< null without a volume
  std::unique_ptr<volume::VolumeIntegrator> m_shadow;  ///< unlit, for transmittance(); made on first use
  std::vector<core::Interval> m_intervals;
  RaySetupScratch m_setupScratch;
  std::uint64_t m_shadowRays = 0;  ///< transmittance() calls
  bool m_errorEstimate = false;    ///< the film keeps the error AOV (output.aovs "error")
};

}  // namespace mfrt::scenes
