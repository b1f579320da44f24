// Changing scene-file settings by key ("integrator.step=0.25"), so studies, the CLI and
// embedding programs can vary any setting without a second schema: the patched JSON goes
// through the same loader and the same validation as a file.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "volume/field.h"

namespace mfrt::scenes {

/// Sets `value` at the dotted `key` of `root` ("integrator.step", "meshes.0.color");
/// creates missing objects; numeric parts index arrays. Throws SceneError on a key that
/// walks into a non-container or past an array's end.
void applySetting(nlohmann::json& root, const std::string& key, const nlohmann::json& value);

/// The value at the dotted `key` of `root` (the same walk as applySetting, creating nothing),
/// or null when `root` does not set it.
const nlohmann::json* findSetting(const nlohmann::json& root, const std::string& key);

/// Reads a command-line value: JSON when it parses (numbers, arrays, true/false, quoted
/// strings), else the text as a string ("classifyThenInterpolate").
nlohmann::json parseSettingValue(const std::string& text);

/// Reads a scene file's JSON (comments allowed). Throws IoError / SceneError.
nlohmann::json readSceneJson(const std::string& path);

/// `--spp N`: every pixel traced with N = n x n explicit rays of the scene's kernel
/// (filter.samples = n; the neighbour rule, if any, removed, so no pixel keeps one ray; the
/// kernel type and radius kept, box when the scene has no `filter`). Throws SceneError unless
/// N is a square n^2 with n in [1, 64], or when the scene's filter is "tensor".
void applySamplesPerPixel(nlohmann::json& root, long long samplesPerPixel);

/// Loads the scene file `path` with "KEY=VALUE" overrides applied to its JSON first, so the
/// overrides are validated like the file itself, then `samplesPerPixel` (> 0) as
/// applySamplesPerPixel. Throws SceneError on a malformed override.
struct Scene;
Scene loadSceneWithSettings(const std::string& path, const std::vector<std::string>& settings,
                            long long samplesPerPixel = 0);

/// What data-parallel rendering reads of a scene file before loading it (tools/mpi_render.h):
/// the volume's field sources (volume_loader.h, volumeFieldSources) and integrator.step in
/// voxels, from the JSON with "KEY=VALUE" `settings` applied. No volume: no sources.
struct VolumeSourcesOfScene {
  std::vector<volume::FieldDesc> fields;
  double stepVoxels = 0.5;
  bool shadowFields = false;  ///< a field of volume.fields is a decoder shadow field ("shadow")
  /// shadows.step in voxels when shadows.method is "field" (the shadow grid's rays), else 0
  double shadowStepVoxels = 0.0;
};
VolumeSourcesOfScene readVolumeSources(const std::string& path, const std::vector<std::string>& settings);

}  // namespace mfrt::scenes
