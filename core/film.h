// The film: per-pixel premultiplied RGBA, the transparency left T, and optional AOVs
// (samples and subdivisions per ray, depth and normal of the pixel's centre ray). Tiles write
// disjoint pixels, so no locking. An AOV not asked for has no buffer.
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
  bool depth = false;         ///< opacity-weighted distance along the centre ray (world units)
  bool normal = false;        ///< opacity-weighted unit normal of the centre ray (world space)
  /// Estimated error of the pixel against the continuum limit (largest premultiplied RGBA
  /// channel), a posteriori from the march's own samples (core/richardson_accumulator.h)
  bool error = false;
  bool depthOrNormal() const { return depth || normal; }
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
  /// Depth (world units along the ray, +inf where the ray saw nothing) and unit world normal
  /// (0 where none) of pixel (x, y); kept only when asked for.
  void setDepthNormal(int x, int y, float depth, const Vec3& normal) {
    const std::size_t i = index(x, y);
    if (m_aovs.depth) m_depth[i] = depth;
    if (m_aovs.normal) m_normal[i] = normal;
  }
  /// The error AOV of pixel (x, y); kept only when asked for.
  void setError(int x, int y, float error) {
    if (m_aovs.error) m_error[index(x, y)] = error;
  }
  float error(int x, int y) const { return m_aovs.error ? m_error[index(x, y)] : 0.0f; }
  const Vec4& rgba(int x, int y) const { return m_rgba[index(x, y)]; }
  float transparency(int x, int y) const { return m_transparency[index(x, y)]; }
  float samples(int x, int y) const { return m_aovs.samples ? m_samples[index(x, y)] : 0.0f; }
  float subdivisions(int x, int y) const {
    return m_aovs.subdivisions ? m_subdivisions[index(x, y)] : 0.0f;
  }
  float depth(int x, int y) const { return m_aovs.depth ? m_depth[index(x, y)] : 0.0f; }
  Vec3 normal(int x, int y) const { return m_aovs.normal ? m_normal[index(x, y)] : Vec3(0.0f); }
  const std::vector<Vec4>& rgbaBuffer() const { return m_rgba; }
  const std::vector<float>& transparencyBuffer() const { return m_transparency; }

 private:
  std::size_t index(int x, int y) const { return std::size_t(y) * m_width + x; }
  int m_width, m_height;
  AovSet m_aovs;
  std::vector<Vec4> m_rgba;
  std::vector<float> m_transparency;
  std::vector<float> m_samples, m_subdivisions, m_depth;
  std::vector<Vec3> m_normal;
  std::vector<float> m_error;
};

}  // namespace mfrt::core
