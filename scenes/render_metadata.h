// The metadata a rendered image carries (docs/scene-format.md, "Image metadata"): the camera
// as pbrt-v4 and OpenEXR name it (worldToCamera, worldToNDC), the render time, mfrt's
// version and the scene's settings as typed values, so a compositor or a script reads numbers,
// not strings. One function for the CLI and the Python module.
#pragma once

#include "core/image_writer.h"
#include "scenes/renderer.h"
#include "scenes/scene.h"

namespace mfrt::scenes {

/// Metadata of `result` rendered from `scene`: worldToCamera and worldToNDC (m44f),
/// renderTimeSeconds (float), Software and mfrt:version (strings), and mfrt:* settings
/// (float, int or string, as the setting is).
core::ImageMetadata renderMetadata(const Scene& scene, const RenderResult& result);

}  // namespace mfrt::scenes
