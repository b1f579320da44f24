// The packet kernel (volume/packet_march.h) against the scalar double kernel it replaces on
// fixed-step single-field intervals, unlit and lit (eq. 14-15): the same samples (count and early termination),
// the same image within what float arithmetic is entitled to, dense spans (tau > 2) and
// infinite extinction through the scalar fallback, and a known integral.
#include <gtest/gtest.h>

#include <openvdb/openvdb.h>

#include <cmath>
#include <random>
#include <vector>

#include "volume/block_ranges.h"
#include "volume/extinction_bounds.h"
#include "volume/lookup_table.h"
#include "volume/openvdb_interop.h"
#include "volume/packet_march.h"
#include "volume/shading.h"
#include "core/transmittance_accumulator.h"
#include "volume/volume.h"
#include "volume/volume_classifier.h"
#include "volume/volume_integrator.h"

namespace mfrt::volume {
namespace {

constexpr double kVoxel = 0.02;

/// A Gaussian blob of peak `peak` (radius ~0.5) on voxels of 0.02, plus a sparse shell of
/// tiles: leaves, constant blocks and background all occur along the rays.
openvdb::FloatGrid::Ptr blobGrid(float peak) {
  openvdb::initialize();
  auto g = openvdb::FloatGrid::create(0.0f);
  g->setName("density");
  g->setTransform(openvdb::math::Transform::createLinearTransform(kVoxel));
  auto acc = g->getAccessor();
  for (int z = -40; z <= 40; ++z)
    for (int y = -40; y <= 40; ++y)
      for (int x = -40; x <= 40; ++x) {
        const double r2 = (x * x + y * y + z * z) * kVoxel * kVoxel;
        const float v = float(peak * std::exp(-r2 / 0.16));
        if (v > 1e-3f) acc.setValue(openvdb::Coord(x, y, z), v);
      }
  g->tree().addTile(1, openvdb::Coord(48, 0, 0), 0.5f * peak, true);  // one constant 8^3 block
  return g;
}

/// One field's 1D transfer function: rgba linear from `lo` at 0 to `hi` at `top`.
VolumeClassifier rampClassifier(const Volume& volume, double top, const Vec4& lo, const Vec4& hi) {
  CascadedDecoder::Tables tables;
  tables[0] = LookupTable::fromControlPoints(0.0, top, std::vector<LookupTable::RgbaPoint>{{0.0, lo}, {top, hi}});
  return VolumeClassifier(volume, std::make_shared<CascadedDecoder>(tables), {0, -1, -1, -1},
                          ClassificationOrder::InterpolateThenClassify);
}

/// Opacities per voxel length.
OpticalModel voxelOpacityModel() {
  OpticalModel model;
  model.opacityUnit = kVoxel;
  return model;
}

/// Rays through the blob from a sphere of radius 2 (world units).
std::vector<core::Ray> rays(int count) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<core::Ray> out;
  for (int i = 0; i < count; ++i) {
    const DVec3 o = 2.0 * glm::normalize(DVec3(u(rng), u(rng), u(rng)));
    const DVec3 target(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
    out.push_back({o, glm::normalize(target - o)});
  }
  return out;
}

struct Traced {
  DVec3 color;
  double transparency;
  std::uint64_t samples;
  bool terminated;
};

class PacketKernel : public ::testing::Test {
 protected:
  /// The Riemann rule (MarchSettings::riemann) instead of linear spans.
  bool riemann = false;

  void render(float peak, double alphaAtPeak, double cutoff, bool packets, std::vector<Traced>& out,
              double step = 0.5 * kVoxel) {
    const auto volume = volumeFromGrids({{"density", blobGrid(peak)}});
    const VolumeClassifier classifier = rampClassifier(*volume, double(peak), Vec4(0.2f, 0.4f, 1.0f, 0.0f),
                                                       Vec4(1.0f, 0.8f, 0.3f, float(alphaAtPeak)));
    const OpticalModel model = voxelOpacityModel();
    VolumeIntegrator integrator(*volume, classifier, model);
    integrator.setPacketKernel(packets);
    core::MarchSettings settings;
    settings.step = step;
    settings.phaseOrigin = 0.013;
    settings.terminationTransparency = cutoff;
    settings.riemann = riemann;
    EXPECT_EQ(!integrator.kernelFeatures(settings).packet.empty(), packets);
    out.clear();
    for (const core::Ray& r : rays(200)) {
      core::FrontToBack acc;
      core::RayCounters counters;
      // Two intervals per ray (split off the grid lattice), as empty-space skipping makes them.
      integrator.integrate(r, {1.0, 1.9137}, settings, acc, counters);
      integrator.integrate(r, {1.9137, 3.0}, settings, acc, counters);
      out.push_back({acc.color(), acc.transparency(), counters.samples, counters.terminatedEarly});
    }
  }
};

// Float arithmetic: positions to ~1e-6 voxel, table indices in float, spans' weights and the
// prefix sum of optical depth in float. Against the double kernel the colour and T of every
// ray stay within 2e-5 (measured: see the maxima printed), far below 1/255 and below the
// discretisation error of the step itself (docs/performance.md). Under the Riemann rule too
// (grid points held over whole steps, the colour in float across a packet).
TEST_F(PacketKernel, MatchesTheScalarKernelWithinFloatRounding) {
  for (const bool rule : {false, true})
  for (const double cutoff : {0.0, 1e-2}) {
    riemann = rule;
    SCOPED_TRACE(riemann ? "riemann" : "linear");
    std::vector<Traced> scalar, packet;
    const double alpha = cutoff > 0.0 ? 0.3 : 0.05;  // dense enough to terminate rays
    render(1.0f, alpha, cutoff, false, scalar);
    render(1.0f, alpha, cutoff, true, packet);
    ASSERT_EQ(scalar.size(), packet.size());
    double maxColor = 0.0, maxT = 0.0;
    int terminated = 0;
    for (std::size_t i = 0; i < scalar.size(); ++i) {
      if (cutoff == 0.0) {
        EXPECT_EQ(scalar[i].samples, packet[i].samples) << "ray " << i;
      } else {
        EXPECT_LE(std::abs(double(scalar[i].samples) - double(packet[i].samples)), 1.0) << "ray " << i;
      }
      EXPECT_EQ(scalar[i].terminated, packet[i].terminated) << "ray " << i;
      terminated += packet[i].terminated;
      for (int c = 0; c < 3; ++c) maxColor = std::max(maxColor, std::abs(scalar[i].color[c] - packet[i].color[c]));
      maxT = std::max(maxT, std::abs(scalar[i].transparency - packet[i].transparency));
    }
    EXPECT_LT(maxColor, 2e-5) << "cutoff " << cutoff;
    EXPECT_LT(maxT, 2e-5) << "cutoff " << cutoff;
    if (cutoff > 0.0) {
      EXPECT_GT(terminated, 10);  // the termination path is exercised
    }
    std::printf("%s, cutoff %g: max |dC| %.3g, max |dT| %.3g, %d rays terminated\n", riemann ? "riemann" : "linear",
                cutoff, maxColor, maxT, terminated);
  }
}

// Spans with tau > 2 (an opacity of 0.999 per voxel) and infinite extinction (opacity 1)
// composite through the scalar model in double: the same as the scalar kernel to rounding.
// The Riemann rule takes them in its packets (opacity -expm1(-tau) is exact in float for any
// tau, an opaque lane's +inf stops only the lanes behind it): within the same bound.
TEST_F(PacketKernel, DenseAndOpaqueSpansTakeTheScalarModel) {
  for (const bool rule : {false, true})
  for (const double alpha : {0.999, 1.0}) {
    riemann = rule;
    SCOPED_TRACE(riemann ? "riemann" : "linear");
    std::vector<Traced> scalar, packet;
    render(1.0f, alpha, 1e-4, false, scalar);
    render(1.0f, alpha, 1e-4, true, packet);
    double maxDiff = 0.0;
    int opaque = 0;
    for (std::size_t i = 0; i < scalar.size(); ++i) {
      EXPECT_LE(std::abs(double(scalar[i].samples) - double(packet[i].samples)), 1.0) << "ray " << i;
      for (int c = 0; c < 3; ++c) maxDiff = std::max(maxDiff, std::abs(scalar[i].color[c] - packet[i].color[c]));
      maxDiff = std::max(maxDiff, std::abs(scalar[i].transparency - packet[i].transparency));
      opaque += packet[i].transparency < 1e-4;
    }
    EXPECT_GT(opaque, 50) << "alpha " << alpha;
    EXPECT_LT(maxDiff, 1e-4) << "alpha " << alpha;
  }
}

// Shadow rays (TransmittanceAccumulator): the optical depth alone, in packets, against the
// scalar kernel's trapezoid per span (and, under the Riemann rule, its sum of kappa step over
// the grid points in (tNear, tFar]): within 2e-5 relative (float extinction, and a value on
// a table bin's edge that the float index map puts in the next bin; measured 6.3e-6), the
// same samples, and with a cut-off the same rays stop within one sample.
TEST(PacketKernelShadowRays, OpticalDepthMatchesTheScalarKernel) {
  const auto volume = volumeFromGrids({{"density", blobGrid(1.0f)}});
  const VolumeClassifier classifier =
      rampClassifier(*volume, 1.0, Vec4(0.2f, 0.4f, 1.0f, 0.0f), Vec4(1.0f, 0.8f, 0.3f, 0.3f));
  OpticalModel model = voxelOpacityModel();
  for (const bool riemann : {false, true})
  for (const double cutoff : {0.0, 1e-2}) {
    SCOPED_TRACE(riemann ? "riemann" : "linear");
    std::vector<double> depth[2];
    std::vector<std::uint64_t> samples[2];
    std::vector<bool> terminated[2];
    for (const bool packets : {false, true}) {
      VolumeIntegrator integrator(*volume, classifier, model);
      integrator.setPacketKernel(packets);
      core::MarchSettings settings;
      settings.step = 0.5 * kVoxel;
      settings.phaseOrigin = 0.013;
      settings.terminationTransparency = cutoff;
      settings.riemann = riemann;
      for (const core::Ray& r : rays(200)) {
        core::TransmittanceAccumulator acc;
        core::RayCounters counters;
        integrator.integrate(r, {1.0, 1.9137}, settings, acc, counters);
        if (!counters.terminatedEarly) integrator.integrate(r, {1.9137, 3.0}, settings, acc, counters);
        depth[packets].push_back(acc.opticalDepth());
        samples[packets].push_back(counters.samples);
        terminated[packets].push_back(counters.terminatedEarly);
      }
    }
    int stopped = 0;
    double worst = 0.0;
    for (std::size_t i = 0; i < depth[0].size(); ++i) {
      EXPECT_EQ(terminated[0][i], terminated[1][i]) << "ray " << i;
      stopped += terminated[1][i];
      if (cutoff == 0.0) {
        EXPECT_EQ(samples[0][i], samples[1][i]) << "ray " << i;
        worst = std::max(worst, std::abs(depth[0][i] - depth[1][i]) / std::max(depth[0][i], 1e-3));
      } else {
        EXPECT_LE(std::abs(double(samples[0][i]) - double(samples[1][i])), 1.0) << "ray " << i;
      }
    }
    EXPECT_LT(worst, 2e-5) << "cutoff " << cutoff;
    if (cutoff > 0.0) {
      EXPECT_GT(stopped, 10);
    }
    std::printf("shadow rays (%s), cutoff %g: max relative |d depth| %.3g, %d terminated\n",
                riemann ? "riemann" : "linear", cutoff, worst, stopped);
  }
}

// tNear is the first packet's lane 0 (a span of length 0) and the grid points fill its other
// lanes: short intervals of every sample count from 1 (tFar alone after tNear) to three
// packets, starting off the grid, inside the blob where an opacity of 1 makes the sample at
// tNear opaque (infinite extinction at a zero-length span), both accumulators. The packet
// kernel takes the scalar kernel's samples and stays within its float rounding (2e-5; dense
// and opaque spans 1e-4, as above).
TEST(PacketKernelShortIntervals, EverySampleCountMatchesTheScalarKernel) {
  const auto volume = volumeFromGrids({{"density", blobGrid(1.0f)}});
  const OpticalModel model = voxelOpacityModel();
  const double step = 0.5 * kVoxel;
  for (const double alpha : {0.3, 1.0}) {
    const VolumeClassifier classifier =
        // Opacity 1 from density 0.5 up: the blob's core is opaque (infinite extinction).
        rampClassifier(*volume, alpha < 1.0 ? 1.0 : 0.5, Vec4(0.2f, 0.4f, 1.0f, 0.0f), Vec4(1.0f, 0.8f, 0.3f, float(alpha)));
    VolumeIntegrator scalar(*volume, classifier, model), packet(*volume, classifier, model);
    scalar.setPacketKernel(false);
    packet.setPacketKernel(true);
    core::MarchSettings settings;
    settings.step = step;
    settings.phaseOrigin = 0.013;
    settings.terminationTransparency = 0.0;
    ASSERT_FALSE(packet.kernelFeatures(settings).packet.empty());
    const double bound = alpha < 1.0 ? 2e-5 : 1e-4;
    int opaqueFronts = 0;
    const std::vector<core::Ray> rs = rays(40);
    for (std::size_t i = 0; i < rs.size(); ++i)
      for (int n = 0; n <= 50; ++n) {
        // From a point inside the blob (t = 2 is its centre), n grid points inside the interval.
        const double tNear = 1.9 + 0.37 * step, tFar = tNear + (double(n) + 0.5) * step;
        core::FrontToBack c[2];
        core::TransmittanceAccumulator d[2];
        core::RayCounters cc[2], dc[2];
        scalar.integrate(rs[i], {tNear, tFar}, settings, c[0], cc[0]);
        packet.integrate(rs[i], {tNear, tFar}, settings, c[1], cc[1]);
        scalar.integrate(rs[i], {tNear, tFar}, settings, d[0], dc[0]);
        packet.integrate(rs[i], {tNear, tFar}, settings, d[1], dc[1]);
        ASSERT_EQ(cc[0].samples, cc[1].samples) << "ray " << i << ", " << n << " grid points";
        ASSERT_EQ(dc[0].samples, dc[1].samples) << "ray " << i << ", " << n << " grid points";
        EXPECT_EQ(cc[1].samples, std::uint64_t(n) + 2);  // tNear, the grid points, tFar
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[0].color()[k], c[1].color()[k], bound) << "ray " << i << ", n " << n;
        EXPECT_NEAR(c[0].transparency(), c[1].transparency(), bound) << "ray " << i << ", n " << n;
        EXPECT_NEAR(d[0].transparency(), d[1].transparency(), bound) << "ray " << i << ", n " << n;
        EXPECT_TRUE(std::isfinite(c[1].color()[0]) && std::isfinite(c[1].transparency())) << "ray " << i << ", n " << n;
        // One span and T exactly 0: an end sample of infinite extinction (tNear's or tFar's).
        opaqueFronts += alpha == 1.0 && n == 0 && c[0].transparency() == 0.0;
      }
    if (alpha == 1.0) {
      EXPECT_GT(opaqueFronts, 20);  // of the 40 rays' one-span intervals
      std::printf("one-span intervals with an opaque end sample: %d of %zu\n", opaqueFronts, rs.size());
    }
  }
}

// A constant medium (a field of one value everywhere the ray goes): T = exp(-kappa L) and
// C = c (1 - T), the continuum limit exactly (eq. 18, 27), to float precision.
TEST_F(PacketKernel, ConstantMediumMatchesItsIntegral) {
  openvdb::initialize();
  auto g = openvdb::FloatGrid::create(0.0f);
  g->setTransform(openvdb::math::Transform::createLinearTransform(kVoxel));
  g->denseFill(openvdb::CoordBBox(openvdb::Coord(-64), openvdb::Coord(63)), 0.5f, true);
  const auto volume = volumeFromGrids({{"density", g}});
  const VolumeClassifier classifier =
      rampClassifier(*volume, 1.0, Vec4(0.5f, 0.25f, 1.0f, 0.02f), Vec4(0.5f, 0.25f, 1.0f, 0.02f));
  OpticalModel model = voxelOpacityModel();
  VolumeIntegrator integrator(*volume, classifier, model);
  core::MarchSettings settings;
  settings.step = 0.37 * kVoxel;
  settings.terminationTransparency = 0.0;
  ASSERT_FALSE(integrator.kernelFeatures(settings).packet.empty());
  const double kappa = -std::log1p(-double(0.02f)) / kVoxel;
  for (const double length : {0.01, 0.3, 1.2}) {
    core::FrontToBack acc;
    core::RayCounters counters;
    integrator.integrate({DVec3(-0.6, 0.1, 0.05), DVec3(1, 0, 0)}, {0.0, length}, settings, acc, counters);
    const double t = std::exp(-kappa * length);
    EXPECT_NEAR(acc.transparency(), t, 2e-6 * std::max(t, 1e-3)) << length;
    EXPECT_NEAR(acc.color().r, 0.5 * (1.0 - t), 2e-6) << length;
    EXPECT_NEAR(acc.color().b, 1.0 * (1.0 - t), 2e-6) << length;
    EXPECT_NEAR(acc.logTransparency(), -kappa * length, 1e-5 * kappa * length) << length;
  }
}

/// The blob with voxel noise and constant tiles of several values beside it (every corner
/// of a cell may differ; cells straddle bricks, constant blocks and the background).
openvdb::FloatGrid::Ptr noisyBlobGrid() {
  auto g = blobGrid(1.0f);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> noise(0.0f, 0.3f);
  auto acc = g->getAccessor();
  for (auto it = g->tree().beginLeaf(); it; ++it)
    for (auto v = it->beginValueOn(); v; ++v) v.setValue(std::min(1.0f, v.getValue() + noise(rng)));
  for (int k = 0; k < 6; ++k) g->tree().addTile(1, openvdb::Coord(-48 + 16 * k, -48, 8 * (k % 3)), 0.15f * float(k), true);
  return g;
}

/// A light visibility that varies smoothly in space (a stand-in for shadows): counts its
/// queries, so the lit packet kernel can be held to the scalar kernel's queries.
class StripedVisibility final : public LightVisibility {
 public:
  double visibility(const DVec3& p, std::size_t light, const DVec3&, double) override {
    ++queries;
    return 0.6 + 0.4 * std::sin(7.0 * p.x + 3.0 * p.y + double(light));
  }
  std::uint64_t queries = 0;
};

struct LitCase {
  const char* name;
  GradientMethod gradient;
  bool opacityTerm, twoSided, isotropic, pointLight, shadows, extinctionModel;
  float peakAlpha = 0.2f;  ///< the table's opacity at the blob's peak
  bool noisy = false;      ///< noisyBlobGrid
};

class LitPacketKernel : public ::testing::TestWithParam<LitCase> {
 protected:
  struct Run {
    std::vector<Traced> rays;
    std::uint64_t gradients = 0, queries = 0;
  };
  Run render(bool packets, double cutoff, bool riemann = false) {
    const LitCase& c = GetParam();
    const auto volume = volumeFromGrids({{"density", c.noisy ? noisyBlobGrid() : blobGrid(1.0f)}});
    const VolumeClassifier classifier =
        rampClassifier(*volume, 1.0, Vec4(0.2f, 0.4f, 1.0f, 0.0f), Vec4(1.0f, 0.8f, 0.3f, c.peakAlpha));
    OpticalModel model = voxelOpacityModel();
    if (c.extinctionModel) {
      model.kind = OpticalModel::Kind::Extinction;
      model.extinctionScale = 400.0;
    }
    VolumeIntegrator integrator(*volume, classifier, model);
    integrator.setPacketKernel(packets);
    std::vector<core::Light> lights(2);
    lights[0].direction = glm::normalize(DVec3(-0.3, -1.0, -0.4));
    lights[0].color = Vec3(1.0f, 0.9f, 0.8f);
    lights[1].kind = c.pointLight ? core::Light::Kind::Point : core::Light::Kind::Directional;
    lights[1].direction = glm::normalize(DVec3(0.5, 0.2, -1.0));
    lights[1].position = DVec3(1.5, 1.0, 2.0);
    lights[1].intensity = c.pointLight ? 6.0 : 0.5;
    VolumeLighting lighting;
    lighting.nwm.gradient = c.gradient;
    lighting.nwm.opacity = {c.opacityTerm, 1.0};  // per (value per world unit): |grad| up to ~4
    lighting.nwm.diffuse = {true, 0.1};
    lighting.nwm.twoSided = c.twoSided;
    lighting.nwm.isotropic = c.isotropic;
    lighting.lights = lights.data();
    lighting.lightCount = lights.size();
    StripedVisibility visibility;
    if (c.shadows) lighting.visibility = &visibility;
    integrator.setLighting(&lighting);
    core::MarchSettings settings;
    settings.step = 0.5 * kVoxel;
    settings.phaseOrigin = 0.013;
    settings.terminationTransparency = cutoff;
    settings.riemann = riemann;
    EXPECT_EQ(!integrator.kernelFeatures(settings).packet.empty(), packets);
    Run out;
    for (const core::Ray& r : rays(200)) {
      core::FrontToBack acc;
      core::RayCounters counters;
      integrator.integrate(r, {1.0, 1.9137}, settings, acc, counters);
      integrator.integrate(r, {1.9137, 3.0}, settings, acc, counters);
      out.rays.push_back({acc.color(), acc.transparency(), counters.samples, counters.terminatedEarly});
    }
    out.gradients = integrator.gradientEvaluations();
    out.queries = visibility.queries;
    return out;
  }
};

// Eq. (14-15) in float against the scalar kernel in double: every ray's colour and T within
// 5e-5 (float gradients, normals and Blinn-Phong powers; the unlit kernel's own differences
// are 2e-5), the same samples, gradients and shadow queries. With early termination the same
// rays stop, within one sample. Under the Riemann rule too.
TEST_P(LitPacketKernel, MatchesTheScalarKernelWithinFloatRounding) {
  for (const bool riemann : {false, true})
  for (const double cutoff : {0.0, 0.05}) {
    SCOPED_TRACE(riemann ? "riemann" : "linear");
    const Run scalar = render(false, cutoff, riemann), packet = render(true, cutoff, riemann);
    ASSERT_EQ(scalar.rays.size(), packet.rays.size());
    double maxColor = 0.0, maxT = 0.0, lit = 0.0, sum = 0.0;
    int terminated = 0;
    for (std::size_t i = 0; i < scalar.rays.size(); ++i) {
      const Traced &s = scalar.rays[i], &p = packet.rays[i];
      if (cutoff == 0.0) {
        EXPECT_EQ(s.samples, p.samples) << "ray " << i;
      } else {
        EXPECT_LE(std::abs(double(s.samples) - double(p.samples)), 1.0) << "ray " << i;
      }
      EXPECT_EQ(s.terminated, p.terminated) << "ray " << i;
      terminated += p.terminated;
      for (int k = 0; k < 3; ++k) {
        maxColor = std::max(maxColor, std::abs(s.color[k] - p.color[k]));
        lit = std::max(lit, s.color[k]);
        sum += s.color[k];
      }
      maxT = std::max(maxT, std::abs(s.transparency - p.transparency));
    }
    EXPECT_LT(maxColor, 5e-5) << "cutoff " << cutoff;
    EXPECT_LT(maxT, 5e-5) << "cutoff " << cutoff;
    EXPECT_GT(lit, 0.05);  // something is lit at all
    if (cutoff == 0.0) {
      EXPECT_EQ(scalar.gradients, packet.gradients);
      EXPECT_EQ(scalar.queries, packet.queries);
    } else {
      EXPECT_GT(terminated, 10);
      EXPECT_LE(std::abs(double(scalar.gradients) - double(packet.gradients)), double(terminated));
    }
    EXPECT_GT(packet.gradients, 0u);
    std::printf("%s, %s, cutoff %g: max |dC| %.3g, max |dT| %.3g, %d terminated, %llu gradients, sum C %.9g\n",
                GetParam().name, riemann ? "riemann" : "linear", cutoff, maxColor, maxT, terminated,
                static_cast<unsigned long long>(packet.gradients), sum);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Lighting, LitPacketKernel,
    ::testing::Values(
        LitCase{"analytic", GradientMethod::Analytic, false, false, false, false, false, false},
        LitCase{"central_difference", GradientMethod::CentralDifference, false, false, false, false, false, false},
        LitCase{"opacity_term", GradientMethod::Analytic, true, false, false, false, false, false},
        LitCase{"two_sided_point_light", GradientMethod::Analytic, false, true, false, true, false, false},
        LitCase{"shadows", GradientMethod::Analytic, true, false, false, true, true, false},
        LitCase{"isotropic", GradientMethod::Analytic, false, false, true, false, true, false},
        LitCase{"extinction_model", GradientMethod::CentralDifference, true, false, false, false, false, true},
        // Opacities near 1 modulated by eq. (14): the extinction of a' from the table's
        // -ln(1 - a) and log1p of the change (packet_march.cpp), spans of tau > 2 in double.
        LitCase{"dense_opacity_term", GradientMethod::Analytic, true, false, false, false, false, false, 0.999f},
        LitCase{"noisy_analytic", GradientMethod::Analytic, false, false, false, false, false, false, 0.2f, true},
        LitCase{"noisy_central_difference", GradientMethod::CentralDifference, false, false, false, false, false, false, 0.2f, true}),
    [](const ::testing::TestParamInfo<LitCase>& info) { return std::string(info.param.name); });

// A plateau of equal voxels has no gradient, so no normal: with only the diffuse term
// (kEmissive 0) its samples are black in both kernels, exactly. The scalar kernel once
// summed v_i dw_i over the eight corners, whose rounding (~1e-17) gave a random normal and
// lit up to half the plateau's samples.
TEST(LitKernels, FlatCellsHaveNoNormalInEitherKernel) {
  openvdb::initialize();
  auto g = openvdb::FloatGrid::create(0.0f);
  g->setTransform(openvdb::math::Transform::createLinearTransform(kVoxel));
  auto acc = g->getAccessor();
  for (int z = -20; z <= 20; ++z)
    for (int y = -20; y <= 20; ++y)
      for (int x = -20; x <= 20; ++x) acc.setValue(openvdb::Coord(x, y, z), std::max(x, 0) > 12 ? 0.7f : 1.0f);
  const auto volume = volumeFromGrids({{"density", g}});
  const VolumeClassifier classifier =
      rampClassifier(*volume, 1.0, Vec4(1.0f, 1.0f, 1.0f, 0.5f), Vec4(1.0f, 1.0f, 1.0f, 0.5f));
  OpticalModel model = voxelOpacityModel();
  core::Light light;
  light.direction = glm::normalize(DVec3(-0.3, -1.0, -0.4));
  VolumeLighting lighting;
  lighting.nwm.gradient = GradientMethod::Analytic;
  lighting.nwm.kEmissive = 0.0;
  lighting.nwm.kDiffuse = 1.0;
  lighting.nwm.kSpecular = 0.0;
  lighting.lights = &light;
  lighting.lightCount = 1;
  core::MarchSettings settings;
  settings.step = 0.37 * kVoxel;
  settings.terminationTransparency = 0.0;
  for (const bool packets : {false, true}) {
    VolumeIntegrator integrator(*volume, classifier, model);
    integrator.setPacketKernel(packets);
    integrator.setLighting(&lighting);
    ASSERT_EQ(!integrator.kernelFeatures(settings).packet.empty(), packets);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.35, 0.2);
    for (int i = 0; i < 200; ++i) {
      // Rays inside the plateau (index x < 12), along random directions.
      const DVec3 o(u(rng), u(rng), u(rng));
      const DVec3 d = glm::normalize(DVec3(u(rng), u(rng), u(rng)));
      core::FrontToBack f;
      core::RayCounters counters;
      integrator.integrate({o, d}, {0.0, 0.03}, settings, f, counters);
      EXPECT_LT(f.transparency(), 1.0);
      EXPECT_EQ(f.color().r, 0.0) << (packets ? "packet" : "scalar") << " ray " << i;
    }
  }
}

// The error-controlled rule in packets (marchEstimatedPackets) on the blob, against the
// continuum limit of the same voxels (VolumeIntegrator::integrateReference) and the scalar
// rule: within its tolerance of the continuum on every ray, and never cheaper than the
// scalar rule by more than float rounding of its decisions (T at a batch's start bounds the
// T in front of each span, so it refines at least where the scalar rule does).
TEST(PacketKernelErrorControlled, StaysWithinItsToleranceAndRefinesAtLeastWhereTheScalarRuleDoes) {
  const auto volume = volumeFromGrids({{"density", blobGrid(1.0f)}});
  for (const double alphaAtPeak : {0.3, 0.95}) {
    const VolumeClassifier classifier =
        rampClassifier(*volume, 1.0, Vec4(0.2f, 0.4f, 1.0f, 0.0f), Vec4(1.0f, 0.8f, 0.3f, float(alphaAtPeak)));
    const OpticalModel model = voxelOpacityModel();
    const auto bounds = ExtinctionBounds::build(*computeBlockRanges(*volume), classifier, model, volume.get());
    ASSERT_TRUE(bounds);
    VolumeIntegrator packet(*volume, classifier, model), scalar(*volume, classifier, model);
    packet.setExtinctionBounds(bounds);
    scalar.setExtinctionBounds(bounds);
    scalar.setPacketKernel(false);
    const std::vector<core::Ray> probes = rays(100);
    const core::Interval interval{1.0, 3.0};
    std::vector<core::ContinuumResult> references;
    for (const core::Ray& r : probes) references.push_back(scalar.integrateReference(r, interval, 0.5 * kVoxel, 1e-6));
    for (const double tolerance : {1e-2, 1e-3}) {
      core::MarchSettings settings;
      settings.step = 8 * kVoxel;
      settings.phaseOrigin = 0.013;
      settings.maxSubdivisionDepth = 6;
      settings.adaptiveRule = core::AdaptiveRule::ErrorEstimate;
      settings.errorTolerance = tolerance;
      settings.errorLength = 2.0;  // the rays' interval
      settings.featureLength = 3 * kVoxel;
      settings.terminationTransparency = 0.0;
      ASSERT_FALSE(packet.kernelFeatures(settings).packet.empty());
      ASSERT_TRUE(scalar.kernelFeatures(settings).packet.empty());
      std::uint64_t packetSamples = 0, scalarSamples = 0, packetSubdivisions = 0;
      double worst = 0.0, worstScalar = 0.0;
      for (std::size_t i = 0; i < probes.size(); ++i) {
        const core::Ray& r = probes[i];
        const core::ContinuumResult& ref = references[i];
        core::FrontToBack a, b;
        core::RayCounters ca, cb;
        packet.integrate(r, interval, settings, a, ca);
        scalar.integrate(r, interval, settings, b, cb);
        const auto error = [&](const core::FrontToBack& acc) {
          double e = std::abs(acc.transparency() - ref.transparency);
          for (int c = 0; c < 3; ++c) e = std::max(e, std::abs(acc.color()[c] - ref.color[c]));
          return e;
        };
        worst = std::max(worst, error(a));
        worstScalar = std::max(worstScalar, error(b));
        packetSamples += ca.samples;
        scalarSamples += cb.samples;
        packetSubdivisions += ca.subdivisions;
        EXPECT_EQ(ca.samples - cb.samples, ca.subdivisions - cb.subdivisions) << ca.samples << " " << cb.samples << " " << ca.subdivisions << " " << cb.subdivisions;  // the same base grid
      }
      EXPECT_LE(worst, tolerance) << "alpha " << alphaAtPeak << " tolerance " << tolerance << " (scalar " << worstScalar << ")";
      EXPECT_GT(packetSubdivisions, 0u);
      EXPECT_GE(double(packetSamples), 0.99 * double(scalarSamples)) << alphaAtPeak << " " << tolerance;
      // Dense matter (tau ~ 24 per base span at alpha 0.95) is handed back to the scalar rule;
      // elsewhere T at a batch's start stands for T in front of its spans: 1.015x here.
      EXPECT_LE(double(packetSamples), 1.1 * double(scalarSamples)) << alphaAtPeak << " " << tolerance;
      std::printf("alpha %.2f tolerance %g: worst error %.3g (scalar %.3g), samples %llu (scalar %llu)\n", alphaAtPeak,
                  tolerance, worst, worstScalar, (unsigned long long)packetSamples, (unsigned long long)scalarSamples);
    }
  }
}

// Intervals the packet kernel must not take (the scalar march's checks stand).
TEST(PacketMarchApplies, RefusesWhatTheScalarMarchGuards) {
  PacketInterval in;
  in.direction[0] = 1.0;
  in.tNear = 0.0;
  in.tFar = 1.0;
  in.step = 0.01;
  EXPECT_TRUE(packetMarchApplies(in, 100.0, 1 << 20));
  EXPECT_FALSE(packetMarchApplies(in, 100.0, 50));  // beyond the sample budget
  PacketInterval far = in;
  far.tNear = 1e14;
  far.tFar = 1e14 + 1.0;
  EXPECT_FALSE(packetMarchApplies(far, 100.0, 1 << 20));  // step below t's resolution there
  PacketInterval nan = in;
  nan.tFar = std::nan("");
  EXPECT_FALSE(packetMarchApplies(nan, 100.0, 1 << 20));
  PacketInterval huge = in;
  huge.origin[1] = 3e9;  // cells beyond int32
  EXPECT_FALSE(packetMarchApplies(huge, 100.0, 1 << 20));
  EXPECT_GE(packetLanes(), 1);
}

}  // namespace
}  // namespace mfrt::volume
