// Reads a JSON scene file (comments allowed) into a validated Scene: every volume and
// mesh is loaded here, so all bad input fails before rendering with a message naming
// the file, the JSON pointer and what was expected. Keys are documented in
// docs/scene-format.md; unknown keys are errors.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "scenes/scene.h"

namespace mfrt::scenes {

/// Loads `path`; relative paths inside resolve from the scene file's folder.
/// Throws IoError or SceneError (or UnsupportedError) on bad input.
Scene loadScene(const std::string& path);

/// Parses scene text as if it were the file `path` (for tests and embedding).
Scene parseScene(const std::string& text, const std::string& path);

/// The "camera" and "integrator" objects of a scene file alone, read and validated exactly as
/// loadScene reads them (JSON pointers /camera, /integrator in messages naming `path`), without
/// loading any volume or mesh: studies that vary only sampling keys, and camera sizes.
core::Camera parseCameraObject(const nlohmann::json& camera, const std::string& path);
IntegratorSettings parseIntegratorObject(const nlohmann::json& integrator, const std::string& path);

/// Memory the render of `scene` allocates at once, bytes: the film (RGBA, T, AOVs), the image
/// writer's buffer, with shadows.method "field" one float grid per light (as the renderer
/// sizes them), and with the error-controlled rule the per-block extinction bounds (from the
/// volume's block ranges, as FrameSetup allocates them). parseScene() checks it (core::requireMemory); check again after changing the
/// resolution.
double estimateRenderMemory(const Scene& scene);
/// core::requireMemory(estimateRenderMemory(scene)) with a message naming its parts.
void checkRenderMemory(const Scene& scene);

/// Non-empty when integrator.step makes rays across the volume need more samples than
/// integrator.maxSamplesPerRay: the warning, with the expected samples per ray and a rough
/// frame time (at an assumed 10 M samples per second per thread; `threads` 0 = all cores).
std::string sampleCapWarning(const Scene& scene, int threads);

}  // namespace mfrt::scenes
