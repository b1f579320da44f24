// Classification orders: the section-5 boundary example (pale red vs green), labels in
// the mixed order, eq. (25), and Theorem 1 -- on random non-overlapping neighbourhoods
// the exact average over all choice functions (eq. 6-9) equals the iteration (10).
#include "volume/classification.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <random>
#include <vector>

#include "volume/cascaded_decoder.h"

namespace mfrt::volume {
namespace {

using LT = LookupTable;

// L(0) = (0,0,0,0), L(50) = (0,1,0,1), L(100) = (1,0,0,1), linear between, one entry per
// integer value so 50 is an entry.
LT boundaryTable() {
  std::vector<Vec4> e(101);
  for (int v = 0; v <= 100; ++v) {
    e[v] = v <= 50 ? Vec4(0, v / 50.0f, 0, v / 50.0f)
                   : Vec4((v - 50) / 50.0f, (100 - v) / 50.0f, 0, 1);
  }
  return LT::fromEntries(0, 100, e);
}

CascadedDecoder singleField(LT table) {
  CascadedDecoder::Tables t;
  t[0] = std::move(table);
  return CascadedDecoder(t);
}

Neighbourhood<2> cell(float v0, float v1, float u) {
  Neighbourhood<2> n;
  n.fields[0] = {v0, 0, 0, 0};
  n.fields[1] = {v1, 0, 0, 0};
  n.weights = {1.0f - u, u};
  return n;
}

TEST(Classification, BoundaryClassifyThenInterpolateIsPaleRed) {
  const CascadedDecoder dec = singleField(boundaryTable());
  const ClassifiedSample s = classifyThenInterpolate(cell(0.0f, 100.0f, 0.5f), dec);
  EXPECT_DOUBLE_EQ(s.alpha, 0.5);
  EXPECT_DOUBLE_EQ(s.premultiplied.r, 0.5);  // pale red: half-opaque red
  EXPECT_DOUBLE_EQ(s.premultiplied.g, 0.0);
  EXPECT_DOUBLE_EQ(s.color.r, 1.0);          // eq. (25): effective colour is red
  EXPECT_DOUBLE_EQ(s.color.g, 0.0);
  EXPECT_DOUBLE_EQ(s.color.b, 0.0);
}

TEST(Classification, BoundaryInterpolateThenClassifyIsGreen) {
  const CascadedDecoder dec = singleField(boundaryTable());
  const ClassifiedSample s = interpolateThenClassify(cell(0.0f, 100.0f, 0.5f), dec);
  EXPECT_DOUBLE_EQ(s.alpha, 1.0);
  EXPECT_DOUBLE_EQ(s.color.r, 0.0);
  EXPECT_DOUBLE_EQ(s.color.g, 1.0);  // the artefact: green never present in the data
  EXPECT_DOUBLE_EQ(s.premultiplied.g, 1.0);
}

TEST(Classification, BoundaryWithControlPointTableAgreesWithinQuantisation) {
  const LT t = LT::fromControlPoints(
      0, 100, {{0, Vec4(0.0f)}, {50, Vec4(0, 1, 0, 1)}, {100, Vec4(1, 0, 0, 1)}});
  const CascadedDecoder dec = singleField(t);
  const ClassifiedSample a = classifyThenInterpolate(cell(0.0f, 100.0f, 0.5f), dec);
  const ClassifiedSample b = interpolateThenClassify(cell(0.0f, 100.0f, 0.5f), dec);
  EXPECT_NEAR(a.color.r, 1.0, 1e-6);
  EXPECT_NEAR(a.alpha, 0.5, 1e-6);
  EXPECT_NEAR(b.color.g, 1.0, 1e-3);  // 50 falls half an entry from a 12-bit entry
  EXPECT_NEAR(b.color.r, 0.0, 1e-3);
}

TEST(Classification, InterpolateThenClassifyIgnoresVariance) {
  // Section 5: {0, 240} and {118, 122} decode alike after interpolation, not before.
  const LT t = LT::fromControlPoints(0, 255, {{0, Vec4(0.0f)}, {100, Vec4(0.0f)},
                                              {120, Vec4(1, 1, 1, 1)}, {140, Vec4(0.0f)}},
                                     8);
  const CascadedDecoder dec = singleField(t);
  const ClassifiedSample wide = interpolateThenClassify(cell(0, 240, 0.5f), dec);
  const ClassifiedSample narrow = interpolateThenClassify(cell(118, 122, 0.5f), dec);
  EXPECT_EQ(wide.alpha, narrow.alpha);
  EXPECT_GT(narrow.alpha, 0.5);
  EXPECT_LT(classifyThenInterpolate(cell(0, 240, 0.5f), dec).alpha, 0.01);
  EXPECT_GT(classifyThenInterpolate(cell(118, 122, 0.5f), dec).alpha, 0.5);
}

TEST(Classification, EffectiveColourIsZeroWhenTransparent) {
  EXPECT_EQ(effectiveColor(DVec3(0.0), 0.0), DVec3(0.0));
  EXPECT_EQ(effectiveColor(DVec3(0.2, 0.1, 0.0), 0.4), DVec3(0.5, 0.25, 0.0));
  const ClassifiedSample s = fromStraightRgba(Vec4(1, 1, 1, 0));
  EXPECT_EQ(s.color, DVec3(0.0));  // no self-occlusion colour from transparent samples
  EXPECT_EQ(s.premultiplied, DVec3(0.0));
  const CascadedDecoder dec = singleField(boundaryTable());
  EXPECT_EQ(classifyThenInterpolate(cell(0, 0, 0.3f), dec).color, DVec3(0.0));
}

TEST(Classification, ZeroWeightVoxelsAreNotDecoded) {
  int calls = 0;
  const auto decode = [&calls](const float* f) {
    ++calls;
    return Vec4(f[0], 0, 0, 1);
  };
  Neighbourhood<2, 1> n;
  n.fields = {{{0.25f}, {NAN}}};
  n.weights = {1.0f, 0.0f};
  const ClassifiedSample s = classifyThenInterpolate(n, decode);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(s.color.r, 0.25);
  EXPECT_EQ(interpolateFields(n)[0], 0.25f);  // NaN of the unweighted voxel not read
}

TEST(Classification, MixedTakesLabelsFromTheNearestVoxel) {
  // F0 = intensity, F1 = label. Labels 1 and 3 interpolate to 1.8 -> label 2, a category
  // neither voxel has; mixed classification reads the label of the 0.6-weight voxel.
  CascadedDecoder::Tables t;
  t[1] = LT::fromLabels({{1, Vec4(1, 0, 0, 1)}, {2, Vec4(0, 1, 0, 1)}, {3, Vec4(0, 0, 1, 1)}});
  t[0] = LT::fromEntries(0, 100, std::vector<Vec4>(101, Vec4(1.0f)));
  const CascadedDecoder dec(t, RgbaOperator::allOr(),
                            RgbaOperator::uniform(ChannelOp::Multiply));
  Neighbourhood<2, 2> n;
  n.fields = {{{10.0f, 1.0f}, {30.0f, 3.0f}}};
  n.weights = {0.6f, 0.4f};
  EXPECT_EQ(nearestVoxel(n), 0u);
  const ClassifiedSample mixed = classifyMixed(n, 0b10u, dec);
  EXPECT_EQ(mixed.color, DVec3(1, 0, 0));
  const ClassifiedSample interp = interpolateThenClassify(n, dec);
  EXPECT_EQ(interp.color, DVec3(0, 1, 0));  // the bogus in-between category
  // No label slots: mixed is interpolate-then-classify.
  EXPECT_EQ(classifyMixed(n, 0u, dec).color, interp.color);
  // The interpolated slot really is interpolated: intensity 18 reads entry 18.
  const auto echo = [](const float* f) { return Vec4(f[0] / 100.0f, f[1] / 3.0f, 0, 1); };
  const ClassifiedSample e = classifyMixed(n, 0b10u, echo);
  EXPECT_NEAR(e.color.r, 0.18, 1e-6);
  EXPECT_NEAR(e.color.g, 1.0 / 3.0, 1e-6);
  // Ties go to the first voxel.
  n.weights = {0.5f, 0.5f};
  EXPECT_EQ(nearestVoxel(n), 0u);
  n.weights = {0.4f, 0.6f};
  EXPECT_EQ(classifyMixed(n, 0b10u, dec).color, DVec3(0, 0, 1));
}

TEST(Classification, TrilinearNeighbourhood) {
  const std::array<float, 8> w = trilinearWeights(Vec3(0.25f, 0.5f, 1.0f));
  float sum = 0;
  for (float x : w) sum += x;
  EXPECT_FLOAT_EQ(sum, 1.0f);
  EXPECT_FLOAT_EQ(w[0], 0.0f);                 // z = 0 corners carry no weight
  EXPECT_FLOAT_EQ(w[4], 0.75f * 0.5f);         // (0, 0, 1)
  EXPECT_FLOAT_EQ(w[7], 0.25f * 0.5f);         // (1, 1, 1)
  // Classify-then-interpolate over 8 corners = the weighted sum of c a and a.
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Vec4> rgba(8);
  for (Vec4& c : rgba) c = Vec4(u(rng), u(rng), u(rng), u(rng));
  Neighbourhood<8, 1> n;
  n.weights = trilinearWeights(Vec3(u(rng), u(rng), u(rng)));
  for (int i = 0; i < 8; ++i) n.fields[i] = {float(i)};
  const auto decode = [&rgba](const float* f) { return rgba[std::size_t(f[0])]; };
  const ClassifiedSample s = classifyThenInterpolate(n, decode);
  DVec3 pre(0.0);
  double a = 0;
  for (int i = 0; i < 8; ++i) {
    pre += double(n.weights[i]) * double(rgba[i].a) * DVec3(rgba[i]);
    a += double(n.weights[i]) * rgba[i].a;
  }
  EXPECT_NEAR(s.alpha, a, 1e-12);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(s.premultiplied[c], pre[c], 1e-12);
    EXPECT_NEAR(s.color[c], pre[c] / a, 1e-12);
  }
}

// ---- Theorem 1 ------------------------------------------------------------------------

struct RaySample {
  std::vector<int> voxels;      // global voxel ids in N(s); neighbourhoods are disjoint
  std::vector<double> weights;  // p_s(i), sum 1
};

template <std::size_t K>
ClassifiedSample classifySample(const RaySample& s, const std::vector<Vec4>& rgba) {
  Neighbourhood<K, 1, double> n;
  for (std::size_t i = 0; i < K; ++i) {
    n.fields[i] = {float(s.voxels[i])};
    n.weights[i] = s.weights[i];
  }
  const auto decode = [&rgba](const float* f) { return rgba[std::size_t(f[0])]; };
  return classifyThenInterpolate(n, decode);
}

TEST(Classification, Theorem1IterationEqualsAverageOverChoiceFunctions) {
  std::mt19937 rng(314159);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::uniform_int_distribution<int> sampleCount(1, 6), voxelCount(2, 3);
  for (int trial = 0; trial < 200; ++trial) {
    // A ray of S samples with disjoint neighbourhoods, eq. (4).
    std::vector<RaySample> ray(std::size_t(sampleCount(rng)));
    std::vector<Vec4> rgba;
    for (RaySample& s : ray) {
      const int k = voxelCount(rng);
      double total = 0;
      for (int i = 0; i < k; ++i) {
        s.voxels.push_back(int(rgba.size()));
        rgba.push_back(Vec4(u(rng), u(rng), u(rng), trial % 4 == 0 ? 1.0f : u(rng)));
        s.weights.push_back(0.05 + u(rng));
        total += s.weights.back();
      }
      for (double& w : s.weights) w /= total;
    }

    // Iteration (10) with <t> = 1 - <a> and <c~> from classifyThenInterpolate.
    double T = 1.0;
    DVec3 C(0.0);
    for (const RaySample& s : ray) {
      const ClassifiedSample c =
          s.voxels.size() == 2 ? classifySample<2>(s, rgba) : classifySample<3>(s, rgba);
      C += c.premultiplied * T;
      T *= 1.0 - c.alpha;
    }

    // Eq. (6)-(9): enumerate every choice function phi with its product measure (8).
    double avgT = 0.0;
    DVec3 avgC(0.0);
    std::vector<std::size_t> phi(ray.size(), 0);
    std::size_t choices = 0;
    while (true) {
      double p = 1.0, Tphi = 1.0;
      DVec3 Cphi(0.0);
      for (std::size_t s = 0; s < ray.size(); ++s) {
        const Vec4& v = rgba[std::size_t(ray[s].voxels[phi[s]])];
        p *= ray[s].weights[phi[s]];
        Cphi += DVec3(v) * double(v.a) * Tphi;  // eq. (7): c~(phi(p)) T_phi(p - 1)
        Tphi *= 1.0 - double(v.a);             // eq. (6)
      }
      avgT += p * Tphi;
      avgC += p * Cphi;
      ++choices;
      std::size_t s = 0;  // next phi, mixed radix
      while (s < ray.size() && ++phi[s] == ray[s].voxels.size()) phi[s++] = 0;
      if (s == ray.size()) break;
    }
    std::size_t expectedChoices = 1;
    for (const RaySample& s : ray) expectedChoices *= s.voxels.size();
    ASSERT_EQ(choices, expectedChoices);

    EXPECT_NEAR(T, avgT, 1e-12) << "trial " << trial;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(C[c], avgC[c], 1e-12) << "trial " << trial;
  }
}

TEST(Classification, Theorem1NeedsOpacityWeightedColour) {
  // Interpolating c instead of c a (<c a> = <c><a>) breaks the equality of Theorem 1
  // whenever colour and opacity are correlated: one sample, red opaque + blue clear.
  const std::vector<Vec4> rgba = {Vec4(1, 0, 0, 1), Vec4(0, 0, 1, 0)};
  RaySample s{{0, 1}, {0.5, 0.5}};
  const ClassifiedSample c = classifySample<2>(s, rgba);
  const double exactBlue = 0.5 * 0.0 + 0.5 * 0.0;  // the clear voxel adds nothing
  EXPECT_DOUBLE_EQ(c.premultiplied.b, exactBlue);
  const double naiveBlue = 0.5 * (0.0 + 1.0) * 0.5 * (1.0 + 0.0);  // <c_b><a>
  EXPECT_NE(c.premultiplied.b, naiveBlue);
}

}  // namespace
}  // namespace mfrt::volume
