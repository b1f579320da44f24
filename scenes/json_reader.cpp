// See json_reader.h.
#include "scenes/json_reader.h"

#include <cmath>

#include "core/errors.h"

namespace mfrt::scenes {

nlohmann::json::parser_callback_t jsonDepthLimit(const std::string& file) {
  return [file](int depth, nlohmann::json::parse_event_t event, nlohmann::json&) {
    if (depth > kMaxJsonDepth &&
        (event == nlohmann::json::parse_event_t::object_start ||
         event == nlohmann::json::parse_event_t::array_start))
      throw SceneError(file + ": JSON nested deeper than " + std::to_string(kMaxJsonDepth) +
                       " levels");
    return true;
  };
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
