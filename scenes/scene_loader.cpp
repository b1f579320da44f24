// Scene-file parsing with nlohmann::json; see scene_loader.h and docs/scene-format.md.
#include "scenes/scene_loader.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <glm/gtc/matrix_transform.hpp>
#include <sstream>

#include "core/errors.h"
#include "scenes/json_reader.h"
#include "scenes/mesh_loader.h"
#include "volume/procedural_volume.h"
#include "volume/volume_grid.h"

namespace mfrt::scenes {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kMaxResolution = 16384;

struct Context {
  std::string file;
  fs::path folder;
  std::string resolve(const std::string& p) const {
    const fs::path path(p);
    return (path.is_absolute() ? path : folder / path).lexically_normal().string();
  }
};

core::Camera readCamera(JsonReader r) {
  core::Camera::Desc d;
  const std::string projection =
      r.choice("projection", {"perspective", "orthographic"}, std::string("perspective"));
  d.projection = projection == "perspective" ? core::Projection::Perspective
                                             : core::Projection::Orthographic;
  d.position = r.vec3("position");
  d.lookAt = r.vec3("lookAt", DVec3(0.0));
  d.up = r.vec3("up", DVec3(0.0, 1.0, 0.0));
  if (d.projection == core::Projection::Perspective) {
    d.verticalFovDegrees = r.number("fovY", 40.0);
    if (!(d.verticalFovDegrees > 0.0 && d.verticalFovDegrees < 180.0))
      r.fail(r.pointerOf("fovY"), "expected a vertical field of view in (0, 180) degrees");
  } else {
    d.frameWidth = r.positive("frameWidth", 2.0);
  }
  if (r.has("resolution")) {
    const std::vector<double> res = numberArray(r.require("resolution"), r, r.pointerOf("resolution"), 2);
    for (int i = 0; i < 2; ++i)
      if (!(res[i] >= 1.0 && res[i] <= kMaxResolution && res[i] == std::floor(res[i])))
        r.fail(r.pointerOf("resolution") + "/" + std::to_string(i),
               "expected an integer in [1, " + std::to_string(kMaxResolution) + "]");
    d.width = int(res[0]);
    d.height = int(res[1]);
  }
  r.finish();
  try {
    return core::Camera(d);
  } catch (const SceneError& e) {
    r.fail(r.pointer(), e.what());
  }
}

std::shared_ptr<const volume::LookupTable> readTransferFunction(JsonReader r, const volume::VolumeGrid& grid) {
  std::vector<double> range{grid.minValue(), grid.maxValue()};
  if (r.has("range")) range = numberArray(r.require("range"), r, r.pointerOf("range"), 2);
  if (!(range[0] < range[1])) {
    if (r.has("range")) r.fail(r.pointerOf("range"), "expected [low, high] with low < high");
    range[1] = range[0] + 1.0;  // constant field: any non-empty range maps it to entry 0
  }
  std::vector<volume::LookupTable::ColorPoint> colors;
  std::vector<volume::LookupTable::OpacityPoint> opacities;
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
  const int bits = int(r.integer("bits", volume::LookupTable::kDefaultControlPointBitWidth));
  r.finish();
  try {
    return std::make_shared<volume::LookupTable>(
        volume::LookupTable::fromControlPoints(range[0], range[1], colors, opacities, bits));
  } catch (const std::invalid_argument& e) {
    r.fail(r.pointer(), e.what());
  }
}

volume::ProceduralDesc readProceduralVolume(JsonReader r) {
  volume::ProceduralDesc d;
  const std::string type = r.choice("type", {"blobs", "box", "marschnerLobb"});
  d.name = r.string("name", std::string("density"));
  d.voxelSize = r.positive("voxelSize", 0.05);
  if (type == "blobs") {
    d.kind = volume::ProceduralDesc::Kind::Blobs;
    d.cutoff = r.positive("cutoff", 1e-3);
    const json& blobs = r.require("blobs");
    if (!blobs.is_array() || blobs.empty())
      r.fail(r.pointerOf("blobs"), "expected a non-empty array of blob objects");
    for (std::size_t i = 0; i < blobs.size(); ++i) {
      JsonReader b(blobs[i], r.pointerOf("blobs") + "/" + std::to_string(i), r.file());
      volume::Blob blob;
      blob.center = b.vec3("center");
      blob.radius = b.positive("radius");
      blob.density = b.positive("density", 1.0);
      b.finish();
      d.blobs.push_back(blob);
    }
  } else {
    d.kind = type == "box" ? volume::ProceduralDesc::Kind::Box
                           : volume::ProceduralDesc::Kind::MarschnerLobb;
    d.lower = r.vec3("lower", DVec3(-1.0));
    d.upper = r.vec3("upper", DVec3(1.0));
    if (!(d.lower.x < d.upper.x && d.lower.y < d.upper.y && d.lower.z < d.upper.z))
      r.fail(r.pointerOf("upper"), "expected upper > lower on every axis");
    if (type == "box") d.value = r.number("value", 1.0);
  }
  r.finish();
  const DVec3 extent = (d.kind == volume::ProceduralDesc::Kind::Blobs) ? DVec3(0.0) : d.upper - d.lower;
  const double voxels = extent.x * extent.y * extent.z / (d.voxelSize * d.voxelSize * d.voxelSize);
  if (voxels > 1.0e9) r.fail(r.pointerOf("voxelSize"), "the box would need over 1e9 voxels; raise voxelSize");
  return d;
}

VolumeDesc readVolume(JsonReader r, const Context& ctx) {
  VolumeDesc v;
  const bool hasFile = r.has("file"), hasProcedural = r.has("procedural");
  if (hasFile == hasProcedural)
    r.fail(r.pointer(), "expected exactly one of 'file' (a .vdb) or 'procedural'");
  try {
    if (hasFile) {
      const std::string file = ctx.resolve(r.string("file"));
      const std::string grid = r.string("grid", std::string("density"));
      try {
        v.grid = volume::VolumeGrid::fromFile(file, grid);
      } catch (const SceneError& e) {
        r.fail(r.pointerOf("grid"), e.what());
      }
      v.source = file;
    } else {
      const volume::ProceduralDesc desc = readProceduralVolume(r.object("procedural"));
      v.grid = volume::VolumeGrid::fromProcedural(desc);
      v.source = "procedural:" + desc.name;
    }
  } catch (const IoError& e) {
    throw IoError(ctx.file + ": " + r.pointerOf(hasFile ? "file" : "procedural") + ": " + e.what());
  }
  v.transferFunction = readTransferFunction(r.object("transferFunction"), *v.grid);
  r.finish();
  return v;
}

Mat4 readTransform(JsonReader r) {
  Mat4 m(1.0f);
  // Applied as scale, then rotate, then translate (T * R * S).
  if (r.has("translate")) m = glm::translate(m, Vec3(r.vec3("translate")));
  if (r.has("rotate")) {
    const std::vector<double> a = numberArray(r.require("rotate"), r, r.pointerOf("rotate"), 4);
    const Vec3 axis(a[1], a[2], a[3]);
    if (!(glm::length(axis) > 0.0f)) r.fail(r.pointerOf("rotate"), "expected [degrees, x, y, z] with a non-zero axis");
    m = glm::rotate(m, float(glm::radians(a[0])), glm::normalize(axis));
  }
  if (r.has("scale")) {
    const json& s = r.require("scale");
    Vec3 scale;
    if (s.is_number()) {
      scale = Vec3(float(s.get<double>()));
    } else {
      scale = Vec3(r.vec3("scale"));
    }
    if (!(scale.x != 0.0f && scale.y != 0.0f && scale.z != 0.0f) || !std::isfinite(scale.x + scale.y + scale.z))
      r.fail(r.pointerOf("scale"), "expected a non-zero finite scale");
    m = glm::scale(m, scale);
  }
  r.finish();
  return m;
}

MeshInstance readMesh(JsonReader r, const Context& ctx) {
  MeshInstance inst;
  const bool hasFile = r.has("file"), hasProcedural = r.has("procedural");
  if (hasFile == hasProcedural) r.fail(r.pointer(), "expected exactly one of 'file' or 'procedural'");
  if (hasFile) {
    const std::string file = ctx.resolve(r.string("file"));
    try {
      inst.mesh = loadMeshFile(file);
    } catch (const IoError& e) {
      throw IoError(ctx.file + ": " + r.pointerOf("file") + ": " + e.what());
    } catch (const SceneError& e) {
      r.fail(r.pointerOf("file"), e.what());
    }
    inst.source = file;
  } else {
    JsonReader p = r.object("procedural");
    const std::string type = p.choice("type", {"torus", "sphere", "quad"});
    try {
      if (type == "torus") {
        const double major = p.positive("majorRadius", 1.0), minor = p.positive("minorRadius", 0.25);
        inst.mesh = makeTorus(major, minor, int(p.integer("majorSegments", 96)),
                              int(p.integer("minorSegments", 48)));
      } else if (type == "sphere") {
        inst.mesh = makeSphere(p.positive("radius", 1.0), int(p.integer("segments", 48)));
      } else {
        inst.mesh = makeQuad(p.positive("size", 1.0));
      }
    } catch (const SceneError& e) {
      p.fail(p.pointer(), e.what());
    }
    p.finish();
    inst.source = "procedural:" + type;
  }
  if (r.has("transform")) core::transformMesh(inst.mesh, readTransform(r.object("transform")));
  inst.color = r.color("color", Vec3(0.8f));
  r.finish();
  try {
    core::validateMesh(inst.mesh, inst.source);
  } catch (const SceneError& e) {
    r.fail(r.pointer(), e.what());
  }
  return inst;
}

IntegratorSettings readIntegrator(JsonReader r) {
  IntegratorSettings s;
  s.stepVoxels = r.positive("step", s.stepVoxels);
  if (r.has("opacityUnit")) s.opacityUnit = r.positive("opacityUnit");
  const std::string model = r.choice("opacityModel", {"opacity", "extinction"}, std::string("opacity"));
  s.opacityModel = model == "opacity" ? volume::OpticalModel::Kind::Opacity : volume::OpticalModel::Kind::Extinction;
  s.extinctionScale = r.positive("extinctionScale", s.extinctionScale, /*allowZero=*/true);
  s.transparencyThreshold = r.positive("transparencyThreshold", s.transparencyThreshold, true);
  if (s.transparencyThreshold > 1.0) r.fail(r.pointerOf("transparencyThreshold"), "expected a value in [0, 1]");
  s.maxSubdivisionDepth = int(r.integer("maxSubdivisionDepth", s.maxSubdivisionDepth));
  if (s.maxSubdivisionDepth < 0 || s.maxSubdivisionDepth > 30)
    r.fail(r.pointerOf("maxSubdivisionDepth"), "expected an integer in [0, 30]");
  s.maxSamplesPerRay = r.integer("maxSamplesPerRay", s.maxSamplesPerRay);
  if (s.maxSamplesPerRay < 2) r.fail(r.pointerOf("maxSamplesPerRay"), "expected an integer >= 2");
  s.terminationTransparency = r.positive("terminationTransparency", s.terminationTransparency, true);
  if (s.terminationTransparency >= 1.0) r.fail(r.pointerOf("terminationTransparency"), "expected a value in [0, 1)");
  r.finish();
  return s;
}

OutputSettings readOutput(JsonReader r, const Context& ctx) {
  OutputSettings o;
  o.path = ctx.resolve(r.string("path", o.path));
  if (r.has("aovs")) {
    const json& a = r.require("aovs");
    if (!a.is_array()) r.fail(r.pointerOf("aovs"), "expected an array of AOV names");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string p = r.pointerOf("aovs") + "/" + std::to_string(i);
      if (!a[i].is_string()) r.fail(p, "expected \"samples\" or \"subdivisions\"");
      const std::string name = a[i].get<std::string>();
      if (name == "samples") o.aovs.samples = true;
      else if (name == "subdivisions") o.aovs.subdivisions = true;
      else r.fail(p, "unknown AOV '" + name + "' (expected \"samples\" or \"subdivisions\")");
    }
  }
  r.finish();
  return o;
}

}  // namespace

Scene parseScene(const std::string& text, const std::string& path) {
  Context ctx{path, fs::path(path).parent_path()};
  json root;
  try {
    root = json::parse(text, nullptr, /*allow_exceptions=*/true, /*ignore_comments=*/true);
  } catch (const json::parse_error& e) {
    // Turn the byte offset into line:column for the message.
    std::size_t line = 1, column = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
      if (text[i] == '\n') { ++line; column = 1; } else { ++column; }
    }
    std::string what = e.what();
    const auto pos = what.find("syntax error");
    throw SceneError(path + ":" + std::to_string(line) + ":" + std::to_string(column) +
                     ": malformed JSON: " + (pos == std::string::npos ? what : what.substr(pos)));
  }
  JsonReader r(root, "", path);
  Scene scene;
  scene.sourcePath = path;
  scene.camera = readCamera(r.object("camera"));
  if (r.has("volume")) scene.volume = readVolume(r.object("volume"), ctx);
  if (r.has("meshes")) {
    const json& meshes = r.require("meshes");
    if (!meshes.is_array()) r.fail("/meshes", "expected an array of mesh objects");
    for (std::size_t i = 0; i < meshes.size(); ++i)
      scene.meshes.push_back(readMesh(JsonReader(meshes[i], "/meshes/" + std::to_string(i), path), ctx));
  }
  scene.background = r.color("background", Vec3(0.0f));
  if (r.has("integrator")) scene.integrator = readIntegrator(r.object("integrator"));
  if (r.has("output")) scene.output = readOutput(r.object("output"), ctx);
  else scene.output.path = ctx.resolve(scene.output.path);
  r.finish();
  if (!scene.volume && scene.meshes.empty()) r.fail("/", "the scene has neither a volume nor meshes");
  return scene;
}

Scene loadScene(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw IoError(path + ": scene file not found");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open scene file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw IoError(path + ": cannot read scene file");
  return parseScene(text.str(), path);
}

}  // namespace mfrt::scenes
