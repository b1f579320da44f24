// See decoder_reader.h.
#include "scenes/decoder_reader.h"

#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <vector>

namespace mfrt::scenes {
using nlohmann::json;
using volume::LookupTable;

namespace {

Vec4 rgbaAt(const json& v, const JsonReader& r, const std::string& p, std::size_t first) {
  const std::vector<double> a = numberArray(v, r, p, first + 4);
  for (std::size_t k = first; k < first + 4; ++k)
    if (!(a[k] >= 0.0 && a[k] <= 1.0)) r.fail(p + "/" + std::to_string(k), "expected a channel in [0, 1]");
  return Vec4(a[first], a[first + 1], a[first + 2], a[first + 3]);
}

/// [lo, hi] from "range" or the field's value range (a constant field gets [v, v + 1]).
std::array<double, 2> readRange(JsonReader& r, const volume::FieldInfo& field) {
  std::vector<double> range{field.minValue, field.maxValue};
  if (r.has("range")) {
    range = numberArray(r.require("range"), r, r.pointerOf("range"), 2);
    if (!(range[0] < range[1])) r.fail(r.pointerOf("range"), "expected [low, high] with low < high");
  }
  if (!(range[0] < range[1])) range[1] = range[0] + 1.0;  // constant field: entry 0
  return {range[0], range[1]};
}

}  // namespace

LookupTable readTable(JsonReader r, const volume::FieldInfo& field) {
  try {
    if (r.has("labels")) {
      const json& l = r.require("labels");
      if (!l.is_array() || l.empty())
        r.fail(r.pointerOf("labels"), "expected a non-empty array of [label, r, g, b, a]");
      std::vector<LookupTable::LabelEntry> entries;
      for (std::size_t i = 0; i < l.size(); ++i) {
        const std::string p = r.pointerOf("labels") + "/" + std::to_string(i);
        const std::vector<double> a = numberArray(l[i], r, p, 5);
        if (!(a[0] >= 0.0 && a[0] == std::floor(a[0]) && a[0] < 65536.0))
          r.fail(p + "/0", "expected an integer label in [0, 65535]");
        entries.push_back({std::int64_t(a[0]), rgbaAt(l[i], r, p, 1)});
      }
      Vec4 fallback(0.0f);
      if (r.has("default")) fallback = rgbaAt(r.require("default"), r, r.pointerOf("default"), 0);
      const int bits = int(r.integer("bits", 0));
      r.finish();
      return LookupTable::fromLabels(entries, fallback, bits);
    }
    const std::array<double, 2> range = readRange(r, field);
    if (r.has("entries")) {
      const json& e = r.require("entries");
      if (!e.is_array() || e.empty())
        r.fail(r.pointerOf("entries"), "expected a non-empty array of [r, g, b, a] entries");
      std::vector<Vec4> entries;
      for (std::size_t i = 0; i < e.size(); ++i)
        entries.push_back(rgbaAt(e[i], r, r.pointerOf("entries") + "/" + std::to_string(i), 0));
      r.finish();
      return LookupTable::fromEntries(range[0], range[1], std::move(entries));
    }
    const int bits = int(r.integer("bits", LookupTable::kDefaultControlPointBitWidth));
    if (r.has("rgba")) {
      const json& c = r.require("rgba");
      if (!c.is_array() || c.empty())
        r.fail(r.pointerOf("rgba"), "expected a non-empty array of [value, r, g, b, a] points");
      std::vector<LookupTable::RgbaPoint> points;
      for (std::size_t i = 0; i < c.size(); ++i) {
        const std::string p = r.pointerOf("rgba") + "/" + std::to_string(i);
        points.push_back({numberArray(c[i], r, p, 5)[0], rgbaAt(c[i], r, p, 1)});
      }
      r.finish();
      return LookupTable::fromControlPoints(range[0], range[1], points, bits);
    }
    std::vector<LookupTable::ColorPoint> colors;
    std::vector<LookupTable::OpacityPoint> opacities;
    if (!r.has("color") && !r.has("opacity"))
      r.fail(r.pointer(), "expected a table: 'color' + 'opacity' points, 'rgba' points, "
                          "'entries' or 'labels'");
    const json& c = r.require("color");
    if (!c.is_array() || c.empty())
      r.fail(r.pointerOf("color"), "expected a non-empty array of [value, r, g, b] points");
    for (std::size_t i = 0; i < c.size(); ++i) {
      const std::string p = r.pointerOf("color") + "/" + std::to_string(i);
      const std::vector<double> v = numberArray(c[i], r, p, 4);
      for (int k = 1; k < 4; ++k)
        if (!(v[k] >= 0.0 && v[k] <= 1.0)) r.fail(p + "/" + std::to_string(k), "expected a colour channel in [0, 1]");
      colors.push_back({v[0], Vec3(v[1], v[2], v[3])});
    }
    const json& o = r.require("opacity");
    if (!o.is_array() || o.empty())
      r.fail(r.pointerOf("opacity"), "expected a non-empty array of [value, opacity] points");
    for (std::size_t i = 0; i < o.size(); ++i) {
      const std::string p = r.pointerOf("opacity") + "/" + std::to_string(i);
      const std::vector<double> v = numberArray(o[i], r, p, 2);
      if (!(v[1] >= 0.0 && v[1] <= 1.0)) r.fail(p + "/1", "expected an opacity in [0, 1]");
      opacities.push_back({v[0], float(v[1])});
    }
    r.finish();
    return LookupTable::fromControlPoints(range[0], range[1], colors, opacities, bits);
  } catch (const std::invalid_argument& e) {
    r.fail(r.pointer(), e.what());
  }
}

volume::RgbaOperator readOperator(const json& v, const JsonReader& where, const std::string& p) {
  const json* ops = &v;
  std::string opsPointer = p;
  int bits = volume::RgbaOperator::kDefaultBitWidth;
  std::optional<JsonReader> obj;
  if (v.is_object()) {
    obj.emplace(v, p, where.file());
    ops = &obj->require("ops");
    opsPointer = obj->pointerOf("ops");
    bits = int(obj->integer("bits", bits));
    if (bits < volume::RgbaOperator::kMinBitWidth || bits > volume::RgbaOperator::kMaxBitWidth)
      obj->fail(obj->pointerOf("bits"), "expected an integer in [1, 16]");
    obj->finish();
  }
  const auto parse = [&](const json& name, const std::string& at) {
    if (!name.is_string()) where.fail(at, "expected an operator name, got " + describe(name));
    try {
      return volume::parseChannelOp(name.get<std::string>());
    } catch (const std::invalid_argument& e) {
      where.fail(at, e.what());
    }
  };
  std::array<volume::ChannelOp, 4> channels{};
  if (ops->is_string()) {
    channels.fill(parse(*ops, opsPointer));
  } else if (ops->is_array() && ops->size() == 4) {
    for (std::size_t c = 0; c < 4; ++c) channels[c] = parse((*ops)[c], opsPointer + "/" + std::to_string(c));
  } else {
    where.fail(opsPointer, "expected an operator name or an array of 4 (r, g, b, a), got " + describe(*ops));
  }
  try {
    return volume::RgbaOperator(channels, bits);
  } catch (const std::invalid_argument& e) {
    where.fail(p, e.what());
  }
}

}  // namespace mfrt::scenes
