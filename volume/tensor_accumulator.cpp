// The tensor filter's stencil march through the decoder; see tensor_accumulator.h.
#include "volume/tensor_accumulator.h"

#include "volume/volume_integrator.h"

namespace mfrt::volume {

void integrateTensorInterval(VolumeIntegrator& integrator, const core::TensorStencil& stencil,
                             const core::Interval& interval, const core::MarchSettings& settings,
                             core::TensorCompositor& tc, core::RayCounters& counters) {
  core::marchTensorStencil([&](const DVec3& p) { return integrator.sampleAt(p); }, stencil,
                           interval, settings, tc, counters);
}

}  // namespace mfrt::volume
