// Explicit and tensor pixel filtering; see pixel_filtering.h.
#include "scenes/pixel_filtering.h"

#include <algorithm>
#include <cmath>

namespace mfrt::scenes {

PixelFilterPlan::PixelFilterPlan(const FilterSettings& s, const core::Camera& camera)
    : m_settings(s) {
  core::PixelFilterDesc desc;
  desc.samples = s.samples;
  desc.sigma = s.sigma;
  desc.radius = s.radius;
  switch (s.type) {
    case FilterSettings::Type::Box: desc.kind = core::FilterKind::Box; break;
    case FilterSettings::Type::Tent: desc.kind = core::FilterKind::Tent; break;
    case FilterSettings::Type::Gaussian:
    case FilterSettings::Type::Tensor: desc.kind = core::FilterKind::Gaussian; break;
  }
  m_samples = core::filterSamples(desc);
  m_trivial = s.type != FilterSettings::Type::Tensor && m_samples.size() == 1;
  if (s.type == FilterSettings::Type::Tensor) {
    // Orthographic: every ray of the bundle is a translate along the image-plane axes, one
    // pixel being frameWidth / width world units (camera.cpp's frame).
    const double pixel = camera.desc().frameWidth / camera.width();
    m_sigmaWorld = s.sigma * pixel;
    const core::Ray c = camera.generateRay(0.5 * camera.width(), 0.5 * camera.height());
    m_u = glm::normalize(camera.generateRay(0.5 * camera.width() + 1.0, 0.5 * camera.height()).origin -
                         c.origin);
    m_v = glm::normalize(camera.generateRay(0.5 * camera.width(), 0.5 * camera.height() + 1.0).origin -
                         c.origin);
  }
}

FilteredPixel PixelFilterPlan::explicitPixel(int x, int y,
                                             const std::vector<core::FilterSample>& samples,
                                             const TraceRay& trace, core::RenderStats& stats) const {
  FilteredPixel p;
  p.transparency = 0.0;
  for (const core::FilterSample& s : samples) {
    const TracedRay r = trace(x + 0.5 + s.dx, y + 0.5 + s.dy, TensorFrame{});
    ++stats.rays;
    p.color += s.weight * r.color;
    p.transparency += s.weight * r.transparency;
    p.samples += r.counters.samples;
    p.subdivisions += r.counters.subdivisions;
  }
  // Weights sum to 1 up to rounding: keep T <= 1 so that A = -expm1(ln T) is not -1e-16.
  p.transparency = std::min(p.transparency, 1.0);
  p.logTransparency = std::log(p.transparency);
  return p;
}

FilteredPixel PixelFilterPlan::shade(int x, int y, const TraceRay& trace,
                                     core::RenderStats& stats) const {
  if (m_settings.type != FilterSettings::Type::Tensor)
    return explicitPixel(x, y, m_samples, trace, stats);
  core::TensorCompositor tc(m_sigmaWorld, m_settings.maxCorrection);
  // Stencil spacing = the bundle's width: the differences see the field at the scale the
  // Gaussian averages over (O(h^2) error, the same order as eq. (29)'s own).
  const TracedRay r = trace(x + 0.5, y + 0.5, TensorFrame{&tc, m_u, m_v, m_sigmaWorld});
  ++stats.rays;
  ++stats.tensorPixels;
  const core::TensorTransparency tt = tc.neighbourhoodTransparency();
  if (r.surface || tc.fallback() != core::TensorFallback::None ||
      tt.fallback != core::TensorFallback::None) {
    ++stats.tensorFallbacks;
    FilteredPixel p = explicitPixel(x, y, m_samples, trace, stats);
    p.samples += r.counters.samples;
    return p;
  }
  stats.tensorClamps += tc.clamped();
  FilteredPixel p;
  p.color = tc.neighbourhoodColor();
  p.transparency = tt.transparency;
  p.logTransparency = std::log(tt.transparency);
  p.samples = r.counters.samples;
  return p;
}

}  // namespace mfrt::scenes
