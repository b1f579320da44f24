// Drives a frame: builds the Embree scenes once (build phase, frame_setup.h), then renders
// tiles in parallel; each pixel goes through the pixel filter plan (pixel_filtering.h) and
// each of its rays through a per-thread RayTracer (ray_tracer.h): camera ray -> occupied
// volume intervals and first surface (accel, ray_setup.h) -> march each interval clipped at
// the surface (volume + core compositor) -> composite the shaded surface (surface_shading.h)
// with the transparency left -> film. Tile statistics merge once per tile.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/film.h"
#include "core/parallel.h"
#include "core/render_stats.h"
#include "scenes/effects.h"
#include "scenes/scene.h"
#include "scenes/shadow_skipping.h"

namespace mfrt::scenes {

class FrameSetup;

/// Frame options that are not part of the scene (they do not change the image).
struct RenderOptions {
  int threads = 0;    ///< 0 = all hardware threads
  int tileSize = 16;  ///< pixels per tile edge
  /// Called with the fraction done (0..1), possibly from worker threads; may be empty.
  std::function<void(double)> progress;
  /// > 0: render the ground truth instead — every interval by the continuum-limit
  /// reference integrator (eq. 18, step halved until T and C change by less than this).
  double referenceTolerance = 0.0;
  /// Asked before each tile, possibly from worker threads; may be empty. Once it returns
  /// true the remaining tiles are skipped and the result has `cancelled` set (no throw).
  std::function<bool()> cancel = {};
};

/// Result of a frame.
struct RenderResult {
  core::Film film;
  core::RenderStats stats;
  double buildSeconds = 0.0;   ///< Embree scene construction
  double renderSeconds = 0.0;  ///< tiles
  /// RenderOptions::cancel stopped the frame: skipped tiles keep the cleared film (C = 0,
  /// A = 0, T = 1) and the statistics count only the tiles that were rendered.
  bool cancelled = false;
  /// The volume sampling kernel the frame used (kernel_features.h), empty without a volume.
  std::string kernel;
  /// How the shadow rays found the occupied volume (shadows.skipping), when shadow rays
  /// march a volume.
  std::optional<ShadowSkippingChoice> shadowSkipping;
};

/// Holds a scene's acceleration structures; render() may be called repeatedly and from
/// several threads at once (it keeps no per-frame state in the object).
class Renderer {
 public:
  /// Builds Embree geometry for the scene's meshes and volume regions. The scene must
  /// outlive the renderer.
  explicit Renderer(const Scene& scene);
  ~Renderer();

  RenderResult render(const RenderOptions& options = {}) const;

  /// Renders only the pixels of `rect` (image pixels, [x0, x1) x [y0, y1)), split into
  /// options.tileSize tiles; the result's film is rect-sized, its pixel (0, 0) being image
  /// pixel (x0, y0), bit-identical to the same pixel of render(). Throws mfrt::Error when
  /// `rect` is empty or leaves the image.
  RenderResult renderTile(const core::TileRect& rect, const RenderOptions& options = {}) const;

  /// The continuum-limit reference (eq. 18) for pixel (x, y) through its centre: T and
  /// premultiplied C of the volume in front of the first surface (tests, studies).
  struct PixelReference {
    double transparency = 1.0;
    DVec3 color{0.0};
    bool converged = true;
  };
  PixelReference referencePixel(int x, int y, double tolerance = 1e-6) const;

  double buildSeconds() const { return m_buildSeconds; }
  /// What the frame built once (Embree scenes, march, optics), shared read-only by every
  /// thread; the host-ray API (host_rays.h) traces through it.
  const FrameSetup& frame() const;
  /// The effects the scene uses, as derived at construction (effects.h).
  const SceneEffects& effects() const;

 private:
  RenderResult renderRect(const core::TileRect& rect, const RenderOptions& options) const;
  struct Impl;
  std::unique_ptr<Impl> m_impl;
  double m_buildSeconds = 0.0;
};

}  // namespace mfrt::scenes
