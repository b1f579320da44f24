// Reading the scene file's "volume" object: its fields (file grids by name or index,
// procedural fields, vec3 components, integer masks), the eq. (1) decoder (lookup tables per
// slot, per-channel operators) and the classification order, or the single-field shorthand
// (file/grid or procedural + transferFunction). Keys: docs/scene-format.md, "Multi-field
// volumes and the decoder". Every error names the file, the JSON pointer and what was
// expected; unknown keys are errors.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "core/triangle_mesh.h"
#include "scenes/json_reader.h"
#include "scenes/scene.h"
#include "volume/field.h"

namespace mfrt::scenes {

/// What the volume needs from the rest of the scene, read before it (dependency order): the
/// lights, under which a decoder shadow field (volume/shadow_field.h) is computed, and the
/// integrator settings that give its optical model.
struct VolumeContext {
  const std::vector<core::Light>* lights = nullptr;
  const IntegratorSettings* integrator = nullptr;
  /// Where a level-set grid drawn as its zero surface goes (the single-field form's default
  /// for OpenVDB level sets, volume/level_set_surface.h); readVolumeObject then returns a
  /// volume without fields. Null: level sets are refused unless `"levelSet": "volume"`.
  std::optional<core::TriangleMesh>* levelSetSurface = nullptr;
};

/// Reads and loads the volume object `r`, computing its shadow fields
/// (`{"name": ..., "shadow": {"light": i}}`) once, under `context`; relative file paths resolve
/// against `folder` (the scene file's folder). Throws SceneError, IoError or UnsupportedError.
VolumeDesc readVolumeObject(JsonReader r, const std::string& folder, const VolumeContext& context);

/// The file grids and procedural fields the volume object `r` reads, without loading any of
/// them (data-parallel rendering splits the volume from their topology before a process loads
/// its brick: volume_layout.h, sourceLayout). Shadow fields and 'from' fields add no data and
/// are left out. Throws SceneError for a malformed field object (as readVolumeObject would).
std::vector<volume::FieldDesc> volumeFieldSources(JsonReader r, const std::string& folder);

}  // namespace mfrt::scenes
