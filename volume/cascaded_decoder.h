// The cascaded multi-field voxel decoder of eq. (1):
//   (F3, F2, F1, F0) -> (L3(F3) *32 L2(F2)) *(32)(10) (L1(F1) *10 L0(F0)).
// Fixed grammar, variable width: any of the four tables may be absent, and a node with
// one absent input passes the other through. The shape is fixed at construction, so
// decode() is a handful of predictable branches, four table loads and three operators.
#pragma once

#include <array>
#include <cstddef>
#include <optional>

#include "core/math.h"
#include "volume/channel_operator.h"
#include "volume/lookup_table.h"

namespace mfrt::volume {

/// Decoder of eq. (1). Slot i holds lookup table L_i for field F_i; decode() reads field
/// values in slot order F0, F1, F2, F3 (index = slot), e.g. (i, s) segmentation puts the
/// intensity in slot 0 and the label in slot 1. Immutable; share between threads.
class CascadedDecoder {
 public:
  static constexpr std::size_t kSlotCount = 4;  ///< fields F0..F3 of eq. (1)
  /// L0..L3 by slot; an empty optional removes that leaf from the tree.
  using Tables = std::array<std::optional<LookupTable>, kSlotCount>;

  /// tables[i] = L_i or empty; ops for the *32, *10 and *(32)(10) nodes (ignored where a
  /// node has fewer than two inputs). Throws std::invalid_argument if no table is given.
  CascadedDecoder(Tables tables, RgbaOperator op32 = RgbaOperator::allOr(),
                  RgbaOperator op10 = RgbaOperator::allOr(),
                  RgbaOperator opTop = RgbaOperator::allOr());

  /// Straight rgba of one voxel (or one interpolated sample); fieldValues[i] = F_i in
  /// its table's units. Slots without a table are not read.
  Vec4 decode(const float* fieldValues) const noexcept {
    Vec4 left{0.0f}, right{0.0f};
    if (m_has[3] && m_has[2]) {
      left = m_op32.apply(m_tables[3]->lookup(fieldValues[3]),
                          m_tables[2]->lookup(fieldValues[2]));
    } else if (m_has[3]) {
      left = m_tables[3]->lookup(fieldValues[3]);
    } else if (m_has[2]) {
      left = m_tables[2]->lookup(fieldValues[2]);
    }
    if (m_has[1] && m_has[0]) {
      right = m_op10.apply(m_tables[1]->lookup(fieldValues[1]),
                           m_tables[0]->lookup(fieldValues[0]));
    } else if (m_has[1]) {
      right = m_tables[1]->lookup(fieldValues[1]);
    } else if (m_has[0]) {
      right = m_tables[0]->lookup(fieldValues[0]);
    }
    if (m_hasLeft && m_hasRight) return m_opTop.apply(left, right);
    return m_hasLeft ? left : right;
  }
  /// Same as decode(), so a decoder can be handed to classification.h directly.
  Vec4 operator()(const float* fieldValues) const noexcept { return decode(fieldValues); }

  /// True when slot i (0..3) has a lookup table.
  bool hasTable(std::size_t slot) const { return m_has[slot]; }
  /// L_slot; only valid when hasTable(slot).
  const LookupTable& table(std::size_t slot) const { return *m_tables[slot]; }
  /// Number of fields the decoder reads (1..4).
  int fieldCount() const;
  /// The operators of the *32, *10 and *(32)(10) nodes.
  const RgbaOperator& op32() const { return m_op32; }
  const RgbaOperator& op10() const { return m_op10; }
  const RgbaOperator& opTop() const { return m_opTop; }

 private:
  Tables m_tables;
  RgbaOperator m_op32, m_op10, m_opTop;
  std::array<bool, kSlotCount> m_has{};
  bool m_hasLeft = false, m_hasRight = false;
};

}  // namespace mfrt::volume
