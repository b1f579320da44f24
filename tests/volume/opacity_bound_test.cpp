// Interval evaluation through the decoder: the bound never excludes a decoded opacity
// (randomised over tables, operators incl. all logical ones, bit widths and intervals),
// is exact for point intervals, and is zero where every reachable entry is transparent.
#include "volume/opacity_bound.h"

#include <gtest/gtest.h>

#include <random>

#include "volume/cascaded_decoder.h"

namespace mfrt::volume {
namespace {

constexpr ChannelOp kAllOps[] = {
    ChannelOp::False, ChannelOp::And, ChannelOp::AAndNotB, ChannelOp::A, ChannelOp::NotAAndB,
    ChannelOp::B, ChannelOp::Xor, ChannelOp::Or, ChannelOp::Nor, ChannelOp::Xnor, ChannelOp::NotB,
    ChannelOp::AOrNotB, ChannelOp::NotA, ChannelOp::NotAOrB, ChannelOp::Nand, ChannelOp::True,
    ChannelOp::Multiply, ChannelOp::ComplementMultiply, ChannelOp::Add, ChannelOp::Subtract,
    ChannelOp::Average, ChannelOp::Min, ChannelOp::Max, ChannelOp::First, ChannelOp::Second};

TEST(OpacityBound, ChannelOpIntervalsContainEveryResult) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (ChannelOp op : kAllOps)
    for (int bits : {1, 4, 8, 16})
      for (int trial = 0; trial < 300; ++trial) {
        float a0 = u(rng), a1 = u(rng), b0 = u(rng), b1 = u(rng);
        if (trial % 5 == 0) a0 = a1 = 0.0f;  // zero intervals matter most for skipping
        if (trial % 7 == 0) b1 = b0;
        const ChannelInterval a{std::min(a0, a1), std::max(a0, a1)}, b{std::min(b0, b1), std::max(b0, b1)};
        const ChannelInterval r = applyChannelOpInterval(op, a, b, bits);
        ASSERT_LE(r.lo, r.hi);
        for (int k = 0; k < 20; ++k) {
          const float x = a.lo + (a.hi - a.lo) * u(rng), y = b.lo + (b.hi - b.lo) * u(rng);
          const float v = applyChannelOp(op, x, y, bits);
          ASSERT_GE(v, r.lo) << toString(op) << " bits " << bits;
          ASSERT_LE(v, r.hi) << toString(op) << " bits " << bits;
        }
        if (a.lo == a.hi && b.lo == b.hi) {
          const float v = applyChannelOp(op, a.lo, b.lo, bits);
          EXPECT_EQ(r.lo, v);
          EXPECT_EQ(r.hi, v);
        }
      }
}

LookupTable randomTable(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<LookupTable::RgbaPoint> points;
  for (int i = 0; i < 4; ++i) {
    // Often transparent stretches, so bounds of exactly zero are exercised.
    const float alpha = u(rng) < 0.4f ? 0.0f : u(rng);
    points.push_back({i / 3.0, Vec4(u(rng), u(rng), u(rng), alpha)});
  }
  return LookupTable::fromControlPoints(0.0, 1.0, points, 8);
}

TEST(OpacityBound, DecoderBoundIsNeverBelowADecodedOpacity) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::uniform_int_distribution<int> opIndex(0, int(std::size(kAllOps)) - 1);
  int zeroBounds = 0;
  for (int trial = 0; trial < 400; ++trial) {
    CascadedDecoder::Tables tables;
    for (std::size_t s = 0; s < 4; ++s)
      if (s == 0 || u(rng) < 0.6f) tables[s] = randomTable(rng);
    const auto randomOp = [&] {
      return RgbaOperator({kAllOps[opIndex(rng)], kAllOps[opIndex(rng)], kAllOps[opIndex(rng)],
                           kAllOps[opIndex(rng)]},
                          1 + trial % 16);
    };
    const CascadedDecoder decoder(tables, randomOp(), randomOp(), randomOp());
    Vec2 ranges[4];
    for (Vec2& r : ranges) {
      const float a = u(rng), b = u(rng);
      r = Vec2(std::min(a, b), std::max(a, b));
    }
    const ChannelInterval bound = decodedOpacityInterval(decoder, ranges);
    zeroBounds += bound.hi == 0.0f;
    for (int k = 0; k < 50; ++k) {
      float values[4];
      for (int s = 0; s < 4; ++s) values[s] = ranges[s].x + (ranges[s].y - ranges[s].x) * u(rng);
      const float alpha = decoder.decode(values).a;
      ASSERT_LE(alpha, bound.hi) << "trial " << trial;
      ASSERT_GE(alpha, bound.lo) << "trial " << trial;
    }
  }
  EXPECT_GT(zeroBounds, 10);  // the test saw invisible cases, not only trivially loose bounds
}

TEST(OpacityBound, HiddenLabelBoundIsZeroOnlyWhereTheLabelAlone) {
  // Segmentation hides label 2 by AND with a table that is zero there (section 2's set op).
  CascadedDecoder::Tables tables;
  tables[1] = LookupTable::fromLabels({{1, Vec4(1.0f)}, {2, Vec4(0.0f)}, {3, Vec4(1.0f)}}, Vec4(0.0f), 2);
  tables[0] = LookupTable::fromControlPoints(0.0, 1.0, std::vector<LookupTable::RgbaPoint>{{0.0, Vec4(0.5f)}, {1.0, Vec4(0.5f)}}, 8);
  const CascadedDecoder decoder(tables, RgbaOperator::allOr(), RgbaOperator::uniform(ChannelOp::And, 8));
  Vec2 onlyTwo[4] = {Vec2(0.0f, 1.0f), Vec2(2.0f, 2.0f), Vec2(0.0f), Vec2(0.0f)};
  EXPECT_EQ(decodedOpacityInterval(decoder, onlyTwo).hi, 0.0f);
  Vec2 twoAndThree[4] = {Vec2(0.0f, 1.0f), Vec2(2.0f, 3.0f), Vec2(0.0f), Vec2(0.0f)};
  EXPECT_GT(decodedOpacityInterval(decoder, twoAndThree).hi, 0.0f);
}

}  // namespace
}  // namespace mfrt::volume
