// The tensor filter's neighbour-ray stencil (core/tensor_stencil.h) for perspective and
// orthographic cameras, through the real stencil march, against explicit Gaussian
// supersampling in pixel offset: many camera rays, each integrated by the same march (a
// stencil of nine copies of the one ray, whose central composite is that ray alone).
#include "core/tensor_stencil.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

namespace mfrt::core {
namespace {

using Sampler = std::function<OpticalSample(const DVec3&)>;

/// Camera at the origin looking down +z; 16x12 pixels over 60 degrees, so one pixel is
/// ~0.1 rad and the footprint of a pixel grows from ~0.3 to ~0.7 world units over the slab.
Camera perspectiveCamera() {
  Camera::Desc d;
  d.projection = Projection::Perspective;
  d.position = DVec3(0.0);
  d.lookAt = DVec3(0.0, 0.0, 5.0);
  d.up = DVec3(0.0, 1.0, 0.0);
  d.verticalFovDegrees = 60.0;
  d.width = 16;
  d.height = 12;
  return Camera(d);
}

Camera orthographicCamera() {
  Camera::Desc d;
  d.projection = Projection::Orthographic;
  d.position = DVec3(0.3, -0.2, 0.0);
  d.lookAt = DVec3(0.5, 0.1, 5.0);  // oblique to the axes of the field
  d.up = DVec3(0.0, 1.0, 0.0);
  d.frameWidth = 6.0;
  d.width = 16;
  d.height = 12;
  return Camera(d);
}

MarchSettings march() {
  MarchSettings m;
  m.step = 1.0 / 16.0;
  m.terminationTransparency = 0.0;  // the whole slab, for the comparisons
  return m;
}

/// The slab of ray parameter the tests integrate (shared by every ray: the depth coordinate).
constexpr Interval kSlab{3.0, 7.0};

TensorCompositor tensorPixel(const Sampler& f, const TensorStencil& stencil, double sigma) {
  TensorCompositor tc(sigma);
  RayCounters counters;
  marchTensorStencil(f, stencil, kSlab, march(), tc, counters);
  return tc;
}

/// One ray through the same march: a stencil of nine copies, read through the central composite.
FrontToBack plainRay(const Sampler& f, const Ray& ray) {
  TensorStencil s;
  for (Ray& r : s.rays) r = ray;
  s.h = 1.0;
  return tensorPixel(f, s, 0.0).ray();
}

struct Average {
  double transparency = 0.0;
  DVec3 color{0.0};
};

/// Gaussian average over camera rays through (x + wx, y + wy), w on a (2n+1)^2 grid over
/// +-8 sigma pixels: the explicit filter the tensor filter stands for (trapezoid rule on a
/// smooth Gaussian-weighted integrand, spectrally accurate).
Average explicitGaussian(const Sampler& f, const Camera& camera, double x, double y, double sigma,
                         int n = 24) {
  Average a;
  double wsum = 0.0;
  const double dw = 8.0 * sigma / n;
  for (int j = -n; j <= n; ++j)
    for (int i = -n; i <= n; ++i) {
      const double wx = i * dw, wy = j * dw;
      const double w = std::exp(-(wx * wx + wy * wy) / (2.0 * sigma * sigma));
      const FrontToBack r = plainRay(f, camera.generateRay(x + wx, y + wy));
      a.transparency += w * r.transparency();
      a.color += w * r.color();
      wsum += w;
    }
  a.transparency /= wsum;
  a.color /= wsum;
  return a;
}

/// Smooth random optics: extinction ~0.35 +- 25% and colour from a few plane waves, wavelengths
/// 3-10 world units (the first tests' fields, at the depth of this camera's slab).
Sampler smoothField(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  struct Wave { DVec3 k; double phase, amp; };
  std::vector<Wave> kw, cw;
  for (int i = 0; i < 4; ++i)
    kw.push_back({DVec3(1.5 * U(rng), 1.5 * U(rng), 1.5 * U(rng)), 3 * U(rng), 0.06 * U(rng)});
  for (int i = 0; i < 3; ++i)
    cw.push_back({DVec3(1.5 * U(rng), 1.5 * U(rng), 1.5 * U(rng)), 3 * U(rng), 0.3 * U(rng)});
  return [kw, cw](const DVec3& p) {
    OpticalSample s;
    double k = 0.35;
    for (const Wave& w : kw) k += w.amp * std::sin(glm::dot(w.k, p) + w.phase);
    DVec3 c(0.5, 0.4, 0.6);
    for (int i = 0; i < 3; ++i) c[i] += cw[i].amp * std::sin(glm::dot(cw[i].k, p) + cw[i].phase);
    s.extinction = k;
    s.color = Vec3(c);
    return s;
  };
}

TEST(TensorStencil, CentreIsTheCameraRayAndOrthographicIsATranslate) {
  const Camera persp = perspectiveCamera();
  const TensorStencil s = tensorStencil(persp, 3.5, 9.5, 0.5);
  EXPECT_EQ(s.h, 0.5);
  const Ray c = persp.generateRay(3.5, 9.5);
  EXPECT_EQ(s.centre().origin, c.origin);
  EXPECT_EQ(s.centre().direction, c.direction);
  for (int j = -1; j <= 1; ++j)
    for (int i = -1; i <= 1; ++i) {
      const Ray& r = s.rays[stencilIndex(i, j)];
      EXPECT_EQ(r.origin, persp.desc().position);  // perspective: one eye, diverging directions
      EXPECT_NEAR(glm::length(r.direction), 1.0, 1e-15);
      const Ray g = persp.generateRay(3.5 + 0.5 * i, 9.5 + 0.5 * j);
      EXPECT_EQ(r.direction, g.direction);
    }
  // Orthographic: the paper's parallel bundle, translates along the image-plane axes by
  // i h pixels = i h frameWidth / width world units.
  const Camera ortho = orthographicCamera();
  const TensorStencil o = tensorStencil(ortho, 7.5, 4.5, 0.25);
  const Ray oc = ortho.generateRay(7.5, 4.5);
  const DVec3 right = ortho.generateRay(8.5, 4.5).origin - oc.origin;  // one pixel
  const DVec3 down = ortho.generateRay(7.5, 5.5).origin - oc.origin;
  for (int j = -1; j <= 1; ++j)
    for (int i = -1; i <= 1; ++i) {
      const Ray& r = o.rays[stencilIndex(i, j)];
      EXPECT_EQ(r.direction, oc.direction);
      const DVec3 expected = oc.origin + (0.25 * i) * right + (0.25 * j) * down;
      EXPECT_NEAR(glm::length(r.origin - expected), 0.0, 1e-14);
    }
}

TEST(TensorStencil, PerspectiveTransverselyUniformGivesExactlyTheRay) {
  // Transversely uniform for a perspective bundle: the optics depend on the distance from the
  // eye only (shells), so the nine rays see the same samples at each t. Piecewise constant,
  // with shell radii off the sample grid, so rounding in |p| cannot change a sample.
  const Sampler f = [](const DVec3& p) {
    const double r = glm::length(p);
    OpticalSample s;
    s.extinction = r < 3.9 ? 0.2 : (r < 5.3 ? 1.1 : 0.05);
    s.color = Vec3(r < 4.7 ? 0.9f : 0.2f, 0.5f, r < 6.1 ? 0.1f : 0.7f);
    return s;
  };
  const Camera camera = perspectiveCamera();
  for (double sigma : {0.25, 1.0, 4.0}) {
    const TensorStencil s = tensorStencil(camera, 1.5, 10.5, sigma);  // near a corner: oblique
    const TensorCompositor tc = tensorPixel(f, s, sigma);
    const FrontToBack ray = plainRay(f, s.centre());
    const TensorTransparency tt = tc.neighbourhoodTransparency();
    EXPECT_EQ(tt.fallback, TensorFallback::None);
    EXPECT_EQ(tt.transparency, ray.transparency()) << sigma;
    EXPECT_EQ(tc.neighbourhoodColor(), ray.color()) << sigma;
    EXPECT_LT(ray.transparency(), 0.5);  // the shells are not empty
  }
}

TEST(TensorStencil, PerspectiveSigmaZeroGivesTheRay) {
  const Sampler f = smoothField(11u);
  const Camera camera = perspectiveCamera();
  const TensorStencil s = tensorStencil(camera, 4.5, 2.5, 0.5);
  const TensorCompositor tc = tensorPixel(f, s, 0.0);
  const FrontToBack ray = plainRay(f, s.centre());
  EXPECT_EQ(tc.fallback(), TensorFallback::None);
  EXPECT_EQ(tc.neighbourhoodTransparency().transparency, ray.transparency());
  EXPECT_EQ(tc.ray().transparency(), ray.transparency());
  // C(N) is summed by the compositor (T_k E_k per segment), not by FrontToBack: equal to rounding.
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(tc.neighbourhoodColor()[c], ray.color()[c], 1e-14);
  EXPECT_NE(tc.gradient(), DVec2(0.0));  // the field does vary transversely
}

TEST(TensorStencil, PerspectiveConvergesToGaussianSupersampling) {
  const Sampler f = smoothField(20240607u);
  const Camera camera = perspectiveCamera();
  // An off-axis pixel (~25 degrees from the axis): the stencil rays diverge and are oblique.
  const double x = 3.5, y = 9.5;
  const double sigmas[] = {0.4, 0.2, 0.1, 0.05};
  double prevT = 0.0, prevC = 0.0;
  for (int k = 0; k < 4; ++k) {
    const double sigma = sigmas[k];
    const TensorStencil s = tensorStencil(camera, x, y, sigma);
    const TensorCompositor tc = tensorPixel(f, s, sigma);
    const Average ref = explicitGaussian(f, camera, x, y, sigma);
    const double errT = std::abs(tc.neighbourhoodTransparency().transparency - ref.transparency);
    const double errC = glm::length(tc.neighbourhoodColor() - ref.color);
    const double rayT = std::abs(tc.ray().transparency() - ref.transparency);
    const double rayC = glm::length(tc.ray().color() - ref.color);
    // The parallel bundle of the orthographic scheme with the footprint of the slab's middle
    // (t0 = 5): neighbour i, j passes through the perspective neighbour's point at t0 with
    // the centre's direction. It ignores the footprint's growth with depth.
    TensorStencil parallel = s;
    const double t0 = 5.0;
    for (Ray& r : parallel.rays) {
      r.origin = s.centre().origin + t0 * (r.direction - s.centre().direction);
      r.direction = s.centre().direction;
    }
    const TensorCompositor tp = tensorPixel(f, parallel, sigma);
    const double errParallelT =
        std::abs(tp.neighbourhoodTransparency().transparency - ref.transparency);
    EXPECT_EQ(tc.fallback(), TensorFallback::None);
    std::printf("sigma %.3f px: |dT| %.3e (ray %.3e, parallel bundle %.3e), |dC| %.3e (ray %.3e)",
                sigma, errT, rayT, errParallelT, errC, rayC);
    if (k > 0) {
      const double orderT = std::log2(prevT / errT), orderC = std::log2(prevC / errC);
      std::printf(", order T %.2f C %.2f", orderT, orderC);
      // Observed 3.9-4.0 (C: 3.6 from 0.1 to 0.05 px), the orthographic order: the neglected
      // terms are O(w^4) and O(w^3) times the O(sigma^2) mean, as without divergence.
      EXPECT_GT(orderT, 3.3) << sigma;
      EXPECT_GT(orderC, 3.3) << sigma;
    }
    std::printf("\n");
    if (sigma <= 0.2) {
      EXPECT_LT(errT, 0.05 * rayT) << sigma;  // far better than the single ray
      EXPECT_LT(errC, 0.05 * rayC) << sigma;
    }
    // The divergence matters: the parallel bundle's error is O(sigma^2) (observed order ~1.9,
    // the footprint's relative change over the slab times the O(sigma^2) correction), the
    // perspective stencil's O(sigma^4).
    if (sigma <= 0.1) {
      EXPECT_LT(errT, 0.1 * errParallelT) << sigma;
    }
    prevT = errT;
    prevC = errC;
  }
}

TEST(TensorStencil, OrthographicEqualsTheParallelBundleInWorldUnits) {
  // The scheme before perspective support: world-unit sigma and spacing, the stencil as
  // translates of the ray by i h u + j h v (u, v unit image-plane axes). In pixel units with
  // the camera's own neighbour rays the result must agree: eq. (29) is invariant under the
  // scaling w -> s w (sigma^2 M and sigma^2 g g^T unchanged), only rounding differs.
  const Sampler f = smoothField(5u);
  const Camera camera = orthographicCamera();
  const double pixel = camera.desc().frameWidth / camera.width();
  const double x = 5.5, y = 7.5;
  const Ray c = camera.generateRay(x, y);
  const DVec3 u = glm::normalize(camera.generateRay(x + 1.0, y).origin - c.origin);
  const DVec3 v = glm::normalize(camera.generateRay(x, y + 1.0).origin - c.origin);
  for (double sigma : {0.5, 0.1}) {
    const TensorCompositor now = tensorPixel(f, tensorStencil(camera, x, y, sigma), sigma);
    TensorStencil old;
    old.h = sigma * pixel;
    for (int j = -1; j <= 1; ++j)
      for (int i = -1; i <= 1; ++i)
        old.rays[stencilIndex(i, j)] = Ray{c.origin + (i * old.h) * u + (j * old.h) * v, c.direction};
    const TensorCompositor before = tensorPixel(f, old, sigma * pixel);
    ASSERT_EQ(now.fallback(), TensorFallback::None);
    const double tNow = now.neighbourhoodTransparency().transparency;
    const double tBefore = before.neighbourhoodTransparency().transparency;
    EXPECT_NEAR(tNow / tBefore, 1.0, 1e-12) << sigma;
    EXPECT_NE(tNow, now.ray().transparency());  // the filter does something here
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(now.neighbourhoodColor()[k], before.neighbourhoodColor()[k], 1e-12) << sigma;
    EXPECT_EQ(now.ray().transparency(), before.ray().transparency());  // same centre ray
    // Derivatives per pixel = per world unit x pixel size (g), x pixel^2 (M).
    EXPECT_NEAR(now.gradient().x, before.gradient().x * pixel, 1e-9 * std::abs(now.gradient().x) + 1e-12);
    EXPECT_NEAR(now.hessian().yy, before.hessian().yy * pixel * pixel,
                1e-6 * std::abs(now.hessian().yy) + 1e-10);
  }
}

}  // namespace
}  // namespace mfrt::core
