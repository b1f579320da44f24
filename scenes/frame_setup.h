// What a frame builds once and every tile reads: the Embree scenes (surfaces, occupied
// volume regions, clip meshes), the march settings taken from the scene's integrator
// settings, the optical model, the lit-volume template, the shadow grids and the pixel
// filter plan. Built by the Renderer (the frame level), immutable afterwards and shared by
// all threads; the per-thread state lives in RayTracer (ray_tracer.h).
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "accel/device.h"
#include "accel/region_scene.h"
#include "accel/surface_scene.h"
#include "core/ray_marcher.h"
#include "scenes/effects.h"
#include "scenes/light_visibility.h"
#include "scenes/pixel_filtering.h"
#include "scenes/ray_setup.h"
#include "scenes/scene.h"
#include "scenes/shadow_skipping.h"
#include "volume/opacity_bound.h"
#include "volume/optical_model.h"
#include "volume/shading.h"

namespace mfrt::volume {
class ExtinctionBounds;
class VolumeIntegrator;
}

namespace mfrt::scenes {

/// The primary march of `scene`'s integrator settings: step in world units, samples on a grid
/// anchored at each ray's origin. Requires a volume.
core::MarchSettings primaryMarch(const Scene& scene);
/// The shadow march derived from `primary`: the coarser fixed shadows.stepVoxels step, no
/// subdivision, stopping once the light is practically gone.
core::MarchSettings shadowMarch(const Scene& scene, const core::MarchSettings& primary);
/// The optical model of `scene`'s integrator settings (opacity unit in world units).
volume::OpticalModel opticalModel(const Scene& scene);

/// Immutable after construction; every member may be read from any thread.
class FrameSetup {
 public:
  /// Builds everything for `scene`, which must outlive this. Throws mfrt::Error from Embree.
  explicit FrameSetup(const Scene& scene);
  ~FrameSetup();
  FrameSetup(const FrameSetup&) = delete;
  FrameSetup& operator=(const FrameSetup&) = delete;

  const Scene& scene;
  SceneEffects effects;  ///< what the scene uses (effects.h), derived once
  accel::Device device;
  std::unique_ptr<accel::SurfaceScene> surfaces;      ///< drawn meshes (null without)
  std::unique_ptr<accel::RegionScene> regions;        ///< occupied volume boxes (null without a volume)
  std::unique_ptr<accel::SurfaceScene> clipSurfaces;  ///< closed clip meshes (not drawn)
  double surfaceEpsilon = 1e-6;  ///< re-trace offset past a hit, world units (scene scale)
  core::MarchSettings march;
  core::MarchSettings shadowMarch;  ///< coarser, fixed step (shadows.stepVoxels)
  volume::OpticalModel model;
  volume::VisibleRegions visible;  ///< the boxes ray setup integrates, and the skip counts
  /// Per-block extinction bounds for the error-controlled adaptive rule (null unless the
  /// scene uses it with decoder skipping).
  std::shared_ptr<const volume::ExtinctionBounds> extinctionBounds;
  RaySetup raySetup;               ///< occupied intervals, clipped (valid with a volume)
  /// Shadow rays' ray setup: raySetup, or the one box around the occupied ones
  /// (shadows.skipping, shadow_skipping.h); `shadowSkipping` says which and why.
  RaySetup shadowRaySetup;
  ShadowSkippingChoice shadowSkipping;
  std::unique_ptr<accel::RegionScene> shadowBounds;  ///< that one box (null when not taken)
  /// Lit volume (NWM): the settings and lights; each RayTracer copies it and sets its own
  /// `visibility`.
  std::optional<volume::VolumeLighting> lighting;
  std::vector<ShadowGrid> shadowGrids;  ///< per light, shadows.method == Field
  PixelFilterPlan filter;               ///< image-plane filter (section 6), resolved once

  bool shadowed() const { return scene.shadows.method != ShadowSettings::Method::None; }
  /// A volume integrator for this frame's kernel choice (specialised or every effect).
  std::unique_ptr<volume::VolumeIntegrator> makeIntegrator() const;
  /// First step of the reference integrator: half a voxel whatever the scene's step, so the
  /// reference depends on the optics alone and its first levels resolve the trilinear ramps.
  double referenceStep() const;
};

}  // namespace mfrt::scenes
