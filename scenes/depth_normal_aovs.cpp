// The depth and normal AOVs (core/depth_normal_accumulator.h): a pass of their own over the
// pixel's centre ray, run only when a scene asks for them, so the image and its counters keep
// their bits and a scene without them pays nothing. The volume is walked in equal steps of at
// most the march step over each occupied interval, each step taken as uniform at its midpoint
// sample (unlit classification), so a piecewise-uniform medium gets its exact opacity-weighted
// depth; surfaces are walked as trace() walks them.
#include <cmath>
#include <limits>

#include "accel/surface_scene.h"
#include "core/depth_normal_accumulator.h"
#include "scenes/frame_setup.h"
#include "scenes/ray_tracer.h"
#include "scenes/surface_shading.h"
#include "volume/volume_integrator.h"

namespace mfrt::scenes {
namespace {

/// -grad kappa / |grad kappa| at world point p by central differences h apart on the world
/// axes (zero where kappa is flat): the volume's normal, pointing out of denser medium.
DVec3 extinctionNormal(volume::VolumeIntegrator& integrator, const DVec3& p, double h) {
  DVec3 g(0.0);
  for (int k = 0; k < 3; ++k) {
    DVec3 e(0.0);
    e[k] = h;
    g[k] = integrator.sampleAt(p + e).extinction - integrator.sampleAt(p - e).extinction;
  }
  const double n = glm::length(g);
  return n > 0.0 && std::isfinite(n) ? -g / n : DVec3(0.0);
}

}  // namespace

RayTracer::DepthNormal RayTracer::traceDepthNormal(const core::Ray& ray, bool wantNormal,
                                                   core::RenderStats& stats) {
  const FrameSetup& frame = m_frame;
  const Scene& scene = frame.scene;
  const double step = frame.march.step;
  const double cutoff = frame.march.terminationTransparency;
  const auto maxSteps = static_cast<double>(frame.march.maxSamplesPerRay);
  core::DepthNormalAccumulator acc;
  double transparency = 1.0;
  double tStart = 0.0;
  for (int layer = 0; transparency >= cutoff; ++layer) {
    accel::SurfaceHit hit;
    if (frame.surfaces) hit = frame.surfaces->intersect(ray, tStart, std::numeric_limits<double>::infinity());
    if (m_integrator) {
      frame.raySetup.intervals(ray, tStart, hit.t, m_intervals, m_setupScratch);
      for (const core::Interval& iv : m_intervals) {
        const double length = iv.tFar - iv.tNear;
        if (!(length > 0.0) || !std::isfinite(length) || !(step > 0.0)) continue;
        const double steps = std::min(std::ceil(length / step), maxSteps);
        const double d = length / steps;
        for (double i = 0; i < steps && transparency >= cutoff; ++i) {
          const double front = iv.tNear + i * d;
          const DVec3 p = ray.origin + (front + 0.5 * d) * ray.direction;
          const double kappa = m_integrator->sampleAt(p).extinction;
          ++stats.aovSamples;
          if (!(kappa > 0.0)) continue;
          const DVec3 n = wantNormal ? extinctionNormal(*m_integrator, p, 0.5 * step) : DVec3(0.0);
          if (wantNormal) stats.aovSamples += 6;
          transparency *= acc.addUniformStep(transparency, front, d, kappa, n);
        }
      }
    }
    if (!hit.hit() || transparency < cutoff) break;
    // The shading normal turned towards the viewer: the side of the surface the ray sees.
    DVec3 n(hitNormal(scene, hit));
    if (glm::dot(n, ray.direction) > 0.0) n = -n;
    const double opacity = layer + 1 >= kMaxSurfaceLayers ? 1.0 : scene.meshes[hit.meshId].material.opacity;
    acc.add(transparency * std::min(opacity, 1.0), hit.t, n);
    if (opacity >= 1.0) break;
    transparency *= 1.0 - opacity;
    tStart = hit.t + frame.surfaceEpsilon;
  }
  return {acc.depth(), acc.normal()};
}

}  // namespace mfrt::scenes
