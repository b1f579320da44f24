// See volume_loader.h. Parsing only: the volume module builds and validates the grids,
// tables and operators; their std::invalid_argument / SceneError messages are re-thrown
// here with the file and the JSON pointer of the object they came from.
#include "scenes/volume_loader.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <optional>

#include "core/errors.h"
#include "core/output_file.h"
#include "scenes/decoder_reader.h"
#include "volume/cascaded_decoder.h"
#include "volume/channel_operator.h"
#include "volume/emission.h"
#include "volume/field.h"
#include "volume/level_set_surface.h"
#include "volume/lookup_table.h"
#include "volume/procedural_volume.h"
#include "volume/shadow_field.h"
#include "volume/volume.h"
#include "volume/volume_classifier.h"
#include "volume/volume_partition.h"
#include "volume/volume_integrator.h"

namespace mfrt::scenes {
namespace fs = std::filesystem;
using nlohmann::json;
using volume::LookupTable;

namespace {

/// builder.build(), its memory refusal located at the volume object (issue 19).
std::shared_ptr<const volume::Volume> buildLocated(volume::VolumeBuilder& builder, const JsonReader& r) {
  try {
    return builder.build();
  } catch (const UnsupportedError& e) {
    throw UnsupportedError(r.file() + ": " + r.pointer() + ": " + e.what());
  }
}

/// The volume file at the scene's 'file' key of `r`: a missing one is said at that key with
/// the path it resolved to (absolute, and the text of the key when that was relative); one
/// that is no regular file (a folder, FIFO, device, symlink loop) is said as such.
void requireVolumeFile(const JsonReader& r, const std::string& given, const std::string& file) {
  const std::string kind = core::describeNonRegularFile(file);
  if (!kind.empty())
    throw IoError(r.file() + ": " + r.pointerOf("file") + ": " + file + ": volume file is " + kind +
                  " (expected a regular .vdb file)");
  std::error_code ec;
  if (!fs::exists(file, ec)) {
    const std::string resolved = fs::absolute(file, ec).lexically_normal().string();
    throw IoError(r.file() + ": " + r.pointerOf("file") + ": volume file not found: " + resolved +
                  (fs::path(given).is_absolute() ? std::string()
                                                 : " ('" + given + "' from the scene file's folder)"));
  }
}

constexpr const char* kSlotKeys[volume::CascadedDecoder::kSlotCount] = {"L0", "L1", "L2", "L3"};

std::string resolvePath(const std::string& folder, const std::string& p) {
  const fs::path path(p);
  return (path.is_absolute() ? path : fs::path(folder) / path).lexically_normal().string();
}

volume::ProceduralDesc readProcedural(JsonReader r, std::optional<double> inheritedVoxelSize = {});

volume::PackPart readPackPart(JsonReader r, double voxelSize) {
  volume::PackPart part;
  part.field = std::make_shared<volume::ProceduralDesc>(readProcedural(r.object("field"), voxelSize));
  part.shift = int(r.integer("shift", 0));
  part.bits = int(r.integer("bits", 8));
  if (part.bits < 1 || part.bits > 32) r.fail(r.pointerOf("bits"), "expected an integer in [1, 32]");
  if (part.shift < 0 || part.shift + part.bits > 53)
    r.fail(r.pointerOf("shift"), "expected an integer >= 0 with shift + bits <= 53");
  const std::vector<double> range =
      r.has("range") ? numberArray(r.require("range"), r, r.pointerOf("range"), 2) : std::vector<double>{0.0, 1.0};
  if (!(range[0] < range[1])) r.fail(r.pointerOf("range"), "expected [low, high] with low < high");
  part.lo = range[0];
  part.hi = range[1];
  r.finish();
  return part;
}

volume::ProceduralDesc readProcedural(JsonReader r, std::optional<double> inheritedVoxelSize) {
  volume::ProceduralDesc d;
  const std::string type =
      r.choice("type", {"blobs", "box", "marschnerLobb", "spheres", "ramp", "pack"});
  d.name = r.string("name", std::string("density"));
  if (inheritedVoxelSize) {
    if (r.has("voxelSize")) r.fail(r.pointerOf("voxelSize"), "a pack part takes the pack's voxelSize");
    d.voxelSize = *inheritedVoxelSize;
  } else {
    d.voxelSize = r.positive("voxelSize", 0.05);
  }
  using Kind = volume::ProceduralDesc::Kind;
  if (type == "blobs") {
    d.kind = Kind::Blobs;
    d.cutoff = r.positive("cutoff", 1e-3);
    for (JsonReader& b : r.objectArray("blobs", "blob objects")) {
      volume::Blob blob;
      blob.center = b.vec3("center");
      blob.radius = b.positive("radius");
      blob.density = b.positive("density", 1.0);
      b.finish();
      d.blobs.push_back(blob);
    }
  } else if (type == "spheres") {
    d.kind = Kind::Spheres;
    for (JsonReader& b : r.objectArray("spheres", "sphere objects")) {
      volume::LabelSphere s;
      s.center = b.vec3("center");
      s.radius = b.positive("radius");
      s.label = b.integer("label", 1);
      if (s.label <= 0 || s.label > (std::int64_t{1} << 31))
        b.fail(b.pointerOf("label"), "expected an integer label in [1, 2^31] (0 is outside)");
      b.finish();
      d.spheres.push_back(s);
    }
  } else if (type == "pack") {
    d.kind = Kind::Pack;
    const json& parts = r.require("parts");
    if (!parts.is_array() || parts.empty())
      r.fail(r.pointerOf("parts"), "expected a non-empty array of {field, shift, bits, range}");
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const std::string p = r.pointerOf("parts") + "/" + std::to_string(i);
      d.parts.push_back(readPackPart(JsonReader(parts[i], p, r.file()), d.voxelSize));
      if (d.parts.back().field->integer()) r.fail(p + "/field/type", "expected a float kind (not spheres or pack)");
    }
  } else {
    d.kind = type == "box" ? Kind::Box : type == "ramp" ? Kind::Ramp : Kind::MarschnerLobb;
    d.lower = r.vec3("lower", DVec3(-1.0));
    d.upper = r.vec3("upper", DVec3(1.0));
    if (!(d.lower.x < d.upper.x && d.lower.y < d.upper.y && d.lower.z < d.upper.z))
      r.fail(r.pointerOf("upper"), "expected upper > lower on every axis");
    if (type == "box") d.value = r.number("value", 1.0);
    if (type == "ramp") {
      d.origin = r.vec3("origin", DVec3(0.0));
      d.direction = r.vec3("direction", DVec3(1.0, 0.0, 0.0));
      if (!(glm::length(d.direction) > 0.0)) r.fail(r.pointerOf("direction"), "expected a non-zero vector");
      d.length = r.positive("length", 1.0);
    }
  }
  r.finish();
  if (d.kind != Kind::Blobs && d.kind != Kind::Spheres && d.kind != Kind::Pack) {
    const DVec3 extent = d.upper - d.lower;
    const double voxels = extent.x * extent.y * extent.z / (d.voxelSize * d.voxelSize * d.voxelSize);
    if (voxels > 1.0e9) r.fail(r.pointerOf("voxelSize"), "the box would need over 1e9 voxels; raise voxelSize");
  }
  return d;
}

std::uint64_t readMask(JsonReader& r) {
  const json& m = r.require("mask");
  if (m.is_number_unsigned()) return m.get<std::uint64_t>();
  if (m.is_number_integer() && m.get<long long>() > 0) return std::uint64_t(m.get<long long>());
  if (m.is_string()) {
    const std::string s = m.get<std::string>();
    try {
      std::size_t used = 0;
      const unsigned long long v = std::stoull(s, &used, 0);  // "0xff00", "65280", "0777"
      if (used == s.size() && v != 0) return v;
    } catch (const std::exception&) {
    }
  }
  r.fail(r.pointerOf("mask"), "expected a non-zero integer mask (a number or a string such as \"0xff00\"), got " +
                                  describe(m));
}

volume::FieldDesc readField(JsonReader r, const std::string& folder, const std::string& defaultFile) {
  volume::FieldDesc f;
  f.name = r.string("name");
  if (f.name.empty()) r.fail(r.pointerOf("name"), "expected a non-empty field name");
  if (r.has("procedural") || r.has("from")) {
    if (r.has("file") || r.has("grid") || r.has("gridIndex") || (r.has("procedural") && r.has("from")))
      r.fail(r.pointer(), "expected one source: 'procedural', 'from' (an earlier field) or a file grid "
                          "('file', 'grid'/'gridIndex')");
    if (r.has("procedural")) f.procedural = readProcedural(r.object("procedural"));
    else f.from = r.string("from");
  } else {
    f.file = r.has("file") ? resolvePath(folder, r.string("file")) : defaultFile;
    if (r.has("file")) requireVolumeFile(r, r.string("file"), f.file);  // defaultFile: checked at the volume's 'file'
    if (f.file.empty())
      r.fail(r.pointer(), "expected 'procedural' or 'file' (here or on the volume) with 'grid' or 'gridIndex'");
    if (!r.has("grid") && !r.has("gridIndex"))
      r.fail(r.pointer(), "expected 'grid' (a grid name) or 'gridIndex' (its position in the file)");
    if (r.has("grid")) f.grid = r.string("grid");
    if (r.has("gridIndex")) {
      const long long i = r.integer("gridIndex");
      if (i < 0 || i > 1000000) r.fail(r.pointerOf("gridIndex"), "expected an integer >= 0");
      f.gridIndex = int(i);
    }
  }
  const std::string c = r.choice("component", {"value", "x", "y", "z", "magnitude"}, std::string("value"));
  using C = volume::FieldComponent;
  f.component = c == "x" ? C::X : c == "y" ? C::Y : c == "z" ? C::Z : c == "magnitude" ? C::Magnitude : C::Value;
  if (r.has("mask")) {
    const std::uint64_t mask = readMask(r);
    const long long shift = r.integer("shift", 0);
    if (shift < 0 || shift > 63) r.fail(r.pointerOf("shift"), "expected an integer in [0, 63]");
    try {
      f.mask = volume::makeMaskedField(mask, int(shift));
    } catch (const std::invalid_argument& e) {
      r.fail(r.pointerOf("mask"), e.what());
    }
  } else if (r.has("shift")) {
    r.fail(r.pointerOf("shift"), "'shift' needs a 'mask'");
  }
  f.label = r.boolean("label", false);
  if (r.has("interpolation")) {
    const std::string i = r.choice("interpolation", {"nearest", "trilinear"});
    f.interpolation = i == "nearest" ? volume::Interpolation::Nearest : volume::Interpolation::Trilinear;
  }
  r.finish();
  return f;
}

volume::ClassificationOrder readOrder(JsonReader& r, volume::ClassificationOrder fallback) {
  const std::string s = r.choice("classification", {"interpolateThenClassify", "classifyThenInterpolate", "mixed"},
                                 std::string(volume::toString(fallback)));
  if (s == "classifyThenInterpolate") return volume::ClassificationOrder::ClassifyThenInterpolate;
  if (s == "mixed") return volume::ClassificationOrder::Mixed;
  return volume::ClassificationOrder::InterpolateThenClassify;
}

/// Adds one field, re-throwing the volume module's errors at `pointer`.
void addField(volume::VolumeBuilder& b, const volume::FieldDesc& f, const JsonReader& r,
              const std::string& pointer) {
  try {
    b.add(f);
  } catch (const IoError& e) {
    throw IoError(r.file() + ": " + pointer + ": " + e.what());
  } catch (const UnsupportedError& e) {
    throw UnsupportedError(r.file() + ": " + pointer + ": " + e.what());
  } catch (const SceneError& e) {
    r.fail(pointer, e.what());
  }
}

/// G switch of one NWM term: absent = off, a number = on with that constant.
volume::NwmTerm readTerm(JsonReader& r, const std::string& key) {
  volume::NwmTerm t;
  if (!r.has(key)) return t;
  t.enabled = true;
  t.constant = r.positive(key);
  return t;
}

/// The volume's `lighting` block: normal-weighted modulation, eq. (14-15).
volume::NwmSettings readLighting(JsonReader r, const volume::Volume& fields, int defaultField) {
  volume::NwmSettings s;
  s.gradientField = defaultField;
  if (r.has("gradientField")) {
    const std::string name = r.string("gradientField");
    const std::optional<std::size_t> index = fields.findField(name);
    if (!index) r.fail(r.pointerOf("gradientField"), "no field named '" + name + "'");
    s.gradientField = int(*index);
  }
  const std::string g = r.choice("gradient", {"auto", "analytic", "centralDifference"}, std::string("auto"));
  s.gradient = g == "analytic"            ? volume::GradientMethod::Analytic
               : g == "centralDifference" ? volume::GradientMethod::CentralDifference
                                          : volume::GradientMethod::Auto;
  if (r.has("edgeWeight")) {
    JsonReader e = r.object("edgeWeight");
    s.opacity = readTerm(e, "opacity");
    s.emissive = readTerm(e, "emissive");
    s.diffuse = readTerm(e, "diffuse");
    s.specular = readTerm(e, "specular");
    e.finish();
  }
  s.kEmissive = r.positive("emissive", s.kEmissive, true);
  s.kDiffuse = r.positive("diffuse", s.kDiffuse, true);
  s.kSpecular = r.positive("specular", s.kSpecular, true);
  s.specularColor = DVec3(r.color("specularColor", Vec3(1.0f)));
  s.shininess = r.positive("shininess", s.shininess);
  s.twoSided = r.boolean("twoSided", s.twoSided);
  s.isotropic = r.choice("phase", {"surface", "isotropic"}, std::string("surface")) == "isotropic";
  r.finish();
  return s;
}

/// The volume's `blackbody` block: emission from the temperature field `name` of `fields`
/// (docs/scene-format.md, "volume.blackbody"); `nameKey` is the key that named it.
volume::BlackbodyEmission readBlackbody(JsonReader& b, const volume::Volume& fields, const std::string& name,
                                        const std::string& nameKey) {
  volume::BlackbodyEmission e;
  const std::optional<std::size_t> index = fields.findField(name);
  if (!index) b.fail(b.pointerOf(nameKey), "no field named '" + name + "'");
  e.temperatureField = int(*index);
  e.temperatureScale = b.positive("temperatureScale", 1.0);
  e.temperatureOffset = b.number("temperatureOffset", 0.0);
  e.emissionScale = b.positive("emissionScale", 1.0, true);
  b.finish();
  const volume::FieldInfo info = fields.field(*index);
  const double maxKelvin = (info.maxValue - e.temperatureOffset) * e.temperatureScale;
  if (!std::isfinite(maxKelvin) || maxKelvin > 1e9)
    b.fail(b.pointer(), "the field's largest value " + std::to_string(info.maxValue) + " gives " +
                            std::to_string(maxKelvin) + " K; expected at most 1e9 K (check temperatureScale)");
  // Table over [0, the field's hottest], 4096 entries: linear interpolation between them
  // is within 1e-5 of the largest channel (tests/core/blackbody_test.cpp).
  e.table = std::make_shared<core::BlackbodyTable>(maxKelvin, e.emissionScale);
  return e;
}

}  // namespace

namespace {

/// A shadow field entry of the "fields" list: its name and light, validated as read; its grid
/// is computed once the fields it accumulates and the decoder are read (buildShadowFields).
struct ShadowFieldRequest {
  std::size_t field = 0;  ///< its index in the final volume (file order)
  std::string name;
  long long light = 0;    ///< index into the scene's `lights`
  std::string pointer;    ///< JSON pointer of the field object, for messages
};

ShadowFieldRequest readShadowField(JsonReader r, std::size_t index) {
  ShadowFieldRequest q;
  q.field = index;
  q.pointer = r.pointer();
  q.name = r.string("name");
  if (q.name.empty()) r.fail(r.pointerOf("name"), "expected a non-empty field name");
  if (index == 0)
    r.fail(r.pointer(), "a shadow field is computed from the fields before it; it cannot be the first field");
  JsonReader s = r.object("shadow");
  q.light = s.integer("light", 0);
  if (q.light < 0) s.fail(s.pointerOf("light"), "expected a light index >= 0");
  s.finish();
  r.finish();
  return q;
}

/// The volume of `sources` (the fields that are not shadow fields) with the requested shadow
/// fields added at their positions, each computed once under its light with the scene's
/// optical model, through the decoder without the shadow fields' slots (an absent leaf
/// passes the other input through, cascaded_decoder.h). `slotField` indexes the final volume.
std::shared_ptr<const volume::Volume> buildShadowFields(
    const volume::Volume& sources, const std::vector<ShadowFieldRequest>& requests,
    const volume::CascadedDecoder& decoder, const std::array<int, 4>& slotField,
    volume::ClassificationOrder order, const VolumeContext& context, const std::string& file) {
  const auto fail = [&](const std::string& pointer, const std::string& what) {
    throw SceneError(file + ": " + pointer + ": " + what);
  };
  // Final index -> index among the source fields (shadow fields removed).
  const auto sourceIndex = [&](int f) {
    int shift = 0;
    for (const ShadowFieldRequest& q : requests)
      if (int(q.field) < f) ++shift;
    return f - shift;
  };
  volume::CascadedDecoder::Tables tables;
  std::array<int, volume::CascadedDecoder::kSlotCount> slots{};
  bool any = false;
  for (std::size_t s = 0; s < volume::CascadedDecoder::kSlotCount; ++s) {
    slots[s] = slotField[s];
    const bool shadow = std::any_of(requests.begin(), requests.end(), [&](const ShadowFieldRequest& q) {
      return int(q.field) == slots[s];
    });
    if (shadow || slots[s] == volume::VolumeClassifier::kNoField) {
      slots[s] = volume::VolumeClassifier::kNoField;
      continue;
    }
    slots[s] = sourceIndex(slots[s]);
    tables[s] = decoder.table(s);
    any = true;
  }
  if (!any)
    fail(requests.front().pointer, "a shadow field needs a decoder slot with another field, whose opacity it accumulates");
  const volume::VolumeClassifier opacity(
      sources,
      std::make_shared<volume::CascadedDecoder>(std::move(tables), decoder.op32(), decoder.op10(), decoder.opTop()),
      slots, order);
  std::vector<volume::ShadowFieldSpec> specs;
  for (const ShadowFieldRequest& q : requests) {
    const std::string at = q.pointer + "/shadow/light";
    const std::vector<core::Light>& lights = *context.lights;
    if (q.light >= static_cast<long long>(lights.size()))
      fail(at, "no light " + std::to_string(q.light) + " (the scene has " +
                   std::to_string(lights.size()) + " in 'lights')");
    const core::Light& light = lights[std::size_t(q.light)];
    if (light.kind != core::Light::Kind::Directional)
      fail(at, "a shadow field needs a directional light (it is swept across parallel light "
               "rays); for point lights use \"shadows\": {\"method\": \"field\"} or \"rays\"");
    volume::ShadowFieldSpec spec;
    spec.name = q.name;
    spec.index = q.field;
    spec.settings.lightDirection = light.direction;
    spec.settings.model.kind = context.integrator->opacityModel;
    // Scene::worldOpacityUnit(): the fields share one transform, so the voxel size is known.
    spec.settings.model.opacityUnit = context.integrator->opacityUnit.value_or(sources.voxelSize());
    spec.settings.model.extinctionScale = context.integrator->extinctionScale;
    specs.push_back(std::move(spec));
  }
  std::size_t failed = 0;
  try {
    return volume::withShadowFields(sources, specs, opacity, &failed);
  } catch (const SceneError& e) {
    throw SceneError(file + ": " + requests[failed].pointer + ": " + e.what());
  }
}

}  // namespace

std::vector<volume::FieldDesc> volumeFieldSources(JsonReader r, const std::string& folder) {
  std::vector<volume::FieldDesc> out;
  if (!r.has("fields")) {
    volume::FieldDesc f;
    if (r.has("file")) {
      f.file = resolvePath(folder, r.string("file"));
      f.grid = r.string("grid", std::string("density"));
      out.push_back(f);
      if (r.has("blackbody")) {
        volume::FieldDesc t;
        t.file = f.file;
        t.grid = r.object("blackbody").string("grid", std::string("temperature"));
        out.push_back(t);
      }
    } else if (r.has("procedural")) {
      f.procedural = readProcedural(r.object("procedural"));
      out.push_back(f);
    }
    return out;
  }
  const std::string defaultFile = r.has("file") ? resolvePath(folder, r.string("file")) : std::string();
  const json& fields = r.require("fields");
  if (!fields.is_array()) return out;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const JsonReader fr(fields[i], r.pointerOf("fields") + "/" + std::to_string(i), r.file());
    if (fr.has("shadow") || fr.has("from")) continue;
    out.push_back(readField(fr, folder, defaultFile));
  }
  return out;
}

VolumeDesc readVolumeObject(JsonReader r, const std::string& folder, const VolumeContext& context) {
  VolumeDesc v;
  volume::VolumeBuilder builder;
  if (!r.has("fields")) {
    // Single-field shorthand: (file + grid | procedural) + transferFunction -> L0.
    if (r.has("decoder")) r.fail(r.pointerOf("decoder"), "a 'decoder' needs 'fields'");
    const bool hasFile = r.has("file"), hasProcedural = r.has("procedural");
    if (hasFile == hasProcedural)
      r.fail(r.pointer(), "expected exactly one of 'file' (a .vdb) or 'procedural', or a 'fields' list");
    volume::FieldDesc f;
    std::string at;
    if (hasFile) {
      f.file = resolvePath(folder, r.string("file"));
      requireVolumeFile(r, r.string("file"), f.file);
      f.grid = r.string("grid", std::string("density"));
      f.name = f.grid;
      at = r.has("grid") ? r.pointerOf("grid") : r.pointerOf("file");
      v.source = f.file;
    } else {
      f.procedural = readProcedural(r.object("procedural"));
      f.name = f.procedural->name;
      at = r.pointerOf("procedural");
      v.source = "procedural:" + f.procedural->name;
    }
    addField(builder, f, r, at);
    // `blackbody` in the shorthand names a second grid of the same file.
    std::string temperatureGrid;
    if (r.has("blackbody")) {
      JsonReader b = r.object("blackbody");
      if (!hasFile) b.fail(b.pointer(), "'blackbody' on the single-field form needs 'file' (it reads the "
                                        "temperature grid from it); with 'procedural' use 'fields'");
      temperatureGrid = b.string("grid", std::string("temperature"));
      if (temperatureGrid == f.grid)
        b.fail(b.pointerOf("grid"), "the temperature grid must differ from the volume's grid '" + f.grid + "'");
      volume::FieldDesc t;
      t.file = f.file;
      t.grid = temperatureGrid;
      t.name = temperatureGrid;
      addField(builder, t, r, b.has("grid") ? b.pointerOf("grid") : b.pointer());
    }
    v.fields = buildLocated(builder, r);
    if (hasFile) {
      // A level set is a surface (vdb_render draws it so); a fog table would make it a box.
      const bool levelSet = volume::isLevelSet(*v.fields, 0);
      const std::string mode =
          r.choice("levelSet", {"surface", "volume"}, std::string(levelSet ? "surface" : "volume"));
      if (mode == "surface") {
        if (!levelSet)
          r.fail(r.pointerOf("levelSet"), "grid '" + f.grid + "' is not of OpenVDB's level-set class, so it has "
                                          "no surface to draw (expected \"volume\")");
        for (const char* key : {"transferFunction", "classification", "lighting", "blackbody"})
          if (r.has(key))
            r.fail(r.pointerOf(key), "grid '" + f.grid + "' is a level set, drawn as its zero surface (as "
                                     "vdb_render does); add \"levelSet\": \"volume\" to render it as a field "
                                     "through '" + key + "'");
        if (!context.levelSetSurface)
          r.fail(r.pointer(), "grid '" + f.grid + "' is a level set, drawn as a surface, which needs a scene; "
                              "add \"levelSet\": \"volume\" to read it as a field");
        if (volume::volumePartition())
          r.fail(r.pointer(), "--distribute data: grid '" + f.grid + "' is a level set drawn as its zero surface, "
                              "a mesh every rank would need whole; render with --distribute image");
        try {
          *context.levelSetSurface = volume::levelSetSurface(*v.fields, 0);
        } catch (const SceneError& e) {
          r.fail(at, e.what());
        }
        r.finish();
        return v;
      }
    }
    if (!temperatureGrid.empty()) {
      JsonReader b = r.object("blackbody");
      b.string("grid", std::string());
      v.emission = readBlackbody(b, *v.fields, temperatureGrid, "grid");
    }
    volume::CascadedDecoder::Tables tables;
    tables[0] = readTable(r.object("transferFunction"), v.fields->field(0));
    const volume::ClassificationOrder order =
        readOrder(r, volume::ClassificationOrder::InterpolateThenClassify);
    if (r.has("lighting")) v.lighting = readLighting(r.object("lighting"), *v.fields, 0);
    r.finish();
    v.classifier = std::make_shared<volume::VolumeClassifier>(
        *v.fields, std::make_shared<volume::CascadedDecoder>(std::move(tables)),
        std::array<int, 4>{0, -1, -1, -1}, order);
    return v;
  }

  // Multi-field form.
  for (const char* key : {"grid", "procedural", "transferFunction"})
    if (r.has(key)) r.fail(r.pointerOf(key), std::string("'") + key + "' is for the single-field form; with 'fields' give each field its own source and use 'decoder'");
  const std::string defaultFile = r.has("file") ? resolvePath(folder, r.string("file")) : std::string();
  if (!defaultFile.empty()) requireVolumeFile(r, r.string("file"), defaultFile);
  const json& fields = r.require("fields");
  if (!fields.is_array() || fields.empty())
    r.fail(r.pointerOf("fields"), "expected a non-empty array of field objects");
  // Dependency order: the source fields first (one builder, each file read once), then the
  // decoder, then the shadow fields computed once from them; `names` is the final field order.
  std::vector<ShadowFieldRequest> shadowFields;
  std::vector<std::string> names;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const std::string p = r.pointerOf("fields") + "/" + std::to_string(i);
    const JsonReader fr(fields[i], p, r.file());
    if (fr.has("shadow")) {
      shadowFields.push_back(readShadowField(fr, i));
      const std::string& name = shadowFields.back().name;
      if (std::find(names.begin(), names.end(), name) != names.end())
        r.fail(p, "two fields are named '" + name + "'");
      names.push_back(name);
      continue;
    }
    const volume::FieldDesc f = readField(fr, folder, defaultFile);
    for (const ShadowFieldRequest& q : shadowFields)
      if (q.name == f.name) r.fail(p, "two fields are named '" + f.name + "'");
    addField(builder, f, r, p);
    names.push_back(f.name);
    const std::string src = f.procedural ? "procedural:" + f.procedural->name
                            : f.from.empty() ? f.file : std::string();
    if (!src.empty() && v.source.find(src) == std::string::npos) v.source += (v.source.empty() ? "" : ",") + src;
  }
  const std::shared_ptr<const volume::Volume> sources = buildLocated(builder, r);
  // Field `name` of the final volume: its index, and its info (a shadow field's values are
  // opacities in [0, 1], its default table range).
  const auto findField = [&](const std::string& name) -> std::optional<std::size_t> {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) return std::nullopt;
    return std::size_t(it - names.begin());
  };
  const auto fieldInfo = [&](std::size_t index) {
    for (const ShadowFieldRequest& q : shadowFields)
      if (q.field == index) {
        volume::FieldInfo info;
        info.name = q.name;
        info.minValue = 0.0;
        info.maxValue = 1.0;
        return info;
      }
    return sources->field(*sources->findField(names[index]));
  };

  JsonReader d = r.object("decoder");
  volume::CascadedDecoder::Tables tables;
  std::array<int, 4> slotField{-1, -1, -1, -1};
  bool any = false;
  for (std::size_t s = 0; s < volume::CascadedDecoder::kSlotCount; ++s) {
    if (!d.has(kSlotKeys[s])) continue;
    JsonReader slot = d.object(kSlotKeys[s]);
    const std::string name = slot.string("field");
    const std::optional<std::size_t> index = findField(name);
    if (!index) {
      std::string list;
      for (std::size_t i = 0; i < names.size(); ++i) list += (i ? ", '" : "'") + names[i] + "'";
      slot.fail(slot.pointerOf("field"), "no field named '" + name + "' (the volume has " + list + ")");
    }
    slotField[s] = int(*index);
    const volume::FieldInfo info = fieldInfo(*index);
    tables[s] = readTable(slot.object("table"), info);
    slot.finish();
    any = true;
  }
  if (!any) d.fail(d.pointer(), "expected at least one slot table: 'L0', 'L1', 'L2' or 'L3'");
  volume::RgbaOperator ops[3];
  const char* opKeys[3] = {"op32", "op10", "opTop"};
  for (int i = 0; i < 3; ++i)
    if (d.has(opKeys[i])) ops[i] = readOperator(d.require(opKeys[i]), d, d.pointerOf(opKeys[i]));
  d.finish();
  const volume::ClassificationOrder order = readOrder(r, volume::ClassificationOrder::ClassifyThenInterpolate);
  std::shared_ptr<volume::CascadedDecoder> decoder;
  try {
    decoder = std::make_shared<volume::CascadedDecoder>(std::move(tables), ops[0], ops[1], ops[2]);
  } catch (const std::invalid_argument& e) {
    r.fail(r.pointerOf("decoder"), e.what());
  }
  v.fields = shadowFields.empty()
                 ? sources
                 : buildShadowFields(*sources, shadowFields, *decoder, slotField, order, context, r.file());
  if (r.has("lighting")) {
    // Default normal: the field of the lowest decoder slot in use.
    int first = 0;
    for (int f : slotField)
      if (f >= 0) { first = f; break; }
    v.lighting = readLighting(r.object("lighting"), *v.fields, first);
  }
  if (r.has("blackbody")) {
    JsonReader b = r.object("blackbody");
    const std::string name = b.string("field");
    v.emission = readBlackbody(b, *v.fields, name, "field");
  }
  r.finish();
  try {
    v.classifier = std::make_shared<volume::VolumeClassifier>(*v.fields, std::move(decoder), slotField, order);
  } catch (const std::invalid_argument& e) {
    r.fail(r.pointerOf("decoder"), e.what());
  }
  // Fields on different lattices: per-voxel classification cannot combine them.
  try {
    volume::checkFieldLattices(*v.fields, *v.classifier);
  } catch (const UnsupportedError& e) {
    throw UnsupportedError(r.file() + ": " + r.pointerOf("decoder") + ": " + e.what());
  }
  return v;
}

}  // namespace mfrt::scenes
