// Reading the scene file's "volume" object: its fields (file grids by name or index,
// procedural fields, vec3 components, integer masks), the eq. (1) decoder (lookup tables per
// slot, per-channel operators) and the classification order, or the single-field shorthand
// (file/grid or procedural + transferFunction). Keys: docs/scene-format.md, "Multi-field
// volumes and the decoder". Every error names the file, the JSON pointer and what was
// expected; unknown keys are errors.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "scenes/json_reader.h"
#include "scenes/scene.h"

namespace mfrt::scenes {

/// A field computed once the scene around the volume is known: the paper's shadow field
/// (volume/shadow_field.h) of one of the scene's lights, `{"name": ..., "shadow": {"light": i}}`.
struct ShadowFieldRequest {
  std::size_t field = 0;  ///< its index in the volume (its grid is computed once the scene is read)
  long long light = 0;    ///< index into the scene's `lights`
  std::string pointer;    ///< JSON pointer of the field object, for messages
};

/// The volume as read, and the fields still to compute from the rest of the scene.
struct LoadedVolume {
  VolumeDesc volume;
  std::vector<ShadowFieldRequest> shadowFields;
};

/// Reads and loads the volume object `r`; relative file paths resolve against `folder`
/// (the scene file's folder). Throws SceneError, IoError or UnsupportedError.
LoadedVolume readVolumeObject(JsonReader r, const std::string& folder);

/// Computes the requested shadow fields of `scene.volume` under `scene.lights` with the
/// scene's optical model (integrator settings), then rebuilds the classifier over the new
/// fields. Call after lights and integrator are read. Throws SceneError naming `file`.
void computeShadowFields(Scene& scene, const std::vector<ShadowFieldRequest>& requests,
                         const std::string& file);

}  // namespace mfrt::scenes
