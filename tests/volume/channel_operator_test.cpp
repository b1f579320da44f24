// Channel operators against independent references: explicit truth tables for the 1-bit
// case, integer bit expressions written out per operator for random w-bit codes, and the
// arithmetic formulas of section 2 including saturation.
#include "volume/channel_operator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>

namespace mfrt::volume {
namespace {

constexpr ChannelOp kLogical[16] = {
    ChannelOp::False,   ChannelOp::And,     ChannelOp::AAndNotB, ChannelOp::A,
    ChannelOp::NotAAndB, ChannelOp::B,      ChannelOp::Xor,      ChannelOp::Or,
    ChannelOp::Nor,     ChannelOp::Xnor,    ChannelOp::NotB,     ChannelOp::AOrNotB,
    ChannelOp::NotA,    ChannelOp::NotAOrB, ChannelOp::Nand,     ChannelOp::True};

// Truth tables written out by hand, outputs for (a, b) = (0,0), (0,1), (1,0), (1,1).
constexpr int kTruth[16][4] = {
    {0, 0, 0, 0},  // false
    {0, 0, 0, 1},  // and
    {0, 0, 1, 0},  // a_and_not_b
    {0, 0, 1, 1},  // a
    {0, 1, 0, 0},  // not_a_and_b
    {0, 1, 0, 1},  // b
    {0, 1, 1, 0},  // xor
    {0, 1, 1, 1},  // or
    {1, 0, 0, 0},  // nor
    {1, 0, 0, 1},  // xnor
    {1, 0, 1, 0},  // not_b
    {1, 0, 1, 1},  // a_or_not_b
    {1, 1, 0, 0},  // not_a
    {1, 1, 0, 1},  // not_a_or_b
    {1, 1, 1, 0},  // nand
    {1, 1, 1, 1},  // true
};

// Reference bit expressions, independent of the minterm implementation.
std::uint32_t reference(ChannelOp op, std::uint32_t a, std::uint32_t b, std::uint32_t ones) {
  std::uint32_t r = 0;
  switch (op) {
    case ChannelOp::False: r = 0; break;
    case ChannelOp::And: r = a & b; break;
    case ChannelOp::AAndNotB: r = a & ~b; break;
    case ChannelOp::A: r = a; break;
    case ChannelOp::NotAAndB: r = ~a & b; break;
    case ChannelOp::B: r = b; break;
    case ChannelOp::Xor: r = a ^ b; break;
    case ChannelOp::Or: r = a | b; break;
    case ChannelOp::Nor: r = ~(a | b); break;
    case ChannelOp::Xnor: r = ~(a ^ b); break;
    case ChannelOp::NotB: r = ~b; break;
    case ChannelOp::AOrNotB: r = a | ~b; break;
    case ChannelOp::NotA: r = ~a; break;
    case ChannelOp::NotAOrB: r = ~a | b; break;
    case ChannelOp::Nand: r = ~(a & b); break;
    case ChannelOp::True: r = ~0u; break;
    default: ADD_FAILURE() << "not logical"; break;
  }
  return r & ones;
}

TEST(ChannelOp, TruthTablesAtOneBit) {
  for (int k = 0; k < 16; ++k) {
    for (int a = 0; a < 2; ++a) {
      for (int b = 0; b < 2; ++b) {
        const float r = applyChannelOp(kLogical[k], float(a), float(b), 1);
        EXPECT_EQ(r, float(kTruth[k][2 * a + b]))
            << toString(kLogical[k]) << "(" << a << ", " << b << ")";
      }
    }
  }
}

TEST(ChannelOp, TruthTablesOnAllOnesAtEightAndSixteenBits) {
  // 1.0 is all ones at every width, so the truth table holds channel-wide.
  for (int w : {8, 16}) {
    for (int k = 0; k < 16; ++k) {
      for (int a = 0; a < 2; ++a) {
        for (int b = 0; b < 2; ++b) {
          EXPECT_EQ(applyChannelOp(kLogical[k], float(a), float(b), w),
                    float(kTruth[k][2 * a + b]))
              << toString(kLogical[k]) << " w=" << w;
        }
      }
    }
  }
}

TEST(ChannelOp, RandomCodesMatchIntegerBitOps) {
  std::mt19937 rng(12345);
  for (int w : {1, 3, 8, 12, 16}) {
    const std::uint32_t ones = (1u << w) - 1u;
    std::uniform_int_distribution<std::uint32_t> code(0, ones);
    for (int trial = 0; trial < 500; ++trial) {
      const std::uint32_t qa = code(rng), qb = code(rng);
      const float a = float(qa) / float(ones), b = float(qb) / float(ones);
      ASSERT_EQ(quantizeChannel(a, w), qa);
      for (ChannelOp op : kLogical) {
        const float expected = float(reference(op, qa, qb, ones)) / float(ones);
        ASSERT_EQ(applyChannelOp(op, a, b, w), expected)
            << toString(op) << " w=" << w << " a=" << qa << " b=" << qb;
      }
    }
  }
}

TEST(ChannelOp, QuantizationRoundsHalfUpAndClamps) {
  EXPECT_EQ(quantizeChannel(0.5f, 1), 1u);   // 0.5 * 1 + 0.5 -> 1
  EXPECT_EQ(quantizeChannel(0.49f, 1), 0u);
  EXPECT_EQ(quantizeChannel(0.3f, 8), 77u);  // 76.5 -> 77
  EXPECT_EQ(quantizeChannel(-0.2f, 8), 0u);
  EXPECT_EQ(quantizeChannel(1.7f, 8), 255u);
  EXPECT_EQ(quantizeChannel(std::nanf(""), 8), 0u);
  EXPECT_EQ(dequantizeChannel(255u, 8), 1.0f);
  EXPECT_EQ(dequantizeChannel(0u, 8), 0.0f);
}

TEST(ChannelOp, AndWithAllOnesIsExactOnTheGrid) {
  // Segmentation example: keeping a channel with AND 1.0 loses nothing at width w when
  // the value is on the w-bit grid, and at most half an LSB otherwise.
  for (int w : {8, 12}) {
    const std::uint32_t ones = (1u << w) - 1u;
    for (std::uint32_t q = 0; q <= ones; q += (w == 8 ? 1 : 7)) {
      const float x = float(q) / float(ones);
      EXPECT_EQ(applyChannelOp(ChannelOp::And, x, 1.0f, w), x) << "w=" << w;
      EXPECT_EQ(applyChannelOp(ChannelOp::And, 1.0f, x, w), x) << "w=" << w;
      EXPECT_EQ(applyChannelOp(ChannelOp::Or, x, 0.0f, w), x) << "w=" << w;
    }
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int i = 0; i < 200; ++i) {
      const float x = u(rng);
      EXPECT_NEAR(applyChannelOp(ChannelOp::And, x, 1.0f, w), x, 0.5 / ones + 1e-7);
    }
  }
}

TEST(ChannelOp, ArithmeticOperators) {
  const float a = 0.75f, b = 0.5f;
  EXPECT_FLOAT_EQ(applyChannelOp(ChannelOp::Multiply, a, b, 8), 0.375f);
  EXPECT_FLOAT_EQ(applyChannelOp(ChannelOp::ComplementMultiply, a, b, 8), 0.875f);
  EXPECT_FLOAT_EQ(applyChannelOp(ChannelOp::Add, 0.25f, b, 8), 0.75f);
  EXPECT_EQ(applyChannelOp(ChannelOp::Add, a, b, 8), 1.0f);  // saturates
  EXPECT_FLOAT_EQ(applyChannelOp(ChannelOp::Subtract, a, b, 8), 0.25f);
  EXPECT_EQ(applyChannelOp(ChannelOp::Subtract, b, a, 8), 0.0f);  // clamps at 0
  EXPECT_FLOAT_EQ(applyChannelOp(ChannelOp::Average, a, b, 8), 0.625f);
  EXPECT_EQ(applyChannelOp(ChannelOp::Min, a, b, 8), b);
  EXPECT_EQ(applyChannelOp(ChannelOp::Min, b, a, 8), b);
  EXPECT_EQ(applyChannelOp(ChannelOp::Max, a, b, 8), a);
  EXPECT_EQ(applyChannelOp(ChannelOp::Max, b, a, 8), a);
  EXPECT_EQ(applyChannelOp(ChannelOp::First, a, b, 8), a);
  EXPECT_EQ(applyChannelOp(ChannelOp::Second, a, b, 8), b);
  // Arithmetic ops are not quantised: 0.3 survives at 1 bit.
  EXPECT_EQ(applyChannelOp(ChannelOp::First, 0.3f, 0.0f, 1), 0.3f);
  EXPECT_EQ(applyChannelOp(ChannelOp::A, 0.3f, 0.0f, 1), 0.0f);
}

TEST(ChannelOp, ArithmeticMatchesFormulasOnRandomInputs) {
  std::mt19937 rng(99);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 1000; ++i) {
    const float a = u(rng), b = u(rng);
    EXPECT_FLOAT_EQ(applyChannelOp(ChannelOp::Multiply, a, b, 16), a * b);
    EXPECT_NEAR(applyChannelOp(ChannelOp::ComplementMultiply, a, b, 16),
                1.0 - (1.0 - a) * (1.0 - b), 1e-6);
    EXPECT_NEAR(applyChannelOp(ChannelOp::Add, a, b, 16), std::min(1.0, double(a) + b), 1e-6);
    EXPECT_NEAR(applyChannelOp(ChannelOp::Subtract, a, b, 16), std::max(0.0, double(a) - b),
                1e-6);
    EXPECT_NEAR(applyChannelOp(ChannelOp::Average, a, b, 16), (double(a) + b) / 2, 1e-7);
  }
}

TEST(ChannelOp, NamesRoundTrip) {
  const char* expected[kChannelOpCount] = {
      "false", "and", "a_and_not_b", "a", "not_a_and_b", "b", "xor", "or", "nor", "xnor",
      "not_b", "a_or_not_b", "not_a", "not_a_or_b", "nand", "true", "multiply",
      "complement_multiply", "add", "subtract", "average", "min", "max", "first", "second"};
  for (int i = 0; i < kChannelOpCount; ++i) {
    const auto op = static_cast<ChannelOp>(i);
    EXPECT_STREQ(toString(op), expected[i]);
    EXPECT_EQ(parseChannelOp(expected[i]), op);
  }
  EXPECT_TRUE(isLogical(ChannelOp::True));
  EXPECT_FALSE(isLogical(ChannelOp::Multiply));
}

TEST(ChannelOp, UnknownNameThrowsListingValidNames) {
  EXPECT_THROW(parseChannelOp("AND"), std::invalid_argument);  // case-sensitive
  EXPECT_THROW(parseChannelOp(""), std::invalid_argument);
  try {
    parseChannelOp("screen");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'screen'"), std::string::npos) << m;
    EXPECT_NE(m.find("xnor"), std::string::npos) << m;
    EXPECT_NE(m.find("complement_multiply"), std::string::npos) << m;
  }
}

TEST(RgbaOperator, ValidatesBitWidth) {
  EXPECT_THROW(RgbaOperator::allOr(0), std::invalid_argument);
  EXPECT_THROW(RgbaOperator::allOr(17), std::invalid_argument);
  EXPECT_NO_THROW(RgbaOperator::allOr(1));
  EXPECT_NO_THROW(RgbaOperator::allOr(16));
  EXPECT_THROW(RgbaOperator({ChannelOp::Or, ChannelOp::Or, ChannelOp::Or,
                             static_cast<ChannelOp>(200)}),
               std::invalid_argument);
}

TEST(RgbaOperator, AppliesOneOpPerChannel) {
  const RgbaOperator op({ChannelOp::Multiply, ChannelOp::Max, ChannelOp::Second,
                         ChannelOp::ComplementMultiply});
  const Vec4 r = op.apply(Vec4(0.5f, 0.2f, 0.3f, 0.5f), Vec4(0.5f, 0.6f, 0.9f, 0.5f));
  EXPECT_FLOAT_EQ(r.r, 0.25f);
  EXPECT_FLOAT_EQ(r.g, 0.6f);
  EXPECT_FLOAT_EQ(r.b, 0.9f);
  EXPECT_FLOAT_EQ(r.a, 0.75f);
}

TEST(RgbaOperator, ConvenienceConstructors) {
  const RgbaOperator orOp = RgbaOperator::allOr(8);
  for (int c = 0; c < 4; ++c) EXPECT_EQ(orOp.op(c), ChannelOp::Or);
  EXPECT_EQ(orOp.bitWidth(), 8);
  const RgbaOperator def;
  EXPECT_EQ(def.op(0), ChannelOp::Or);
  EXPECT_EQ(def.bitWidth(), RgbaOperator::kDefaultBitWidth);
  const RgbaOperator scans = RgbaOperator::maxColorComplementAlpha();
  EXPECT_EQ(scans.op(0), ChannelOp::Max);
  EXPECT_EQ(scans.op(1), ChannelOp::Max);
  EXPECT_EQ(scans.op(2), ChannelOp::Max);
  EXPECT_EQ(scans.op(3), ChannelOp::ComplementMultiply);
}

}  // namespace
}  // namespace mfrt::volume
