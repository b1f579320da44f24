// The lookup table L_i of eq. (1): one field value -> straight (not premultiplied) rgba.
// Every table, however it is specified (control points, full entries, labels), is baked
// at build time into 2^w (or exactly n) entries and looked up by rounding to the nearest
// entry, as a hardware table would; so the per-sample path is one multiply-add, a
// compare and a load, and channelRange() can bound it exactly for empty-space skipping.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/math.h"

namespace mfrt::volume {

/// Per-channel bounds of a table over a value interval: lo <= L(v) <= hi channel-wise.
struct ChannelRange {
  Vec4 lo{1.0f};  ///< channel-wise minimum, each in [0, 1]
  Vec4 hi{0.0f};  ///< channel-wise maximum; the default (lo > hi) is the empty range
  /// True when `rgba` lies inside the bounds in every channel.
  constexpr bool contains(const Vec4& rgba) const {
    return lo.r <= rgba.r && rgba.r <= hi.r && lo.g <= rgba.g && rgba.g <= hi.g &&
           lo.b <= rgba.b && rgba.b <= hi.b && lo.a <= rgba.a && rgba.a <= hi.a;
  }
};

/// L_i: field value -> rgba, channels in [0, 1], colour straight (not opacity-weighted).
///
/// Resolution rule (the "bit width" w is the number of index bits):
///  - control points: resampled to 2^w entries, w = 12 unless given;
///  - full tables: the n given entries are used exactly, w = ceil(log2 n);
///  - label tables: labels are indices, exactly; w is the least width holding the largest
///    label unless given, and the table has 2^w entries.
/// Lookup rounds to the nearest entry, halves up: k = floor((v - lo) * (n-1)/(hi - lo) + 0.5).
/// Continuous tables clamp k to [0, n-1] (NaN -> entry 0); label tables return the default
/// rgba for k outside [0, n-1] and for NaN.
///
/// Immutable after construction; safe to share read-only between threads.
class LookupTable {
 public:
  static constexpr int kMinBitWidth = 1;   ///< index bits, smallest table: 2 entries
  static constexpr int kMaxBitWidth = 16;  ///< 65536 entries, 1 MiB of rgba
  static constexpr int kDefaultControlPointBitWidth = 12;  ///< 4096 entries

  /// Continuous: clamp outside [lo, hi]. Label: integer indices, default outside.
  enum class Kind { Continuous, Label };

  /// Colour control point: piecewise-linear colour through (value, rgb).
  struct ColorPoint {
    double value = 0.0;  ///< field value, same units as the table range
    Vec3 rgb{0.0f};      ///< straight colour, each channel in [0, 1]
  };
  /// Opacity control point: piecewise-linear opacity through (value, alpha).
  struct OpacityPoint {
    double value = 0.0;  ///< field value, same units as the table range
    float alpha = 0.0f;  ///< opacity in [0, 1] per the scene's reference length
  };
  /// Combined control point, for tables whose colour and opacity share their knots.
  struct RgbaPoint {
    double value = 0.0;  ///< field value, same units as the table range
    Vec4 rgba{0.0f};     ///< straight rgba, each channel in [0, 1]
  };
  /// One listed label of a label (segmentation) field.
  struct LabelEntry {
    std::int64_t label = 0;  ///< integer category index, 0 <= label < 2^kMaxBitWidth
    Vec4 rgba{0.0f};         ///< straight rgba, each channel in [0, 1]
  };

  /// Piecewise-linear table over field values [lo, hi] sampled at 2^bitWidth entries.
  /// Point lists must be non-empty and sorted by value (non-decreasing; two points at one
  /// value make a step, right-continuous); beyond the end points the value is held.
  /// Throws std::invalid_argument.
  static LookupTable fromControlPoints(double lo, double hi,
                                       const std::vector<ColorPoint>& colorPoints,
                                       const std::vector<OpacityPoint>& opacityPoints,
                                       int bitWidth = kDefaultControlPointBitWidth);
  /// As above with shared knots for colour and opacity.
  static LookupTable fromControlPoints(double lo, double hi,
                                       const std::vector<RgbaPoint>& points,
                                       int bitWidth = kDefaultControlPointBitWidth);
  /// Full table: entry k holds the rgba of value lo + k (hi - lo) / (n - 1); hi > lo
  /// unless n == 1. Throws std::invalid_argument (empty, > 2^16 entries, bad rgba).
  static LookupTable fromEntries(double lo, double hi, std::vector<Vec4> entries);
  /// Label table: listed labels map to their rgba, all others (and values outside the
  /// table) to `defaultRgba`. bitWidth 0 derives it from the largest label.
  /// Throws std::invalid_argument (empty list, negative or duplicate labels, a label
  /// that does not fit bitWidth, bad rgba).
  static LookupTable fromLabels(const std::vector<LabelEntry>& labels,
                                Vec4 defaultRgba = Vec4(0.0f), int bitWidth = 0);

  /// rgba of field value `v` (field units), quantised to the nearest entry.
  Vec4 lookup(float v) const noexcept { return m_entries[index(v)]; }
  /// Same as lookup(), so a table is a callable value -> rgba.
  Vec4 operator()(float v) const noexcept { return lookup(v); }

  /// index()'s map as numbers: floor((v - lo) scale + 0.5) in [0, limit), else the indices
  /// for below (and NaN) and above (the packet kernel evaluates it in SIMD).
  struct IndexMap {
    double lo, scale, limit;
    std::size_t below, above;
  };
  IndexMap indexMap() const noexcept { return {m_lo, m_scale, m_limit, m_belowIndex, m_aboveIndex}; }

  /// Index into the entries that `v` reads; entryCount() for a label table's default.
  std::size_t index(float v) const noexcept {
    const double x = (static_cast<double>(v) - m_lo) * m_scale + 0.5;
    if (!(x >= 0.0)) return m_belowIndex;  // also NaN
    if (x >= m_limit) return m_aboveIndex;
    return static_cast<std::size_t>(x);  // floor: round half up
  }

  /// Channel-wise min and max of lookup(v) over all v in [vLo, vHi] (field units;
  /// swapped if reversed; NaN -> the whole table). Exact, hence conservative: it is
  /// computed over precisely the entries index() can return inside the interval.
  ChannelRange channelRange(double vLo, double vHi) const noexcept;

  /// How out-of-table values are treated.
  Kind kind() const { return m_kind; }
  /// Index bits w; the table has entryCount() <= 2^w entries.
  int bitWidth() const { return m_bitWidth; }
  /// Number of table entries n (excluding a label table's default).
  std::size_t entryCount() const { return m_count; }
  /// Field value mapped to entry 0 and to entry n - 1.
  double valueLo() const { return m_lo; }
  double valueHi() const { return m_hi; }
  /// Field value entry k stands for (a label table's labels are 0..n-1).
  double entryValue(std::size_t k) const;
  /// Entry k, k < entryCount().
  const Vec4& entry(std::size_t k) const { return m_entries[k]; }
  /// rgba of unlisted / out-of-table labels; for a continuous table, its last entry.
  const Vec4& defaultRgba() const { return m_entries[m_aboveIndex]; }

 private:
  LookupTable(Kind kind, double lo, double hi, int bitWidth, std::vector<Vec4> entries);
  void buildBlockRanges();

  static constexpr std::size_t kBlockSize = 64;  // entries per channelRange() summary

  Kind m_kind = Kind::Continuous;
  double m_lo = 0.0, m_hi = 1.0;
  double m_scale = 1.0;  // (n - 1) / (hi - lo): entries per field unit
  double m_limit = 1.0;  // n as a double
  int m_bitWidth = 1;
  std::size_t m_count = 1;
  std::size_t m_belowIndex = 0, m_aboveIndex = 0;
  std::vector<Vec4> m_entries;  // n entries, plus the default for label tables
  std::vector<ChannelRange> m_blocks;  // per kBlockSize entries: min/max summary
};

}  // namespace mfrt::volume
