// The film: per-pixel premultiplied RGBA, the transparency left T, and optional AOVs
// (samples and subdivisions per ray). Tiles write disjoint pixels, so no locking.
// A = 1 - T is kept alongside T because T may be far below float resolution of 1 - A.
#pragma once

#include <cstdint>
#include <vector>

#include "core/math.h"

namespace mfrt::core {

/// Which optional per-pixel outputs to keep.
struct AovSet {
  bool samples = false;       ///< volume samples taken along the pixel's rays
  bool subdivisions = false;  ///< adaptive subdivisions along the pixel's rays
};

/// Pixel buffers; row-major, row 0 at the top.
class Film {
 public:
  Film(int width, int height, AovSet aovs = {});

  int width() const { return m_width; }
  int height() const { return m_height; }
  const AovSet& aovs() const { return m_aovs; }

  /// Stores premultiplied colour C, opacity A and transparency T of pixel (x, y).
  void setPixel(int x, int y, const Vec3& color, float opacity, float transparency) {
    const std::size_t i = index(x, y);
    m_rgba[i] = Vec4(color, opacity);
    m_transparency[i] = transparency;
  }
  void setAovs(int x, int y, float samples, float subdivisions) {
    const std::size_t i = index(x, y);
    if (m_aovs.samples) m_samples[i] = samples;
    if (m_aovs.subdivisions) m_subdivisions[i] = subdivisions;
  }
  const Vec4& rgba(int x, int y) const { return m_rgba[index(x, y)]; }
  float transparency(int x, int y) const { return m_transparency[index(x, y)]; }
  float samples(int x, int y) const { return m_aovs.samples ? m_samples[index(x, y)] : 0.0f; }
  float subdivisions(int x, int y) const {
    return m_aovs.subdivisions ? m_subdivisions[index(x, y)] : 0.0f;
  }
  const std::vector<Vec4>& rgbaBuffer() const { return m_rgba; }
  const std::vector<float>& transparencyBuffer() const { return m_transparency; }

 private:
  std::size_t index(int x, int y) const { return std::size_t(y) * m_width + x; }
  int m_width, m_height;
  AovSet m_aovs;
  std::vector<Vec4> m_rgba;
  std::vector<float> m_transparency;
  std::vector<float> m_samples, m_subdivisions;
};

}  // namespace mfrt::core
