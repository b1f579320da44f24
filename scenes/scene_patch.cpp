// See scene_patch.h.
#include "scenes/scene_patch.h"

#include <filesystem>
#include <optional>
#include <fstream>
#include <sstream>

#include "core/errors.h"
#include "scenes/scene_loader.h"
#include "scenes/json_reader.h"
#include "scenes/scene.h"
#include "scenes/volume_loader.h"

namespace mfrt::scenes {

namespace {

/// The dotted parts of `key` in order ("meshes.0.color" -> meshes, 0, color); empty parts
/// are kept for the caller to reject.
std::vector<std::string> keyParts(const std::string& key) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    parts.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) return parts;
    start = dot + 1;
  }
}

/// `part` as an array index (the whole text a number), or nothing.
std::optional<std::size_t> arrayIndex(const std::string& part) {
  try {
    std::size_t used = 0;
    const std::size_t index = std::stoul(part, &used);
    if (used == part.size()) return index;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

}  // namespace

void applySetting(nlohmann::json& root, const std::string& key, const nlohmann::json& value) {
  if (key.empty()) throw SceneError("setting: empty key");
  nlohmann::json* node = &root;
  for (const std::string& part : keyParts(key)) {
    if (part.empty()) throw SceneError("setting '" + key + "': empty key part");
    if (node->is_array()) {
      const std::optional<std::size_t> index = arrayIndex(part);
      if (!index) throw SceneError("setting '" + key + "': '" + part + "' must be an array index");
      if (*index >= node->size())
        throw SceneError("setting '" + key + "': index " + part + " is past the array's end");
      node = &(*node)[*index];
    } else if (node->is_object() || node->is_null()) {
      node = &(*node)[part];
    } else {
      throw SceneError("setting '" + key + "': '" + part + "' is inside a " + node->type_name());
    }
  }
  *node = value;
}

const nlohmann::json* findSetting(const nlohmann::json& root, const std::string& key) {
  const nlohmann::json* node = &root;
  for (const std::string& part : keyParts(key)) {
    if (part.empty()) return nullptr;
    if (node->is_array()) {
      const std::optional<std::size_t> index = arrayIndex(part);
      if (!index || *index >= node->size()) return nullptr;
      node = &(*node)[*index];
    } else if (node->is_object()) {
      const auto it = node->find(part);
      if (it == node->end()) return nullptr;
      node = &*it;
    } else {
      return nullptr;
    }
  }
  return node;
}

nlohmann::json parseSettingValue(const std::string& text) {
  nlohmann::json value = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) return nlohmann::json(text);
  return value;
}

nlohmann::json readSceneJson(const std::string& path) {
  const std::string text = readSceneText(path);
  try {
    return nlohmann::json::parse(text, jsonParseChecks(path), true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range for 1e400
    throw SceneError(path + ": malformed JSON: " + e.what());
  }
}

void applySamplesPerPixel(nlohmann::json& root, long long samplesPerPixel) {
  long long n = 1;
  while (n < 64 && n * n < samplesPerPixel) ++n;
  if (samplesPerPixel < 1 || n * n != samplesPerPixel)
    throw SceneError("--spp " + std::to_string(samplesPerPixel) +
                     ": expected a square number of rays per pixel, N x N with N in [1, 64] "
                     "(1, 4, 9, 16, ..., 4096: the filter's rays are stratified on an N x N grid)");
  if (root.is_object() && root.contains("filter") && root["filter"].is_object() &&
      root["filter"].value("type", "") == "tensor")
    throw SceneError("--spp: the scene's filter is \"tensor\" (one ray per pixel, eq. 29); set the "
                     "rays of its fallback pixels with --set filter.samples=N");
  applySetting(root, "filter.samples", n);
  root["filter"].erase("neighbourThreshold");
}

Scene loadSceneWithSettings(const std::string& path, const std::vector<std::string>& settings,
                            long long samplesPerPixel) {
  if (settings.empty() && samplesPerPixel == 0) return loadScene(path);
  nlohmann::json j = readSceneJson(path);
  for (const std::string& s : settings) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw SceneError("--set: expected KEY=VALUE, got '" + s + "'");
    applySetting(j, s.substr(0, eq), parseSettingValue(s.substr(eq + 1)));
  }
  if (samplesPerPixel != 0) applySamplesPerPixel(j, samplesPerPixel);
  return parseScene(j.dump(), path);
}

VolumeSourcesOfScene readVolumeSources(const std::string& path, const std::vector<std::string>& settings) {
  nlohmann::json j = readSceneJson(path);
  for (const std::string& s : settings) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw SceneError("--set: expected KEY=VALUE, got '" + s + "'");
    applySetting(j, s.substr(0, eq), parseSettingValue(s.substr(eq + 1)));
  }
  VolumeSourcesOfScene out;
  out.stepVoxels = IntegratorSettings{}.stepVoxels;
  if (const nlohmann::json* step = findSetting(j, "integrator.step"); step && step->is_number())
    out.stepVoxels = step->get<double>();
  if (const nlohmann::json* method = findSetting(j, "shadows.method"); method && *method == "field") {
    out.shadowStepVoxels = ShadowSettings{}.stepVoxels;
    if (const nlohmann::json* step = findSetting(j, "shadows.step"); step && step->is_number())
      out.shadowStepVoxels = step->get<double>();
  }
  if (!j.is_object() || !j.contains("volume")) return out;
  const std::string folder = std::filesystem::path(path).parent_path().string();
  out.fields = volumeFieldSources(JsonReader(j["volume"], "/volume", path), folder);
  if (const nlohmann::json& v = j["volume"]; v.is_object() && v.contains("fields") && v["fields"].is_array())
    for (const nlohmann::json& f : v["fields"])
      if (f.is_object() && f.contains("shadow")) out.shadowFields = true;
  return out;
}

}  // namespace mfrt::scenes
