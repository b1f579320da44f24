// Stratum-centre sample positions and separable kernels; see pixel_filter.h.
#include "core/pixel_filter.h"

#include <algorithm>
#include <cmath>

namespace mfrt::core {

double filterRadius(const PixelFilterDesc& desc) {
  if (desc.radius > 0.0) return desc.radius;
  switch (desc.kind) {
    case FilterKind::Box: return 0.5;
    case FilterKind::Tent: return 1.0;
    case FilterKind::Gaussian: return 3.0 * desc.sigma;
  }
  return 0.5;
}

double filterKernel(const PixelFilterDesc& desc, double dx, double dy) {
  const double r = filterRadius(desc);
  if (std::abs(dx) > r || std::abs(dy) > r) return 0.0;
  switch (desc.kind) {
    case FilterKind::Box: return 1.0;
    case FilterKind::Tent:  // separable tent, zero at the support edge
      return std::max(0.0, 1.0 - std::abs(dx) / r) * std::max(0.0, 1.0 - std::abs(dy) / r);
    case FilterKind::Gaussian:  // truncated at the support; normalised with the samples
      return std::exp(-(dx * dx + dy * dy) / (2.0 * desc.sigma * desc.sigma));
  }
  return 0.0;
}

std::vector<FilterSample> filterSamples(const PixelFilterDesc& desc) {
  const int n = std::max(1, desc.samples);
  const double r = filterRadius(desc);
  std::vector<FilterSample> out;
  out.reserve(std::size_t(n) * n);
  double sum = 0.0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      // Stratum centres of [-r, r]^2: deterministic, symmetric about the pixel centre.
      const double dx = n == 1 ? 0.0 : -r + (i + 0.5) * (2.0 * r / n);
      const double dy = n == 1 ? 0.0 : -r + (j + 0.5) * (2.0 * r / n);
      const double w = n == 1 ? 1.0 : filterKernel(desc, dx, dy);
      if (!(w > 0.0)) continue;
      out.push_back({dx, dy, w});
      sum += w;
    }
  for (FilterSample& s : out) s.weight /= sum;
  return out;
}

}  // namespace mfrt::core
