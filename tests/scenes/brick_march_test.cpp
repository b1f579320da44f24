// Data-parallel bricks without MPI (issue 21, docs/distributed.md): a ray's volume marched
// brick by brick (RayTracer::traceBrick over a k-d decomposition) and composited front to back
// in the tree's visibility order equals the one-process march of the same ray, and every brick
// boundary is cut on a sample-grid point (the pieces take the single march's samples plus one
// shared grid point per crossing). With early termination, the bricks marched in turn, each
// resumed from the composite in front (BrickEntry), give the single march to the bit. The
// shadow grid (shadows.method field) built from each brick's optical depths, summed, is the
// one-process grid.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "accel/surface_scene.h"
#include "core/front_to_back.h"
#include "core/kd_decomposition.h"
#include "scenes/frame_setup.h"
#include "scenes/light_visibility.h"
#include "scenes/ray_tracer.h"
#include "scenes/renderer.h"
#include "scenes/scene_patch.h"
#include "volume/volume.h"
#include "volume/volume_layout.h"

namespace mfrt::scenes {
namespace {

/// The bricks of `kd` as index-space clips (the planes between voxels).
std::vector<BrickClip> clipsOf(const core::KdDecomposition& kd, const DMat4& worldToIndex) {
  std::vector<BrickClip> clips(kd.bricks().size());
  for (std::size_t b = 0; b < clips.size(); ++b) {
    const core::KdBrick& k = kd.bricks()[b];
    clips[b].worldToIndex = worldToIndex;
    for (int a = 0; a < 3; ++a) {
      const auto plane = [](int v) {
        return std::abs(v) >= core::KdBrick::kUnbounded ? (v < 0 ? -INFINITY : INFINITY) : double(v) - 0.5;
      };
      clips[b].lower[a] = plane(k.lower[a]);
      clips[b].upper[a] = plane(k.upper[a]);
    }
  }
  return clips;
}

/// What a pixel's checks see: its camera ray, the single march up to the first surface hit,
/// the bricks of the split in visibility order from the camera, and the tracer of both.
struct SplitPixel {
  int x, y;
  const core::Ray& ray;
  const TracedRay& whole;
  const std::vector<int>& order;
  const std::vector<BrickClip>& clips;
  RayTracer& tracer;
  core::RenderStats& stats;
};

/// `file` with `settings` on the scalar kernel (its bricks compose to the single march to
/// 1e-12 and resume bit for bit; the packet kernel groups samples per interval, so only to
/// float rounding), split by the k-d tree into 2, 3, 4 and 7 bricks: `pixel(p)` for every
/// third pixel of each split, then `splitDone(parts)`.
template <class Pixel, class SplitDone>
void forEachSplitPixel(const std::string& file, std::vector<std::string> settings, Pixel pixel, SplitDone splitDone) {
  settings.push_back("integrator.simd=false");
  const Scene scene = loadSceneWithSettings(std::string(MFRT_SOURCE_DIR) + "/scenes/" + file, settings, 0);
  const Renderer renderer(scene);
  const FrameSetup& frame = renderer.frame();
  const volume::OccupiedLayout layout = volume::occupiedLayout(*scene.volume->fields);
  const DMat4 worldToIndex = glm::inverse(layout.indexToWorld);
  const DVec3 eye(worldToIndex * DVec4(scene.camera.desc().position, 1.0));
  RayTracer tracer(frame, 0.0);
  for (int parts : {2, 3, 4, 7}) {
    const core::KdDecomposition kd = core::KdDecomposition::build(layout.blocks, 8, parts);
    const std::vector<BrickClip> clips = clipsOf(kd, worldToIndex);
    const std::vector<int> order = kd.orderFromPoint(eye);
    for (int y = 0; y < scene.camera.height(); y += 3)
      for (int x = 0; x < scene.camera.width(); x += 3) {
        const core::Ray ray = scene.camera.generateRay(x + 0.5, y + 0.5);
        double tHit = std::numeric_limits<double>::infinity();
        if (frame.surfaces) tHit = frame.surfaces->intersect(ray, 0.0, tHit).t;
        core::RenderStats stats;
        const TracedRay whole = tracer.traceSegment(ray, 0.0, tHit, stats);
        pixel(SplitPixel{x, y, ray, whole, order, clips, tracer, stats});
      }
    splitDone(parts);
  }
}

void checkScene(const std::string& file, std::vector<std::string> settings) {
  double worst = 0.0;
  int crossed = 0;
  forEachSplitPixel(
      file, std::move(settings),
      [&](const SplitPixel& p) {
        core::FrontToBack acc;
        std::uint64_t samples = 0;
        int pieces = 0;
        for (int b : p.order) {
          const TracedRay piece = p.tracer.traceBrick(p.ray, p.clips[std::size_t(b)], p.stats);
          acc.compositeSegment(piece.color, piece.transparency);
          samples += piece.counters.samples;
          pieces += piece.counters.samples > 0;
        }
        crossed += pieces > 1;
        worst = std::max({worst, std::abs(acc.transparency() - p.whole.transparency),
                          std::abs(acc.color().x - p.whole.color.x), std::abs(acc.color().y - p.whole.color.y),
                          std::abs(acc.color().z - p.whole.color.z)});
        // The pieces' samples: the single march's, plus the grid point each cut shares.
        EXPECT_GE(samples, p.whole.counters.samples);
      },
      [&](int parts) {
        EXPECT_LE(worst, 1e-12) << file << ", " << parts << " bricks";
        EXPECT_GT(crossed, 0) << file << ": no ray crossed a brick boundary with " << parts << " bricks";
        worst = 0.0;
        crossed = 0;
      });
}

/// Early termination: the bricks in visibility order, each resumed from the composite of those
/// in front and skipped once the ray terminated, equal the single march bit for bit (C, T,
/// ln T and whether it terminated); some rays must terminate.
void checkResumed(const std::string& file, std::vector<std::string> settings) {
  int terminated = 0, rays = 0, differing = 0;
  forEachSplitPixel(
      file, std::move(settings),
      [&](const SplitPixel& p) {
        BrickEntry entry;
        bool stopped = false;
        for (int b : p.order) {
          if (stopped) break;
          const TracedRay piece = p.tracer.traceBrick(p.ray, p.clips[std::size_t(b)], p.stats, entry);
          entry = {piece.color, piece.transparency, piece.logTransparency, entry.samples + piece.counters.samples};
          stopped = piece.counters.terminatedEarly;
        }
        ++rays;
        terminated += p.whole.counters.terminatedEarly;
        EXPECT_EQ(stopped, p.whole.counters.terminatedEarly) << file << ", pixel " << p.x << "," << p.y;
        const bool same = entry.transparency == p.whole.transparency &&
                          entry.logTransparency == p.whole.logTransparency && entry.color == p.whole.color;
        differing += !same;
      },
      [&](int parts) {
        EXPECT_EQ(differing, 0) << file << ", " << parts << " bricks: " << differing << " of " << rays << " rays differ";
        EXPECT_GT(terminated, 0) << file << ": no ray terminated early";
        terminated = rays = differing = 0;
      });
}

TEST(BrickMarch, EarlyTerminationResumedBrickByBrickIsTheSingleMarch) {
  checkResumed("default.json", {"camera.resolution=[48,36]", "camera.position=[1.7,1.2,4.3]",
                                "integrator.terminationTransparency=0.5"});
  checkResumed("thin_shell.json", {"camera.resolution=[48,36]", "camera.position=[1.2,0.8,2.9]",
                                   "integrator.maxSubdivisionDepth=4", "integrator.terminationTransparency=0.2"});
}

// The scenes' own cameras sit on the planes x = 0 or y = 0 where the first splits fall, so
// their rays never cross those planes inside the volume: the cameras are moved off them.
TEST(BrickMarch, ProceduralVolumeWithMeshComposesToTheSingleMarch) {
  checkScene("default.json", {"camera.resolution=[48,36]", "camera.position=[1.7,1.2,4.3]",
                              "integrator.terminationTransparency=0"});
}

TEST(BrickMarch, ThinShellWithAdaptiveSubdivisionComposesToTheSingleMarch) {
  checkScene("thin_shell.json", {"camera.resolution=[48,36]", "camera.position=[1.2,0.8,2.9]",
                                 "integrator.terminationTransparency=0", "integrator.maxSubdivisionDepth=4"});
}

TEST(BrickMarch, DecoderSceneComposesToTheSingleMarch) {
  checkScene("two_scans.json", {"camera.resolution=[48,36]", "camera.position=[1.5,1.0,3.8]",
                                "integrator.terminationTransparency=0"});
}

/// The shadow grid of `settings` on default.json (lit, shadows.method field) from each brick's
/// optical depths (shadowGridDepths with the brick, as a data-parallel rank computes its share)
/// summed over 2, 3, 4 and 7 bricks: every grid point's transparency within `tolerance` of the
/// one-process grid's (and that grid is the frame's), with rays crossing brick faces and some
/// grid points in shadow.
void checkShadowGrid(std::vector<std::string> settings, double tolerance) {
  for (const char* s : {"camera.resolution=[16,12]", "shadows.method=field", "shadows.fieldResolution=20",
                        "lights=[{\"type\": \"directional\", \"direction\": [0.4, -1.0, -0.25]}, "
                        "{\"type\": \"point\", \"position\": [-1.5, 1.2, 1.8], \"intensity\": 3.0}]",
                        "volume.lighting={\"diffuse\": 0.9}"})
    settings.push_back(s);
  const Scene scene = loadSceneWithSettings(std::string(MFRT_SOURCE_DIR) + "/scenes/default.json", settings, 0);
  const Renderer renderer(scene);
  const FrameSetup& frame = renderer.frame();
  ASSERT_EQ(frame.shadowGrids.size(), 2u);
  const volume::OccupiedLayout layout = volume::occupiedLayout(*scene.volume->fields);
  const DMat4 worldToIndex = glm::inverse(layout.indexToWorld);
  for (std::size_t light = 0; light < scene.lights.size(); ++light) {
    const ShadowGrid grid = shadowGridLayout(frame);
    const std::vector<double> whole = shadowGridDepths(frame, light, grid, nullptr);
    ASSERT_EQ(whole.size(), frame.shadowGrids[light].transparency.size());
    int shadowed = 0;
    for (std::size_t j = 0; j < whole.size(); ++j) {
      EXPECT_EQ(float(transparencyOfDepth(frame, whole[j])), frame.shadowGrids[light].transparency[j]);
      shadowed += transparencyOfDepth(frame, whole[j]) < 0.9;
    }
    EXPECT_GT(shadowed, 0) << "light " << light << ": no grid point in shadow";
    for (int parts : {2, 3, 4, 7}) {
      const core::KdDecomposition kd = core::KdDecomposition::build(layout.blocks, 8, parts);
      std::vector<double> sum(whole.size(), 0.0);
      std::vector<int> pieces(whole.size(), 0);
      for (const BrickClip& clip : clipsOf(kd, worldToIndex)) {
        const std::vector<double> d = shadowGridDepths(frame, light, grid, &clip);
        for (std::size_t j = 0; j < d.size(); ++j) {
          sum[j] += d[j];
          pieces[j] += d[j] > 0.0;
        }
      }
      double worst = 0.0;
      int crossed = 0;
      for (std::size_t j = 0; j < whole.size(); ++j) {
        worst = std::max(worst, std::abs(transparencyOfDepth(frame, sum[j]) - transparencyOfDepth(frame, whole[j])));
        crossed += pieces[j] > 1;
      }
      EXPECT_LE(worst, tolerance) << "light " << light << ", " << parts << " bricks";
      EXPECT_GT(crossed, 0) << "light " << light << ": no shadow ray crossed a brick face with " << parts << " bricks";
    }
  }
}

TEST(BrickMarch, ShadowGridFromSummedBrickDepthsIsTheOneProcessGrid) {
  checkShadowGrid({"integrator.simd=false"}, 1e-12);  // scalar kernel: the same spans, sums rounded apart
  checkShadowGrid({}, 1e-6);  // packet kernel: float sums per packet, regrouped at the cuts
}

}  // namespace
}  // namespace mfrt::scenes
