// Issue 9, "Geometry and rays" (cases 10-16): ray/box slabs, Embree ray setup and surface
// queries at their edge cases, and whole frames where only a render shows the failure (far
// origins, rotated grids). RayBox.* and RegionScene.* in tests/core, tests/accel cover the
// generic cases. Index: tests/hardcases/README.md.
#include <gtest/gtest.h>

#include <openvdb/openvdb.h>

#include <cfenv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <glm/gtc/matrix_transform.hpp>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "accel/device.h"
#include "accel/region_scene.h"
#include "accel/surface_scene.h"
#include "core/ray_box.h"
#include "core/ray_marcher.h"
#include "scenes/mesh_loader.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "tests/accel/embree_precision.h"
#include "tests/hardcases/hardcase_util.h"
#include "volume/volume.h"
#include "volume/volume_integrator.h"

namespace mfrt {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using core::Ray;

// Case 10. Origin exactly on a surface, inside the volume, inside a closed mesh.
TEST(HardGeometry, Case10OriginOnSurfaceInsideVolumeAndInsideMesh) {
  accel::Device device;
  const core::TriangleMesh quad = scenes::makeQuad(2.0);  // z = 0
  accel::SurfaceScene quads(device, {&quad});
  const accel::SurfaceHit onSurface = quads.intersect(Ray{DVec3(0.2, 0.1, 0.0), DVec3(0, 0, -1)}, 0.0, kInf);
  ASSERT_TRUE(onSurface.hit()) << "a ray starting on the surface hits it at t = 0";
  EXPECT_NEAR(onSurface.t, 0.0, testutil::embreeDistanceTolerance(0.0, 0.2));  // float ulps, any ISA

  accel::RegionScene regions(device, {Box3{DVec3(-1.0), DVec3(1.0)}});
  std::vector<core::Interval> iv;
  regions.intervals(Ray{DVec3(0.1, 0.2, 0.3), DVec3(0, 0, 1)}, 0.0, kInf, iv);
  ASSERT_EQ(iv.size(), 1u);
  EXPECT_EQ(iv[0].tNear, 0.0);  // inside: the interval starts at the origin
  EXPECT_DOUBLE_EQ(iv[0].tFar, 0.7);

  const core::TriangleMesh sphere = scenes::makeSphere(1.0, 32);
  accel::SurfaceScene spheres(device, {&sphere});
  for (int i = 0; i < 32; ++i) {
    const double a = 0.2 * i;
    const DVec3 d = glm::normalize(DVec3(std::cos(a), std::sin(1.7 * a), std::sin(a)));
    const accel::SurfaceHit hit = spheres.intersect(Ray{DVec3(0.05, -0.1, 0.02), d}, 0.0, kInf);
    ASSERT_TRUE(hit.hit()) << "inside a closed mesh every ray hits it, i=" << i;
    EXPECT_GT(hit.t, 0.85);
    EXPECT_LT(hit.t, 1.15);
  }
}

// Case 11. Grazing the shared diagonal of a quad's two triangles; a ray in the triangle's
// plane; two coincident copies of a surface. Closest hit reports one hit each; terminates.
TEST(HardGeometry, Case11SharedEdgeCoplanarAndDuplicateSurfaces) {
  accel::Device device;
  const core::TriangleMesh quad = scenes::makeQuad(2.0);  // diagonal from (-1,-1) to (1,1)
  accel::SurfaceScene one(device, {&quad});
  for (int i = 0; i <= 20; ++i) {
    const double s = -0.95 + 0.095 * i;  // points exactly on the shared edge x = y
    const accel::SurfaceHit hit = one.intersect(Ray{DVec3(s, s, 3.0), DVec3(0, 0, -1)}, 0.0, kInf);
    ASSERT_TRUE(hit.hit()) << "no crack along the shared edge at s=" << s;
    EXPECT_NEAR(hit.t, 3.0, testutil::embreeDistanceTolerance(3.0)) << s;  // float ulps, any ISA
  }
  // Coplanar with the triangles: Embree may report a hit or a miss, but nothing else.
  const accel::SurfaceHit coplanar = one.intersect(Ray{DVec3(-3.0, 0.1, 0.0), DVec3(1, 0, 0)}, 0.0, kInf);
  EXPECT_TRUE(!coplanar.hit() || std::isfinite(coplanar.t));

  accel::SurfaceScene two(device, {&quad, &quad});
  const accel::SurfaceHit dup = two.intersect(Ray{DVec3(0.3, -0.4, 2.0), DVec3(0, 0, -1)}, 0.0, kInf);
  ASSERT_TRUE(dup.hit());
  EXPECT_NEAR(dup.t, 2.0, testutil::embreeDistanceTolerance(2.0));
  EXPECT_LT(dup.meshId, 2u);
}

// Case 12. Degenerate (zero-area) triangles are accepted and never hit; geometry 1e7 units
// from the origin is hit at the right distance by every pixel (no speckle).
TEST(HardGeometry, Case12DegenerateTrianglesAndFarGeometry) {
  accel::Device device;
  core::TriangleMesh m = scenes::makeQuad(2.0);
  m.positions.push_back(Vec3(0.0f, 0.0f, 1.0f));
  m.normals.push_back(Vec3(0.0f, 0.0f, 1.0f));
  m.indices.insert(m.indices.end(), {4, 4, 4, 0, 4, 0});  // a point and a line "triangle"
  core::validateMesh(m, "degenerate");
  accel::SurfaceScene s(device, {&m});
  const accel::SurfaceHit h = s.intersect(Ray{DVec3(0.0, 0.0, 3.0), DVec3(0, 0, -1)}, 0.0, kInf);
  ASSERT_TRUE(h.hit());
  EXPECT_NEAR(h.t, 3.0, testutil::embreeDistanceTolerance(3.0));

  const std::string text = R"({
    "camera": { "position": [1e7, 1e7, 1e7], "lookAt": [1e7, 1e7, 0], "fovY": 10, "resolution": [24, 24] },
    "meshes": [ { "procedural": { "type": "quad", "size": 1e6 },
                  "transform": { "translate": [1e7, 1e7, 9999996] } } ] })";
  const scenes::Scene scene = scenes::parseScene(text, "far.json");
  const scenes::Renderer renderer(scene);
  const scenes::RenderResult r = renderer.render(hardcases::oneThread());
  EXPECT_EQ(r.stats.surfaceHits, r.stats.rays) << "every pixel hits the far quad";
  const Vec4 ref = r.film.rgba(0, 0);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 24; ++x) {
      EXPECT_EQ(r.film.transparency(x, y), 0.0f);
      EXPECT_NEAR(r.film.rgba(x, y).a, 1.0f, 1e-6f);
      EXPECT_NEAR(r.film.rgba(x, y).r, ref.r, 0.01f) << x << "," << y;
    }
}

// Case 12, lighting part: shadow rays from surfaces and volume samples 1e7 units from the
// origin. Each frame is rendered at the origin and translated by (1e7, 1e7, 1e7) (float vertices
// there are 1 unit apart) and every pixel is checked against an analytic ray cast of the ideal
// shapes; pixels within `margin` of an edge or shadow boundary (tessellation, rounding) are
// skipped. Directional light, ambient 0, white: a lit point shows cos(n, l), a shadowed or
// back-facing one 0. No acne: no lit point is darkened by its own surface. No leak: a thin
// occluder 40 units (40 float ulps at 1e7) above the floor still casts its shadow there.
struct AnalyticShape {
  bool sphere;    // else a horizontal square (normal +y)
  DVec3 center;   // relative to the scene offset
  double size;    // sphere radius, square half-width
  // Ray parameter of the hit with the shape grown by `grow` (< 0: shrunk), or -1.
  double hit(const DVec3& o, const DVec3& d, double grow) const {
    if (sphere) {
      const DVec3 oc = o - center;
      const double b = glm::dot(oc, d), r = size + grow;
      const double disc = b * b - (glm::dot(oc, oc) - r * r);
      if (disc < 0.0) return -1.0;
      const double t = -b - std::sqrt(disc);
      return t > 1e-9 * (1.0 + glm::length(oc)) ? t : -1.0;
    }
    if (d.y == 0.0) return -1.0;
    const double t = (center.y - o.y) / d.y;
    const DVec3 p = o + t * d;
    const double h = size + grow;
    return t > 1e-9 && std::abs(p.x - center.x) <= h && std::abs(p.z - center.z) <= h ? t : -1.0;
  }
};

// Expected red value of the pixel whose ray (relative to the offset) is o + t d, or -1 when
// the pixel is within `margin` of a boundary (the answer changes with the shapes grown or shrunk).
double expectedShade(const std::vector<AnalyticShape>& shapes, const DVec3& o, const DVec3& d,
                     const DVec3& toLight, double margin) {
  double answer[2];
  for (int k = 0; k < 2; ++k) {
    const double grow = k ? margin : -margin;
    double tBest = kInf;
    int best = -1;
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      const double t = shapes[i].hit(o, d, grow);
      if (t > 0.0 && t < tBest) tBest = t, best = int(i);
    }
    if (best < 0) return -1.0;
    const AnalyticShape& s = shapes[std::size_t(best)];
    const DVec3 p = o + tBest * d;
    const DVec3 n = s.sphere ? glm::normalize(p - s.center) : DVec3(0, 1, 0);
    const double cosine = glm::dot(n, toLight);
    if (cosine < 0.1) {
      if (cosine > -0.1) return -1.0;  // near the terminator: tessellation decides
      answer[k] = 0.0;
      continue;
    }
    bool shadowed = false;
    for (std::size_t i = 0; i < shapes.size(); ++i)
      if (int(i) != best && shapes[i].hit(p, toLight, -grow) > 0.0) shadowed = true;
    answer[k] = shadowed ? 0.0 : cosine;
  }
  return answer[0] == answer[1] ? answer[0] : -1.0;
}

std::string num17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string vec17(const DVec3& v) {
  return "[" + num17(v.x) + ", " + num17(v.y) + ", " + num17(v.z) + "]";
}

// Renders `shapes` (the first one the floor) seen orthographically from above the point `look`,
// all translated by `offset`, shadow rays on; checks every pixel not within `margin` of an edge.
// Returns the numbers of lit and dark pixels checked.
std::pair<int, int> checkLitFrame(const std::vector<AnalyticShape>& shapes, const DVec3& offset, const DVec3& look,
                  double frameWidth, const DVec3& travel, double margin) {
  std::string meshes;
  for (const AnalyticShape& s : shapes) {
    meshes += std::string(meshes.empty() ? "" : ", ") + R"({"procedural": )" +
              (s.sphere ? R"({"type": "sphere", "radius": )" + num17(s.size) + R"(, "segments": 96})"
                        : R"({"type": "quad", "size": )" + num17(2.0 * s.size) + "}") +
              R"(, "transform": {"translate": )" + vec17(offset + s.center) +
              (s.sphere ? "" : R"(, "rotate": [-90, 1, 0, 0])") +
              R"(}, "color": [1, 1, 1], "material": {"ambient": 0}})";
  }
  const std::string text = R"({"camera": {"projection": "orthographic", "position": )" +
                           vec17(offset + look + DVec3(0, 5000, 0)) + R"(, "lookAt": )" +
                           vec17(offset + look) + R"(, "up": [0, 0, -1], "frameWidth": )" +
                           num17(frameWidth) + R"(, "resolution": [64, 64]},
    "meshes": [)" + meshes + R"(],
    "lights": [{"type": "directional", "direction": )" + vec17(travel) + R"(}],
    "shadows": {"method": "rays"}})";
  const scenes::Scene scene = scenes::parseScene(text, "lit_far.json");
  const scenes::RenderResult r = scenes::Renderer(scene).render(hardcases::oneThread());
  EXPECT_GT(r.stats.shadowRays, 0u);
  const DVec3 toLight = -glm::normalize(travel);
  int lit = 0, dark = 0, wrong = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const Ray ray = scene.camera.generateRay(x + 0.5, y + 0.5);
      const double want = expectedShade(shapes, ray.origin - offset, glm::normalize(ray.direction),
                                        toLight, margin);
      if (want < 0.0) continue;
      ++(want > 0.0 ? lit : dark);
      const float got = r.film.rgba(x, y).r;
      // Lit: cos(n, l) up to the sphere's interpolated normals; shadowed: exactly 0.
      const bool ok = want == 0.0 ? got == 0.0f : std::abs(got - want) < 0.03;
      if (!ok && ++wrong <= 10)
        ADD_FAILURE() << "pixel " << x << "," << y << ": expected " << want << ", got " << got
                      << (want > 0.0 ? " (shadow acne)" : " (light leak)");
    }
  EXPECT_EQ(wrong, 0);
  return {lit, dark};
}

TEST(HardGeometry, Case12ShadowRaysFarFromTheOriginHaveNoAcneAndNoLeaks) {
  for (const DVec3 offset : {DVec3(0.0), DVec3(1e7)}) {
    SCOPED_TRACE("offset " + num17(offset.x));
    const double ulp = offset.x * 0x1p-23;  // float spacing there: 0 or ~1
    // A floor lit at 45 degrees and a sphere above it: the sphere's lit half is lit, its far
    // half dark, its shadow on the floor dark; the floor outside it lit.
    const AnalyticShape floor{false, DVec3(0.0), 4000.0};
    const AnalyticShape sphere{true, DVec3(-1500.0, 1200.0, 0.0), 1000.0};
    const auto [lit, dark] = checkLitFrame({floor, sphere}, offset, DVec3(0.0), 8000.0, DVec3(1, -1, 0), 60.0);
    EXPECT_GT(lit, 1500);
    EXPECT_GT(dark, 100);
    // A 200 x 200 occluder 40 units above the floor, light 30 degrees above the horizon: its
    // shadow reaches x in [-30.7, 169.3]; the part beyond the occluder's edge (x > 100) shows.
    // Shadow rays leave 8 float ulps above the floor, which moves the shadow's far edge by up
    // to 8 ulps / tan(30 deg) toward the occluder: the margin allows 20 ulps.
    const AnalyticShape occluder{false, DVec3(0.0, 40.0, 0.0), 100.0};
    const DVec3 travel(std::cos(M_PI / 6), -std::sin(M_PI / 6), 0.0);
    const auto [litFloor, shadow] =
        checkLitFrame({floor, occluder}, offset, DVec3(135.0, 0.0, 0.0), 160.0, travel, 4.0 + 20.0 * ulp);
    EXPECT_GT(litFloor, 500);
    EXPECT_GT(shadow, 300);
  }
}

// Case 12, volume part: a lit volume 1e7 units from the origin, shadow rays marched from its
// samples: the frame ends, is finite and matches the same scene at the origin.
TEST(HardGeometry, Case12LitVolumeFarFromTheOriginMatchesTheOrigin) {
  const auto render = [](const DVec3& offset) {
    const std::string text = R"({"camera": {"position": )" + vec17(offset + DVec3(300, 400, 3000)) +
                             R"(, "lookAt": )" + vec17(offset) + R"(, "fovY": 30, "resolution": [24, 24]},
      "volume": {"procedural": {"type": "blobs", "voxelSize": 20, "cutoff": 0.01,
                   "blobs": [{"center": )" + vec17(offset) + R"(, "radius": 400}]},
                 "transferFunction": {"range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.2]]},
                 "lighting": {"emissive": 0.1, "diffuse": 1, "specular": 0}},
      "lights": [{"type": "directional", "direction": [-1, -1, -1]}],
      "shadows": {"method": "rays"}, "filter": {"samples": 1}})";
    const scenes::Scene scene = scenes::parseScene(text, "lit_volume_far.json");
    return scenes::Renderer(scene).render(hardcases::oneThread());
  };
  const auto start = std::chrono::steady_clock::now();
  const scenes::RenderResult near = render(DVec3(0.0)), far = render(DVec3(1e7));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 60.0);
  EXPECT_GT(far.stats.shadowRays, 0u);
  EXPECT_EQ(far.stats.degenerateSteps, 0u);
  double maxDiff = 0.0, maxAlpha = 0.0;
  for (std::size_t i = 0; i < far.film.rgbaBuffer().size(); ++i)
    for (int c = 0; c < 4; ++c) {
      const float v = far.film.rgbaBuffer()[i][c];
      ASSERT_TRUE(std::isfinite(v));
      maxDiff = std::max(maxDiff, double(std::abs(v - near.film.rgbaBuffer()[i][c])));
      if (c == 3) maxAlpha = std::max(maxAlpha, double(v));
    }
  EXPECT_GT(maxAlpha, 0.2);
  EXPECT_LT(maxDiff, 1e-3);
}

// Case 13. +0/-0 direction components and origins on slab planes with FE_INVALID,
// FE_DIVBYZERO and FE_OVERFLOW trapping, in a death-test child: a SIGFPE fails the test
// instead of killing the suite. RayBox.NoFloatingPointExceptionsOnParallelRays checks the
// flags for the slab test alone; this runs slab, Embree ray setup, surface query and march.
void tracedWithTraps() {
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  accel::Device device;
  const Box3 box{DVec3(-1.0), DVec3(1.0)};
  accel::RegionScene regions(device, {box});
  const core::TriangleMesh quad = scenes::makeQuad(2.0);
  accel::SurfaceScene surfaces(device, {&quad});
  std::vector<core::Interval> iv;
  int hits = 0;
  for (double zero : {0.0, -0.0})
    for (double o : {-1.0, 0.0, 1.0, 0.5, 2.0})
      for (int axis = 0; axis < 3; ++axis)
        for (double sign : {1.0, -1.0}) {
          DVec3 d(zero), origin(zero);
          d[axis] = sign;
          origin[(axis + 1) % 3] = o;  // o = +-1: on a slab plane
          origin[(axis + 2) % 3] = -zero;
          origin[axis] = -2.0 * sign;
          const Ray ray{origin, d};
          const core::Interval slab = core::intersectBox(ray, box, 0.0, kInf);
          regions.intervals(ray, 0.0, kInf, iv);
          const bool inside = std::abs(o) <= 1.0;
          if (slab.empty() == inside) std::_Exit(3);  // wrong hit/miss
          if (iv.empty() == inside) std::_Exit(4);
          hits += surfaces.intersect(ray, 0.0, kInf).hit();
          core::FrontToBack acc;
          core::RayCounters c;
          core::MarchSettings ms;
          if (!slab.empty())
            core::march(slab, ms, [](double) { return core::OpticalSample{Vec3(1.0f), 0.5}; }, acc, c);
        }
  std::_Exit(hits > 0 ? 0 : 5);
}

TEST(HardGeometryDeathTest, Case13SignedZeroAndSlabPlaneOriginsWithTrapsEnabled) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(tracedWithTraps(), ::testing::ExitedWithCode(0), "");
}

// Case 14. An empty grid (no active voxels) and a ray to infinity past a sparse grid: no
// interval, no sample, fast.
TEST(HardGeometry, Case14EmptyGridAndRaysPastASparseGrid) {
  openvdb::initialize();
  const std::string dir = hardcases::tempDir("case14");
  openvdb::FloatGrid::Ptr empty = openvdb::FloatGrid::create(0.0f);
  empty->setName("density");
  openvdb::io::File(dir + "/empty.vdb").write({empty});
  const std::string text = R"({
    "camera": { "position": [0, 0, 4], "resolution": [16, 16] },
    "volume": { "file": "empty.vdb", "grid": "density", "transferFunction": {
      "range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 1]] } } })";
  const scenes::Scene scene = scenes::parseScene(text, dir + "/scene.json");
  const scenes::Renderer renderer(scene);
  const scenes::RenderResult r = renderer.render(hardcases::oneThread());
  EXPECT_EQ(r.stats.samples, 0u);
  for (float t : r.film.transparencyBuffer()) EXPECT_EQ(t, 1.0f);

  accel::Device device;
  accel::RegionScene sparse(device, {Box3{DVec3(-0.5), DVec3(0.5)}, Box3{DVec3(1e6), DVec3(1e6 + 1)}});
  std::vector<core::Interval> iv;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 10000; ++i)
    sparse.intervals(Ray{DVec3(0.0, 2.0, 0.0), glm::normalize(DVec3(1.0, 0.1 * (i % 7), 1.0))}, 0.0, kInf, iv);
  EXPECT_TRUE(iv.empty());
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
}

// Case 15. Far origin where t + step == t: the frame ends (bounded samples) and the rays are
// counted as degenerate (mfrt render warns; tests/hardcases/data_input_test.cpp checks the CLI).
// RayMarcher.DegenerateFarOriginStepTerminates covers the marcher alone.
TEST(HardGeometry, Case15FarOriginTerminatesAndIsCounted) {
  const std::string text = R"({
    "camera": { "position": [0, 0, 1e17], "fovY": 1e-15, "resolution": [4, 4] },
    "volume": { "procedural": { "type": "box", "lower": [-1, -1, -1], "upper": [1, 1, 1], "voxelSize": 0.1 },
                "transferFunction": { "range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.2]] } } })";
  const scenes::Scene scene = scenes::parseScene(text, "far.json");
  const scenes::Renderer renderer(scene);
  const auto start = std::chrono::steady_clock::now();
  const scenes::RenderResult r = renderer.render(hardcases::oneThread());
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 30.0);
  EXPECT_GT(r.stats.degenerateSteps, 0u);
  EXPECT_LE(r.stats.samples, r.stats.rays * 64);
  for (const Vec4& p : r.film.rgbaBuffer()) EXPECT_TRUE(std::isfinite(p.r) && std::isfinite(p.a));
}

// Case 16. A non-unit ray direction gives the same integral as the unit one (the integrator
// normalises); a grid rotated by 90 degrees about z holding the same world field gives the same
// image. Scaling the grid with the scene: CompositorScene.ScalingSceneAndOpacityUnitTogetherKeepsTheImage.
openvdb::FloatGrid::Ptr worldFieldGrid(bool rotated) {
  constexpr double kVoxel = 0.1;
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setName("density");
  auto xform = openvdb::math::Transform::createLinearTransform(kVoxel);
  if (rotated) xform->postRotate(M_PI / 2, openvdb::math::Z_AXIS);  // x' = -y, y' = x
  xform->postTranslate(openvdb::Vec3d(rotated ? 0.75 : -0.75, -0.75, -0.75));
  grid->setTransform(xform);
  auto acc = grid->getAccessor();
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < 16; ++j)
      for (int k = 0; k < 16; ++k) {
        const openvdb::Vec3d w = xform->indexToWorld(openvdb::Coord(i, j, k));
        acc.setValue(openvdb::Coord(i, j, k),
                     float(0.5 + 0.4 * std::sin(3.0 * w.x()) * std::cos(2.0 * w.y() + w.z())));
      }
  return grid;
}

TEST(HardGeometry, Case16NonUnitDirectionsAndRotatedGridsGiveTheSameImage) {
  openvdb::initialize();
  const std::string dir = hardcases::tempDir("case16");
  openvdb::io::File(dir + "/plain.vdb").write({worldFieldGrid(false)});
  openvdb::io::File(dir + "/rotated.vdb").write({worldFieldGrid(true)});
  const auto scene = [&](const std::string& file) {
    return scenes::parseScene(R"({
      "camera": { "position": [0.4, 0.3, 3], "fovY": 45, "resolution": [20, 20] },
      "volume": { "file": ")" + file + R"(", "transferFunction": {
        "range": [0, 1], "color": [[0, 1, 0.5, 0], [1, 0, 0.5, 1]], "opacity": [[0, 0], [1, 0.3]] } },
      "integrator": { "step": 0.5 } })", dir + "/scene.json");
  };
  const scenes::Scene a = scene("plain.vdb"), b = scene("rotated.vdb");
  const scenes::RenderResult ra = scenes::Renderer(a).render(hardcases::oneThread()), rb = scenes::Renderer(b).render(hardcases::oneThread());
  double maxDiff = 0.0;
  for (std::size_t i = 0; i < ra.film.rgbaBuffer().size(); ++i)
    for (int c = 0; c < 4; ++c)
      maxDiff = std::max(maxDiff, double(std::abs(ra.film.rgbaBuffer()[i][c] - rb.film.rgbaBuffer()[i][c])));
  EXPECT_LT(maxDiff, 1e-4);
  EXPECT_GT(ra.film.rgba(10, 10).a, 0.05f);

  // Non-unit directions through the integrator: same T and C as the unit ray.
  volume::OpticalModel model;
  model.opacityUnit = 0.1;
  volume::VolumeIntegrator integrator(*a.volume->fields, *a.volume->classifier, model);
  core::MarchSettings ms;
  ms.step = 0.05;
  ms.terminationTransparency = 0.0;
  const DVec3 origin(0.4, 0.3, 3.0), d = glm::normalize(DVec3(-0.1, -0.05, -1.0));
  const Box3 bounds = a.volume->fields->worldBounds();
  for (double scale : {1.0, 3.0, 0.01}) {
    const Ray ray{origin, d * scale};
    const core::Interval iv = core::intersectBox(ray, bounds, 0.0, kInf);
    core::FrontToBack acc;
    core::RayCounters c;
    integrator.integrate(ray, iv, ms, acc, c);
    static double t1 = -1.0;
    if (scale == 1.0) t1 = acc.transparency();
    EXPECT_NEAR(acc.transparency(), t1, 1e-9) << "scale " << scale;
    EXPECT_LT(acc.transparency(), 0.99);
  }
}

}  // namespace
}  // namespace mfrt
