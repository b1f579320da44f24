// The host-ray API (scenes/host_rays.h): a frame's own rays give the frame's bits (volume
// alone, and with the frame's surface composited by hand); batch size, threads and host
// threads change no bit; segments composite to the whole ray; view depth, placement and
// direction length mean what they say; the transmittance query is the frame's shadow march;
// bad rays are named.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "accel/surface_scene.h"
#include "scenes/frame_setup.h"
#include "scenes/mfrt.h"
#include "scenes/surface_shading.h"
#include "volume/volume_integrator.h"

namespace mfrt {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// scenes/default.json (procedural blobs, a torus through them) at 48 x 36, one ray per pixel.
/// The default scene at 48x36; the scalar kernel unless `simd` (the exact composition
/// identities below are the scalar kernel's; the packet kernel meets them to float rounding).
Scene defaultScene(bool withMeshes, bool simd = false) {
  Scene scene = loadScene(MFRT_SOURCE_DIR "/scenes/default.json",
                          {"camera.resolution=[48,36]", simd ? "integrator.simd=true" : "integrator.simd=false"}, 1);
  if (!withMeshes) scene.meshes.clear();
  return scene;
}

/// The camera ray through each pixel centre, [0, tFar) with tFar the frame's first surface.
std::vector<HostRay> cameraRays(const SceneRenderer& renderer) {
  const scenes::FrameSetup& frame = renderer.renderer().frame();
  std::vector<HostRay> rays;
  for (int y = 0; y < renderer.height(); ++y)
    for (int x = 0; x < renderer.width(); ++x) {
      const core::Ray r = renderer.scene().camera.generateRay(x + 0.5, y + 0.5);
      double tFar = kInf;
      if (frame.surfaces) tFar = frame.surfaces->intersect(r, 0.0, kInf).t;
      rays.push_back({r.origin, r.direction, 0.0, tFar});
    }
  return rays;
}

std::vector<VolumeSegment> traceAll(const SceneRenderer& renderer, const std::vector<HostRay>& rays,
                                    const RayQueryOptions& options = {}) {
  std::vector<VolumeSegment> out(rays.size());
  renderer.traceRays(rays.data(), rays.size(), out.data(), options);
  return out;
}

void expectSameBits(const std::vector<VolumeSegment>& a, const std::vector<VolumeSegment>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].color, b[i].color) << "ray " << i;
    EXPECT_EQ(a[i].transparency, b[i].transparency) << "ray " << i;
    EXPECT_EQ(a[i].logTransparency, b[i].logTransparency) << "ray " << i;
    EXPECT_EQ(a[i].samples, b[i].samples) << "ray " << i;
  }
}

TEST(HostRays, FrameRaysGiveTheFramesVolumeBits) {
  const SceneRenderer renderer(defaultScene(false));
  const core::Film film = renderer.render({}).film;
  const std::vector<HostRay> rays = cameraRays(renderer);
  const std::vector<VolumeSegment> out = traceAll(renderer, rays);
  int seen = 0;
  for (int y = 0; y < renderer.height(); ++y)
    for (int x = 0; x < renderer.width(); ++x) {
      const VolumeSegment& s = out[std::size_t(y) * renderer.width() + x];
      seen += s.transparency < 1.0;
      const Vec4 c = film.rgba(x, y);
      EXPECT_EQ(Vec3(s.color), Vec3(c)) << x << ", " << y;
      EXPECT_EQ(float(-std::expm1(s.logTransparency)), c.a) << x << ", " << y;
      EXPECT_EQ(float(s.transparency), film.transparency(x, y)) << x << ", " << y;
    }
  EXPECT_GT(seen, 100);  // the blobs cover a good part of the view
}

TEST(HostRays, DepthAtTheFramesSurfaceClipsAsEmbreeDoes) {
  // The host ends each ray at the frame's own hit and composites the frame's shading: the
  // frame's pixels, bit for bit (C + T c_surface, T = 0 behind an opaque surface).
  const SceneRenderer renderer(defaultScene(true));
  const core::Film film = renderer.render({}).film;
  const std::vector<HostRay> rays = cameraRays(renderer);
  const std::vector<VolumeSegment> out = traceAll(renderer, rays);
  const scenes::FrameSetup& frame = renderer.renderer().frame();
  int surfacePixels = 0;
  for (int y = 0; y < renderer.height(); ++y)
    for (int x = 0; x < renderer.width(); ++x) {
      const std::size_t i = std::size_t(y) * renderer.width() + x;
      DVec3 c = out[i].color;
      double t = out[i].transparency;
      if (std::isfinite(rays[i].tFar)) {
        const core::Ray r{rays[i].origin, rays[i].direction};
        const accel::SurfaceHit hit = frame.surfaces->intersect(r, 0.0, kInf);
        c += DVec3(scenes::shadeSurface(renderer.scene(), hit, r, nullptr)) * t;
        t = 0.0;
        ++surfacePixels;
      }
      EXPECT_EQ(Vec3(c), Vec3(film.rgba(x, y))) << x << ", " << y;
      EXPECT_EQ(float(t), film.transparency(x, y)) << x << ", " << y;
    }
  EXPECT_GT(surfacePixels, 50);
}

TEST(HostRays, BatchSizeThreadsAndHostThreadsChangeNoBit) {
  const SceneRenderer renderer(defaultScene(false));
  const std::vector<HostRay> rays = cameraRays(renderer);
  const std::vector<VolumeSegment> one = traceAll(renderer, rays);

  RayQueryOptions parallel;
  parallel.threads = 2;  // tasks of 256 rays over a TBB arena
  expectSameBits(one, traceAll(renderer, rays, parallel));

  std::vector<VolumeSegment> single(rays.size());
  HostRayTracer tracer(renderer);
  for (std::size_t i = 0; i < rays.size(); ++i) tracer.trace(&rays[i], 1, &single[i]);
  expectSameBits(one, single);
  EXPECT_EQ(tracer.stats().rays, rays.size());

  // Four host threads, each with its own tracer, interleaved slices of the same batch.
  std::vector<VolumeSegment> hosts(rays.size());
  std::vector<std::thread> threads;
  for (int h = 0; h < 4; ++h)
    threads.emplace_back([&, h] {
      HostRayTracer own(renderer);
      for (std::size_t i = std::size_t(h) * 7; i < rays.size(); i += 28)
        own.trace(&rays[i], std::min<std::size_t>(7, rays.size() - i), &hosts[i]);
    });
  for (std::thread& t : threads) t.join();
  expectSameBits(one, hosts);
}

/// Two segments cut at a grid point composite to the whole ray: exactly (1e-12) with the
/// scalar kernel, to float rounding with the packet kernel.
void expectSegmentsComposeToTheWholeRay(bool simd, double tolerance) {
  const SceneRenderer renderer(defaultScene(false, simd));
  const double step = renderer.renderer().frame().march.step;
  const std::vector<HostRay> rays = cameraRays(renderer);
  const std::vector<VolumeSegment> whole = traceAll(renderer, rays);
  std::vector<HostRay> front = rays, back = rays;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const double cut = std::round(4.6 / step) * step;  // near the scene's centre, on the grid
    front[i].tFar = cut;
    back[i].tNear = cut;
  }
  const std::vector<VolumeSegment> a = traceAll(renderer, front), b = traceAll(renderer, back);
  int split = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    if (whole[i].terminated) continue;  // the whole ray stopped where the parts did not
    const VolumeSegment ab = over(a[i], b[i]);
    split += a[i].transparency < 1.0 && b[i].transparency < 1.0;
    EXPECT_NEAR(ab.transparency, whole[i].transparency, tolerance) << i;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(ab.color[k], whole[i].color[k], tolerance) << i;
  }
  EXPECT_GT(split, 20);  // volume on both sides of the cut
}

TEST(HostRays, SegmentsAtGridPointsCompositeToTheWholeRay) { expectSegmentsComposeToTheWholeRay(false, 1e-12); }

TEST(HostRays, SegmentsCompositeToTheWholeRayWithThePacketKernel) { expectSegmentsComposeToTheWholeRay(true, 2e-5); }

TEST(HostRays, ViewDepthMeansDistanceAlongTheViewAxis) {
  const SceneRenderer renderer(defaultScene(false));
  const core::Camera::Desc& cam = renderer.scene().camera.desc();
  const DVec3 forward = glm::normalize(cam.lookAt - cam.position);
  std::vector<HostRay> byT = cameraRays(renderer), byDepth = byT;
  for (std::size_t i = 0; i < byT.size(); ++i) {
    byT[i].tFar = 4.4;  // a plane through the blobs, as a ray parameter...
    byDepth[i].tFar = 4.4 * glm::dot(byT[i].direction, forward);  // ...and as its view depth
  }
  RayQueryOptions view;
  view.farDepth = DepthSpace::View;
  view.viewAxis = forward;
  const std::vector<VolumeSegment> a = traceAll(renderer, byT), b = traceAll(renderer, byDepth, view);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a[i].transparency, b[i].transparency, 1e-9) << i;
    EXPECT_NEAR(a[i].color.r, b[i].color.r, 1e-9) << i;
  }
}

TEST(HostRays, PlacementAndDirectionLengthMoveTheVolumeNotTheResult) {
  const SceneRenderer renderer(defaultScene(false));
  const std::vector<HostRay> rays = cameraRays(renderer);
  const std::vector<VolumeSegment> inScene = traceAll(renderer, rays);
  // The host puts the volume elsewhere, rotated and twice as large; its rays are the scene's
  // rays carried along, with directions of length 2 (t unchanged).
  const DMat4 objectToWorld = glm::translate(DMat4(1.0), DVec3(3.0, -1.0, 2.0)) *
                              glm::rotate(DMat4(1.0), 0.7, DVec3(0.3, 1.0, 0.2)) *
                              glm::scale(DMat4(1.0), DVec3(2.0));
  RayQueryOptions placed;
  placed.placement = HostTransform(objectToWorld);
  std::vector<HostRay> host = rays;
  for (HostRay& r : host) {
    r.origin = DVec3(objectToWorld * DVec4(r.origin, 1.0));
    r.direction = DVec3(objectToWorld * DVec4(r.direction, 0.0));
  }
  const std::vector<VolumeSegment> out = traceAll(renderer, host, placed);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    EXPECT_NEAR(out[i].transparency, inScene[i].transparency, 1e-9) << i;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(out[i].color[k], inScene[i].color[k], 1e-9) << i;
  }
  // Without the placement the same host rays see something else: the volume really moved.
  const std::vector<VolumeSegment> unplaced = traceAll(renderer, host);
  int changed = 0;
  for (std::size_t i = 0; i < rays.size(); ++i)
    changed += std::abs(unplaced[i].transparency - inScene[i].transparency) > 0.01;
  EXPECT_GT(changed, 100);

  EXPECT_THROW(HostTransform(DMat4(0.0)), SceneError);  // singular
  DMat4 projective(1.0);
  projective[2][3] = -1.0;
  EXPECT_THROW(HostTransform{projective}, SceneError);
}

TEST(HostRays, TransmittanceIsTheFramesShadowMarch) {
  Scene scene = defaultScene(false);
  const SceneRenderer renderer(std::move(scene));
  const scenes::FrameSetup& frame = renderer.renderer().frame();
  std::vector<HostRay> rays = cameraRays(renderer);
  std::vector<double> t(rays.size());
  const RenderStats stats = renderer.transmittance(rays.data(), rays.size(), t.data());
  EXPECT_EQ(stats.shadowRays, rays.size());
  const std::vector<VolumeSegment> traced = traceAll(renderer, rays);
  auto shadow = frame.makeIntegrator();
  std::vector<core::Interval> intervals;
  scenes::RaySetupScratch scratch;
  int dark = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const core::Ray r{rays[i].origin, rays[i].direction};
    EXPECT_EQ(t[i], scenes::volumeTransparency(frame, *shadow, r, 0.0, kInf, intervals, scratch)) << i;
    // A coarser march of the same volume: close to the primary ray's T.
    EXPECT_NEAR(t[i], traced[i].transparency, 0.05) << i;
    dark += t[i] < 0.9;
  }
  EXPECT_GT(dark, 20);
  HostRay empty = rays[rays.size() / 2];
  empty.tFar = empty.tNear;
  double one = 0.0;
  renderer.transmittance(&empty, 1, &one);
  EXPECT_EQ(one, 1.0);
}

TEST(HostRays, InvalidRaysAreNamedBeforeAnythingIsWritten) {
  const SceneRenderer renderer(defaultScene(false));
  std::vector<HostRay> rays(5);
  rays[3].direction = DVec3(0.0);
  std::vector<VolumeSegment> out(5);
  out[0].transparency = 0.5;
  try {
    renderer.traceRays(rays.data(), rays.size(), out.data());
    FAIL() << "no error";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("host ray 3: direction"), std::string::npos) << e.what();
  }
  EXPECT_EQ(out[0].transparency, 0.5);
  rays[3].direction = DVec3(0.0, 0.0, 1.0);
  rays[1].tNear = -1.0;
  EXPECT_THROW(renderer.traceRays(rays.data(), rays.size(), out.data()), SceneError);
  rays[1].tNear = 0.0;
  rays[2].origin.x = std::nan("");
  EXPECT_THROW(renderer.traceRays(rays.data(), rays.size(), out.data()), SceneError);
}

/// The message of the SceneError that tracing `ray` (as ray 2 of 4) throws; "" if none.
std::string rayErrorOf(const SceneRenderer& renderer, const HostRay& ray, const RayQueryOptions& options = {}) {
  std::vector<HostRay> rays(4, HostRay{DVec3(0.0, 0.0, 5.0), DVec3(0.0, 0.0, -1.0)});
  rays[2] = ray;
  std::vector<VolumeSegment> out(rays.size());
  std::vector<double> t(rays.size());
  std::string traced, transmitted;
  try {
    renderer.traceRays(rays.data(), rays.size(), out.data(), options);
  } catch (const SceneError& e) {
    traced = e.what();
  }
  try {
    renderer.transmittance(rays.data(), rays.size(), t.data(), options);
  } catch (const SceneError& e) {
    transmitted = e.what();
  }
  EXPECT_EQ(traced, transmitted);
  return traced;
}

TEST(HostRays, OriginsAndDirectionsBeyondWhatEmbreeTakesAreNamed) {
  // Issue 19: an origin beyond Embree's FLT_LARGE (1.8e18) aborted the process (ray.valid()
  // assertion); a direction of 1e300 or 1e-160 gave T = 1 without a word (its squared length
  // overflowed or flushed to zero). Each is refused naming the ray and the component, with
  // the camera's limit (2^60, core::kMaxRayOrigin).
  const SceneRenderer renderer(defaultScene(false));
  const DVec3 down(0.0, 0.0, -1.0);
  EXPECT_EQ(rayErrorOf(renderer, {DVec3(0.0, 0.0, 3e18), down}),
            "host ray 2: origin component 2 (z) = 3e+18 is beyond +-1.15e+18 (2^60) world units, where "
            "the ray tracer (Embree, single precision) cannot start rays; move the origin closer along "
            "the ray");
  EXPECT_EQ(rayErrorOf(renderer, {DVec3(-1e30, 0.0, 5.0), down}).substr(0, 83),
            "host ray 2: origin component 0 (x) = -1e+30 is beyond +-1.15e+18 (2^60) world units");
  EXPECT_EQ(rayErrorOf(renderer, {DVec3(0.0, kInf, 5.0), down}),
            "host ray 2: origin component 1 (y) is not finite (inf)");
  EXPECT_EQ(rayErrorOf(renderer, {DVec3(0.0, 0.0, 5.0), DVec3(0.0, std::nan(""), -1.0)}),
            "host ray 2: direction component 1 (y) is not finite (nan)");
  EXPECT_EQ(rayErrorOf(renderer, {DVec3(0.0, 0.0, 5.0), DVec3(0.0, 0.0, -1e300)}),
            "host ray 2: direction component 2 (z) = -1e+300 is beyond +-1.15e+18 "
            "(2^60): scale the direction down (any non-zero length will do)");
  EXPECT_NE(rayErrorOf(renderer, {DVec3(0.0, 0.0, 5.0), DVec3(0.0, 0.0, -1e-160)})
                .find("host ray 2: direction (0, 0, -1e-160) is shorter than 2^-60"),
            std::string::npos);
  EXPECT_EQ(rayErrorOf(renderer, {DVec3(0.0, 0.0, 5.0), DVec3(0.0)}), "host ray 2: direction is zero");

  // At the limit, rays run: the camera's 2^60, and a direction of 2^60 or 2^-60.
  EXPECT_EQ(rayErrorOf(renderer, {DVec3(0.0, 0.0, 0x1p60), down}), "");
  EXPECT_EQ(rayErrorOf(renderer, {DVec3(0.0, 0.0, 5.0), DVec3(0.0, 0.0, -0x1p60)}), "");
  EXPECT_EQ(rayErrorOf(renderer, {DVec3(0.0, 0.0, 5.0), DVec3(0.0, 0.0, -0x1p-60)}), "");
  // Direction length changes nothing within the range.
  std::vector<HostRay> rays{{DVec3(0.1, 0.2, 5.0), down}, {DVec3(0.1, 0.2, 5.0), down * 0x1p59},
                            {DVec3(0.1, 0.2, 5.0), down * 0x1p-59}};
  const std::vector<VolumeSegment> out = traceAll(renderer, rays);
  EXPECT_LT(out[0].transparency, 1.0);
  for (int i = 1; i < 3; ++i) EXPECT_NEAR(out[i].transparency, out[0].transparency, 1e-12) << i;

  // What Embree sees is the ray in the volume's object space: a placement that shrinks the
  // volume by 2^-40 takes a host origin of 2^30 to 2^70 there.
  RayQueryOptions options;
  options.placement = HostTransform(glm::scale(DMat4(1.0), DVec3(0x1p-40)));
  EXPECT_EQ(rayErrorOf(renderer, {DVec3(0.0, 0.0, 0x1p30), down}, options),
            "host ray 2: origin component 2 (z) = 1.18059162e+21 in the volume's object space "
            "(after the placement's inverse) is beyond +-1.15e+18 (2^60) world units, where the ray "
            "tracer (Embree, single precision) cannot start rays; move the origin closer along the ray");
}

}  // namespace
}  // namespace mfrt
