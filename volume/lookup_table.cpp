// Builds and validates lookup tables (all checks happen here, at load time, so lookup()
// never checks), and answers channelRange() from per-block summaries so a brick's bound
// costs O(n / 64 + 128) entry reads rather than O(n).
#include "volume/lookup_table.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace mfrt::volume {
namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("LookupTable: " + what);
}

std::string str(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

void checkBitWidth(int bitWidth) {
  if (bitWidth < LookupTable::kMinBitWidth || bitWidth > LookupTable::kMaxBitWidth) {
    fail("bit width " + std::to_string(bitWidth) + " is outside [" +
         std::to_string(LookupTable::kMinBitWidth) + ", " +
         std::to_string(LookupTable::kMaxBitWidth) + "]");
  }
}

void checkRange(double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo)) {
    fail("value range [" + str(lo) + ", " + str(hi) + "] must be finite with hi > lo");
  }
}

void checkChannel(float c, const std::string& where) {
  if (!(c >= 0.0f && c <= 1.0f)) {  // also rejects NaN
    fail(where + " has channel value " + str(c) + " outside [0, 1]");
  }
}

void checkRgba(const Vec4& c, const std::string& where) {
  for (int i = 0; i < 4; ++i) checkChannel(c[i], where);
}

/// Validates a sorted knot list of (value, channels) and evaluates it piecewise-linearly.
template <class Point, class Channels>
class Knots {
 public:
  Knots(const std::vector<Point>& points, const char* kind, Channels (*channels)(const Point&))
      : m_points(points), m_channels(channels) {
    if (points.empty()) fail(std::string("no ") + kind + " points given");
    for (std::size_t i = 0; i < points.size(); ++i) {
      const std::string where = std::string(kind) + " point " + std::to_string(i);
      if (!std::isfinite(points[i].value)) fail(where + " has a non-finite value");
      if (i > 0 && points[i].value < points[i - 1].value) {
        fail(where + " (value " + str(points[i].value) + ") is below " + kind + " point " +
             std::to_string(i - 1) + " (value " + str(points[i - 1].value) +
             "); points must be sorted by value");
      }
      const Channels c = channels(points[i]);
      for (int k = 0; k < Channels::length(); ++k) checkChannel(c[k], where);
    }
  }

  /// Value of the polyline at x; held constant beyond the ends, right-continuous at steps.
  Channels operator()(double x) const {
    const auto after = std::upper_bound(m_points.begin(), m_points.end(), x,
                                        [](double v, const Point& p) { return v < p.value; });
    if (after == m_points.begin()) return m_channels(m_points.front());
    if (after == m_points.end()) return m_channels(m_points.back());
    const Point& p0 = *(after - 1);
    const Point& p1 = *after;  // p1.value > x >= p0.value, so the span is positive
    const double t = (x - p0.value) / (p1.value - p0.value);
    const Channels c0 = m_channels(p0), c1 = m_channels(p1);
    Channels c = c0;
    for (int k = 0; k < Channels::length(); ++k) {
      const double v = static_cast<double>(c0[k]) + t * (static_cast<double>(c1[k]) - c0[k]);
      c[k] = static_cast<float>(std::clamp(v, 0.0, 1.0));
    }
    return c;
  }

 private:
  const std::vector<Point>& m_points;
  Channels (*m_channels)(const Point&);
};

using Vec1 = glm::vec<1, float>;

}  // namespace

LookupTable::LookupTable(Kind kind, double lo, double hi, int bitWidth,
                         std::vector<Vec4> entries)
    : m_kind(kind),
      m_lo(lo),
      m_hi(hi),
      m_bitWidth(bitWidth),
      m_count(kind == Kind::Label ? entries.size() - 1 : entries.size()),
      m_entries(std::move(entries)) {
  m_scale = m_count > 1 ? static_cast<double>(m_count - 1) / (hi - lo) : 0.0;
  m_limit = static_cast<double>(m_count);
  if (kind == Kind::Label) {
    m_belowIndex = m_aboveIndex = m_count;  // the default entry
  } else {
    m_belowIndex = 0;
    m_aboveIndex = m_count - 1;
  }
  buildBlockRanges();
}

void LookupTable::buildBlockRanges() {
  m_blocks.assign((m_count + kBlockSize - 1) / kBlockSize, ChannelRange{});
  for (std::size_t k = 0; k < m_count; ++k) {
    ChannelRange& b = m_blocks[k / kBlockSize];
    b.lo = glm::min(b.lo, m_entries[k]);
    b.hi = glm::max(b.hi, m_entries[k]);
  }
}

LookupTable LookupTable::fromControlPoints(double lo, double hi,
                                           const std::vector<ColorPoint>& colorPoints,
                                           const std::vector<OpacityPoint>& opacityPoints,
                                           int bitWidth) {
  checkRange(lo, hi);
  checkBitWidth(bitWidth);
  const Knots<ColorPoint, Vec3> color(colorPoints, "color",
                                      [](const ColorPoint& p) { return p.rgb; });
  const Knots<OpacityPoint, Vec1> opacity(opacityPoints, "opacity",
                                          [](const OpacityPoint& p) { return Vec1(p.alpha); });
  const std::size_t n = std::size_t{1} << bitWidth;
  std::vector<Vec4> entries(n);
  for (std::size_t k = 0; k < n; ++k) {
    // Entry k stands for the value it is looked up at; the last one is hi exactly.
    const double x = k + 1 == n ? hi : lo + (hi - lo) * (static_cast<double>(k) / (n - 1));
    entries[k] = Vec4(color(x), opacity(x).x);
  }
  return LookupTable(Kind::Continuous, lo, hi, bitWidth, std::move(entries));
}

LookupTable LookupTable::fromControlPoints(double lo, double hi,
                                           const std::vector<RgbaPoint>& points,
                                           int bitWidth) {
  std::vector<ColorPoint> color(points.size());
  std::vector<OpacityPoint> opacity(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    color[i] = {points[i].value, Vec3(points[i].rgba)};
    opacity[i] = {points[i].value, points[i].rgba.a};
  }
  return fromControlPoints(lo, hi, color, opacity, bitWidth);
}

LookupTable LookupTable::fromEntries(double lo, double hi, std::vector<Vec4> entries) {
  if (entries.empty()) fail("full table has no entries");
  const std::size_t maxEntries = std::size_t{1} << kMaxBitWidth;
  if (entries.size() > maxEntries) {
    fail("full table has " + std::to_string(entries.size()) + " entries, more than " +
         std::to_string(maxEntries) + " (2^" + std::to_string(kMaxBitWidth) + ")");
  }
  if (entries.size() > 1) {
    checkRange(lo, hi);
  } else if (!std::isfinite(lo)) {
    fail("value range start " + str(lo) + " must be finite");
  }
  for (std::size_t k = 0; k < entries.size(); ++k) {
    checkRgba(entries[k], "entry " + std::to_string(k));
  }
  int bitWidth = kMinBitWidth;  // least w with n <= 2^w
  while ((std::size_t{1} << bitWidth) < entries.size()) ++bitWidth;
  if (entries.size() == 1) hi = lo;
  return LookupTable(Kind::Continuous, lo, hi, bitWidth, std::move(entries));
}

LookupTable LookupTable::fromLabels(const std::vector<LabelEntry>& labels, Vec4 defaultRgba,
                                    int bitWidth) {
  if (labels.empty()) fail("label table lists no labels");
  checkRgba(defaultRgba, "default rgba");
  const std::int64_t maxLabel = (std::int64_t{1} << kMaxBitWidth) - 1;
  std::int64_t largest = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const std::string where = "label " + std::to_string(labels[i].label);
    if (labels[i].label < 0 || labels[i].label > maxLabel) {
      fail(where + " (entry " + std::to_string(i) + ") is outside [0, " +
           std::to_string(maxLabel) + "]");
    }
    checkRgba(labels[i].rgba, where);
    largest = std::max(largest, labels[i].label);
  }
  if (bitWidth == 0) {
    bitWidth = kMinBitWidth;
    while ((std::int64_t{1} << bitWidth) <= largest) ++bitWidth;
  }
  checkBitWidth(bitWidth);
  const std::size_t n = std::size_t{1} << bitWidth;
  if (static_cast<std::size_t>(largest) >= n) {
    fail("label " + std::to_string(largest) + " does not fit a " + std::to_string(bitWidth) +
         "-bit label table (labels 0.." + std::to_string(n - 1) + ")");
  }
  std::vector<Vec4> entries(n + 1, defaultRgba);  // entry n is the default
  std::vector<bool> seen(n, false);
  for (const LabelEntry& e : labels) {
    const auto k = static_cast<std::size_t>(e.label);
    if (seen[k]) fail("label " + std::to_string(e.label) + " is listed twice");
    seen[k] = true;
    entries[k] = e.rgba;
  }
  return LookupTable(Kind::Label, 0.0, static_cast<double>(n - 1), bitWidth,
                     std::move(entries));
}

double LookupTable::entryValue(std::size_t k) const {
  if (m_count == 1) return m_lo;
  if (k + 1 == m_count) return m_hi;
  return m_lo + (m_hi - m_lo) * (static_cast<double>(k) / (m_count - 1));
}

ChannelRange LookupTable::channelRange(double vLo, double vHi) const noexcept {
  if (vLo > vHi) std::swap(vLo, vHi);
  // The same affine map as index(); it is monotonic in v, so the entries reachable from
  // [vLo, vHi] are exactly those between the two ends' entries (plus the out-of-table
  // entry for a label table when an end falls outside it).
  const double xLo = (vLo - m_lo) * m_scale + 0.5;
  const double xHi = (vHi - m_lo) * m_scale + 0.5;
  ChannelRange r;
  std::size_t k0 = 0, k1 = m_count - 1;
  bool anyEntry = true;
  if (std::isnan(xLo) || std::isnan(xHi)) {
    if (m_kind == Kind::Label) r = {m_entries[m_count], m_entries[m_count]};
  } else {
    const auto clampIndex = [this](double x) {
      if (!(x >= 0.0)) return std::size_t{0};
      if (x >= m_limit) return m_count - 1;
      return static_cast<std::size_t>(x);
    };
    k0 = clampIndex(xLo);
    k1 = clampIndex(xHi);
    if (m_kind == Kind::Label) {
      if (xLo < 0.0 || xHi >= m_limit) r = {m_entries[m_count], m_entries[m_count]};
      anyEntry = xHi >= 0.0 && xLo < m_limit;
    }
  }
  if (!anyEntry) return r;
  const auto add = [&r](const Vec4& e) {
    r.lo = glm::min(r.lo, e);
    r.hi = glm::max(r.hi, e);
  };
  const std::size_t b0 = k0 / kBlockSize, b1 = k1 / kBlockSize;
  if (b0 == b1) {
    for (std::size_t k = k0; k <= k1; ++k) add(m_entries[k]);
    return r;
  }
  for (std::size_t k = k0; k < (b0 + 1) * kBlockSize; ++k) add(m_entries[k]);
  for (std::size_t b = b0 + 1; b < b1; ++b) {
    r.lo = glm::min(r.lo, m_blocks[b].lo);
    r.hi = glm::max(r.hi, m_blocks[b].hi);
  }
  for (std::size_t k = b1 * kBlockSize; k <= k1; ++k) add(m_entries[k]);
  return r;
}

}  // namespace mfrt::volume
