// The effects a scene uses (ARCHITECTURE.md, "Effects on demand"), derived once from the
// validated scene. The renderer builds only what they need (no Embree surface scene without
// meshes, no shadow tracer without shadows, no shadow field unless asked) and the volume
// integrator dispatches to a kernel compiled for the volume's subset (kernel_features.h).
// Reported in `mfrt render --stats` so a claim about cost can be checked against the work.
#pragma once

#include <string>
#include <vector>

namespace mfrt::scenes {

struct Scene;

struct SceneEffects {
  bool volume = false;              ///< a volume is integrated at all
  bool lighting = false;            ///< NWM of the volume (eq. 14-15) under scene lights
  bool gradients = false;           ///< volume gradients are evaluated (lit volume)
  bool shadowRays = false;          ///< lights shadowed by rays (surfaces and volume)
  bool shadowField = false;         ///< the volume's shadow by a precomputed field per light
  bool decoderShadowField = false;  ///< a shadow field in the volume, combined by the decoder
  bool surfaces = false;            ///< meshes are drawn
  bool semiTransparentSurfaces = false;  ///< some mesh has opacity < 1
  bool clipPlanes = false;
  bool clipMeshes = false;
  bool adaptive = false;            ///< section-5 subdivision along rays
  bool explicitSupersampling = false;  ///< more than one ray per pixel (N x N filter)
  bool tensorFilter = false;        ///< eq. (29) single-ray filter
  bool neighbourAdaptive = false;   ///< N x N rays only where neighbouring centre rays differ
  bool sampleCountAov = false;
  bool subdivisionAov = false;
  bool depthAov = false;   ///< the depth pass (scenes/depth_normal_aovs.cpp)
  bool normalAov = false;  ///< the depth pass with normals (6 more classifications a step)

  /// The names of the effects in use, e.g. {"volume", "lighting", "gradients", "adaptive"}.
  std::vector<std::string> names() const;
};

SceneEffects effectsOf(const Scene& scene);

}  // namespace mfrt::scenes
