// Names and validation of channel operators: the scene format spells operators by the
// names below, and an RgbaOperator's width is checked once here so the inline apply()
// never has to.
#include "volume/channel_operator.h"

#include <stdexcept>
#include <string>

namespace mfrt::volume {
namespace {

// Indexed by the enumerator value.
constexpr std::array<const char*, kChannelOpCount> kNames = {
    "false", "and", "a_and_not_b", "a", "not_a_and_b", "b", "xor", "or", "nor", "xnor",
    "not_b", "a_or_not_b", "not_a", "not_a_or_b", "nand", "true", "multiply",
    "complement_multiply", "add", "subtract", "average", "min", "max", "first", "second"};

}  // namespace

const char* toString(ChannelOp op) {
  const auto i = static_cast<std::size_t>(op);
  return i < kNames.size() ? kNames[i] : "invalid";
}

ChannelOp parseChannelOp(const std::string& name) {
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    if (name == kNames[i]) return static_cast<ChannelOp>(i);
  }
  std::string valid;
  for (const char* n : kNames) valid += (valid.empty() ? "" : ", ") + std::string(n);
  throw std::invalid_argument("unknown channel operator '" + name + "'; valid: " + valid);
}

RgbaOperator::RgbaOperator(const std::array<ChannelOp, 4>& ops, int bitWidth)
    : m_ops(ops), m_bitWidth(bitWidth) {
  if (bitWidth < kMinBitWidth || bitWidth > kMaxBitWidth) {
    throw std::invalid_argument("RgbaOperator: bit width " + std::to_string(bitWidth) +
                                " is outside [" + std::to_string(kMinBitWidth) + ", " +
                                std::to_string(kMaxBitWidth) + "]");
  }
  for (std::size_t c = 0; c < ops.size(); ++c) {
    if (static_cast<int>(ops[c]) >= kChannelOpCount) {
      throw std::invalid_argument("RgbaOperator: channel " + std::to_string(c) +
                                  " has invalid operator code " +
                                  std::to_string(static_cast<int>(ops[c])));
    }
  }
}

RgbaOperator RgbaOperator::uniform(ChannelOp op, int bitWidth) {
  return RgbaOperator({op, op, op, op}, bitWidth);
}

RgbaOperator RgbaOperator::allOr(int bitWidth) { return uniform(ChannelOp::Or, bitWidth); }

RgbaOperator RgbaOperator::maxColorComplementAlpha() {
  return RgbaOperator(
      {ChannelOp::Max, ChannelOp::Max, ChannelOp::Max, ChannelOp::ComplementMultiply});
}

}  // namespace mfrt::volume
