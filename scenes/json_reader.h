// Typed, location-aware reading of one JSON object of a scene file. Every error names
// the file and the JSON pointer of the offending value and says what was expected;
// finish() rejects keys that were never read, so a typo is an error, not a no-op.
#pragma once

#include <cstdint>

#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/math.h"

namespace mfrt::scenes {

/// Reader over one JSON object; not thread-safe (scene loading is single-threaded).
class JsonReader {
 public:
  /// Throws SceneError when `value` is not an object.
  JsonReader(const nlohmann::json& value, std::string pointer, std::string file);

  bool has(const std::string& key) const { return m_value.contains(key); }
  const std::string& pointer() const { return m_pointer; }
  const std::string& file() const { return m_file; }
  std::string pointerOf(const std::string& key) const { return m_pointer + "/" + key; }

  /// Raw access (marks the key as used); throws SceneError when missing.
  const nlohmann::json& require(const std::string& key);
  /// Nested object reader; throws SceneError when missing or not an object.
  JsonReader object(const std::string& key);

  double number(const std::string& key, std::optional<double> fallback = std::nullopt);
  /// Number > 0 (or >= 0 with allowZero).
  double positive(const std::string& key, std::optional<double> fallback = std::nullopt,
                  bool allowZero = false);
  long long integer(const std::string& key, std::optional<long long> fallback = std::nullopt);
  bool boolean(const std::string& key, std::optional<bool> fallback = std::nullopt);
  std::string string(const std::string& key, std::optional<std::string> fallback = std::nullopt);
  /// One of `choices`.
  std::string choice(const std::string& key, const std::vector<std::string>& choices,
                     std::optional<std::string> fallback = std::nullopt);
  DVec3 vec3(const std::string& key, std::optional<DVec3> fallback = std::nullopt);
  /// Colour: three numbers in [0, 1].
  Vec3 color(const std::string& key, std::optional<Vec3> fallback = std::nullopt);

  /// Readers over the elements of the array at `key`, which must be a non-empty array of
  /// objects (`what` names them in the message, e.g. "blob objects").
  std::vector<JsonReader> objectArray(const std::string& key, const std::string& what);

  /// Throws SceneError naming the first key that was never read.
  void finish() const;

  /// SceneError "file: pointer: message".
  [[noreturn]] void fail(const std::string& pointer, const std::string& message) const;

 private:
  const nlohmann::json* lookup(const std::string& key);
  const nlohmann::json& m_value;
  std::string m_pointer, m_file;
  std::set<std::string> m_used;
};

/// Deepest array/object nesting a scene file may have. Deeper text is rejected while parsing:
/// nlohmann's dump() (messages, --set) recurses per level, so 10^5 levels would overflow
/// the stack (hard case 21).
constexpr int kMaxJsonDepth = 64;
/// Parser callback for nlohmann::json::parse that throws SceneError("file: ...") past
/// kMaxJsonDepth, and SceneError("file: /json/pointer: duplicate key 'k'") for a key given
/// twice in one object (nlohmann keeps the last silently; issue 19).
nlohmann::json::parser_callback_t jsonParseChecks(const std::string& file);

/// Largest scene file read (bytes): a scene is settings and file names, never data.
constexpr std::uintmax_t kMaxSceneFileBytes = std::uintmax_t(64) << 20;

/// Reads a scene file's text: IoError when it is missing, not a regular file (saying what
/// it is), larger than kMaxSceneFileBytes, or unreadable.
std::string readSceneText(const std::string& path);

/// Short description of a JSON value for messages: "a string", "the number 3", ...
std::string describe(const nlohmann::json& value);

/// Reads `key` as an array of finite numbers of length `n` (0 = any), else fails.
std::vector<double> numberArray(const nlohmann::json& value, const JsonReader& where,
                                const std::string& pointer, std::size_t n);

}  // namespace mfrt::scenes
