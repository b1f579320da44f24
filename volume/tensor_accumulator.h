// Accumulates the transverse tensors of eq. (29) along one ray through a multi-field volume:
// the derivatives of ln t = -kappa (per unit length) and of the premultiplied colour come from
// central differences of the decoder's optical samples (VolumeIntegrator::sampleAt) on the
// 3x3 stencil of neighbour rays (core/tensor_stencil.h): 1 + 4 + 4 = 9 decoder evaluations per
// position, since the decoder chain (lookup tables, channel operators, classification order)
// has no analytic second derivative in general. Positions are the fixed-step grid of the
// marcher (no along-ray subdivision), each span's end samples holding half the span as in
// ray_marcher.h.
#pragma once

#include "core/interval.h"
#include "core/ray_marcher.h"
#include "core/tensor_filter.h"
#include "core/tensor_stencil.h"

namespace mfrt::volume {

class VolumeIntegrator;

/// Composites `interval` (ray parameter; world units since the camera's directions are unit)
/// of the stencil's rays into `tc`, decoding the nine neighbour-ray points at every grid
/// position of `settings` (step, phaseOrigin; maxSubdivisionDepth is ignored). Early
/// termination when T(N) < settings.terminationTransparency. Counts decoder calls in
/// counters.samples. Not thread-safe: `integrator` is per thread.
void integrateTensorInterval(VolumeIntegrator& integrator, const core::TensorStencil& stencil,
                             const core::Interval& interval, const core::MarchSettings& settings,
                             core::TensorCompositor& tc, core::RayCounters& counters);

}  // namespace mfrt::volume
