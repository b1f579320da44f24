// See frame_setup.h. Effects a scene does not use cost nothing here: no Embree surface
// scene without meshes, no region scene without a volume, no shadow grid unless
// shadows.method is "field".
#include "scenes/frame_setup.h"

#include <algorithm>

#include "volume/block_ranges.h"
#include "volume/extinction_bounds.h"
#include "volume/volume.h"
#include "volume/volume_classifier.h"
#include "volume/volume_integrator.h"

namespace mfrt::scenes {
namespace {

/// Pointers to the `.mesh` of each element (for Embree), widening `extent` to the largest
/// distance of a vertex box corner from the origin (world units).
template <class Items>
std::vector<const core::TriangleMesh*> meshPointers(const Items& items, double& extent) {
  std::vector<const core::TriangleMesh*> out;
  for (const auto& m : items) {
    out.push_back(&m.mesh);
    const Box3 b = core::meshBounds(m.mesh);
    extent = std::max({extent, glm::length(b.lower), glm::length(b.upper)});
  }
  return out;
}

}  // namespace

core::MarchSettings primaryMarch(const Scene& scene) {
  const IntegratorSettings& in = scene.integrator;
  core::MarchSettings march;
  march.step = scene.worldStep();
  march.phaseOrigin = 0.0;  // samples on a grid anchored at each ray's origin
  march.maxSubdivisionDepth = in.maxSubdivisionDepth;
  march.transparencyThreshold = in.transparencyThreshold;
  march.adaptiveRule = in.adaptiveRule;
  march.errorTolerance = in.errorTolerance;
  // No ray's path through the volume is longer than its bounding box's diagonal, so spreading
  // the tolerance over it bounds the ray's estimated total by errorTolerance (ray_marcher.h).
  if (scene.volume) {
    const Box3 b = scene.volume->fields->worldBounds();
    if (!b.empty()) march.errorLength = glm::length(b.upper - b.lower);
    march.featureLength = in.featureVoxels * scene.volume->fields->voxelSize();
  }
  march.maxSamplesPerRay = in.maxSamplesPerRay;
  march.terminationTransparency = in.terminationTransparency;
  march.riemann = in.riemann;  // shadow rays too (shadowMarch copies it)
  return march;
}

core::MarchSettings shadowMarch(const Scene& scene, const core::MarchSettings& primary) {
  core::MarchSettings march = primary;
  march.step = scene.shadows.stepVoxels * scene.volume->fields->voxelSize();
  march.maxSubdivisionDepth = 0;
  march.terminationTransparency = 1e-3;  // the light is gone: stop
  return march;
}

volume::OpticalModel opticalModel(const Scene& scene) {
  volume::OpticalModel model;
  model.kind = scene.integrator.opacityModel;
  model.opacityUnit = scene.worldOpacityUnit();
  model.extinctionScale = scene.integrator.extinctionScale;
  return model;
}

FrameSetup::FrameSetup(const Scene& s) : scene(s), effects(effectsOf(s)), filter(s.filter, s.camera) {
  if (!scene.meshes.empty()) {
    double extent = 1.0;
    const auto meshes = meshPointers(scene.meshes, extent);
    surfaces = std::make_unique<accel::SurfaceScene>(device, meshes);
    // Well above float rounding of hit points (Embree works in float), far below any
    // feature: coincident duplicates fall inside it and count once.
    surfaceEpsilon = 1e-5 * extent;
  }
  if (!scene.clipMeshes.empty()) {
    double extent = 1.0;
    const auto meshes = meshPointers(scene.clipMeshes, extent);
    surfaceEpsilon = std::max(surfaceEpsilon, 1e-5 * extent);
    clipSurfaces = std::make_unique<accel::SurfaceScene>(device, meshes);
  }
  if (!scene.volume) return;
  const Box3 bounds = scene.volume->fields->worldBounds();
  if (scene.integrator.emptySpaceSkipping == EmptySpaceSkipping::Decoder) {
    // Ranges come with the loaded volume; volumes built in code get them here.
    const std::shared_ptr<const volume::BlockRanges> ranges =
        scene.volume->blockRanges ? scene.volume->blockRanges
                                  : volume::computeBlockRanges(*scene.volume->fields);
    visible = volume::visibleRegions(*ranges, *scene.volume->classifier, bounds);
    if (scene.integrator.adaptiveRule == core::AdaptiveRule::ErrorEstimate &&
        scene.integrator.maxSubdivisionDepth > 0)
      extinctionBounds = volume::ExtinctionBounds::build(*ranges, *scene.volume->classifier,
                                                         opticalModel(scene), scene.volume->fields.get());
  } else {
    visible.worldBoxes = {bounds};
  }
  regions = std::make_unique<accel::RegionScene>(device, visible.worldBoxes);
  march = primaryMarch(scene);
  shadowMarch = scenes::shadowMarch(scene, march);
  model = opticalModel(scene);
  raySetup = RaySetup(scene, regions.get(), clipSurfaces.get(), march.step, surfaceEpsilon);
  shadowRaySetup = raySetup;
  if (shadowed()) {
    using Skipping = ShadowSettings::Skipping;
    shadowSkipping = chooseShadowSkipping(*regions, visible.worldBoxes, scene.lights, shadowMarch.step);
    if (scene.shadows.skipping != Skipping::Auto) shadowSkipping.boxes = scene.shadows.skipping == Skipping::Boxes;
    if (!shadowSkipping.boxes) {
      shadowBounds = std::make_unique<accel::RegionScene>(device, std::vector<Box3>{boundingBox(visible.worldBoxes)});
      shadowRaySetup = RaySetup(scene, shadowBounds.get(), clipSurfaces.get(), march.step, surfaceEpsilon);
    }
  }
  if (scene.volume->lighting) {
    lighting.emplace();
    lighting->nwm = *scene.volume->lighting;
    lighting->lights = scene.lights.data();
    lighting->lightCount = scene.lights.size();
  }
  if (scene.shadows.method == ShadowSettings::Method::Field) shadowGrids = buildShadowGrids(*this);
}

FrameSetup::~FrameSetup() = default;

std::unique_ptr<volume::VolumeIntegrator> FrameSetup::makeIntegrator() const {
  auto integrator = std::make_unique<volume::VolumeIntegrator>(
      *scene.volume->fields, *scene.volume->classifier, model);
  integrator->setAllEffectsCompiledIn(scene.integrator.kernel == KernelChoice::AllEffects);
  integrator->setPacketKernel(scene.integrator.simd);
  integrator->setExtinctionBounds(extinctionBounds);
  if (scene.volume->emission) integrator->setEmission(&*scene.volume->emission);
  return integrator;
}

double FrameSetup::referenceStep() const { return 0.5 * scene.volume->fields->voxelSize(); }

}  // namespace mfrt::scenes
