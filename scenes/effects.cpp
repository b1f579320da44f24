// Effects analysis; see effects.h.
#include "scenes/effects.h"

#include <algorithm>

#include "scenes/scene.h"
#include "volume/volume.h"

namespace mfrt::scenes {

std::vector<std::string> SceneEffects::names() const {
  std::vector<std::string> n;
  const auto add = [&n](bool on, const char* name) {
    if (on) n.emplace_back(name);
  };
  add(volume, "volume");
  add(lighting, "lighting");
  add(gradients, "gradients");
  add(shadowRays, "shadowRays");
  add(shadowField, "shadowField");
  add(decoderShadowField, "decoderShadowField");
  add(surfaces, "surfaces");
  add(semiTransparentSurfaces, "semiTransparentSurfaces");
  add(clipPlanes, "clipPlanes");
  add(clipMeshes, "clipMeshes");
  add(adaptive, "adaptive");
  add(explicitSupersampling, "explicitSupersampling");
  add(tensorFilter, "tensorFilter");
  add(neighbourAdaptive, "neighbourAdaptive");
  add(sampleCountAov, "aov.samples");
  add(subdivisionAov, "aov.subdivisions");
  add(depthAov, "aov.depth");
  add(normalAov, "aov.normal");
  return n;
}

SceneEffects effectsOf(const Scene& s) {
  SceneEffects e;
  const bool lights = !s.lights.empty();
  const auto method = s.shadows.method;
  e.volume = s.volume.has_value();
  e.lighting = e.volume && s.volume->lighting.has_value();  // NWM applies even without lights
  e.gradients = e.lighting;
  e.surfaces = !s.meshes.empty();
  // Shadows need lights and something shaded by them: a lit volume, or surfaces.
  const bool shaded = lights && (e.lighting || e.surfaces);
  e.shadowRays = shaded && method != ShadowSettings::Method::None &&
                 (method == ShadowSettings::Method::Rays || e.surfaces);
  e.shadowField = shaded && e.volume && method == ShadowSettings::Method::Field;
  if (e.volume)  // computed at load, so the volume says so (volume/shadow_field.h)
    for (std::size_t i = 0; i < s.volume->fields->fieldCount(); ++i)
      e.decoderShadowField |= s.volume->fields->field(i).source.rfind("shadow:", 0) == 0;
  e.semiTransparentSurfaces = std::any_of(s.meshes.begin(), s.meshes.end(), [](const MeshInstance& m) {
    return m.material.opacity < 1.0;
  });
  e.clipPlanes = e.volume && !s.clipPlanes.empty();
  e.clipMeshes = e.volume && !s.clipMeshes.empty();
  e.adaptive = e.volume && s.integrator.maxSubdivisionDepth > 0;
  e.tensorFilter = s.filter.type == FilterSettings::Type::Tensor;
  e.explicitSupersampling = !e.tensorFilter && s.filter.samples > 1;
  e.neighbourAdaptive = e.explicitSupersampling && s.filter.neighbourThreshold.has_value();
  e.sampleCountAov = s.output.aovs.samples;
  e.subdivisionAov = s.output.aovs.subdivisions;
  e.depthAov = s.output.aovs.depth;
  e.normalAov = s.output.aovs.normal;
  return e;
}

}  // namespace mfrt::scenes
