// See json_reader.h.
#include "scenes/json_reader.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <memory>
#include <set>
#include <vector>

#include "core/errors.h"
#include "core/output_file.h"

namespace mfrt::scenes {

namespace {

/// One open object or array while parsing: its keys so far (objects) or the index of the
/// element being read (arrays), for duplicate keys and their JSON pointer.
struct OpenContainer {
  bool array = false;
  std::size_t index = 0;
  std::string key;
  std::set<std::string> keys;
};

std::string escapePointer(const std::string& key) {
  std::string out;
  for (char c : key) out += c == '~' ? std::string("~0") : c == '/' ? std::string("~1") : std::string(1, c);
  return out;
}

}  // namespace

nlohmann::json::parser_callback_t jsonParseChecks(const std::string& file) {
  using Event = nlohmann::json::parse_event_t;
  auto stack = std::make_shared<std::vector<OpenContainer>>();
  // An array element ended (a value, or a nested object/array closed): next index.
  auto elementDone = [stack] {
    if (!stack->empty() && stack->back().array) ++stack->back().index;
  };
  return [file, stack, elementDone](int depth, Event event, nlohmann::json& parsed) {
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        if (depth > kMaxJsonDepth)
          throw SceneError(file + ": JSON nested deeper than " + std::to_string(kMaxJsonDepth) +
                           " levels");
        stack->push_back(OpenContainer{event == Event::array_start, 0, {}, {}});
        break;
      case Event::key: {
        OpenContainer& o = stack->back();
        o.key = parsed.get<std::string>();
        if (!o.keys.insert(o.key).second) {
          std::string pointer;
          for (const OpenContainer& c : *stack)
            pointer += "/" + (c.array ? std::to_string(c.index) : escapePointer(c.key));
          throw SceneError(file + ": " + pointer + ": duplicate key '" + o.key +
                           "' (each key may appear once in an object)");
        }
        break;
      }
      case Event::object_end:
      case Event::array_end:
        if (!stack->empty()) stack->pop_back();
        elementDone();
        break;
      case Event::value:
        elementDone();
        break;
    }
    return true;
  };
}

std::string readSceneText(const std::string& path) {
  core::requireRegularFile(path, "scene file");
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw IoError(path + ": cannot read the scene file's size: " + ec.message());
  if (size > kMaxSceneFileBytes)
    throw IoError(path + ": scene file is " + std::to_string(size) + " bytes; a scene file may be "
                  "at most " + std::to_string(kMaxSceneFileBytes >> 20) +
                  " MiB (volumes and meshes belong in their own files)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open scene file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw IoError(path + ": cannot read scene file");
  return text.str();
}

std::string describe(const nlohmann::json& value) {
  std::string text = value.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return std::string(value.type_name()) + " " + text;
}

JsonReader::JsonReader(const nlohmann::json& value, std::string pointer, std::string file)
    : m_value(value), m_pointer(std::move(pointer)), m_file(std::move(file)) {
  if (!m_value.is_object())
    fail(m_pointer.empty() ? "/" : m_pointer, "expected an object, got " + describe(m_value));
}

void JsonReader::fail(const std::string& pointer, const std::string& message) const {
  throw SceneError(m_file + ": " + (pointer.empty() ? "/" : pointer) + ": " + message);
}

const nlohmann::json* JsonReader::lookup(const std::string& key) {
  auto it = m_value.find(key);
  if (it == m_value.end()) return nullptr;
  m_used.insert(key);
  return &*it;
}

const nlohmann::json& JsonReader::require(const std::string& key) {
  const nlohmann::json* v = lookup(key);
  if (!v) fail(pointerOf(key), "missing required key '" + key + "'");
  return *v;
}

JsonReader JsonReader::object(const std::string& key) {
  return JsonReader(require(key), pointerOf(key), m_file);
}

double JsonReader::number(const std::string& key, std::optional<double> fallback) {
  const nlohmann::json* v = lookup(key);
  if (!v) {
    if (fallback) return *fallback;
    fail(pointerOf(key), "missing required key '" + key + "' (a number)");
  }
  if (!v->is_number()) fail(pointerOf(key), "expected a number, got " + describe(*v));
  const double d = v->get<double>();
  if (!std::isfinite(d)) fail(pointerOf(key), "expected a finite number");
  return d;
}

double JsonReader::positive(const std::string& key, std::optional<double> fallback,
                            bool allowZero) {
  const double d = number(key, fallback);
  if (allowZero ? !(d >= 0.0) : !(d > 0.0))
    fail(pointerOf(key), std::string("expected a number ") + (allowZero ? ">= 0" : "> 0") +
                             ", got " + std::to_string(d));
  return d;
}

long long JsonReader::integer(const std::string& key, std::optional<long long> fallback) {
  const nlohmann::json* v = lookup(key);
  if (!v) {
    if (fallback) return *fallback;
    fail(pointerOf(key), "missing required key '" + key + "' (an integer)");
  }
  if (v->is_number_integer()) return v->get<long long>();
  if (v->is_number_float()) {
    const double d = v->get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::fabs(d) < 9.0e15) return (long long)d;
  }
  fail(pointerOf(key), "expected an integer, got " + describe(*v));
}

bool JsonReader::boolean(const std::string& key, std::optional<bool> fallback) {
  const nlohmann::json* v = lookup(key);
  if (!v) {
    if (fallback) return *fallback;
    fail(pointerOf(key), "missing required key '" + key + "' (true or false)");
  }
  if (!v->is_boolean()) fail(pointerOf(key), "expected true or false, got " + describe(*v));
  return v->get<bool>();
}

std::string JsonReader::string(const std::string& key, std::optional<std::string> fallback) {
  const nlohmann::json* v = lookup(key);
  if (!v) {
    if (fallback) return *fallback;
    fail(pointerOf(key), "missing required key '" + key + "' (a string)");
  }
  if (!v->is_string()) fail(pointerOf(key), "expected a string, got " + describe(*v));
  return v->get<std::string>();
}

std::string JsonReader::choice(const std::string& key, const std::vector<std::string>& choices,
                               std::optional<std::string> fallback) {
  const std::string s = string(key, fallback);
  for (const std::string& c : choices)
    if (s == c) return s;
  std::string list;
  for (const std::string& c : choices) list += (list.empty() ? "'" : ", '") + c + "'";
  fail(pointerOf(key), "expected one of " + list + ", got '" + s + "'");
}

std::vector<double> numberArray(const nlohmann::json& value, const JsonReader& where,
                                const std::string& pointer, std::size_t n) {
  const std::string expected =
      n ? "an array of " + std::to_string(n) + " numbers" : std::string("an array of numbers");
  if (!value.is_array() || (n && value.size() != n))
    where.fail(pointer, "expected " + expected + ", got " + describe(value));
  std::vector<double> out;
  out.reserve(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) {
    if (!value[i].is_number() || !std::isfinite(value[i].get<double>()))
      where.fail(pointer + "/" + std::to_string(i),
                 "expected a finite number, got " + describe(value[i]));
    out.push_back(value[i].get<double>());
  }
  return out;
}

DVec3 JsonReader::vec3(const std::string& key, std::optional<DVec3> fallback) {
  const nlohmann::json* v = lookup(key);
  if (!v) {
    if (fallback) return *fallback;
    fail(pointerOf(key), "missing required key '" + key + "' (an array of 3 numbers)");
  }
  const std::vector<double> a = numberArray(*v, *this, pointerOf(key), 3);
  return DVec3(a[0], a[1], a[2]);
}

Vec3 JsonReader::color(const std::string& key, std::optional<Vec3> fallback) {
  if (!has(key) && fallback) return *fallback;
  const DVec3 c = vec3(key);
  for (int i = 0; i < 3; ++i)
    if (!(c[i] >= 0.0 && c[i] <= 1.0))
      fail(pointerOf(key) + "/" + std::to_string(i), "expected a colour channel in [0, 1]");
  return Vec3(c);
}

std::vector<JsonReader> JsonReader::objectArray(const std::string& key, const std::string& what) {
  const nlohmann::json& a = require(key);
  if (!a.is_array() || a.empty()) fail(pointerOf(key), "expected a non-empty array of " + what);
  std::vector<JsonReader> out;
  out.reserve(a.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    out.emplace_back(a[i], pointerOf(key) + "/" + std::to_string(i), m_file);
  return out;
}

void JsonReader::finish() const {
  for (auto it = m_value.begin(); it != m_value.end(); ++it)
    if (!m_used.count(it.key()))
      fail(pointerOf(it.key()), "unknown key '" + it.key() + "'");
}

}  // namespace mfrt::scenes
