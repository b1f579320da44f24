// Lookup tables: the resolution and rounding rules (exact for integer full and label
// tables, 2^w resampling for control points, halves up, clamp vs default outside), build
// time validation, and channelRange() checked against every value an interval can hold.
#include "volume/lookup_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace mfrt::volume {
namespace {

using LT = LookupTable;

void expectVec4Eq(const Vec4& a, const Vec4& b) {
  for (int c = 0; c < 4; ++c) EXPECT_EQ(a[c], b[c]) << "channel " << c;
}

TEST(LookupTable, FullIntegerTableIsExact) {
  std::vector<Vec4> e(256);
  for (int k = 0; k < 256; ++k) e[k] = Vec4(k / 255.0f, 1.0f - k / 255.0f, 0.5f, (k % 7) / 6.0f);
  const LT t = LT::fromEntries(0.0, 255.0, e);
  EXPECT_EQ(t.bitWidth(), 8);
  EXPECT_EQ(t.entryCount(), 256u);
  for (int k = 0; k < 256; ++k) expectVec4Eq(t.lookup(float(k)), e[k]);
}

TEST(LookupTable, FullTableBitWidthIsCeilLog2) {
  EXPECT_EQ(LT::fromEntries(0, 99, std::vector<Vec4>(100)).bitWidth(), 7);
  EXPECT_EQ(LT::fromEntries(0, 1, std::vector<Vec4>(2)).bitWidth(), 1);
  EXPECT_EQ(LT::fromEntries(0, 4095, std::vector<Vec4>(4096)).bitWidth(), 12);
  EXPECT_EQ(LT::fromEntries(3, 3, std::vector<Vec4>(1, Vec4(0.5f))).lookup(-7.0f).a, 0.5f);
}

TEST(LookupTable, RoundsHalfUpAndClampsContinuous) {
  // 4 entries over [0, 3]: one entry per unit.
  const std::vector<Vec4> e = {Vec4(0.0f), Vec4(0.25f), Vec4(0.5f), Vec4(1.0f)};
  const LT t = LT::fromEntries(0.0, 3.0, e);
  EXPECT_EQ(t.index(0.49f), 0u);
  EXPECT_EQ(t.index(0.5f), 1u);   // halves round up
  EXPECT_EQ(t.index(1.49f), 1u);
  EXPECT_EQ(t.index(1.5f), 2u);
  EXPECT_EQ(t.index(2.5f), 3u);
  EXPECT_EQ(t.index(-1.0f), 0u);  // clamped
  EXPECT_EQ(t.index(10.0f), 3u);
  EXPECT_EQ(t.index(std::nanf("")), 0u);
  EXPECT_EQ(t.index(-INFINITY), 0u);
  EXPECT_EQ(t.index(INFINITY), 3u);
  EXPECT_EQ(t.lookup(2.6f).r, 1.0f);
}

TEST(LookupTable, ControlPointsAreResampledAtTwoToTheW) {
  // Ramp 0 -> 1 over [0, 1] at 2 bits: entries at 0, 1/3, 2/3, 1.
  const LT t = LT::fromControlPoints(0.0, 1.0, {{0.0, Vec4(0.0f)}, {1.0, Vec4(1.0f)}}, 2);
  EXPECT_EQ(t.entryCount(), 4u);
  EXPECT_EQ(t.bitWidth(), 2);
  EXPECT_NEAR(t.lookup(0.16f).r, 0.0f, 1e-7);
  EXPECT_NEAR(t.lookup(0.17f).r, 1.0f / 3.0f, 1e-7);  // 0.51 entries -> entry 1
  EXPECT_NEAR(t.lookup(0.9f).g, 1.0f, 1e-7);
  EXPECT_DOUBLE_EQ(t.entryValue(1), 1.0 / 3.0);
  EXPECT_EQ(t.entryValue(3), 1.0);
  // Default resolution is 12 bits.
  const LT d = LT::fromControlPoints(0.0, 1.0, {{0.0, Vec4(0.0f)}, {1.0, Vec4(1.0f)}});
  EXPECT_EQ(d.bitWidth(), 12);
  EXPECT_EQ(d.entryCount(), 4096u);
  // Quantisation error is at most half an entry spacing of the ramp.
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 1000; ++i) {
    const float v = u(rng);
    EXPECT_NEAR(d.lookup(v).a, v, 0.5 / 4095 + 1e-6);
  }
}

TEST(LookupTable, SeparateColorAndOpacityPoints) {
  const LT t = LT::fromControlPoints(
      0.0, 100.0, {{0.0, Vec3(1, 0, 0)}, {100.0, Vec3(0, 0, 1)}},
      {{0.0, 0.0f}, {50.0, 0.0f}, {75.0, 1.0f}}, 12);
  const Vec4 mid = t.lookup(50.0f);
  EXPECT_NEAR(mid.r, 0.5f, 1e-3);
  EXPECT_NEAR(mid.b, 0.5f, 1e-3);
  EXPECT_NEAR(mid.a, 0.0f, 1e-3);
  EXPECT_NEAR(t.lookup(62.5f).a, 0.5f, 1e-3);
  EXPECT_EQ(t.lookup(90.0f).a, 1.0f);  // held beyond the last opacity point
  EXPECT_EQ(t.lookup(100.0f).b, 1.0f);
}

TEST(LookupTable, CoincidentPointsMakeARightContinuousStep) {
  const LT t = LT::fromControlPoints(0.0, 3.0,
                                     {{0.0, Vec4(0.0f)}, {1.0, Vec4(0.0f)},
                                      {1.0, Vec4(1.0f)}, {3.0, Vec4(1.0f)}},
                                     2);  // entries at 0, 1, 2, 3
  EXPECT_EQ(t.entry(0).a, 0.0f);
  EXPECT_EQ(t.entry(1).a, 1.0f);
  EXPECT_EQ(t.entry(2).a, 1.0f);
}

TEST(LookupTable, LabelsAreExactWithTransparentDefault) {
  const LT t = LT::fromLabels({{1, Vec4(1, 0, 0, 1)}, {5, Vec4(0, 1, 0, 0.5f)}});
  EXPECT_EQ(t.kind(), LT::Kind::Label);
  EXPECT_EQ(t.bitWidth(), 3);  // largest label 5 needs 3 bits
  EXPECT_EQ(t.entryCount(), 8u);
  expectVec4Eq(t.lookup(1.0f), Vec4(1, 0, 0, 1));
  expectVec4Eq(t.lookup(5.0f), Vec4(0, 1, 0, 0.5f));
  expectVec4Eq(t.lookup(0.0f), Vec4(0.0f));   // unlisted
  expectVec4Eq(t.lookup(7.0f), Vec4(0.0f));   // unlisted
  expectVec4Eq(t.lookup(8.0f), Vec4(0.0f));   // outside the table
  expectVec4Eq(t.lookup(-3.0f), Vec4(0.0f));  // outside the table
  expectVec4Eq(t.lookup(0.6f), Vec4(1, 0, 0, 1));  // rounds to label 1
  expectVec4Eq(t.lookup(std::nanf("")), Vec4(0.0f));
  const LT d = LT::fromLabels({{2, Vec4(1.0f)}}, Vec4(0, 0, 1, 0.25f), 8);
  EXPECT_EQ(d.bitWidth(), 8);
  expectVec4Eq(d.lookup(3.0f), Vec4(0, 0, 1, 0.25f));
  expectVec4Eq(d.lookup(300.0f), Vec4(0, 0, 1, 0.25f));
  expectVec4Eq(d.defaultRgba(), Vec4(0, 0, 1, 0.25f));
}

void expectInvalid(const std::function<void()>& build, const std::string& fragment) {
  try {
    build();
    ADD_FAILURE() << "expected std::invalid_argument mentioning '" << fragment << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(LookupTable, RejectsInvalidTablesAtBuildTime) {
  const std::vector<LT::RgbaPoint> ramp = {{0.0, Vec4(0.0f)}, {1.0, Vec4(1.0f)}};
  expectInvalid([&] { LT::fromControlPoints(0, 1, {{0.5, Vec4(0)}, {0.2, Vec4(0)}}); },
                "sorted");
  expectInvalid([&] { LT::fromControlPoints(0, 1, {{0.0, Vec4(0, 0, 0, 1.5f)}}); },
                "outside [0, 1]");
  expectInvalid([&] { LT::fromControlPoints(0, 1, {{0.0, Vec4(-0.1f, 0, 0, 1)}}); },
                "outside [0, 1]");
  expectInvalid([&] { LT::fromControlPoints(0, 1, {{NAN, Vec4(0)}}); }, "non-finite");
  expectInvalid([&] { LT::fromControlPoints(0, 1, std::vector<LT::RgbaPoint>{}); },
                "no color points");
  expectInvalid([&] { LT::fromControlPoints(0, 1, {{0.0, Vec3(0)}}, {}); },
                "no opacity points");
  expectInvalid([&] { LT::fromControlPoints(1, 1, ramp); }, "hi > lo");
  expectInvalid([&] { LT::fromControlPoints(0, INFINITY, ramp); }, "finite");
  expectInvalid([&] { LT::fromControlPoints(0, 1, ramp, 0); }, "bit width 0");
  expectInvalid([&] { LT::fromControlPoints(0, 1, ramp, 17); }, "bit width 17");
  expectInvalid([&] { LT::fromEntries(0, 1, {}); }, "no entries");
  expectInvalid([&] { LT::fromEntries(0, 1, {Vec4(0), Vec4(2.0f)}); }, "entry 1");
  expectInvalid([&] { LT::fromEntries(0, 1, std::vector<Vec4>(65537)); }, "65537");
  expectInvalid([&] { LT::fromEntries(2, 1, std::vector<Vec4>(2)); }, "hi > lo");
  expectInvalid([&] { LT::fromLabels({}); }, "no labels");
  expectInvalid([&] { LT::fromLabels({{-1, Vec4(0)}}); }, "label -1");
  expectInvalid([&] { LT::fromLabels({{70000, Vec4(0)}}); }, "label 70000");
  expectInvalid([&] { LT::fromLabels({{3, Vec4(0)}, {3, Vec4(1)}}); }, "twice");
  expectInvalid([&] { LT::fromLabels({{4, Vec4(0)}}, Vec4(0), 2); }, "does not fit");
  expectInvalid([&] { LT::fromLabels({{1, Vec4(0)}}, Vec4(0, 0, 0, NAN)); }, "default");
  expectInvalid([&] { LT::fromLabels({{1, Vec4(0)}}, Vec4(0), 17); }, "bit width 17");
}

// Brute force, derived independently of index(): entry k is read by the values within
// half an entry spacing of entryValue(k), so it is reachable iff that cell meets [vLo, vHi].
ChannelRange bruteRange(const LT& t, double vLo, double vHi) {
  ChannelRange r;
  const double half = 0.5 * (t.valueHi() - t.valueLo()) / double(t.entryCount() - 1);
  for (std::size_t k = 0; k < t.entryCount(); ++k) {
    const double x = t.entryValue(k);
    if (vLo < x + half && vHi >= x - half) {
      r.lo = glm::min(r.lo, t.entry(k));
      r.hi = glm::max(r.hi, t.entry(k));
    }
  }
  return r;
}

void checkConservative(const LT& t, std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  for (int trial = 0; trial < 300; ++trial) {
    double a = u(rng), b = u(rng);
    if (a > b) std::swap(a, b);
    const ChannelRange r = t.channelRange(a, b);
    std::uniform_real_distribution<double> inside(a, b);
    for (int s = 0; s < 200; ++s) {
      const float v = float(s == 0 ? a : s == 1 ? b : inside(rng));
      if (v < a || v > b) continue;  // float rounding may leave the interval
      ASSERT_TRUE(r.contains(t.lookup(v)))
          << "v=" << v << " in [" << a << ", " << b << "]";
    }
    // Every entry index between the ends is inside as well (the interval holds values
    // mapping to each), so walking the entry values checks conservativeness densely.
    for (std::size_t k = 0; k < t.entryCount(); ++k) {
      const double x = t.entryValue(k);
      if (x >= a && x <= b) {
        ASSERT_TRUE(r.contains(t.entry(k))) << "entry " << k;
      }
    }
    if (t.kind() == LT::Kind::Continuous && a >= t.valueLo() && b <= t.valueHi()) {
      // ...and tight: exactly the brute-force min/max over the reachable entries.
      const ChannelRange brute = bruteRange(t, a, b);
      for (int c = 0; c < 4; ++c) {
        EXPECT_EQ(r.lo[c], brute.lo[c]);
        EXPECT_EQ(r.hi[c], brute.hi[c]);
      }
    }
  }
}

TEST(LookupTable, ChannelRangeIsConservativeOnRandomIntervals) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Vec4> e(4096);
  for (Vec4& x : e) x = Vec4(u(rng), u(rng), u(rng), u(rng));
  const LT full = LT::fromEntries(-10.0, 30.0, e);
  checkConservative(full, rng, -15.0, 35.0);

  std::vector<LT::RgbaPoint> pts;
  for (int i = 0; i <= 20; ++i) pts.push_back({i * 5.0, Vec4(u(rng), u(rng), u(rng), u(rng))});
  const LT cp = LT::fromControlPoints(0.0, 100.0, pts, 10);
  checkConservative(cp, rng, -5.0, 105.0);

  std::vector<LT::LabelEntry> labels;
  for (int l = 0; l < 300; l += 3) labels.push_back({l, Vec4(u(rng), u(rng), u(rng), u(rng))});
  const LT lab = LT::fromLabels(labels, Vec4(0.0f));
  checkConservative(lab, rng, -3.0, 520.0);
}

TEST(LookupTable, ChannelRangeEdgeCases) {
  const LT lab = LT::fromLabels({{1, Vec4(1, 1, 1, 1)}}, Vec4(0.0f), 1);  // labels 0, 1
  ChannelRange r = lab.channelRange(0.8, 1.2);
  expectVec4Eq(r.lo, Vec4(1.0f));
  r = lab.channelRange(0.8, 1.6);  // 1.6 rounds to 2: outside, the default joins
  expectVec4Eq(r.lo, Vec4(0.0f));
  expectVec4Eq(r.hi, Vec4(1.0f));
  r = lab.channelRange(5.0, 9.0);  // entirely outside: only the default
  expectVec4Eq(r.lo, Vec4(0.0f));
  expectVec4Eq(r.hi, Vec4(0.0f));
  r = lab.channelRange(1.2, 0.8);  // reversed ends are swapped
  expectVec4Eq(r.lo, Vec4(1.0f));
  const LT ramp = LT::fromEntries(0, 3, {Vec4(0.0f), Vec4(0.25f), Vec4(0.5f), Vec4(1.0f)});
  r = ramp.channelRange(NAN, 1.0);  // NaN: the whole table
  expectVec4Eq(r.lo, Vec4(0.0f));
  expectVec4Eq(r.hi, Vec4(1.0f));
  r = ramp.channelRange(-INFINITY, 0.2);
  expectVec4Eq(r.hi, Vec4(0.0f));
  r = ramp.channelRange(1.6, INFINITY);
  expectVec4Eq(r.lo, Vec4(0.5f));
  expectVec4Eq(r.hi, Vec4(1.0f));
}

}  // namespace
}  // namespace mfrt::volume
