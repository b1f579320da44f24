// Sub-fields of one integer voxel for the paper's asymmetric decoder (section 2): when
// the tables' widths differ, each field F_i is cut out of the stored voxel by a mask and
// a shift. Masks may overlap -- a luminance-alpha volume can read the same bits twice --
// so a field is just (v & mask) >> shift, with no claim that fields partition the voxel.
#pragma once

#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

namespace mfrt::volume {

/// F = (v & mask) >> shift of a stored integer voxel v. Plain value; validate() once.
struct MaskedField {
  std::uint64_t mask = 0;  ///< voxel bits belonging to the field
  int shift = 0;           ///< right shift after masking, in bits, [0, 63]

  /// Throws std::invalid_argument if the mask is empty, the shift is outside [0, 63] or
  /// the shift discards every bit of the mask (the field would be constant 0).
  void validate() const {
    const auto fail = [this](const std::string& why) {
      std::ostringstream s;
      s << "MaskedField(mask 0x" << std::hex << mask << std::dec << ", shift " << shift
        << "): " << why;
      throw std::invalid_argument(s.str());
    };
    if (mask == 0) fail("mask is zero");
    if (shift < 0 || shift >= 64) fail("shift must be in [0, 63]");
    if ((mask >> shift) == 0) fail("shift discards every bit of the mask");
  }

  /// The field's integer value in voxel `v`.
  constexpr std::uint64_t extract(std::uint64_t v) const { return (v & mask) >> shift; }
  /// The field's value as a float, ready for its lookup table (exact below 2^24).
  constexpr float value(std::uint64_t v) const { return static_cast<float>(extract(v)); }
  /// Largest value the field can take: mask >> shift.
  constexpr std::uint64_t maxValue() const { return mask >> shift; }
  /// Bits a lookup table needs to index every value: position of maxValue()'s top bit + 1.
  constexpr int bitWidth() const {
    int w = 0;
    for (std::uint64_t m = maxValue(); m != 0; m >>= 1) ++w;
    return w;
  }
};

/// Makes a field and validates it (throws std::invalid_argument).
inline MaskedField makeMaskedField(std::uint64_t mask, int shift) {
  const MaskedField f{mask, shift};
  f.validate();
  return f;
}

/// Splits voxel `v` into `count` field values, out[i] = fields[i].value(v) (slot order).
inline void extractFields(std::uint64_t v, const MaskedField* fields, std::size_t count,
                          float* out) noexcept {
  for (std::size_t i = 0; i < count; ++i) out[i] = fields[i].value(v);
}

}  // namespace mfrt::volume
