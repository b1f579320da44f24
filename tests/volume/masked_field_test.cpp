// Masked sub-fields of the asymmetric decoder: extraction, overlapping masks (the
// luminance-alpha case reads the same bits twice), widths, and validation.
#include "volume/masked_field.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace mfrt::volume {
namespace {

TEST(MaskedField, ExtractsMaskedBitsShiftedDown) {
  const MaskedField hi = makeMaskedField(0xF0u, 4), lo = makeMaskedField(0x0Fu, 0);
  EXPECT_EQ(hi.extract(0xA5u), 0xAu);
  EXPECT_EQ(lo.extract(0xA5u), 0x5u);
  EXPECT_EQ(hi.value(0xA5u), 10.0f);
  const MaskedField top = makeMaskedField(0xFFull << 56, 56);
  EXPECT_EQ(top.extract(0xAB00000000000001ull), 0xABu);
  // A non-contiguous mask keeps its holes: bits 0 and 2 -> values 0..5.
  const MaskedField holes = makeMaskedField(0b101u, 0);
  EXPECT_EQ(holes.extract(0b111u), 0b101u);
  EXPECT_EQ(holes.maxValue(), 5u);
}

TEST(MaskedField, OverlappingMasksReadSharedBits) {
  // Luminance = bits 0..7, alpha = bits 4..11 of a 12-bit voxel: bits 4..7 are shared.
  const MaskedField lum = makeMaskedField(0x0FFu, 0), alpha = makeMaskedField(0xFF0u, 4);
  for (std::uint64_t v = 0; v < 4096; ++v) {
    ASSERT_EQ(lum.extract(v), v & 0xFF);
    ASSERT_EQ(alpha.extract(v), (v >> 4) & 0xFF);
    ASSERT_EQ(lum.extract(v) >> 4, alpha.extract(v) & 0xF);  // the shared nibble
  }
  // Full overlap: both fields are the whole value (one table for colour, one for a).
  const MaskedField all = makeMaskedField(0xFFu, 0);
  const MaskedField fields[2] = {all, all};
  float out[2];
  extractFields(0x7Bu, fields, 2, out);
  EXPECT_EQ(out[0], 123.0f);
  EXPECT_EQ(out[1], 123.0f);
}

TEST(MaskedField, BitWidthAndMaxValue) {
  EXPECT_EQ(makeMaskedField(0xFFu, 0).bitWidth(), 8);
  EXPECT_EQ(makeMaskedField(0xFF0u, 4).bitWidth(), 8);
  EXPECT_EQ(makeMaskedField(0xFF0u, 0).bitWidth(), 12);  // unshifted: values up to 0xFF0
  EXPECT_EQ(makeMaskedField(0x1u, 0).bitWidth(), 1);
  EXPECT_EQ(makeMaskedField(~0ull, 0).bitWidth(), 64);
  EXPECT_EQ(makeMaskedField(0xFF0u, 4).maxValue(), 0xFFu);
}

TEST(MaskedField, ValidationRejectsDegenerateFields) {
  EXPECT_THROW(makeMaskedField(0u, 0), std::invalid_argument);
  EXPECT_THROW(makeMaskedField(0xFFu, 64), std::invalid_argument);
  EXPECT_THROW(makeMaskedField(0xFFu, -1), std::invalid_argument);
  EXPECT_THROW(makeMaskedField(0xFFu, 8), std::invalid_argument);  // shifts all bits out
  EXPECT_NO_THROW(makeMaskedField(0x80u, 7));
  try {
    makeMaskedField(0xF0u, 8);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("0xf0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mfrt::volume
