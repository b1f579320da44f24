// See scene_patch.h.
#include "scenes/scene_patch.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/errors.h"
#include "scenes/scene_loader.h"
#include "scenes/json_reader.h"

namespace mfrt::scenes {

void applySetting(nlohmann::json& root, const std::string& key, const nlohmann::json& value) {
  if (key.empty()) throw SceneError("setting: empty key");
  nlohmann::json* node = &root;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty()) throw SceneError("setting '" + key + "': empty key part");
    const bool last = dot == std::string::npos;
    if (node->is_array()) {
      std::size_t index = 0;
      try {
        std::size_t used = 0;
        index = std::stoul(part, &used);
        if (used != part.size()) throw std::invalid_argument(part);
      } catch (const std::exception&) {
        throw SceneError("setting '" + key + "': '" + part + "' must be an array index");
      }
      if (index >= node->size())
        throw SceneError("setting '" + key + "': index " + part + " is past the array's end");
      node = &(*node)[index];
    } else if (node->is_object() || node->is_null()) {
      node = &(*node)[part];
    } else {
      throw SceneError("setting '" + key + "': '" + part + "' is inside a " + node->type_name());
    }
    if (last) break;
    start = dot + 1;
  }
  *node = value;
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

}  // namespace mfrt::scenes
