// One pixel through the scene's image-plane filter (section 6): the renderer supplies a
// function tracing one ray through continuous image coordinates; this file decides which rays
// and how they combine. Explicit filters gather N x N stratified rays over the kernel's
// support (with `neighbourThreshold`, only where a pixel's centre ray differs from a
// neighbour's); the tensor filter traces one ray accumulating eq. (29)'s tensors over its
// stencil of neighbour rays, and traces the explicit Gaussian instead where eq. (29) falls
// back or (adaptive) its correction is large.
#pragma once

#include <functional>
#include <vector>

#include "core/camera.h"
#include "core/pixel_filter.h"
#include "core/ray_marcher.h"
#include "core/parallel.h"
#include "core/render_stats.h"
#include "core/tensor_filter.h"
#include "core/tensor_stencil.h"
#include "scenes/scene.h"

namespace mfrt::scenes {

/// What one traced ray gives the filter.
struct TracedRay {
  DVec3 color{0.0};        ///< premultiplied
  double transparency = 1.0;
  double logTransparency = 0.0;
  core::RayCounters counters;
  bool surface = false;    ///< a surface was composited (the tensor path cannot filter it)
  double errorEstimate = 0.0;  ///< the error AOV's estimate (RayTracer with it asked), else 0
};

/// Traces the ray through image point (x, y) pixels; with `compositor` non-null the volume is
/// accumulated into it over `stencil` (whose centre is that ray) instead.
struct TensorFrame {
  core::TensorCompositor* compositor = nullptr;
  const core::TensorStencil* stencil = nullptr;
};
using TraceRay = std::function<TracedRay(double x, double y, const TensorFrame& tensor)>;

/// The filtered pixel: premultiplied colour, T and ln T (A = -expm1(ln T) keeps precision).
struct FilteredPixel {
  DVec3 color{0.0};
  double transparency = 1.0;
  double logTransparency = 0.0;
  std::uint64_t samples = 0, subdivisions = 0;
  double errorEstimate = 0.0;  ///< the rays' estimates, weighted as their colours are
};

/// Resolved once per frame from the scene; immutable, shared by all tiles.
class PixelFilterPlan {
 public:
  PixelFilterPlan(const FilterSettings& settings, const core::Camera& camera);
  /// True when every pixel is the single centre ray (the renderer's plain path).
  bool trivial() const { return m_trivial; }
  /// True when pixels need their neighbours' centre rays (shadeTile, not shade).
  bool neighbourAdaptive() const { return m_neighbourAdaptive; }
  /// Filters pixel (x, y) with `trace`, counting rays and tensor fallbacks in `stats`.
  /// Not for neighbourAdaptive() plans.
  FilteredPixel shade(int x, int y, const TraceRay& trace, core::RenderStats& stats) const;
  /// Receives each filtered pixel of a tile (image coordinates).
  using PixelSink = std::function<void(int x, int y, const FilteredPixel& pixel)>;
  /// Filters every pixel of `tile` (image coordinates), calling `store` row by row. For
  /// neighbourAdaptive() plans it traces the centre rays of the tile and of its 1-pixel border
  /// (inside the image, corners excluded) first, so each pixel's result depends on its own
  /// and its 4-neighbours' rays only: the same for any tiling and thread count.
  void shadeTile(const core::TileRect& tile, const TraceRay& trace, core::RenderStats& stats,
                 const PixelSink& store) const;

 private:
  FilteredPixel explicitPixel(int x, int y, const std::vector<core::FilterSample>& samples,
                              const TraceRay& trace, core::RenderStats& stats) const;
  FilterSettings m_settings;
  core::Camera m_camera;                      ///< the stencil rays of the tensor filter
  bool m_trivial = true;
  bool m_neighbourAdaptive = false;
  std::vector<core::FilterSample> m_samples;  ///< explicit filter (tensor: its fallback)
};

}  // namespace mfrt::scenes
