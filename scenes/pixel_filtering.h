// One pixel through the scene's image-plane filter (section 6): the renderer supplies a
// function tracing one ray through continuous image coordinates; this file decides which rays
// and how they combine. Explicit filters gather N x N stratified rays over the kernel's
// support; the tensor filter traces one ray accumulating eq. (29)'s tensors, and traces the
// explicit Gaussian instead where eq. (29) falls back or (adaptive) its correction is large.
#pragma once

#include <functional>
#include <vector>

#include "core/camera.h"
#include "core/pixel_filter.h"
#include "core/ray_marcher.h"
#include "core/render_stats.h"
#include "core/tensor_filter.h"
#include "scenes/scene.h"

namespace mfrt::scenes {

/// What one traced ray gives the filter.
struct TracedRay {
  DVec3 color{0.0};        ///< premultiplied
  double transparency = 1.0;
  double logTransparency = 0.0;
  core::RayCounters counters;
  bool surface = false;    ///< a surface was composited (the tensor path cannot filter it)
};

/// Traces the ray through image point (x, y) pixels; with `tensor` non-null the volume is
/// accumulated into it (world-space stencil frame `u`, `v`, spacing `h`) instead.
struct TensorFrame {
  core::TensorCompositor* compositor = nullptr;
  DVec3 u{0.0}, v{0.0};
  double h = 0.0;
};
using TraceRay = std::function<TracedRay(double x, double y, const TensorFrame& tensor)>;

/// The filtered pixel: premultiplied colour, T and ln T (A = -expm1(ln T) keeps precision).
struct FilteredPixel {
  DVec3 color{0.0};
  double transparency = 1.0;
  double logTransparency = 0.0;
  std::uint64_t samples = 0, subdivisions = 0;
};

/// Resolved once per frame from the scene; immutable, shared by all tiles.
class PixelFilterPlan {
 public:
  PixelFilterPlan(const FilterSettings& settings, const core::Camera& camera);
  /// True when every pixel is the single centre ray (the renderer's plain path).
  bool trivial() const { return m_trivial; }
  /// Filters pixel (x, y) with `trace`, counting rays and tensor fallbacks in `stats`.
  FilteredPixel shade(int x, int y, const TraceRay& trace, core::RenderStats& stats) const;

 private:
  FilteredPixel explicitPixel(int x, int y, const std::vector<core::FilterSample>& samples,
                              const TraceRay& trace, core::RenderStats& stats) const;
  FilterSettings m_settings;
  bool m_trivial = true;
  std::vector<core::FilterSample> m_samples;  ///< explicit filter (tensor: its fallback)
  double m_sigmaWorld = 0.0;                  ///< tensor: sigma in world units
  DVec3 m_u{0.0}, m_v{0.0};                   ///< tensor: the camera's image-plane axes
};

}  // namespace mfrt::scenes
