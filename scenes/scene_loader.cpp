// Scene-file parsing with nlohmann::json; see scene_loader.h and docs/scene-format.md.
#include "scenes/scene_loader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <thread>
#include <filesystem>
#include <fstream>
#include <glm/gtc/matrix_transform.hpp>
#include <sstream>

#include "core/errors.h"
#include "core/memory_budget.h"
#include "scenes/json_reader.h"
#include "core/mesh_topology.h"
#include "core/ray.h"
#include "scenes/mesh_loader.h"
#include "volume/block_ranges.h"
#include "volume/extinction_bounds.h"
#include "volume/volume.h"
#include "scenes/volume_loader.h"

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

/// Largest |coordinate| of a mesh vertex (world units): see readMesh.
constexpr double kMaxMeshCoordinate = 0x1p40;
/// Largest |coordinate| of the camera position: below Embree's FLT_LARGE (1.8e18).
using core::kMaxRayOrigin;

core::Camera readCamera(JsonReader r) {
  core::Camera::Desc d;
  const std::string projection =
      r.choice("projection", {"perspective", "orthographic"}, std::string("perspective"));
  d.projection = projection == "perspective" ? core::Projection::Perspective
                                             : core::Projection::Orthographic;
  d.position = r.vec3("position");
  // Embree (surfaces, and the region boxes of every volume) asserts that a ray's origin lies
  // within +-FLT_LARGE (1.8e18) and aborts the process beyond (issue 19: a camera at 3e18).
  for (int a = 0; a < 3; ++a)
    if (!(std::abs(d.position[a]) <= kMaxRayOrigin)) {
      char text[200];
      std::snprintf(text, sizeof text, "component %g is beyond +-%.3g (2^60) world units, where the "
                    "ray tracer (Embree, single precision) cannot start rays; scale the scene down",
                    d.position[a], kMaxRayOrigin);
      r.fail(r.pointerOf("position") + "/" + std::to_string(a), text);
    }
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
    // Bounded before the int cast and the allocation: 1e9 segments must be a message, not
    // a truncated int or a bad_alloc (hard case 21). 2^24 vertices is far beyond any need.
    constexpr long long kMaxSegments = 4096, kMaxVertices = 1ll << 24;
    const auto segments = [&](const std::string& key, long long fallback) {
      const long long n = p.integer(key, fallback);
      if (n < 3 || n > kMaxSegments)
        p.fail(p.pointerOf(key), "expected an integer in [3, " + std::to_string(kMaxSegments) + "]");
      return int(n);
    };
    int nMajor = 0, nMinor = 0, n = 0;
    if (type == "torus") {
      nMajor = segments("majorSegments", 96);
      nMinor = segments("minorSegments", 48);
      if ((long long)nMajor * nMinor > kMaxVertices)
        p.fail(p.pointer(), "majorSegments x minorSegments exceeds 2^24 vertices");
    } else if (type == "sphere") {
      n = segments("segments", 48);
      if ((long long)(n + 1) * (2 * n + 1) > kMaxVertices)
        p.fail(p.pointerOf("segments"), "too many segments (more than 2^24 vertices)");
    }
    try {
      if (type == "torus") {
        const double major = p.positive("majorRadius", 1.0), minor = p.positive("minorRadius", 0.25);
        inst.mesh = makeTorus(major, minor, nMajor, nMinor);
      } else if (type == "sphere") {
        inst.mesh = makeSphere(p.positive("radius", 1.0), n);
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
  if (r.has("material")) {
    JsonReader m = r.object("material");
    if (m.has("color")) {
      if (r.has("color")) m.fail(m.pointerOf("color"), "give the colour once: 'color' or 'material/color'");
      inst.color = m.color("color");
    }
    Material& mat = inst.material;
    mat.opacity = m.positive("opacity", mat.opacity, true);
    if (mat.opacity > 1.0) m.fail(m.pointerOf("opacity"), "expected a value in [0, 1]");
    mat.ambient = m.positive("ambient", mat.ambient, true);
    mat.diffuse = m.positive("diffuse", mat.diffuse, true);
    mat.specular = m.positive("specular", mat.specular, true);
    mat.specularColor = m.color("specularColor", mat.specularColor);
    mat.shininess = m.positive("shininess", mat.shininess);
    mat.twoSided = m.boolean("twoSided", mat.twoSided);
    m.finish();
  }
  r.finish();
  try {
    core::validateMesh(inst.mesh, inst.source);
  } catch (const SceneError& e) {
    r.fail(r.pointer(), e.what());
  }
  // Embree intersects in single precision: a triangle's plane distance is the product of
  // three coordinate differences, which overflows float beyond about 7e12, so farther meshes
  // lost hits (1e13) or vanished (1e15 and beyond), and their normals lit nothing (issue 19).
  // Within 2^40 a sphere renders as it does at the origin (HostileInput.HugeMeshCoordinates...).
  const Box3 b = core::meshBounds(inst.mesh);
  const double reach = std::max({std::abs(b.lower.x), std::abs(b.lower.y), std::abs(b.lower.z),
                                 std::abs(b.upper.x), std::abs(b.upper.y), std::abs(b.upper.z)});
  if (reach > kMaxMeshCoordinate) {
    char text[512];
    std::snprintf(text, sizeof text,
                  "mesh %s reaches %.3g world units from the origin (bounds [%.3g, %.3g, %.3g] to "
                  "[%.3g, %.3g, %.3g]); meshes must lie within +-%.3g (2^40) world units, where the "
                  "single-precision ray tracer (Embree) still hits and shades them; scale the scene down",
                  inst.source.c_str(), reach, b.lower.x, b.lower.y, b.lower.z, b.upper.x, b.upper.y,
                  b.upper.z, kMaxMeshCoordinate);
    r.fail(r.pointer(), text);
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
  s.adaptiveRule = r.choice("adaptive", {"transparencyDifference", "errorEstimate"},
                            std::string("transparencyDifference")) == "errorEstimate"
                       ? core::AdaptiveRule::ErrorEstimate
                       : core::AdaptiveRule::TransparencyDifference;
  s.errorTolerance = r.positive("errorTolerance", s.errorTolerance);
  s.featureVoxels = r.positive("featureVoxels", s.featureVoxels, /*allowZero=*/true);
  s.maxSamplesPerRay = r.integer("maxSamplesPerRay", s.maxSamplesPerRay);
  if (s.maxSamplesPerRay < 2) r.fail(r.pointerOf("maxSamplesPerRay"), "expected an integer >= 2");
  s.terminationTransparency = r.positive("terminationTransparency", s.terminationTransparency, true);
  if (s.terminationTransparency >= 1.0) r.fail(r.pointerOf("terminationTransparency"), "expected a value in [0, 1)");
  s.riemann = r.choice("quadrature", {"linear", "riemann"}, std::string("linear")) == "riemann";
  const std::string skipping =
      r.choice("emptySpaceSkipping", {"decoder", "bounds", "off"}, std::string("decoder"));
  s.emptySpaceSkipping = skipping == "decoder"  ? EmptySpaceSkipping::Decoder
                         : skipping == "bounds" ? EmptySpaceSkipping::Bounds
                                                : EmptySpaceSkipping::Off;
  const std::string access =
      r.choice("voxelAccess", {"bricks", "nanovdb", "openvdb"}, std::string("bricks"));
  s.voxelAccess = access == "bricks"    ? VoxelAccess::Bricks
                  : access == "nanovdb" ? VoxelAccess::NanoVdb
                                        : VoxelAccess::OpenVdb;
  s.kernel = r.choice("kernel", {"specialised", "all-effects"}, std::string("specialised")) ==
                     "specialised"
                 ? KernelChoice::Specialised
                 : KernelChoice::AllEffects;
  s.simd = r.boolean("simd", s.simd);
  r.finish();
  return s;
}

FilterSettings readFilter(JsonReader r) {
  FilterSettings f;
  const std::string type =
      r.choice("type", {"box", "tent", "gaussian", "tensor"}, std::string("box"));
  f.type = type == "box"        ? FilterSettings::Type::Box
           : type == "tent"     ? FilterSettings::Type::Tent
           : type == "gaussian" ? FilterSettings::Type::Gaussian
                                : FilterSettings::Type::Tensor;
  f.samples = int(r.integer("samples", f.samples));
  if (f.samples < 1 || f.samples > 64) r.fail(r.pointerOf("samples"), "expected an integer in [1, 64]");
  f.sigma = r.positive("sigma", f.sigma);
  if (f.sigma > 16.0) r.fail(r.pointerOf("sigma"), "expected at most 16 pixels");
  f.radius = r.positive("radius", f.radius, /*allowZero=*/true);
  if (f.radius > 16.0) r.fail(r.pointerOf("radius"), "expected at most 16 pixels");
  f.maxCorrection = r.positive("maxCorrection", f.maxCorrection);
  if (r.has("neighbourThreshold")) {
    // The neighbour rule chooses between the centre ray and the explicit N x N kernel.
    if (f.type == FilterSettings::Type::Tensor)
      r.fail(r.pointerOf("neighbourThreshold"),
             "applies to the explicit kernels (box, tent, gaussian); the tensor filter's adaptive "
             "limit is 'maxCorrection'");
    f.neighbourThreshold = r.positive("neighbourThreshold", std::nullopt, /*allowZero=*/true);
    if (f.samples < 2)
      r.fail(r.pointerOf("samples"),
             "expected samples >= 2 with 'neighbourThreshold' (a refined pixel traces samples x "
             "samples rays; with 1 it is the centre ray)");
  }
  r.finish();
  return f;
}

core::Light readLight(JsonReader r) {
  core::Light l;
  const std::string type = r.choice("type", {"directional", "point"});
  if (type == "directional") {
    l.kind = core::Light::Kind::Directional;
    const DVec3 d = r.vec3("direction");
    if (!(glm::length(d) > 0.0)) r.fail(r.pointerOf("direction"), "expected a non-zero vector");
    l.direction = glm::normalize(d);
  } else {
    l.kind = core::Light::Kind::Point;
    l.position = r.vec3("position");
  }
  l.color = r.color("color", Vec3(1.0f));
  l.intensity = r.positive("intensity", 1.0, true);
  r.finish();
  return l;
}

ShadowSettings readShadows(JsonReader r) {
  ShadowSettings s;
  const std::string m = r.choice("method", {"rays", "field"}, std::string("rays"));
  s.method = m == "rays" ? ShadowSettings::Method::Rays : ShadowSettings::Method::Field;
  s.stepVoxels = r.positive("step", s.stepVoxels);
  const long long n = r.integer("fieldResolution", s.fieldResolution);
  if (n < 2 || n > 1024) r.fail(r.pointerOf("fieldResolution"), "expected an integer in [2, 1024]");
  s.fieldResolution = int(n);
  const std::string skipping = r.choice("skipping", {"auto", "boxes", "bounds"}, std::string("auto"));
  s.skipping = skipping == "auto"    ? ShadowSettings::Skipping::Auto
               : skipping == "boxes" ? ShadowSettings::Skipping::Boxes
                                     : ShadowSettings::Skipping::Bounds;
  r.finish();
  return s;
}

/// A clip entry: a plane {point, normal} or a closed mesh {mesh: <mesh object>, keep}.
void readClip(JsonReader r, const Context& ctx, Scene& scene) {
  if (r.has("mesh")) {
    ClipMesh c;
    const MeshInstance m = readMesh(r.object("mesh"), ctx);
    c.mesh = m.mesh;
    c.source = m.source;
    // Inside/outside follows the parity of crossings, which only a closed mesh has: an open
    // one would flip the kept side along some rays and not others (issue 19).
    const core::BoundaryEdges open = core::findBoundaryEdges(c.mesh);
    if (open.count > 0) {
      std::ostringstream msg;
      msg.precision(6);
      const Vec3 &a = open.exampleFrom, &b = open.exampleTo;
      msg << "clip mesh " << m.source << " is not closed: " << open.count
          << " boundary edge" << (open.count == 1 ? "" : "s")
          << " (used by an odd number of triangles), e.g. from (" << a.x << ", " << a.y << ", "
          << a.z << ") to (" << b.x << ", " << b.y << ", " << b.z
          << "); a clip mesh must be closed (every edge shared by two triangles)";
      r.fail(r.pointerOf("mesh"), msg.str());
    }
    c.keepInside = r.choice("keep", {"inside", "outside"}, std::string("outside")) == "inside";
    if (!scene.clipMeshes.empty() && scene.clipMeshes.front().keepInside != c.keepInside)
      r.fail(r.pointerOf("keep"), "every clip mesh must keep the same side");
    r.finish();
    scene.clipMeshes.push_back(std::move(c));
    return;
  }
  ClipPlane c;
  c.point = r.vec3("point");
  const DVec3 n = r.vec3("normal");
  if (!(glm::length(n) > 0.0)) r.fail(r.pointerOf("normal"), "expected a non-zero vector");
  c.normal = glm::normalize(n);
  r.finish();
  scene.clipPlanes.push_back(c);
}

OutputSettings readOutput(JsonReader r, const Context& ctx) {
  OutputSettings o;
  o.path = ctx.resolve(r.string("path", o.path));
  o.alpha = r.boolean("alpha", o.alpha);
  if (r.has("aovs")) {
    const json& a = r.require("aovs");
    if (!a.is_array()) r.fail(r.pointerOf("aovs"), "expected an array of AOV names");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string p = r.pointerOf("aovs") + "/" + std::to_string(i);
      constexpr const char* kAovNames = "\"samples\", \"subdivisions\", \"depth\", \"normal\" or \"error\"";
      if (!a[i].is_string()) r.fail(p, std::string("expected ") + kAovNames);
      const std::string name = a[i].get<std::string>();
      if (name == "samples") o.aovs.samples = true;
      else if (name == "subdivisions") o.aovs.subdivisions = true;
      else if (name == "depth") o.aovs.depth = true;
      else if (name == "normal") o.aovs.normal = true;
      else if (name == "error") o.aovs.error = true;
      else r.fail(p, "unknown AOV '" + name + "' (expected " + kAovNames + ")");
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
    root = json::parse(text, jsonParseChecks(path), /*allow_exceptions=*/true, /*ignore_comments=*/true);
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
  } catch (const json::exception& e) {
    // Not a syntax error but still unparseable, e.g. out_of_range 406 for 1e400.
    throw SceneError(path + ": malformed JSON: " + e.what());
  }
  JsonReader r(root, "", path);
  Scene scene;
  scene.sourcePath = path;
  scene.camera = readCamera(r.object("camera"));
  // Dependency order: the lights and the integrator settings before the volume, whose decoder
  // shadow fields are computed once, under those lights with that optical model.
  if (r.has("lights")) {
    const json& lights = r.require("lights");
    if (!lights.is_array()) r.fail("/lights", "expected an array of light objects");
    if (lights.size() > core::kMaxLights)
      r.fail("/lights", "at most " + std::to_string(core::kMaxLights) + " lights");
    for (std::size_t i = 0; i < lights.size(); ++i)
      scene.lights.push_back(readLight(JsonReader(lights[i], "/lights/" + std::to_string(i), path)));
  }
  if (r.has("integrator")) scene.integrator = readIntegrator(r.object("integrator"));
  if (r.has("volume")) {
    std::optional<core::TriangleMesh> surface;  // a level set drawn as its zero surface
    VolumeDesc v = readVolumeObject(r.object("volume"), ctx.folder.string(),
                                    VolumeContext{&scene.lights, &scene.integrator, &surface});
    if (surface) {
      MeshInstance m;
      m.mesh = std::move(*surface);
      m.source = v.source + " (level set surface)";
      core::validateMesh(m.mesh, m.source);
      scene.meshes.push_back(std::move(m));
    } else {
      scene.volume = std::move(v);
    }
  }
  if (r.has("meshes")) {
    const json& meshes = r.require("meshes");
    if (!meshes.is_array()) r.fail("/meshes", "expected an array of mesh objects");
    for (std::size_t i = 0; i < meshes.size(); ++i)
      scene.meshes.push_back(readMesh(JsonReader(meshes[i], "/meshes/" + std::to_string(i), path), ctx));
  }
  if (r.has("shadows")) {
    scene.shadows = readShadows(r.object("shadows"));
    if (scene.lights.empty()) r.fail("/shadows", "shadows need 'lights'");
  }
  if (r.has("clip")) {
    const json& clip = r.require("clip");
    if (!clip.is_array()) r.fail("/clip", "expected an array of {\"point\", \"normal\"} planes");
    for (std::size_t i = 0; i < clip.size(); ++i)
      readClip(JsonReader(clip[i], "/clip/" + std::to_string(i), path), ctx, scene);
  }
  scene.background = r.color("background", Vec3(0.0f));
  // No `filter`: the anti-aliased default (FilterSettings::sceneFileDefault()).
  scene.filter = r.has("filter") ? readFilter(r.object("filter")) : FilterSettings::sceneFileDefault();
  if (r.has("output")) scene.output = readOutput(r.object("output"), ctx);
  if (scene.output.aovs.error && scene.filter.type == FilterSettings::Type::Tensor)
    r.fail("/output/aovs", "the error AOV estimates the error along rays; the tensor filter (filter.type = "
                           "tensor) composites a neighbourhood instead: use an explicit filter");
  else scene.output.path = ctx.resolve(scene.output.path);
  r.finish();
  if (!scene.volume && scene.meshes.empty()) r.fail("/", "the scene has neither a volume nor meshes");
  // The block ranges of the final fields, once per load, for empty-space skipping (and the
  // extinction bounds' share of the estimate).
  if (scene.volume) scene.volume->blockRanges = volume::computeBlockRanges(*scene.volume->fields);
  checkRenderMemory(scene);  // before the film, shadow grids and extinction bounds are allocated
  return scene;
}

namespace {

struct MemoryParts {
  double film = 0.0, writer = 0.0, shadow = 0.0, extinction = 0.0;
  double total() const { return film + writer + shadow + extinction; }
};

MemoryParts renderMemory(const Scene& scene) {
  MemoryParts m;
  const double pixels = double(scene.camera.width()) * double(scene.camera.height());
  const int aovs = int(scene.output.aovs.samples) + int(scene.output.aovs.subdivisions) +
                   int(scene.output.aovs.depth) + 3 * int(scene.output.aovs.normal) + int(scene.output.aovs.error);
  m.film = pixels * (sizeof(Vec4) + sizeof(float) * (1 + aovs));
  m.writer = pixels * sizeof(float) * (5 + aovs);  // EXR's interleaved float channels (PNG: 4)
  if (scene.shadows.method == ShadowSettings::Method::Field && scene.volume && !scene.lights.empty()) {
    // buildShadowGrids() (scenes/light_visibility.cpp): n_k = max(2, ceil(res * extent_k / longest) + 1).
    const Box3 box = scene.volume->fields->worldBounds();
    const DVec3 extent = box.upper - box.lower;
    const double longest = std::max({extent.x, extent.y, extent.z});
    const int res = std::max(2, scene.shadows.fieldResolution);
    double points = 1.0;
    for (int k = 0; k < 3; ++k)
      points *= longest > 0.0 ? std::max(2.0, std::ceil(res * extent[k] / longest) + 1.0) : 2.0;
    m.shadow = double(scene.lights.size()) * points * sizeof(float);
  }
  // FrameSetup builds per-block (and per-sub-block) extinction bounds for the error-controlled rule with decoder
  // skipping (scenes/frame_setup.cpp); their size follows from the block ranges alone.
  if (scene.volume && scene.volume->blockRanges &&
      scene.integrator.emptySpaceSkipping == EmptySpaceSkipping::Decoder &&
      scene.integrator.adaptiveRule == core::AdaptiveRule::ErrorEstimate &&
      scene.integrator.maxSubdivisionDepth > 0)
    m.extinction = volume::ExtinctionBounds::estimateBytes(
        *scene.volume->blockRanges,
        volume::ExtinctionBounds::subBlocksPossible(*scene.volume->fields, *scene.volume->classifier));
  return m;
}

}  // namespace

double estimateRenderMemory(const Scene& scene) { return renderMemory(scene).total(); }

void checkRenderMemory(const Scene& scene) {
  const MemoryParts m = renderMemory(scene);
  std::string what = (scene.sourcePath.empty() ? std::string("scene") : scene.sourcePath) + ": a " +
                     std::to_string(scene.camera.width()) + "x" + std::to_string(scene.camera.height()) +
                     " frame (film " + core::formatBytes(m.film) + ", image writer " +
                     core::formatBytes(m.writer);
  if (m.shadow > 0.0)
    what += ", shadow fields of " + std::to_string(scene.lights.size()) + " light(s) at fieldResolution " +
            std::to_string(scene.shadows.fieldResolution) + " " + core::formatBytes(m.shadow);
  if (m.extinction > 0.0) what += ", extinction bounds " + core::formatBytes(m.extinction);
  core::requireMemory(m.total(), what + ")");
}

std::string sampleCapWarning(const Scene& scene, int threads) {
  if (!scene.volume) return {};
  const Box3 box = scene.volume->fields->worldBounds();
  if (box.empty()) return {};
  const double diagonal = glm::length(box.upper - box.lower);
  const double step = scene.worldStep();
  if (!(step > 0.0) || !std::isfinite(diagonal)) return {};
  const double perRay = diagonal / step;
  const double cap = double(scene.integrator.maxSamplesPerRay);
  if (!(perRay > cap)) return {};
  const double rays = double(scene.camera.width()) * scene.camera.height() *
                      std::max(1, scene.filter.samples) * std::max(1, scene.filter.samples);
  const unsigned cores = threads > 0 ? unsigned(threads) : std::max(1u, std::thread::hardware_concurrency());
  const double seconds = rays * cap / (1e7 * cores);
  char text[512];
  std::snprintf(text, sizeof text,
                "integrator.step (%.3g world units) needs up to %.3g samples per ray across the volume "
                "(diagonal %.3g), beyond integrator.maxSamplesPerRay %.0f: rays through the volume stop "
                "at the cap; the frame takes up to %.3g samples, about %.0f s at 10 M samples/s on "
                "%u thread(s)",
                step, perRay, diagonal, cap, rays * cap, seconds, cores);
  return text;
}

Scene loadScene(const std::string& path) {
  return parseScene(readSceneText(path), path);
}

core::Camera parseCameraObject(const nlohmann::json& camera, const std::string& path) {
  return readCamera(JsonReader(camera, "/camera", path));
}

IntegratorSettings parseIntegratorObject(const nlohmann::json& integrator, const std::string& path) {
  return readIntegrator(JsonReader(integrator, "/integrator", path));
}

}  // namespace mfrt::scenes
