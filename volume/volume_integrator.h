// Integrates one ray interval through a multi-field volume: read each decoder slot's field
// (its own interpolation), classify in the volume's order (section 3/5, eq. 10, 25), turn
// opacity into extinction and hand the optical sample to the core marcher (fixed or
// adaptive step, eq. 2-3, 21, 27). One instance per thread: it owns OpenVDB accessors,
// whose caches are not thread-safe.
#pragma once

#include <memory>

#include "core/continuum_reference.h"
#include "core/front_to_back.h"
#include "core/interval.h"
#include "core/ray.h"
#include "core/ray_marcher.h"
#include "core/richardson_accumulator.h"
#include "core/transmittance_accumulator.h"
#include "volume/classification.h"
#include "volume/emission.h"
#include "volume/kernel_features.h"
#include "volume/optical_model.h"
#include "volume/shading.h"

namespace mfrt::volume {

class ExtinctionBounds;
class Volume;
class VolumeClassifier;

/// Throws UnsupportedError when a decoder slot that is classified at the 8 voxels of a cell
/// (every slot in classifyThenInterpolate, label slots in mixed) reads a field on another
/// lattice than the volume's reference (its first field's transform): the voxels of two
/// lattices are not one cell. Fields on other lattices are otherwise sampled at their own
/// index point (interpolateThenClassify, mixed non-label slots, gradient and temperature
/// fields). The loader calls it; VolumeIntegrator's constructor checks it again.
void checkFieldLattices(const Volume& volume, const VolumeClassifier& classifier);

/// Per-thread integrator over one Volume and its classifier. Not thread-safe; make one per
/// task. The volume and classifier must outlive it. The sampling kernel (a single-field
/// trilinear 1D transfer function, or the general decoder in one of the three orders) is
/// chosen once at construction; no virtual call, allocation or throw per sample.
class VolumeIntegrator {
 public:
  VolumeIntegrator(const Volume& volume, const VolumeClassifier& classifier,
                   const OpticalModel& model);
  ~VolumeIntegrator();
  VolumeIntegrator(const VolumeIntegrator&) = delete;
  VolumeIntegrator& operator=(const VolumeIntegrator&) = delete;

  /// Composites `interval` of the world-space `ray` into `acc` with `settings`
  /// (step in world units), counting work in `counters`.
  void integrate(const core::Ray& ray, const core::Interval& interval,
                 const core::MarchSettings& settings, core::FrontToBack& acc,
                 core::RayCounters& counters);

  /// As above, for shadow rays: only the optical depth is accumulated (T = exp(-depth)), on
  /// the same samples and spans; `acc` carries it across the ray's intervals.
  void integrate(const core::Ray& ray, const core::Interval& interval,
                 const core::MarchSettings& settings, core::TransmittanceAccumulator& acc,
                 core::RayCounters& counters);

  /// As the first, also compositing each two consecutive leaves merged (the `error` AOV's
  /// estimate, core/richardson_accumulator.h); always the scalar kernel, whose samples the
  /// packet kernel shares, so the ray's result is the scalar kernel's.
  void integrate(const core::Ray& ray, const core::Interval& interval,
                 const core::MarchSettings& settings, core::RichardsonAccumulator& acc,
                 core::RayCounters& counters);

  /// The classified sample (<c~>, <a>, eq. 25 colour) at world point `p` (tests, tools).
  ClassifiedSample classifyAt(const DVec3& p);
  /// The optical sample at world point `p` (for tests and the reference integrator).
  core::OpticalSample sampleAt(const DVec3& p);

  /// Reference (continuum-limit, eq. 18) integration of `interval`; see continuum_reference.h.
  core::ContinuumResult integrateReference(const core::Ray& ray, const core::Interval& interval,
                                           double initialStep, double tolerance);

  /// Lit kernel (normal-weighted modulation, eq. 14-15) with `lighting`, or the unlit
  /// kernel when null (no gradient is evaluated). `lighting` must outlive its use; the
  /// choice is made per interval, outside the sample loop.
  void setLighting(const VolumeLighting* lighting);
  /// Blackbody emission from a temperature field (emission.h), or none when null (the
  /// default: the kernels then hold no emission code). `emission` must outlive its use.
  void setEmission(const BlackbodyEmission* emission);
  /// The kernel `integrate` uses for intervals marched with `settings` (statistics).
  KernelFeatures kernelFeatures(const core::MarchSettings& settings) const;
  /// Every effect compiled in, each switched at run time (the counterfactual kernel that
  /// measures what an unused effect would cost; same image). Default off.
  void setAllEffectsCompiledIn(bool on);
  /// The packet kernel (volume/packet_march.h: SIMD, float) for unlit fixed-step intervals
  /// of a single field with bricks; on by default. Off: the scalar double kernel everywhere.
  void setPacketKernel(bool on);

  /// Per-block extinction bounds for the error-controlled adaptive rule (unlit kernels; null
  /// removes them): spans that cannot matter are then left unrefined. Must match the volume,
  /// classifier and model.
  void setExtinctionBounds(std::shared_ptr<const ExtinctionBounds> bounds);

  /// Gradient evaluations since construction (render statistics).
  std::uint64_t gradientEvaluations() const;

  /// Where the single-field trilinear path reads voxels; all three give the same values.
  enum class VoxelReads {
    Bricks,   ///< dense 9^3 bricks (brick_grid.h): eight loads, no tree descent (default)
    NanoVdb,  ///< NanoVDB's pointer-free tree through its cached trilinear sampler
    OpenVdb,  ///< OpenVDB's accessor and BoxSampler (for comparison)
  };
  /// Selects the voxel reads of the single-field path; Bricks falls back to NanoVdb for a
  /// field too large for bricks. Call outside the sample loop.
  void setVoxelReads(VoxelReads reads);
  /// setVoxelReads(NanoVdb) when true, OpenVdb when false (kept for existing callers).
  void setUseNanoVdb(bool useNanoVdb);
  /// The voxel reads the single-field path really uses (after any fallback).
  VoxelReads voxelReads() const;

  /// True when the single-field fast path (one trilinear float field, interpolate then
  /// classify: the Foundation's 1D transfer function) was selected.
  bool usesSingleFieldPath() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace mfrt::volume
