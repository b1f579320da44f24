// The frame level (pbrt-v4's Render); see renderer.h. The frame builds once (FrameSetup),
// splits the image into tiles over TBB, gives each tile its own RayTracer (the ray level) and
// hands the pixels to the pixel filter plan (the pixel level, pixel_filtering.h); tile
// statistics merge under a lock once per tile, never per ray.
#include "scenes/renderer.h"

#include <atomic>
#include <chrono>
#include <limits>
#include <mutex>

#include "accel/surface_scene.h"
#include "core/errors.h"
#include "core/parallel.h"
#include "scenes/frame_setup.h"
#include "scenes/pixel_filtering.h"
#include "scenes/ray_tracer.h"
#include "volume/volume.h"
#include "volume/volume_integrator.h"

namespace mfrt::scenes {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

struct Renderer::Impl {
  explicit Impl(const Scene& scene) : frame(scene) {}
  FrameSetup frame;
};

Renderer::Renderer(const Scene& scene) {
  const auto start = Clock::now();
  m_impl = std::make_unique<Impl>(scene);
  m_buildSeconds = secondsSince(start);
}

Renderer::~Renderer() = default;

const SceneEffects& Renderer::effects() const { return m_impl->frame.effects; }

const FrameSetup& Renderer::frame() const { return m_impl->frame; }

RenderResult Renderer::render(const RenderOptions& options) const {
  const core::Camera& camera = m_impl->frame.scene.camera;
  return renderRect({0, 0, camera.width(), camera.height()}, options);
}

RenderResult Renderer::renderTile(const core::TileRect& rect, const RenderOptions& options) const {
  const core::Camera& camera = m_impl->frame.scene.camera;
  if (rect.x0 < 0 || rect.y0 < 0 || rect.x1 > camera.width() || rect.y1 > camera.height() ||
      rect.x0 >= rect.x1 || rect.y0 >= rect.y1)
    throw Error("tile [" + std::to_string(rect.x0) + ", " + std::to_string(rect.x1) + ") x [" +
                std::to_string(rect.y0) + ", " + std::to_string(rect.y1) +
                ") is empty or outside the " + std::to_string(camera.width()) + "x" +
                std::to_string(camera.height()) + " image");
  return renderRect(rect, options);
}

RenderResult Renderer::renderRect(const core::TileRect& rect, const RenderOptions& options) const {
  const FrameSetup& frame = m_impl->frame;
  const Scene& scene = frame.scene;
  const core::Camera& camera = scene.camera;
  const int rectWidth = rect.x1 - rect.x0, rectHeight = rect.y1 - rect.y0;
  RenderResult result{core::Film(rectWidth, rectHeight, scene.output.aovs), {}, m_buildSeconds,
                      0.0, false, {}};
  core::Film& film = result.film;
  std::mutex statsMutex;
  const int tileSize = options.tileSize > 0 ? options.tileSize : 16;
  const int tilesX = (rectWidth + tileSize - 1) / tileSize;
  const int tilesY = (rectHeight + tileSize - 1) / tileSize;
  const double tileCount = double(tilesX) * tilesY;
  std::atomic<int> tilesDone{0};
  std::atomic<bool> cancelled{false};
  const auto start = Clock::now();

  core::parallelForTiles(
      rectWidth, rectHeight, tileSize, options.threads,
      [&](const core::TileRect& local) {
        if (cancelled.load(std::memory_order_relaxed) || (options.cancel && options.cancel())) {
          cancelled.store(true, std::memory_order_relaxed);
          return;
        }
        // Image pixels of this tile; the film is indexed from the rectangle's corner.
        const core::TileRect tile{local.x0 + rect.x0, local.y0 + rect.y0, local.x1 + rect.x0,
                                  local.y1 + rect.y0};
        core::RenderStats stats;
        RayTracer tracer(frame, options.referenceTolerance);
        // One ray through image point (px, py); the pixel filter plan decides which rays a
        // pixel takes and how they combine.
        const TraceRay traceRay = [&](double px, double py, const TensorFrame& tf) {
          return tracer.trace(camera.generateRay(px, py), tf, stats);
        };
        const auto store = [&](int x, int y, const FilteredPixel& px) {
          const int fx = x - rect.x0, fy = y - rect.y0;
          film.setPixel(fx, fy, Vec3(px.color), float(-std::expm1(px.logTransparency)),
                        float(px.transparency));
          film.setAovs(fx, fy, float(px.samples), float(px.subdivisions));
          film.setError(fx, fy, float(px.errorEstimate));
          if (film.aovs().depthOrNormal()) {  // the centre ray's, unfiltered (no blend across edges)
            const RayTracer::DepthNormal dn =
                tracer.traceDepthNormal(camera.generateRay(x + 0.5, y + 0.5), film.aovs().normal, stats);
            film.setDepthNormal(fx, fy, float(dn.depth), Vec3(dn.normal));
          }
        };
        frame.filter.shadeTile(tile, traceRay, stats, store);
        tracer.addTracerCounts(stats);
        std::lock_guard<std::mutex> lock(statsMutex);
        result.stats += stats;
        if (scene.volume) result.kernel = tracer.kernelName();
      },
      [&] {
        if (cancelled.load(std::memory_order_relaxed)) return;
        const int done = ++tilesDone;
        if (options.progress) options.progress(done / tileCount);
      });
  result.renderSeconds = secondsSince(start);
  // Per frame, not per tile (core/render_stats.h).
  result.stats.regionBoxes = frame.visible.worldBoxes.size();
  if (scene.volume && scene.shadows.method == ShadowSettings::Method::Rays) result.shadowSkipping = frame.shadowSkipping;
  result.stats.visibleBlocks = frame.visible.visibleBlocks;
  result.stats.skippedBlocks = frame.visible.skippedBlocks();
  if (scene.volume)
    for (std::size_t i = 0; i < scene.volume->fields->fieldCount(); ++i)
      result.stats.nonFiniteVoxelValues += scene.volume->fields->field(i).nonFiniteValues;
  result.cancelled = cancelled.load();
  return result;
}

Renderer::PixelReference Renderer::referencePixel(int x, int y, double tolerance) const {
  const FrameSetup& frame = m_impl->frame;
  const Scene& scene = frame.scene;
  PixelReference ref;
  if (!scene.volume) return ref;
  const core::Ray ray = scene.camera.generateRay(x + 0.5, y + 0.5);
  double tHit = std::numeric_limits<double>::infinity();
  if (frame.surfaces) tHit = frame.surfaces->intersect(ray, 0.0, tHit).t;
  std::vector<core::Interval> intervals;
  RaySetupScratch scratch;
  frame.raySetup.intervals(ray, 0.0, tHit, intervals, scratch);
  volume::VolumeIntegrator integrator(*scene.volume->fields, *scene.volume->classifier, frame.model);
  for (const core::Interval& iv : intervals) {
    const core::ContinuumResult r = integrator.integrateReference(ray, iv, frame.referenceStep(), tolerance);
    ref.color += ref.transparency * r.color;
    ref.transparency *= r.transparency;
    ref.converged = ref.converged && r.converged;
  }
  return ref;
}

}  // namespace mfrt::scenes
