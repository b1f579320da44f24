// Accumulates the transverse tensors of eq. (29) along one ray through a multi-field volume:
// the derivatives of ln t = -kappa (per unit length) and of the premultiplied colour come from
// central differences of the decoder's optical samples (VolumeIntegrator::sampleAt) on a 3x3
// stencil in the ray's transverse frame: 1 + 4 + 4 = 9 decoder evaluations per position, since
// the decoder chain (lookup tables, channel operators, classification order) has no analytic
// second derivative in general. Positions are the fixed-step grid of the marcher (no
// along-ray subdivision), each span's end samples holding half the span as in ray_marcher.h.
#pragma once

#include "core/interval.h"
#include "core/math.h"
#include "core/ray.h"
#include "core/ray_marcher.h"
#include "core/tensor_filter.h"

namespace mfrt::volume {

class VolumeIntegrator;

/// Unit vectors `u`, `v` with (u, v, d) orthonormal and right-handed; `d` unit, world space.
void transverseFrame(const DVec3& d, DVec3& u, DVec3& v);

/// Composites `interval` (ray parameter; world units since the camera's directions are unit)
/// of `ray` into `tc`, sampling the 9-point stencil of spacing `h` (world units, > 0) along
/// `u`, `v` at every grid position of `settings` (step, phaseOrigin; maxSubdivisionDepth is
/// ignored). Early termination when T(N) < settings.terminationTransparency. Counts decoder
/// calls in counters.samples. Not thread-safe: `integrator` is per thread.
void integrateTensorInterval(VolumeIntegrator& integrator, const core::Ray& ray,
                             const core::Interval& interval, const core::MarchSettings& settings,
                             const DVec3& u, const DVec3& v, double h,
                             core::TensorCompositor& tc, core::RayCounters& counters);

}  // namespace mfrt::volume
