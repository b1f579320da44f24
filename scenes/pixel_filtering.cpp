// Explicit, neighbour-adaptive and tensor pixel filtering; see pixel_filtering.h.
#include "scenes/pixel_filtering.h"

#include <algorithm>
#include <cmath>

namespace mfrt::scenes {
namespace {

FilteredPixel centrePixel(const TracedRay& r) {
  return {r.color, r.transparency, r.logTransparency, r.counters.samples, r.counters.subdivisions,
          r.errorEstimate};
}

/// The neighbour rule's distance of two centre rays: the largest of |dT| and the premultiplied
/// |dR|, |dG|, |dB|. T alone misses colour edges inside a medium of even opacity (a
/// transfer-function colour boundary, a surface's shading); premultiplied colour keeps faint
/// pixels from counting as edges. NaN propagates (and then refines).
double neighbourDistance(const TracedRay& a, const TracedRay& b) {
  double d = std::abs(a.transparency - b.transparency);
  for (int k = 0; k < 3; ++k) {
    const double c = std::abs(a.color[k] - b.color[k]);
    if (!(c <= d)) d = c;
  }
  return d;
}

}  // namespace

PixelFilterPlan::PixelFilterPlan(const FilterSettings& s, const core::Camera& camera)
    : m_settings(s), m_camera(camera) {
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
  if (s.type == FilterSettings::Type::Tensor) {
    // sigma = 0: the bundle is the ray itself and eq. (29) is T(r) exactly; the stencil
    // (spacing h = sigma) would be degenerate, so the pixel is the plain centre ray.
    m_trivial = !(s.sigma > 0.0);
  } else {
    m_trivial = m_samples.size() == 1;
    // With one ray per pixel a refined pixel is its centre ray: nothing to adapt.
    m_neighbourAdaptive = s.neighbourThreshold.has_value() && !m_trivial;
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
    // The pixel is a weighted mean of its rays: its error is at most the weighted mean of
    // theirs (|weights|: a kernel's negative lobes add, never cancel, errors).
    p.errorEstimate += std::abs(s.weight) * r.errorEstimate;
  }
  // Weights sum to 1 up to rounding: keep T <= 1 so that A = -expm1(ln T) is not -1e-16.
  p.transparency = std::min(p.transparency, 1.0);
  p.logTransparency = std::log(p.transparency);
  return p;
}

FilteredPixel PixelFilterPlan::shade(int x, int y, const TraceRay& trace,
                                     core::RenderStats& stats) const {
  if (m_trivial) {
    ++stats.rays;
    return centrePixel(trace(x + 0.5, y + 0.5, TensorFrame{}));
  }
  if (m_settings.type != FilterSettings::Type::Tensor)
    return explicitPixel(x, y, m_samples, trace, stats);
  // Eq. (29) in image-plane coordinates: sigma and the stencil spacing in pixels, the nine
  // neighbour rays the camera's own (core/tensor_stencil.h), for any projection. Spacing =
  // the bundle's width: the differences see the field at the scale the Gaussian averages
  // over (O(h^2) error, the same order as eq. (29)'s own).
  const double sigma = m_settings.sigma;
  const core::TensorStencil stencil = core::tensorStencil(m_camera, x + 0.5, y + 0.5, sigma);
  core::TensorCompositor tc(sigma, m_settings.maxCorrection);
  const TracedRay r = trace(x + 0.5, y + 0.5, TensorFrame{&tc, &stencil});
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

void PixelFilterPlan::shadeTile(const core::TileRect& tile, const TraceRay& trace,
                                core::RenderStats& stats, const PixelSink& store) const {
  if (!m_neighbourAdaptive) {
    for (int y = tile.y0; y < tile.y1; ++y)
      for (int x = tile.x0; x < tile.x1; ++x) store(x, y, shade(x, y, trace, stats));
    return;
  }
  // Centre rays of the tile and its 1-pixel border, clipped to the image (a pixel on the
  // image edge compares with the neighbours it has). Border rays are traced again by the
  // adjacent tile: a ray is a pure function of its image point, so both tiles see the same
  // values and the image does not depend on the tiling.
  const int bx0 = std::max(tile.x0 - 1, 0), bx1 = std::min(tile.x1 + 1, m_camera.width());
  const int by0 = std::max(tile.y0 - 1, 0), by1 = std::min(tile.y1 + 1, m_camera.height());
  const int bw = bx1 - bx0;
  std::vector<TracedRay> centre(std::size_t(bw) * std::size_t(by1 - by0));
  const auto at = [&](int x, int y) -> TracedRay& {
    return centre[std::size_t(y - by0) * std::size_t(bw) + std::size_t(x - bx0)];
  };
  for (int y = by0; y < by1; ++y)
    for (int x = bx0; x < bx1; ++x) {
      const bool outsideX = x < tile.x0 || x >= tile.x1, outsideY = y < tile.y0 || y >= tile.y1;
      if (outsideX && outsideY) continue;  // a corner is no 4-neighbour of a tile pixel
      at(x, y) = trace(x + 0.5, y + 0.5, TensorFrame{});
      ++stats.rays;
    }
  // Section 5's rule across the image plane: where neighbouring rays differ by less than
  // epsilon the single ray stands for the pixel; elsewhere the kernel's N x N rays are traced.
  // "At least epsilon" refines: epsilon = 0 refines every pixel (the explicit filter).
  const double epsilon = *m_settings.neighbourThreshold;
  for (int y = tile.y0; y < tile.y1; ++y)
    for (int x = tile.x0; x < tile.x1; ++x) {
      const TracedRay& c = at(x, y);
      double d = 0.0;
      const auto compare = [&](int nx, int ny) {
        if (nx < bx0 || nx >= bx1 || ny < by0 || ny >= by1) return;  // outside the image
        const double e = neighbourDistance(c, at(nx, ny));
        if (!(e <= d)) d = e;
      };
      compare(x - 1, y);
      compare(x + 1, y);
      compare(x, y - 1);
      compare(x, y + 1);
      ++stats.adaptivePixels;
      if (d < epsilon) {
        store(x, y, centrePixel(c));
        continue;
      }
      ++stats.refinedPixels;
      FilteredPixel p = explicitPixel(x, y, m_samples, trace, stats);
      p.samples += c.counters.samples;  // the centre ray was traced too
      p.subdivisions += c.counters.subdivisions;
      store(x, y, p);
    }
}

}  // namespace mfrt::scenes
