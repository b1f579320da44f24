// Film allocation; see film.h.
#include "core/film.h"

#include <limits>
#include <string>

#include "core/errors.h"

namespace mfrt::core {

Film::Film(int width, int height, AovSet aovs) : m_width(width), m_height(height), m_aovs(aovs) {
  if (width <= 0 || height <= 0)
    throw Error("film size must be positive, got " + std::to_string(width) + "x" +
                std::to_string(height));
  const std::size_t n = std::size_t(width) * std::size_t(height);
  m_rgba.assign(n, Vec4(0.0f));
  m_transparency.assign(n, 1.0f);
  if (aovs.samples) m_samples.assign(n, 0.0f);
  if (aovs.subdivisions) m_subdivisions.assign(n, 0.0f);
  if (aovs.depth) m_depth.assign(n, std::numeric_limits<float>::infinity());
  if (aovs.normal) m_normal.assign(n, Vec3(0.0f));
  if (aovs.error) m_error.assign(n, 0.0f);
}

}  // namespace mfrt::core
