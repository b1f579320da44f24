// Level-set grids (OpenVDB's GRID_LEVEL_SET class) are drawn as their zero surface by
// default (volume/level_set_surface.h), as vdb_render does: a sphere made by OpenVDB's
// createLevelSetSphere (radius 1, voxel 0.05) shows its silhouette at the analytic radius
// (every pixel centre more than one voxel inside is opaque, more than one voxel outside is
// empty) and rays hit it at the analytic depth within 0.1 voxel (the extracted mesh is
// OpenVDB's dual contouring of the sampled distance: flat faces between vertices on the
// interpolated zero set). `"levelSet": "volume"` renders it as a field again, and a
// transfer function without it is an error that says so.
#include <gtest/gtest.h>
#include <unistd.h>

#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "core/errors.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "tests/support/test_scenes.h"

namespace mfrt::scenes {
namespace {

namespace fs = std::filesystem;
constexpr double kRadius = 1.0, kVoxel = 0.05;

class LevelSet : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    openvdb::initialize();
    s_path = (fs::temp_directory_path() / ("mfrt-level-set-" + std::to_string(::getpid()) + ".vdb")).string();
    openvdb::FloatGrid::Ptr sphere =
        openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(float(kRadius), openvdb::Vec3f(0.0f), float(kVoxel));
    sphere->setName("surface");
    openvdb::io::File(s_path).write({sphere});
  }
  static void TearDownTestSuite() { fs::remove(s_path); }
  static std::string scene(const std::string& volumeExtra) {
    return R"({"camera": {"projection": "orthographic", "position": [0, 0, 5], "lookAt": [0, 0, 0],
                "frameWidth": 3, "resolution": [60, 60]},
               "filter": {"samples": 1},
               "volume": {"file": ")" + s_path + R"(", "grid": "surface")" + volumeExtra + "}}";
  }
  static std::string s_path;
};
std::string LevelSet::s_path;

/// Nearest hit of the ray origin + t dir with the mesh's triangles (Moller-Trumbore, double).
double nearestHit(const core::TriangleMesh& m, const DVec3& o, const DVec3& d) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 2 < m.indices.size(); i += 3) {
    const DVec3 a(m.positions[m.indices[i]]), b(m.positions[m.indices[i + 1]]), c(m.positions[m.indices[i + 2]]);
    const DVec3 e1 = b - a, e2 = c - a, p = glm::cross(d, e2);
    const double det = glm::dot(e1, p);
    if (std::abs(det) < 1e-14) continue;
    const DVec3 s = o - a;
    const double u = glm::dot(s, p) / det;
    if (u < 0.0 || u > 1.0) continue;
    const DVec3 q = glm::cross(s, e1);
    const double v = glm::dot(d, q) / det;
    if (v < 0.0 || u + v > 1.0) continue;
    const double t = glm::dot(e2, q) / det;
    if (t > 0.0) best = std::min(best, t);
  }
  return best;
}

TEST_F(LevelSet, SphereRendersAsItsSurfaceAtTheAnalyticRadiusAndDepth) {
  const Scene s = parseScene(scene(""), "level_set.json");
  ASSERT_FALSE(s.volume.has_value());  // drawn as a surface, not a fog
  ASSERT_EQ(s.meshes.size(), 1u);
  const core::TriangleMesh& mesh = s.meshes[0].mesh;
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const DVec3 p(mesh.positions[i]);
    ASSERT_NEAR(glm::length(p), kRadius, 0.1 * kVoxel) << "vertex " << i;
    ASSERT_GT(glm::dot(DVec3(mesh.normals[i]), glm::normalize(p)), 0.999) << "normal " << i;  // outward, radial
  }
  for (double b : {0.0, 0.3, 0.6, 0.8, 0.9}) {
    const DVec3 o(b * std::cos(0.3), b * std::sin(0.3), 5.0);
    const double t = nearestHit(mesh, o, DVec3(0.0, 0.0, -1.0));
    EXPECT_NEAR(t, 5.0 - std::sqrt(kRadius * kRadius - b * b), 0.1 * kVoxel) << "impact parameter " << b;
  }

  const RenderResult r = mfrt::testing::renderSceneText(scene(""), "level_set.json");
  int inside = 0, outside = 0;
  for (int y = 0; y < r.film.height(); ++y)
    for (int x = 0; x < r.film.width(); ++x) {
      const double px = -1.5 + 3.0 * (x + 0.5) / r.film.width(), py = 1.5 - 3.0 * (y + 0.5) / r.film.height();
      const double b = std::hypot(px, py);
      if (b < kRadius - kVoxel) {
        EXPECT_EQ(r.film.transparency(x, y), 0.0f) << x << "," << y;
        ++inside;
      } else if (b > kRadius + kVoxel) {
        EXPECT_EQ(r.film.transparency(x, y), 1.0f) << x << "," << y;
        ++outside;
      }
    }
  EXPECT_GT(inside, 1000);
  EXPECT_GT(outside, 1000);
}

TEST_F(LevelSet, VolumeRenderingIsAnOptInAndATransferFunctionAloneIsAnError) {
  const std::string table = R"(, "transferFunction": {"color": [[0, 1, 1, 1]], "opacity": [[-0.15, 0], [0.15, 1]]})";
  const Scene asVolume = parseScene(scene(R"(, "levelSet": "volume")" + table), "level_set.json");
  ASSERT_TRUE(asVolume.volume.has_value());
  EXPECT_TRUE(asVolume.meshes.empty());
  try {
    parseScene(scene(table), "level_set.json");
    FAIL() << "expected an error";
  } catch (const SceneError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("level_set.json: /volume/transferFunction"), std::string::npos) << what;
    EXPECT_NE(what.find("\"levelSet\": \"volume\""), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace mfrt::scenes
