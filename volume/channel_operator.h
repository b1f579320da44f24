// The per-channel operators of eq. (1): a *_ij node is the tensor product of four of
// them, one per rgba channel (section 2). Logical operators act bitwise on the channel's
// w-bit fixed-point code, as the paper's hardware decoder would; arithmetic operators act
// on the real value in float. Everything here is inline and branch-on-enum so that a
// decoder node costs four switches, with no virtual call and no allocation.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/math.h"

namespace mfrt::volume {

/// One channel's combining operation a * b, a from the left (higher) node, b the right.
/// The sixteen logical operations are numbered by their truth table: bit (3 - 2a - b) of
/// the enumerator is the output for input bits (a, b), so And = 0b0001, Or = 0b0111.
enum class ChannelOp : std::uint8_t {
  False = 0,      ///< 0
  And = 1,        ///< a & b
  AAndNotB = 2,   ///< a & ~b
  A = 3,          ///< a (quantised to w bits)
  NotAAndB = 4,   ///< ~a & b
  B = 5,          ///< b (quantised to w bits)
  Xor = 6,        ///< a ^ b
  Or = 7,         ///< a | b
  Nor = 8,        ///< ~(a | b)
  Xnor = 9,       ///< ~(a ^ b)
  NotB = 10,      ///< ~b
  AOrNotB = 11,   ///< a | ~b
  NotA = 12,      ///< ~a
  NotAOrB = 13,   ///< ~a | b
  Nand = 14,      ///< ~(a & b)
  True = 15,      ///< all ones = 1.0
  Multiply,            ///< a b
  ComplementMultiply,  ///< 1 - (1 - a)(1 - b), the paper's *_t
  Add,                 ///< min(a + b, 1), saturating
  Subtract,            ///< max(a - b, 0), saturating
  Average,             ///< (a + b) / 2
  Min,                 ///< min(a, b)
  Max,                 ///< max(a, b), the paper's *_c
  First,               ///< a, unquantised
  Second,              ///< b, unquantised
};

/// Number of ChannelOp enumerators (16 logical + 9 arithmetic).
inline constexpr int kChannelOpCount = static_cast<int>(ChannelOp::Second) + 1;

/// True for the sixteen bitwise operations (False .. True).
constexpr bool isLogical(ChannelOp op) { return static_cast<int>(op) <= 15; }

/// Scene-format name: "false", "and", "a_and_not_b", ..., "complement_multiply", "second".
const char* toString(ChannelOp op);
/// Inverse of toString (exact, lower case). Throws std::invalid_argument listing the names.
ChannelOp parseChannelOp(const std::string& name);

/// Fixed-point code of a channel value at `bitWidth` bits: round(clamp(x, 0, 1) (2^w - 1)),
/// halves up, NaN -> 0. bitWidth in [1, 16] (RgbaOperator validates it).
inline std::uint32_t quantizeChannel(float x, int bitWidth) noexcept {
  const std::uint32_t ones = (std::uint32_t{1} << bitWidth) - 1u;
  if (!(x > 0.0f)) return 0u;
  if (x >= 1.0f) return ones;
  return static_cast<std::uint32_t>(static_cast<double>(x) * ones + 0.5);
}

/// Channel value of a w-bit code: q / (2^w - 1), so all ones is exactly 1.0.
inline float dequantizeChannel(std::uint32_t q, int bitWidth) noexcept {
  const std::uint32_t ones = (std::uint32_t{1} << bitWidth) - 1u;
  return static_cast<float>(q & ones) / static_cast<float>(ones);
}

/// a * b for one channel; a, b in [0, 1]; logical ops on `bitWidth`-bit codes.
inline float applyChannelOp(ChannelOp op, float a, float b, int bitWidth) noexcept {
  if (isLogical(op)) {
    // Sum of the minterms the truth-table enumerator selects.
    const auto code = static_cast<std::uint32_t>(op);
    const std::uint32_t qa = quantizeChannel(a, bitWidth), qb = quantizeChannel(b, bitWidth);
    std::uint32_t q = 0;
    if (code & 1u) q |= qa & qb;
    if (code & 2u) q |= qa & ~qb;
    if (code & 4u) q |= ~qa & qb;
    if (code & 8u) q |= ~qa & ~qb;
    return dequantizeChannel(q, bitWidth);
  }
  switch (op) {
    case ChannelOp::Multiply: return a * b;
    case ChannelOp::ComplementMultiply: return 1.0f - (1.0f - a) * (1.0f - b);
    case ChannelOp::Add: return a + b >= 1.0f ? 1.0f : a + b;
    case ChannelOp::Subtract: return a - b <= 0.0f ? 0.0f : a - b;
    case ChannelOp::Average: return 0.5f * (a + b);
    case ChannelOp::Min: return b < a ? b : a;
    case ChannelOp::Max: return b > a ? b : a;
    case ChannelOp::First: return a;
    case ChannelOp::Second: return b;
    default: return 0.0f;  // unreachable: logical ops handled above
  }
}

/// A composite node operator *_ij = op_r (x) op_g (x) op_b (x) op_a (section 2) with the
/// fixed-point width of its logical channels. Immutable; share freely between threads.
class RgbaOperator {
 public:
  static constexpr int kMinBitWidth = 1;       ///< fixed-point bits of logical channels
  static constexpr int kMaxBitWidth = 16;      ///< keeps q / (2^w - 1) exact in float
  static constexpr int kDefaultBitWidth = 16;  ///< error <= 2^-17 for off-grid inputs

  /// All-Or at the default width, the identity-like combiner of the rgba example.
  RgbaOperator() = default;
  /// Channel ops in r, g, b, a order. Throws std::invalid_argument for a bit width
  /// outside [1, 16] or an op that is not a ChannelOp.
  explicit RgbaOperator(const std::array<ChannelOp, 4>& ops, int bitWidth = kDefaultBitWidth);

  /// The same op on all four channels.
  static RgbaOperator uniform(ChannelOp op, int bitWidth = kDefaultBitWidth);
  /// *_OR = (OR, OR, OR, OR), section 2, rgba and luminance-alpha volumes.
  static RgbaOperator allOr(int bitWidth = kDefaultBitWidth);
  /// (*_c, *_c, *_c, *_t) = (max, max, max, complement multiply): two scans, section 2.
  static RgbaOperator maxColorComplementAlpha();

  /// rgba_i *_ij rgba_j, channel-wise; inputs in [0, 1].
  Vec4 apply(const Vec4& a, const Vec4& b) const noexcept {
    return Vec4(applyChannelOp(m_ops[0], a.r, b.r, m_bitWidth),
                applyChannelOp(m_ops[1], a.g, b.g, m_bitWidth),
                applyChannelOp(m_ops[2], a.b, b.b, m_bitWidth),
                applyChannelOp(m_ops[3], a.a, b.a, m_bitWidth));
  }

  /// Op of channel c (0 = r .. 3 = a).
  ChannelOp op(int channel) const { return m_ops[static_cast<std::size_t>(channel)]; }
  /// All four ops, r, g, b, a.
  const std::array<ChannelOp, 4>& ops() const { return m_ops; }
  /// Fixed-point bits w of the logical channels.
  int bitWidth() const { return m_bitWidth; }

 private:
  std::array<ChannelOp, 4> m_ops{ChannelOp::Or, ChannelOp::Or, ChannelOp::Or, ChannelOp::Or};
  int m_bitWidth = kDefaultBitWidth;
};

}  // namespace mfrt::volume
