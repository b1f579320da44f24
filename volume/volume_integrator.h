// Integrates one ray interval through a volume: sample the field, classify, hand the
// optical sample to the core marcher (fixed or adaptive step, eq. 2-3, 21, 27). One
// instance per thread: it owns an OpenVDB accessor, whose cache is not thread-safe.
#pragma once

#include <memory>

#include "core/front_to_back.h"
#include "core/continuum_reference.h"
#include "core/interval.h"
#include "core/ray.h"
#include "core/ray_marcher.h"

namespace mfrt::volume {

class VolumeGrid;
class LookupTable;

/// How the decoder's opacity becomes extinction (see docs/compositing.md).
struct OpticalModel {
  enum class Kind {
    Opacity,     ///< table alpha is the opacity of a slab `opacityUnit` thick
    Extinction,  ///< table alpha times `extinctionScale` is sigma per world unit
  } kind = Kind::Opacity;
  double opacityUnit = 1.0;      ///< world units (scene default: one voxel)
  double extinctionScale = 1.0;  ///< per world unit
};

/// Per-thread integrator over one VolumeGrid and its transfer function. Not thread-safe;
/// make one per task. The grid and table must outlive it.
class VolumeIntegrator {
 public:
  VolumeIntegrator(const VolumeGrid& grid, const LookupTable& table, const OpticalModel& model);
  ~VolumeIntegrator();
  VolumeIntegrator(const VolumeIntegrator&) = delete;
  VolumeIntegrator& operator=(const VolumeIntegrator&) = delete;

  /// Composites `interval` of the world-space `ray` into `acc` with `settings`
  /// (step in world units), counting work in `counters`.
  void integrate(const core::Ray& ray, const core::Interval& interval,
                 const core::MarchSettings& settings, core::FrontToBack& acc,
                 core::RayCounters& counters);

  /// The optical sample at world point `p` (for tests and the reference integrator).
  core::OpticalSample sampleAt(const DVec3& p);

  /// Reference (continuum-limit, eq. 18) integration of `interval`; see continuum_reference.h.
  core::ContinuumResult integrateReference(const core::Ray& ray, const core::Interval& interval,
                                           double initialStep, double tolerance);

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace mfrt::volume
