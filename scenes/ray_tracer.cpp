// See ray_tracer.h. Effects a scene does not use cost nothing here: no Embree surface query
// without meshes, no volume work without a volume, no gradient without a lit volume (the
// integrator's unlit kernel), no shadow ray without `shadows`.
#include "scenes/ray_tracer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "accel/surface_scene.h"
#include "core/front_to_back.h"
#include "core/optical_sample.h"
#include "core/richardson_accumulator.h"
#include "scenes/frame_setup.h"
#include "scenes/surface_shading.h"
#include "volume/tensor_accumulator.h"
#include "volume/volume_integrator.h"

namespace mfrt::scenes {

void countRay(core::RenderStats& stats, const core::RayCounters& counters) {
  stats.samples += counters.samples;
  stats.subdivisions += counters.subdivisions;
  stats.earlyTerminations += counters.terminatedEarly;
  stats.depthCapHits += counters.hitDepthCap;
  stats.sampleCapHits += counters.hitSampleCap;
  stats.degenerateSteps += counters.degenerateStep;
}

namespace {
/// The ray's result from its accumulator and counters, counted into `stats`.
TracedRay& finishRay(TracedRay& traced, const core::FrontToBack& acc, const core::RayCounters& counters,
                     core::RenderStats& stats) {
  traced.color = acc.color();
  traced.transparency = acc.transparency();
  traced.logTransparency = acc.logTransparency();
  traced.counters = counters;
  countRay(stats, counters);
  return traced;
}

/// As above, with the error AOV's estimate: the Richardson estimate of the march, plus what
/// early termination neglected (the rest behind T contributes at most T per channel).
TracedRay& finishRay(TracedRay& traced, core::RichardsonAccumulator& acc, const core::RayCounters& counters,
                     core::RenderStats& stats) {
  traced.errorEstimate = acc.errorEstimate() + (counters.terminatedEarly ? acc.transparency() : 0.0);
  return finishRay(traced, acc.fine(), counters, stats);
}
}  // namespace

RayTracer::RayTracer(const FrameSetup& frame, double referenceTolerance)
    : m_frame(frame), m_referenceTolerance(referenceTolerance), m_lighting(frame.lighting) {
  const Scene& scene = frame.scene;
  if (frame.shadowed() && !scene.lights.empty())
    m_visibility = std::make_unique<LightVisibilityTracer>(frame);
  if (scene.volume) {
    m_integrator = frame.makeIntegrator();
    m_integrator->setVoxelReads(
        scene.integrator.voxelAccess == VoxelAccess::Bricks    ? volume::VolumeIntegrator::VoxelReads::Bricks
        : scene.integrator.voxelAccess == VoxelAccess::NanoVdb ? volume::VolumeIntegrator::VoxelReads::NanoVdb
                                                               : volume::VolumeIntegrator::VoxelReads::OpenVdb);
    if (m_lighting) {
      m_lighting->visibility = m_visibility.get();
      m_integrator->setLighting(&*m_lighting);  // the lit kernel, for this tracer's lifetime
    }
  }
  // The reference is the continuum itself: it has no estimate to give.
  m_errorEstimate = scene.output.aovs.error && referenceTolerance <= 0.0;
}

RayTracer::~RayTracer() = default;

TracedRay RayTracer::trace(const core::Ray& ray, const TensorFrame& tf, core::RenderStats& stats) {
  return m_errorEstimate ? traceWith<core::RichardsonAccumulator>(ray, tf, stats)
                         : traceWith<core::FrontToBack>(ray, tf, stats);
}

template <class Accumulator>
TracedRay RayTracer::traceWith(const core::Ray& ray, const TensorFrame& tf, core::RenderStats& stats) {
  const FrameSetup& frame = m_frame;
  const Scene& scene = frame.scene;
  TracedRay traced;
  Accumulator acc;
  core::RayCounters counters;
  double tStart = 0.0;
  for (int layer = 0;; ++layer) {
    accel::SurfaceHit hit;
    if (frame.surfaces) {
      hit = frame.surfaces->intersect(ray, tStart, std::numeric_limits<double>::infinity());
      ++stats.surfaceQueries;
      if (hit.hit()) ++stats.surfaceHits;
    }
    // The next surface ends this stretch of volume (t < t_hit).
    if (m_integrator) integrateVolume(ray, tStart, hit.t, tf, acc, counters, stats);
    if (!hit.hit() || counters.terminatedEarly) break;
    if (tf.compositor) {  // eq. (29) covers the volume only: the caller traces rays
      traced.surface = true;
      break;
    }
    const double opacity = scene.meshes[hit.meshId].material.opacity;
    const Vec3 shade = shadeSurface(scene, hit, ray, m_visibility.get());
    if (opacity >= 1.0 || layer + 1 >= kMaxSurfaceLayers) {
      // Opaque surface: C += c_surface * T, T = 0.
      core::OpticalSample surface;
      surface.color = shade;
      surface.extinction = std::numeric_limits<double>::infinity();
      acc.composite(surface, 1.0);
      break;
    }
    // Semi-transparent: "over" with premultiplied colour c o and transparency 1 - o.
    acc.compositeSegment(DVec3(shade) * opacity, 1.0 - opacity);
    ++stats.surfaceLayers;
    tStart = hit.t + frame.surfaceEpsilon;
  }
  return finishRay(traced, acc, counters, stats);
}

template <class Accumulator>
void RayTracer::integrateVolume(const core::Ray& ray, double tLo, double tHi, const TensorFrame& tf,
                                Accumulator& acc, core::RayCounters& counters, core::RenderStats& stats) {
  const FrameSetup& frame = m_frame;
  frame.raySetup.intervals(ray, tLo, tHi, m_intervals, m_setupScratch);
  ++stats.intervalQueries;
  for (const core::Interval& iv : m_intervals) {
    ++stats.intervals;
    if (m_referenceTolerance > 0.0) {
      const core::ContinuumResult ref = m_integrator->integrateReference(
          ray, iv, frame.referenceStep(), m_referenceTolerance);
      acc.compositeSegment(ref.color, ref.transparency);
      counters.hitDepthCap |= !ref.converged;
      continue;
    }
    if (tf.compositor) {
      volume::integrateTensorInterval(*m_integrator, *tf.stencil, iv, frame.march, *tf.compositor,
                                      counters);
      if (counters.terminatedEarly) break;
      continue;
    }
    m_integrator->integrate(ray, iv, frame.march, acc, counters);
    if (counters.terminatedEarly) break;
  }
}

TracedRay RayTracer::traceSegment(const core::Ray& ray, double tNear, double tFar,
                                  core::RenderStats& stats) {
  return m_errorEstimate ? traceSegmentWith<core::RichardsonAccumulator>(ray, tNear, tFar, stats)
                         : traceSegmentWith<core::FrontToBack>(ray, tNear, tFar, stats);
}

template <class Accumulator>
TracedRay RayTracer::traceSegmentWith(const core::Ray& ray, double tNear, double tFar, core::RenderStats& stats) {
  TracedRay traced;
  Accumulator acc;
  core::RayCounters counters;
  if (m_integrator && tNear < tFar)
    integrateVolume(ray, tNear, tFar, TensorFrame{}, acc, counters, stats);
  return finishRay(traced, acc, counters, stats);
}

TracedRay RayTracer::traceBrick(const core::Ray& ray, const BrickClip& brick, core::RenderStats& stats,
                                const BrickEntry& entry) {
  const FrameSetup& frame = m_frame;
  TracedRay traced;
  core::FrontToBack acc = core::FrontToBack::resumed(entry.color, entry.transparency, entry.logTransparency);
  core::RayCounters counters;
  counters.samples = entry.samples;  // the cap counts the whole ray's samples
  const auto finish = [&]() -> TracedRay& {
    counters.samples -= entry.samples;  // this brick's own
    return finishRay(traced, acc, counters, stats);
  };
  double tHit = std::numeric_limits<double>::infinity();
  if (frame.surfaces) {
    const accel::SurfaceHit hit = frame.surfaces->intersect(ray, 0.0, tHit);
    ++stats.surfaceQueries;
    if (hit.hit()) {
      ++stats.surfaceHits;
      tHit = hit.t;
      traced.surface = true;
    }
  }
  if (!m_integrator) return finish();
  // The ray's stretch inside the brick, cut at grid points of the march (brick_clip.h).
  double g0 = 0.0, g1 = 0.0;
  if (!brickGridRange(ray, brick, frame.march, g0, g1)) return finish();
  frame.raySetup.intervals(ray, 0.0, tHit, m_intervals, m_setupScratch);
  ++stats.intervalQueries;
  for (const core::Interval& iv : m_intervals) {
    const core::Interval cut{std::max(iv.tNear, g0), std::min(iv.tFar, g1)};
    if (!(cut.tNear < cut.tFar)) continue;
    ++stats.intervals;
    m_integrator->integrate(ray, cut, frame.march, acc, counters);
  }
  return finish();
}

double RayTracer::transmittance(const core::Ray& ray, double tNear, double tFar) {
  ++m_shadowRays;
  if (!m_frame.scene.volume || !(tNear < tFar)) return 1.0;
  if (!m_shadow) m_shadow = m_frame.makeIntegrator();
  return volumeTransparency(m_frame, *m_shadow, ray, tNear, tFar, m_intervals, m_setupScratch);
}

void RayTracer::addTracerCounts(core::RenderStats& stats) const {
  if (m_integrator) stats.gradientEvaluations += m_integrator->gradientEvaluations();
  if (m_visibility) stats.shadowRays += m_visibility->rays();
  stats.shadowRays += m_shadowRays;
}

std::string RayTracer::kernelName() const {
  return m_integrator ? m_integrator->kernelFeatures(m_frame.march).name() : std::string();
}

}  // namespace mfrt::scenes
