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

Scene loadSceneWithSettings(const std::string& path, const std::vector<std::string>& settings) {
  if (settings.empty()) return loadScene(path);
  nlohmann::json j = readSceneJson(path);
  for (const std::string& s : settings) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw SceneError("--set: expected KEY=VALUE, got '" + s + "'");
    applySetting(j, s.substr(0, eq), parseSettingValue(s.substr(eq + 1)));
  }
  return parseScene(j.dump(), path);
}

}  // namespace mfrt::scenes
