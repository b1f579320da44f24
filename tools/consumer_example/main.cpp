// Renders a scene built in code with an installed mfrt: a procedural OpenVDB density grid
// (no file) through a transfer function, in front of a quad given as arrays, then checks
// a few pixels, renders one tile into its own buffer and writes an EXR.
#include <cstdio>
#include <vector>

#include "core/image_writer.h"
#include "scenes/mfrt.h"
#include "volume/openvdb_interop.h"

int main(int argc, char** argv) try {
  // A ball of density 1 - r/R, radius 0.6 (voxels of 0.02): an ordinary openvdb grid.
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setTransform(openvdb::math::Transform::createLinearTransform(0.02));
  auto voxels = grid->getAccessor();
  for (int i = -30; i <= 30; ++i)
    for (int j = -30; j <= 30; ++j)
      for (int k = -30; k <= 30; ++k) {
        const float r = openvdb::Vec3f(i, j, k).length() / 30.0f;
        if (r < 1.0f) voxels.setValue(openvdb::Coord(i, j, k), 1.0f - r);
      }

  mfrt::Scene scene;
  mfrt::core::Camera::Desc camera;
  camera.position = {0.0, 0.5, 3.0};
  camera.width = 160;
  camera.height = 120;
  scene.camera = mfrt::core::Camera(camera);

  mfrt::TransferFunction tf;  // field value -> straight colour and opacity per voxel
  tf.lo = 0.0;
  tf.hi = 1.0;
  tf.color = {{0.0, {0.2f, 0.4f, 1.0f}}, {1.0, {1.0f, 0.6f, 0.2f}}};
  tf.opacity = {{0.0, 0.0f}, {1.0, 0.08f}};
  scene.volume = mfrt::makeVolume(mfrt::volume::volumeFromGrids({{"density", grid}}), tf);

  // A grey quad behind the ball, as vertex and index arrays.
  scene.meshes.push_back(mfrt::makeMesh({{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1}},
                                        {0, 1, 2, 0, 2, 3}, {0.7f, 0.7f, 0.7f}));
  scene.integrator.stepVoxels = 0.5;

  const mfrt::SceneRenderer renderer(std::move(scene));
  mfrt::RenderOptions options;
  options.progress = [](double done) { std::fprintf(stderr, "\r%3d%%", int(100 * done)); };
  const mfrt::RenderResult frame = renderer.render(options);
  std::fprintf(stderr, "\n");
  const mfrt::core::Film& film = frame.film;

  // Checks: the centre sees the ball over the quad, a corner sees nothing.
  const float centreT = film.transparency(80, 60), cornerT = film.transparency(0, 0);
  bool ok = frame.stats.rays == 160 * 120 && frame.stats.samples > 0 && cornerT == 1.0f &&
            centreT == 0.0f && film.rgba(80, 60).a == 1.0f;

  // One 32 x 16 tile into our own buffer: premultiplied R, G, B, A, then T per pixel.
  std::vector<float> tile(32 * 16 * 5);
  renderer.renderTile({64, 52, 96, 68}, tile.data());
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 32; ++x)
      ok = ok && tile[5 * (y * 32 + x) + 3] == film.rgba(64 + x, 52 + y).a &&
           tile[5 * (y * 32 + x) + 4] == film.transparency(64 + x, 52 + y);

  const char* path = argc > 1 ? argv[1] : "consumer_example.exr";
  mfrt::core::writeImage(film, path, mfrt::Vec3(0.0f), {{"mfrt:scene", "consumer_example"}});
  std::printf("%s: %llu rays, %llu samples, T centre %.3f corner %.3f: %s\n", path,
              static_cast<unsigned long long>(frame.stats.rays),
              static_cast<unsigned long long>(frame.stats.samples), centreT, cornerT,
              ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
} catch (const mfrt::Error& e) {  // IoError, SceneError, UnsupportedError
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
