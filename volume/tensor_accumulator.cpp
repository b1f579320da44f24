// Stencil sampling and fixed-step marching for the tensor filter; see tensor_accumulator.h.
#include "volume/tensor_accumulator.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "volume/volume_integrator.h"

namespace mfrt::volume {

void transverseFrame(const DVec3& d, DVec3& u, DVec3& v) {
  // Duff et al. 2017, "Building an orthonormal basis, revisited": branchless, continuous
  // except across d.z = 0 sign flips.
  const double sign = std::copysign(1.0, d.z);
  const double a = -1.0 / (sign + d.z);
  const double b = d.x * d.y * a;
  u = DVec3(1.0 + sign * d.x * d.x * a, sign * b, -sign * d.x);
  v = DVec3(b, sign + d.y * d.y * a, -d.y);
}

namespace {

void sampleStencil(VolumeIntegrator& integrator, const DVec3& p, const DVec3& u, const DVec3& v,
                   double h, core::OpticalSample* out) {
  for (int j = -1; j <= 1; ++j)
    for (int i = -1; i <= 1; ++i)
      out[core::stencilIndex(i, j)] = integrator.sampleAt(p + (i * h) * u + (j * h) * v);
}

}  // namespace

void integrateTensorInterval(VolumeIntegrator& integrator, const core::Ray& ray,
                             const core::Interval& interval, const core::MarchSettings& settings,
                             const DVec3& u, const DVec3& v, double h,
                             core::TensorCompositor& tc, core::RayCounters& counters) {
  const double tNear = interval.tNear, tFar = interval.tFar, step = settings.step;
  if (!(tNear < tFar) || !std::isfinite(tNear) || !std::isfinite(tFar) || !(step > 0.0)) return;
  const double cutoff = settings.terminationTransparency;
  if (tc.neighbourhoodTransparency().transparency < cutoff) {
    counters.terminatedEarly = true;
    return;
  }
  const std::uint64_t maxSamples =
      static_cast<std::uint64_t>(std::max<std::int64_t>(settings.maxSamplesPerRay, 0));
  const auto at = [&](double t) { return ray.origin + t * ray.direction; };
  core::OpticalSample su[core::kStencilSize], sv[core::kStencilSize];
  sampleStencil(integrator, at(tNear), u, v, h, su);
  counters.samples += core::kStencilSize;
  double a = tNear;
  const double kBegin = std::floor((tNear - settings.phaseOrigin) / step);
  std::uint64_t iterations = 0;
  for (double k = kBegin;; k += 1.0) {
    double b = settings.phaseOrigin + k * step;
    if (b <= a && ++iterations <= maxSamples) continue;  // before tNear, or t + step == t
    if (b <= a) {
      counters.degenerateStep = true;
      b = tFar;
    }
    if (b >= tFar || !(b < tFar) || counters.samples + 2 * core::kStencilSize > maxSamples) {
      if (b < tFar) counters.hitSampleCap = true;
      b = tFar;
    }
    sampleStencil(integrator, at(b), u, v, h, sv);
    counters.samples += core::kStencilSize;
    const double half = 0.5 * (b - a);
    tc.composite(su, half, h);  // dual cells, as the marcher's leaves
    tc.composite(sv, half, h);
    if (b >= tFar) break;
    if (tc.neighbourhoodTransparency().transparency < cutoff) {
      counters.terminatedEarly = true;
      break;
    }
    std::copy(sv, sv + core::kStencilSize, su);
    a = b;
  }
}

}  // namespace mfrt::volume
