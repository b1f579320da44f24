// Frame driver; see renderer.h. Effects a scene does not use cost nothing here: no
// Embree surface query without meshes, no volume work without a volume.
#include "scenes/renderer.h"

#include <atomic>
#include <chrono>
#include <mutex>

#include "accel/device.h"
#include "accel/region_scene.h"
#include "accel/surface_scene.h"
#include "core/errors.h"
#include "core/parallel.h"
#include "core/ray_marcher.h"
#include "volume/block_ranges.h"
#include "volume/opacity_bound.h"
#include "volume/volume.h"
#include "volume/volume_classifier.h"
#include "volume/volume_integrator.h"

namespace mfrt::scenes {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// Ambient share of the headlight Lambert term that shades surfaces.
constexpr float kAmbient = 0.15f;

}  // namespace

struct Renderer::Impl {
  const Scene& scene;
  accel::Device device;
  std::unique_ptr<accel::SurfaceScene> surfaces;
  std::unique_ptr<accel::RegionScene> regions;
  core::MarchSettings march;
  volume::OpticalModel model;
  volume::VisibleRegions visible;  ///< the boxes ray setup integrates, and the skip counts

  explicit Impl(const Scene& s) : scene(s) {
    if (!scene.meshes.empty()) {
      std::vector<const core::TriangleMesh*> meshes;
      for (const MeshInstance& m : scene.meshes) meshes.push_back(&m.mesh);
      surfaces = std::make_unique<accel::SurfaceScene>(device, meshes);
    }
    if (scene.volume) {
      const IntegratorSettings& in = scene.integrator;
      const Box3 bounds = scene.volume->fields->worldBounds();
      if (in.emptySpaceSkipping == EmptySpaceSkipping::Decoder) {
        // Ranges come with the loaded volume; volumes built in code get them here.
        const std::shared_ptr<const volume::BlockRanges> ranges =
            scene.volume->blockRanges ? scene.volume->blockRanges
                                      : volume::computeBlockRanges(*scene.volume->fields);
        visible = volume::visibleRegions(*ranges, *scene.volume->classifier, bounds);
      } else {
        visible.worldBoxes = {bounds};
      }
      regions = std::make_unique<accel::RegionScene>(device, visible.worldBoxes);
      march.step = scene.worldStep();
      march.phaseOrigin = 0.0;  // samples on a grid anchored at each ray's origin
      march.maxSubdivisionDepth = in.maxSubdivisionDepth;
      march.transparencyThreshold = in.transparencyThreshold;
      march.maxSamplesPerRay = in.maxSamplesPerRay;
      march.terminationTransparency = in.terminationTransparency;
      model.kind = in.opacityModel;
      model.opacityUnit = scene.worldOpacityUnit();
      model.extinctionScale = in.extinctionScale;
    }
  }

  /// The ray's occupied intervals in [0, tHit], each widened to whole steps of the global
  /// sample grid (k * step from the ray origin) and merged. Widening makes every interval
  /// end a grid point, so the marcher takes the same samples however space was split
  /// (skipping on or off, boxes merged or not): the skipped stretches hold zero opacity,
  /// and compositing zero opacity changes nothing, bit for bit.
  void rayIntervals(const core::Ray& ray, double tHit, std::vector<core::Interval>& out) const {
    regions->intervals(ray, 0.0, tHit, out);
    if (out.empty()) return;
    if (scene.integrator.emptySpaceSkipping == EmptySpaceSkipping::Off)
      out.assign(1, core::Interval{0.0, out.back().tFar});
    const double step = march.step;
    std::size_t w = 0;
    for (std::size_t r = 0; r < out.size(); ++r) {
      core::Interval iv{std::max(0.0, std::floor(out[r].tNear / step) * step),
                        std::min(tHit, std::ceil(out[r].tFar / step) * step)};
      if (w > 0 && iv.tNear <= out[w - 1].tFar)
        out[w - 1].tFar = std::max(out[w - 1].tFar, iv.tFar);
      else
        out[w++] = iv;
    }
    out.resize(w);
  }

  /// First step of the reference integrator: half a voxel whatever the scene's step, so the
  /// reference depends on the optics alone and its first levels resolve the trilinear ramps.
  double referenceStep() const {
    return 0.5 * scene.volume->fields->voxelSize();
  }

  /// Shaded colour of an opaque surface hit: constant colour under a headlight.
  Vec3 shadeSurface(const accel::SurfaceHit& hit, const core::Ray& ray) const {
    const MeshInstance& inst = scene.meshes[hit.meshId];
    Vec3 n = hit.geometricNormal;
    if (!inst.mesh.normals.empty()) {
      const std::uint32_t* idx = &inst.mesh.indices[3 * std::size_t(hit.primId)];
      n = (1.0f - hit.u - hit.v) * inst.mesh.normals[idx[0]] + hit.u * inst.mesh.normals[idx[1]] +
          hit.v * inst.mesh.normals[idx[2]];
    }
    const float len = glm::length(n);
    const float cosine = len > 0.0f ? std::abs(glm::dot(n / len, Vec3(ray.direction))) : 1.0f;
    return inst.color * (kAmbient + (1.0f - kAmbient) * cosine);
  }
};

Renderer::Renderer(const Scene& scene) {
  const auto start = Clock::now();
  m_impl = std::make_unique<Impl>(scene);
  m_buildSeconds = secondsSince(start);
}

Renderer::~Renderer() = default;

RenderResult Renderer::render(const RenderOptions& options) const {
  return renderRect({0, 0, m_impl->scene.camera.width(), m_impl->scene.camera.height()}, options);
}

RenderResult Renderer::renderTile(const core::TileRect& rect, const RenderOptions& options) const {
  const core::Camera& camera = m_impl->scene.camera;
  if (rect.x0 < 0 || rect.y0 < 0 || rect.x1 > camera.width() || rect.y1 > camera.height() ||
      rect.x0 >= rect.x1 || rect.y0 >= rect.y1)
    throw Error("tile [" + std::to_string(rect.x0) + ", " + std::to_string(rect.x1) + ") x [" +
                std::to_string(rect.y0) + ", " + std::to_string(rect.y1) +
                ") is empty or outside the " + std::to_string(camera.width()) + "x" +
                std::to_string(camera.height()) + " image");
  return renderRect(rect, options);
}

RenderResult Renderer::renderRect(const core::TileRect& rect, const RenderOptions& options) const {
  const Impl& impl = *m_impl;
  const Scene& scene = impl.scene;
  const core::Camera& camera = scene.camera;
  const int rectWidth = rect.x1 - rect.x0, rectHeight = rect.y1 - rect.y0;
  RenderResult result{core::Film(rectWidth, rectHeight, scene.output.aovs), {}, m_buildSeconds, 0.0};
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
        std::unique_ptr<volume::VolumeIntegrator> integrator;
        if (scene.volume)
          integrator = std::make_unique<volume::VolumeIntegrator>(
              *scene.volume->fields, *scene.volume->classifier, impl.model);
        std::vector<core::Interval> intervals;
        for (int y = tile.y0; y < tile.y1; ++y)
          for (int x = tile.x0; x < tile.x1; ++x) {
            const core::Ray ray = camera.generateRay(x + 0.5, y + 0.5);
            ++stats.rays;
            accel::SurfaceHit hit;
            if (impl.surfaces) {
              hit = impl.surfaces->intersect(ray, 0.0, std::numeric_limits<double>::infinity());
              ++stats.surfaceQueries;
              if (hit.hit()) ++stats.surfaceHits;
            }
            core::FrontToBack acc;
            core::RayCounters counters;
            if (integrator) {
              // The first surface clips every occupied interval (t < t_hit).
              impl.rayIntervals(ray, hit.t, intervals);
              ++stats.intervalQueries;
              for (const core::Interval& iv : intervals) {
                ++stats.intervals;
                if (options.referenceTolerance > 0.0) {
                  const core::ContinuumResult ref = integrator->integrateReference(
                      ray, iv, impl.referenceStep(), options.referenceTolerance);
                  acc.compositeSegment(ref.color, ref.transparency);
                  counters.hitDepthCap |= !ref.converged;
                  continue;
                }
                integrator->integrate(ray, iv, impl.march, acc, counters);
                if (counters.terminatedEarly) break;
              }
            }
            if (hit.hit() && !counters.terminatedEarly) {
              // Opaque surface behind the volume: C += c_surface * T, T = 0.
              core::OpticalSample surface;
              surface.color = impl.shadeSurface(hit, ray);
              surface.extinction = std::numeric_limits<double>::infinity();
              acc.composite(surface, 1.0);
            }
            const double t = acc.transparency();
            const int fx = x - rect.x0, fy = y - rect.y0;
            film.setPixel(fx, fy, Vec3(acc.color()), float(-std::expm1(acc.logTransparency())), float(t));
            film.setAovs(fx, fy, float(counters.samples), float(counters.subdivisions));
            stats.samples += counters.samples;
            stats.subdivisions += counters.subdivisions;
            stats.earlyTerminations += counters.terminatedEarly;
            stats.depthCapHits += counters.hitDepthCap;
            stats.sampleCapHits += counters.hitSampleCap;
            stats.degenerateSteps += counters.degenerateStep;
          }
        std::lock_guard<std::mutex> lock(statsMutex);
        result.stats += stats;
      },
      [&] {
        if (cancelled.load(std::memory_order_relaxed)) return;
        const int done = ++tilesDone;
        if (options.progress) options.progress(done / tileCount);
      });
  result.renderSeconds = secondsSince(start);
  result.stats.regionBoxes = impl.visible.worldBoxes.size();
  result.stats.visibleBlocks = impl.visible.visibleBlocks;
  result.stats.skippedBlocks = impl.visible.skippedBlocks();
  result.cancelled = cancelled.load();
  return result;
}

Renderer::PixelReference Renderer::referencePixel(int x, int y, double tolerance) const {
  const Impl& impl = *m_impl;
  const Scene& scene = impl.scene;
  PixelReference ref;
  if (!scene.volume) return ref;
  const core::Ray ray = scene.camera.generateRay(x + 0.5, y + 0.5);
  double tHit = std::numeric_limits<double>::infinity();
  if (impl.surfaces) tHit = impl.surfaces->intersect(ray, 0.0, tHit).t;
  std::vector<core::Interval> intervals;
  impl.rayIntervals(ray, tHit, intervals);
  volume::VolumeIntegrator integrator(*scene.volume->fields, *scene.volume->classifier, impl.model);
  for (const core::Interval& iv : intervals) {
    const core::ContinuumResult r = integrator.integrateReference(ray, iv, impl.referenceStep(), tolerance);
    ref.color += ref.transparency * r.color;
    ref.transparency *= r.transparency;
    ref.converged = ref.converged && r.converged;
  }
  return ref;
}

}  // namespace mfrt::scenes
