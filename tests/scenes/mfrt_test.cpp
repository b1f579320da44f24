// The embedding API (scenes/mfrt.h): scenes built in code render what they should, tiles
// are bit-identical to the frame, cancel and progress behave as documented, several scenes
// render at once from different threads with the same result as one after another, and
// scene-file settings are read and changed by key.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <optional>
#include <thread>
#include <vector>

#include "scenes/mfrt.h"
#include "tests/support/films.h"
#include "volume/openvdb_interop.h"

namespace mfrt {
namespace {

/// A ball of density 1 (radius 0.5, voxel 0.05) in front of a grey quad covering the left
/// half of the view; camera on +z looking at the origin.
Scene ballScene(int width, int height, double cameraX = 0.0) {
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(0.0f);
  const double voxel = 0.05;
  grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
  auto acc = grid->getAccessor();
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j)
      for (int k = -10; k <= 10; ++k)
        if (i * i + j * j + k * k <= 100) acc.setValue(openvdb::Coord(i, j, k), 1.0f);

  Scene scene;
  core::Camera::Desc cam;
  cam.position = DVec3(cameraX, 0.0, 4.0);
  cam.lookAt = DVec3(0.0);
  cam.verticalFovDegrees = 30.0;
  cam.width = width;
  cam.height = height;
  scene.camera = core::Camera(cam);
  TransferFunction tf;
  tf.lo = 0.0;
  tf.hi = 1.0;
  tf.color = {{0.0, Vec3(1.0f, 0.5f, 0.2f)}};
  tf.opacity = {{0.0, 0.0f}, {1.0, 0.05f}};
  scene.volume = makeVolume(volume::volumeFromGrids({{"density", grid}}), tf);
  // Quad x in [-2, 0], y in [-2, 2] at z = -1.
  scene.meshes.push_back(makeMesh({{-2.f, -2.f, -1.f}, {0.f, -2.f, -1.f}, {0.f, 2.f, -1.f}, {-2.f, 2.f, -1.f}},
                                  {0, 1, 2, 0, 2, 3}, Vec3(0.5f)));
  scene.output.aovs.samples = true;
  return scene;
}

using testing::expectSameFilm;

TEST(Embedding, SceneBuiltInCodeRendersVolumeAndMesh) {
  const SceneRenderer r(ballScene(40, 30));
  const RenderResult frame = r.render(RenderOptions{2, 8, {}, 0.0});
  EXPECT_FALSE(frame.cancelled);
  EXPECT_EQ(frame.stats.rays, 40u * 30u);
  EXPECT_GT(frame.stats.samples, 0u);
  EXPECT_GT(frame.stats.surfaceHits, 0u);
  const core::Film& f = frame.film;
  // Top-right corner: nothing. Centre: the ball only. Left edge: the quad behind nothing.
  EXPECT_EQ(f.transparency(39, 0), 1.0f);
  EXPECT_EQ(f.rgba(39, 0), Vec4(0.0f));
  EXPECT_GT(f.transparency(21, 15), 0.0f);
  EXPECT_LT(f.transparency(21, 15), 0.9f);
  EXPECT_GT(f.samples(21, 15), 0.0f);
  EXPECT_EQ(f.transparency(0, 15), 0.0f);
  EXPECT_EQ(f.rgba(0, 15).a, 1.0f);
}

TEST(Embedding, TilesAreBitIdenticalToTheFrame) {
  const SceneRenderer r(ballScene(37, 23));
  const core::Film frame = r.render().film;
  std::vector<float> buffer(std::size_t(37) * 23 * 5, -1.0f);
  // Odd rectangles that cover the image exactly once, written into one full-size buffer.
  const int xs[] = {0, 13, 37}, ys[] = {0, 9, 17, 23};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) {
      const TileRect rect{xs[i], ys[j], xs[i + 1], ys[j + 1]};
      const TileResult t = r.renderTile(rect, &buffer[5 * (std::size_t(rect.y0) * 37 + rect.x0)], 37,
                                        RenderOptions{1, 4, {}, 0.0});
      EXPECT_FALSE(t.cancelled);
      EXPECT_EQ(t.stats.rays, std::uint64_t(rect.x1 - rect.x0) * (rect.y1 - rect.y0));
    }
  for (int y = 0; y < 23; ++y)
    for (int x = 0; x < 37; ++x) {
      const float* p = &buffer[5 * (std::size_t(y) * 37 + x)];
      ASSERT_EQ(Vec4(p[0], p[1], p[2], p[3]), frame.rgba(x, y)) << x << "," << y;
      ASSERT_EQ(p[4], frame.transparency(x, y)) << x << "," << y;
    }
}

TEST(Embedding, TileOutsideTheImageIsAnError) {
  const SceneRenderer r(ballScene(16, 16));
  std::vector<float> buffer(16 * 16 * 5);
  EXPECT_THROW(r.renderTile({0, 0, 17, 4}, buffer.data()), Error);
  EXPECT_THROW(r.renderTile({4, 4, 4, 8}, buffer.data()), Error);
  EXPECT_THROW(r.renderTile({0, 0, 4, 4}, buffer.data(), 3), Error);
  EXPECT_THROW(r.renderTile({0, 0, 4, 4}, nullptr), Error);
}

TEST(Embedding, CancelSkipsTheRemainingTiles) {
  const SceneRenderer r(ballScene(32, 32));
  RenderOptions now{1, 8, {}, 0.0, [] { return true; }};
  const RenderResult none = r.render(now);
  EXPECT_TRUE(none.cancelled);
  EXPECT_EQ(none.stats.rays, 0u);
  EXPECT_EQ(none.film.transparency(0, 16), 1.0f);  // cleared, although the quad is there

  std::atomic<int> asked{0};
  RenderOptions later{1, 8, {}, 0.0, [&] { return ++asked > 3; }};  // 16 tiles, 3 rendered
  const RenderResult some = r.render(later);
  EXPECT_TRUE(some.cancelled);
  EXPECT_EQ(some.stats.rays, 3u * 64u);

  RenderOptions never{2, 8, {}, 0.0, [] { return false; }};
  EXPECT_FALSE(r.render(never).cancelled);
}

TEST(Embedding, ProgressReachesOne) {
  const SceneRenderer r(ballScene(20, 20));
  std::atomic<int> calls{0};
  std::atomic<double> last{0.0};
  RenderOptions o{2, 8, [&](double f) {
                    ++calls;
                    double prev = last.load();
                    while (f > prev && !last.compare_exchange_weak(prev, f)) {}
                  }};
  r.render(o);
  EXPECT_EQ(calls.load(), 9);  // 3 x 3 tiles
  EXPECT_DOUBLE_EQ(last.load(), 1.0);
}

TEST(Embedding, SeveralScenesRenderAtOnceFromDifferentThreads) {
  std::vector<SceneRenderer> renderers;
  renderers.emplace_back(ballScene(33, 21, 0.0));
  renderers.emplace_back(ballScene(24, 24, 1.5));
  renderers.emplace_back(ballScene(17, 29, -2.0));
  std::vector<core::Film> sequential;
  for (const SceneRenderer& r : renderers) sequential.push_back(r.render(RenderOptions{1, 8, {}, 0.0}).film);

  // Each scene twice, six threads at once, each render with its own two-thread arena.
  std::vector<std::optional<RenderResult>> results(2 * renderers.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < results.size(); ++i)
    threads.emplace_back([&, i] { results[i] = renderers[i % renderers.size()].render(RenderOptions{2, 4, {}, 0.0}); });
  for (std::thread& t : threads) t.join();
  for (std::size_t i = 0; i < results.size(); ++i) expectSameFilm(results[i]->film, sequential[i % renderers.size()]);
}

TEST(Embedding, MakeMeshValidatesLikeTheLoader) {
  EXPECT_THROW(makeMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 3}), SceneError);
  EXPECT_THROW(makeMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1}), SceneError);
  EXPECT_THROW(makeMesh({{0, 0, 0}, {1, 0, 0}, {0, NAN, 0}}, {0, 1, 2}), SceneError);
  EXPECT_THROW(makeMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 2}, Vec3(1.0f), {{0, 0, 1}}), SceneError);
  EXPECT_EQ(makeMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 2}).mesh.triangleCount(), 1u);
}

TEST(Embedding, MakeVolumeChecksFieldsAndTables) {
  openvdb::initialize();
  const auto v = volume::volumeFromGrids({{"density", openvdb::FloatGrid::create(0.0f)}});
  TransferFunction tf;
  tf.color = {{0.0, Vec3(1.0f)}};
  tf.opacity = {{0.0, 0.5f}};
  EXPECT_NO_THROW(makeVolume(v, tf));
  EXPECT_THROW(makeVolume(v, tf, "nope"), SceneError);
  tf.opacity.clear();
  EXPECT_THROW(makeVolume(v, tf), SceneError);
  EXPECT_THROW(makeVolume(nullptr, tf), SceneError);
}

TEST(SceneDocument, SettingsByKey) {
  SceneDocument doc = SceneDocument::load(MFRT_SOURCE_DIR "/scenes/default.json");
  EXPECT_EQ(doc.get("integrator.step"), 0.5);
  EXPECT_EQ(doc.get("meshes.0.color"), nlohmann::json({0.85, 0.85, 0.80}));
  EXPECT_FALSE(doc.has("integrator.maxSubdivisionDepth"));
  EXPECT_THROW(doc.get("integrator.maxSubdivisionDepth"), SceneError);
  EXPECT_THROW(doc.get("meshes.7.color"), SceneError);
  doc.set("camera.resolution", {16, 12});
  doc.set("filter.samples", 1);  // one ray per pixel (the file default refines edges)
  doc.setText("integrator.step", "0.25");
  EXPECT_EQ(doc.get("integrator.step"), 0.25);
  const Scene s = doc.parse();
  EXPECT_EQ(s.camera.width(), 16);
  EXPECT_EQ(s.camera.height(), 12);
  EXPECT_DOUBLE_EQ(s.integrator.stepVoxels, 0.25);
  const RenderResult r = SceneRenderer::fromDocument(doc).render(RenderOptions{2, 8, {}, 0.0});
  EXPECT_EQ(r.stats.rays, 16u * 12u);
  EXPECT_EQ(statsToJson(r.stats)["rays"], 16 * 12);

  doc.set("integrator.step", "fast");
  EXPECT_THROW(doc.parse(), SceneError);
  EXPECT_THROW(doc.set("integrator.step.x", 1), SceneError);
  EXPECT_THROW(SceneDocument::load("/nonexistent/scene.json"), IoError);
}

}  // namespace
}  // namespace mfrt
