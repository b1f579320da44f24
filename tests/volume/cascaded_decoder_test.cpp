// The cascaded decoder of eq. (1) on every worked example of section 2 (rgba volumes,
// segmentation, luminance-alpha, two scans, shadows) and on every width of the tree.
// Logical examples are exact: table values are chosen on the operator's w-bit grid.
#include "volume/cascaded_decoder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

#include "volume/masked_field.h"

namespace mfrt::volume {
namespace {

using LT = LookupTable;

void expectVec4Eq(const Vec4& a, const Vec4& b) {
  for (int c = 0; c < 4; ++c) EXPECT_EQ(a[c], b[c]) << "channel " << c;
}
void expectVec4FloatEq(const Vec4& a, const Vec4& b) {
  for (int c = 0; c < 4; ++c) EXPECT_FLOAT_EQ(a[c], b[c]) << "channel " << c;
}

// A channel value on the w-bit grid from integer v (a fixed scramble, so f is "arbitrary").
float gridValue(int v, int salt, int w) {
  const std::uint32_t ones = (1u << w) - 1u;
  return float((std::uint32_t(v) * 2654435761u + std::uint32_t(salt) * 40503u) % (ones + 1)) /
         float(ones);
}

// A 256-entry table over [0, 255] putting f(v) in channel `channel`, zero elsewhere.
LT singleChannelTable(int channel, int salt, int w) {
  std::vector<Vec4> e(256, Vec4(0.0f));
  for (int v = 0; v < 256; ++v) e[v][channel] = gridValue(v, salt, w);
  return LT::fromEntries(0.0, 255.0, e);
}

TEST(CascadedDecoder, RgbaVolumeWithAllOrGivesEachChannelItsTable) {
  // Voxel (r, g, b, a) packed as r << 24 | g << 16 | b << 8 | a; F3 = r ... F0 = a.
  const MaskedField fields[4] = {makeMaskedField(0xFFu, 0), makeMaskedField(0xFF00u, 8),
                                 makeMaskedField(0xFF0000u, 16),
                                 makeMaskedField(0xFF000000u, 24)};
  for (int w : {8, 16}) {
    CascadedDecoder::Tables t;
    t[3] = singleChannelTable(0, 3, 8);  // L3(r) = (f3(r), 0, 0, 0)
    t[2] = singleChannelTable(1, 2, 8);  // L2(g) = (0, f2(g), 0, 0)
    t[1] = singleChannelTable(2, 1, 8);  // L1(b) = (0, 0, f1(b), 0)
    t[0] = singleChannelTable(3, 0, 8);  // L0(a) = (0, 0, 0, f0(a))
    const RgbaOperator orOp = RgbaOperator::allOr(w);
    const CascadedDecoder dec(t, orOp, orOp, orOp);
    EXPECT_EQ(dec.fieldCount(), 4);
    std::mt19937 rng(5);
    std::uniform_int_distribution<std::uint32_t> byte(0, 255);
    for (int i = 0; i < 2000; ++i) {
      const int r = int(byte(rng)), g = int(byte(rng)), b = int(byte(rng)), a = int(byte(rng));
      const std::uint64_t voxel = std::uint64_t(r) << 24 | g << 16 | b << 8 | a;
      float f[4];
      extractFields(voxel, fields, 4, f);
      // (f3(r), f2(g), f1(b), f0(a)); on the 8-bit grid, so exact at w = 8 and 16.
      const Vec4 expected(gridValue(r, 3, 8), gridValue(g, 2, 8), gridValue(b, 1, 8),
                          gridValue(a, 0, 8));
      const Vec4 got = dec.decode(f);
      for (int c = 0; c < 4; ++c) ASSERT_EQ(got[c], expected[c]) << "w=" << w << " c=" << c;
    }
  }
}

TEST(CascadedDecoder, RgbaVolumeOffGridIsWithinHalfAnLsb) {
  CascadedDecoder::Tables t;
  t[3] = LT::fromControlPoints(0, 1, {{0, Vec3(0.1f, 0, 0)}, {1, Vec3(0.9f, 0, 0)}}, {{0, 0.f}});
  t[0] = LT::fromControlPoints(0, 1, {{0, Vec3(0.0f)}}, {{0, 0.3f}, {1, 0.7f}});
  const CascadedDecoder dec(t, RgbaOperator::allOr(), RgbaOperator::allOr(),
                            RgbaOperator::allOr(16));
  const float f[4] = {0.25f, NAN, NAN, 0.75f};
  const Vec4 got = dec.decode(f);
  EXPECT_NEAR(got.r, t[3]->lookup(0.75f).r, 0.5 / 65535 + 1e-7);
  EXPECT_NEAR(got.a, t[0]->lookup(0.25f).a, 0.5 / 65535 + 1e-7);
  EXPECT_EQ(got.g, 0.0f);
}

TEST(CascadedDecoder, SegmentationAndKeepsRedAndMakesOpaque) {
  // (s, i): F1 = s (label), F0 = i (intensity); *10 = (AND, AND, AND, OR).
  for (int w : {8, 12}) {
    std::vector<Vec4> e(256);
    for (int v = 0; v < 256; ++v) {
      e[v] = Vec4(gridValue(v, 0, w), gridValue(v, 1, w), gridValue(v, 2, w),
                  gridValue(v, 3, w));
    }
    CascadedDecoder::Tables t;
    t[1] = LT::fromLabels({{1, Vec4(1, 0, 0, 1)}});  // L1(s = 1) = (1, 0, 0, 1)
    t[0] = LT::fromEntries(0.0, 255.0, e);          // L0(i) = (r, g, b, a)
    const RgbaOperator segOp({ChannelOp::And, ChannelOp::And, ChannelOp::And, ChannelOp::Or},
                             w);
    const CascadedDecoder dec(t, RgbaOperator::allOr(), segOp, RgbaOperator::allOr());
    for (int i = 0; i < 256; ++i) {
      const Vec4 rgba = e[i];
      const float in1[4] = {float(i), 1.0f, NAN, NAN};
      expectVec4Eq(dec.decode(in1), Vec4(rgba.r, 0, 0, 1));  // (r, 0, 0, 1)
      // Other categories read the transparent default: AND clears colour, OR keeps a.
      const float in0[4] = {float(i), 0.0f, NAN, NAN};
      expectVec4Eq(dec.decode(in0), Vec4(0, 0, 0, rgba.a));
      if (HasFailure()) FAIL() << "w=" << w << " i=" << i;
    }
  }
}

TEST(CascadedDecoder, LuminanceAlphaFromOverlappingMasks) {
  // 12-bit voxel: luminance is bits 0..7, alpha bits 4..11 -- the masks overlap.
  const MaskedField fields[2] = {makeMaskedField(0x0FF0u, 4), makeMaskedField(0x00FFu, 0)};
  std::vector<Vec4> lum(256), alpha(256);
  for (int v = 0; v < 256; ++v) {
    lum[v] = Vec4(gridValue(v, 4, 8), gridValue(v, 5, 8), gridValue(v, 6, 8), 0.0f);
    alpha[v] = Vec4(0, 0, 0, gridValue(v, 7, 8));
  }
  CascadedDecoder::Tables t;
  t[1] = LT::fromEntries(0, 255, lum);    // L1(l) = (r(l), g(l), b(l), 0)
  t[0] = LT::fromEntries(0, 255, alpha);  // L0(a) = (0, 0, 0, f(a))
  const CascadedDecoder dec(t, RgbaOperator::allOr(), RgbaOperator::allOr(8));
  for (std::uint64_t voxel = 0; voxel < 4096; voxel += 3) {
    float f[2];
    extractFields(voxel, fields, 2, f);  // f[0] = a (slot 0), f[1] = l (slot 1)
    const int l = int(voxel & 0xFF), a = int((voxel >> 4) & 0xFF);
    expectVec4Eq(dec.decode(f), Vec4(Vec3(lum[l]), alpha[a].a));
    if (HasFailure()) FAIL() << "voxel " << voxel;
  }
}

TEST(CascadedDecoder, TwoScansMaxColorComplementAlpha) {
  CascadedDecoder::Tables t;
  t[1] = LT::fromControlPoints(0, 1, {{0, Vec3(0.0f)}, {1, Vec3(1.0f, 0.2f, 0.6f)}},
                               {{0, 0.0f}, {1, 0.8f}});
  t[0] = LT::fromControlPoints(0, 1, {{0, Vec3(0.5f, 0.1f, 0.0f)}, {1, Vec3(0.0f, 1.0f, 0.3f)}},
                               {{0, 0.5f}, {1, 0.1f}});
  const CascadedDecoder dec(t, RgbaOperator::allOr(), RgbaOperator::maxColorComplementAlpha());
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 500; ++i) {
    const float f[2] = {u(rng), u(rng)};
    const Vec4 a = t[1]->lookup(f[1]), b = t[0]->lookup(f[0]);
    const Vec4 got = dec.decode(f);
    EXPECT_EQ(got.r, std::max(a.r, b.r));
    EXPECT_EQ(got.g, std::max(a.g, b.g));
    EXPECT_EQ(got.b, std::max(a.b, b.b));
    EXPECT_NEAR(got.a, 1.0 - (1.0 - a.a) * (1.0 - b.a), 1e-6);  // float cancellation
  }
}

TEST(CascadedDecoder, ShadowMultiplyDarkensColourKeepsOpacity) {
  // (s, i): L1(s) = (1 - s, 1 - s, 1 - s, 1), *_sh = (x, x, x, x).
  std::vector<Vec4> shadow(256), intensity(256);
  for (int v = 0; v < 256; ++v) {
    const float s = v / 255.0f;
    shadow[v] = Vec4(1.0f - s, 1.0f - s, 1.0f - s, 1.0f);
    intensity[v] = Vec4(gridValue(v, 8, 8), gridValue(v, 9, 8), gridValue(v, 10, 8),
                        gridValue(v, 11, 8));
  }
  CascadedDecoder::Tables t;
  t[1] = LT::fromEntries(0, 255, shadow);
  t[0] = LT::fromEntries(0, 255, intensity);
  const CascadedDecoder dec(t, RgbaOperator::allOr(),
                            RgbaOperator::uniform(ChannelOp::Multiply));
  for (int s = 0; s < 256; s += 5) {
    for (int i = 0; i < 256; i += 3) {
      const float f[2] = {float(i), float(s)};
      const float k = 1.0f - s / 255.0f;
      const Vec4 c = intensity[i];
      expectVec4FloatEq(dec.decode(f), Vec4(k * c.r, k * c.g, k * c.b, c.a));
    }
  }
}

// Variable width: distinct arithmetic ops per node reveal which node combined what.
class VariableWidth : public ::testing::Test {
 protected:
  // L_i(0) = kValues[i], so decode({0, 0, 0, 0}) combines these per channel.
  static constexpr float kValues[4][4] = {{0.2f, 0.1f, 0.0f, 0.3f},   // L0
                                          {0.1f, 0.6f, 0.5f, 0.2f},   // L1
                                          {0.5f, 0.5f, 0.9f, 1.0f},   // L2
                                          {0.9f, 0.4f, 0.5f, 0.8f}};  // L3

  static CascadedDecoder make(unsigned slots) {
    CascadedDecoder::Tables t;
    for (int i = 0; i < 4; ++i) {
      if (slots & (1u << i)) {
        const Vec4 v(kValues[i][0], kValues[i][1], kValues[i][2], kValues[i][3]);
        t[i] = LT::fromEntries(0, 1, {v, Vec4(1.0f)});
      }
    }
    return CascadedDecoder(t, RgbaOperator::uniform(ChannelOp::Multiply),  // *32
                           RgbaOperator::uniform(ChannelOp::Add),          // *10
                           RgbaOperator::uniform(ChannelOp::Subtract));    // *(32)(10)
  }
  static float mul(float a, float b) { return a * b; }
  static float add(float a, float b) { return std::min(1.0f, a + b); }
  static float sub(float a, float b) { return std::max(0.0f, a - b); }

  // Absent slots carry NaN: reading them would poison the result.
  static Vec4 decodeZeros(const CascadedDecoder& d, unsigned slots) {
    float f[4];
    for (int i = 0; i < 4; ++i) f[i] = (slots & (1u << i)) ? 0.0f : NAN;
    return d.decode(f);
  }

  void check(unsigned slots, float (*expected)(int c)) {
    const CascadedDecoder d = make(slots);
    const Vec4 got = decodeZeros(d, slots);
    for (int c = 0; c < 4; ++c) {
      EXPECT_FLOAT_EQ(got[c], expected(c)) << "slots 0x" << std::hex << slots << " c=" << c;
    }
  }
};

TEST_F(VariableWidth, OneField) {
  check(0b0001, [](int c) { return kValues[0][c]; });  // L0(F0)
  check(0b0010, [](int c) { return kValues[1][c]; });
  check(0b0100, [](int c) { return kValues[2][c]; });
  check(0b1000, [](int c) { return kValues[3][c]; });  // L3(F3)
  EXPECT_EQ(make(0b0001).fieldCount(), 1);
}

TEST_F(VariableWidth, TwoFields) {
  check(0b0011, [](int c) { return add(kValues[1][c], kValues[0][c]); });  // L1 *10 L0
  check(0b1100, [](int c) { return mul(kValues[3][c], kValues[2][c]); });  // L3 *32 L2
  check(0b0101, [](int c) { return sub(kValues[2][c], kValues[0][c]); });  // L2 *top L0
  check(0b1010, [](int c) { return sub(kValues[3][c], kValues[1][c]); });  // L3 *top L1
  EXPECT_EQ(make(0b0011).fieldCount(), 2);
}

TEST_F(VariableWidth, ThreeFields) {
  check(0b0111, [](int c) { return sub(kValues[2][c], add(kValues[1][c], kValues[0][c])); });
  check(0b1101, [](int c) { return sub(mul(kValues[3][c], kValues[2][c]), kValues[0][c]); });
  check(0b1011, [](int c) { return sub(kValues[3][c], add(kValues[1][c], kValues[0][c])); });
  EXPECT_EQ(make(0b0111).fieldCount(), 3);
}

TEST_F(VariableWidth, FourFields) {
  check(0b1111, [](int c) {
    return sub(mul(kValues[3][c], kValues[2][c]), add(kValues[1][c], kValues[0][c]));
  });
  EXPECT_EQ(make(0b1111).fieldCount(), 4);
}

TEST(CascadedDecoder, RejectsEmptyTree) {
  EXPECT_THROW(CascadedDecoder(CascadedDecoder::Tables{}), std::invalid_argument);
}

TEST(CascadedDecoder, SlotOrderIsF0First) {
  CascadedDecoder::Tables t;
  t[0] = LT::fromEntries(0, 1, {Vec4(0.0f), Vec4(1.0f)});
  const CascadedDecoder dec(t);
  EXPECT_TRUE(dec.hasTable(0));
  EXPECT_FALSE(dec.hasTable(3));
  const float f[4] = {1.0f, 0.0f, 0.0f, 0.0f};
  EXPECT_EQ(dec(f).a, 1.0f);  // operator() forwards to decode()
}

}  // namespace
}  // namespace mfrt::volume
