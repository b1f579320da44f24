// Frame driver; see renderer.h. Effects a scene does not use cost nothing here: no
// Embree surface query without meshes, no volume work without a volume, no gradient
// without a lit volume (the integrator's unlit kernel), no shadow ray without `shadows`.
// A ray is a loop over surface layers: integrate the volume up to the next surface, then
// composite it; a semi-transparent surface (opacity < 1) continues the ray just past the
// hit, an opaque one ends it exactly there.
#include "scenes/renderer.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <optional>
#include <chrono>
#include <mutex>

#include "accel/device.h"
#include "accel/region_scene.h"
#include "accel/surface_scene.h"
#include "core/errors.h"
#include "core/parallel.h"
#include "core/ray_marcher.h"
#include "volume/block_ranges.h"
#include "scenes/effects.h"
#include "scenes/pixel_filtering.h"
#include "volume/opacity_bound.h"
#include "volume/tensor_accumulator.h"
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
/// Semi-transparent surfaces composited per ray at most (then the next one is opaque).
constexpr int kMaxSurfaceLayers = 64;
/// Surfaces a shadow ray passes through at most before the light counts as blocked.
constexpr int kMaxShadowLayers = 16;
/// Shadow rays from a surface hit leave from its barycentric point (on the triangle's plane up
/// to double rounding, whatever the float error of Embree's t) lifted along the normal by
/// kShadowLift x the triangle's largest |coordinate|: 2^-20 is 8 float ulps, above the float
/// rounding of the shadow ray's origin and of Embree's float intersection with that triangle,
/// far below the features float geometry resolves there. (The scene-wide surfaceEpsilon,
/// 1e-5 x the scene's extent, is ~170 units at 1e7: shadow rays started above occluders that
/// close to a surface.) Shadow rays skip hits closer than kShadowTMin x |p| (2 float ulps at
/// p, which may be a volume sample).
constexpr double kShadowLift = 0x1p-20;
constexpr double kShadowTMin = 0x1p-22;

double maxAbs(const DVec3& v) { return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}); }

/// [lo, hi] of the ray parameter kept by all clip planes (empty when lo > hi).
core::Interval clipRange(const core::Ray& ray, const std::vector<ClipPlane>& planes) {
  core::Interval keep{0.0, std::numeric_limits<double>::infinity()};
  for (const ClipPlane& p : planes) {
    // s(t) = dot(o - point, n) + t dot(d, n); keep s >= 0.
    const double s0 = glm::dot(ray.origin - p.point, p.normal);
    const double dn = glm::dot(ray.direction, p.normal);
    if (dn == 0.0) {
      if (s0 < 0.0) return core::Interval{};
      continue;
    }
    const double t = -s0 / dn;
    if (dn > 0.0) keep.tNear = std::max(keep.tNear, t);
    else keep.tFar = std::min(keep.tFar, t);
  }
  return keep;
}

/// A precomputed shadow field of one light: the volume's transparency towards the light
/// (1 - s, s the opacity accumulated from the light, section 2) on a regular grid.
struct ShadowField {
  Box3 box;
  std::array<int, 3> n{0, 0, 0};
  DVec3 spacing{1.0};
  std::vector<float> transparency;
  bool contains(const DVec3& p) const {
    return p.x >= box.lower.x && p.y >= box.lower.y && p.z >= box.lower.z &&
           p.x <= box.upper.x && p.y <= box.upper.y && p.z <= box.upper.z;
  }
  float at(int x, int y, int z) const {
    return transparency[(std::size_t(z) * n[1] + y) * n[0] + x];
  }
  /// Trilinear transparency at p (inside the box).
  double lookup(const DVec3& p) const {
    const DVec3 g = (p - DVec3(box.lower)) / spacing;
    int i[3];
    double f[3];
    for (int k = 0; k < 3; ++k) {
      const double c = std::clamp(g[k], 0.0, double(n[k] - 1));
      i[k] = std::min(int(c), n[k] - 2);
      f[k] = c - i[k];
    }
    double sum = 0.0;
    for (int c = 0; c < 8; ++c) {
      const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
      const double w = (dx ? f[0] : 1 - f[0]) * (dy ? f[1] : 1 - f[1]) * (dz ? f[2] : 1 - f[2]);
      sum += w * at(i[0] + dx, i[1] + dy, i[2] + dz);
    }
    return sum;
  }
};

}  // namespace

struct Renderer::Impl {
  const Scene& scene;
  SceneEffects effects;  ///< what the scene uses (effects.h), derived once
  accel::Device device;
  std::unique_ptr<accel::SurfaceScene> surfaces;
  std::unique_ptr<accel::RegionScene> regions;
  std::unique_ptr<accel::SurfaceScene> clipSurfaces;  ///< closed clip meshes (not drawn)
  core::MarchSettings march;
  core::MarchSettings shadowMarch;  ///< coarser, fixed step (shadows.stepVoxels)
  volume::OpticalModel model;
  volume::VisibleRegions visible;  ///< the boxes ray setup integrates, and the skip counts
  /// Lit volume (NWM): the settings and lights; `visibility` is set per tile.
  std::optional<volume::VolumeLighting> lighting;
  std::vector<ShadowField> shadowFields;  ///< per light, shadows.method == Field
  double surfaceEpsilon = 1e-6;  ///< re-trace offset past a hit, world units (scene scale)
  PixelFilterPlan filter;       ///< image-plane filter (section 6), resolved once

  class ShadowTracer;
  bool shadowed() const { return scene.shadows.method != ShadowSettings::Method::None; }

  /// Pointers to the `.mesh` of each element (for Embree), widening `extent` to the largest
  /// distance of a vertex box corner from the origin (world units).
  template <class Items>
  static std::vector<const core::TriangleMesh*> meshPointers(const Items& items, double& extent) {
    std::vector<const core::TriangleMesh*> out;
    for (const auto& m : items) {
      out.push_back(&m.mesh);
      const Box3 b = core::meshBounds(m.mesh);
      extent = std::max({extent, glm::length(b.lower), glm::length(b.upper)});
    }
    return out;
  }

  /// A volume integrator for this frame's kernel choice (specialised or every effect).
  std::unique_ptr<volume::VolumeIntegrator> makeIntegrator() const {
    auto integrator = std::make_unique<volume::VolumeIntegrator>(
        *scene.volume->fields, *scene.volume->classifier, model);
    integrator->setAllEffectsCompiledIn(scene.integrator.kernel == KernelChoice::AllEffects);
    return integrator;
  }

  explicit Impl(const Scene& s) : scene(s), effects(effectsOf(s)), filter(s.filter, s.camera) {
    if (!scene.meshes.empty()) {
      double extent = 1.0;
      const auto meshes = meshPointers(scene.meshes, extent);
      surfaces = std::make_unique<accel::SurfaceScene>(device, meshes);
      // Well above float rounding of hit points (Embree works in float), far below any
      // feature: coincident duplicates fall inside it and count once.
      surfaceEpsilon = 1e-5 * extent;
    }
    if (!scene.clipMeshes.empty()) {
      double extent = 1.0;
      const auto meshes = meshPointers(scene.clipMeshes, extent);
      surfaceEpsilon = std::max(surfaceEpsilon, 1e-5 * extent);
      clipSurfaces = std::make_unique<accel::SurfaceScene>(device, meshes);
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
      march.riemann = in.riemann;  // shadow rays too (copied below)
      shadowMarch = march;
      shadowMarch.step = scene.shadows.stepVoxels * scene.volume->fields->voxelSize();
      shadowMarch.maxSubdivisionDepth = 0;
      shadowMarch.terminationTransparency = 1e-3;  // the light is gone: stop
      model.kind = in.opacityModel;
      model.opacityUnit = scene.worldOpacityUnit();
      model.extinctionScale = in.extinctionScale;
      if (scene.volume->lighting) {
        lighting.emplace();
        lighting->nwm = *scene.volume->lighting;
        lighting->lights = scene.lights.data();
        lighting->lightCount = scene.lights.size();
      }
      if (scene.shadows.method == ShadowSettings::Method::Field) buildShadowFields();
    }
  }

  /// The ray's occupied intervals in [tLo, tHi], each widened to whole steps of the global
  /// sample grid (k * step from the ray origin) and merged, then cut to the clip planes.
  /// Widening makes every interval end a grid point (or tLo / tHi), so the marcher takes
  /// the same samples however space was split (skipping on or off, boxes merged or not):
  /// the skipped stretches hold zero opacity, and compositing zero opacity changes
  /// nothing, bit for bit. Clipping comes last, so the integral stops exactly at a plane.
  void rayIntervals(const core::Ray& ray, double tLo, double tHi,
                    std::vector<core::Interval>& out) const {
    regions->intervals(ray, tLo, tHi, out);
    if (out.empty()) return;
    if (scene.integrator.emptySpaceSkipping == EmptySpaceSkipping::Off)
      out.assign(1, core::Interval{tLo, out.back().tFar});
    const double step = march.step;
    std::size_t w = 0;
    for (std::size_t r = 0; r < out.size(); ++r) {
      core::Interval iv{std::max(tLo, std::floor(out[r].tNear / step) * step),
                        std::min(tHi, std::ceil(out[r].tFar / step) * step)};
      if (w > 0 && iv.tNear <= out[w - 1].tFar)
        out[w - 1].tFar = std::max(out[w - 1].tFar, iv.tFar);
      else
        out[w++] = iv;
    }
    out.resize(w);
    if (!scene.clipPlanes.empty() || clipSurfaces) clipIntervals(ray, out);
  }

  void clipIntervals(const core::Ray& ray, std::vector<core::Interval>& out) const {
    const core::Interval keep = clipRange(ray, scene.clipPlanes);
    std::size_t w = 0;
    for (const core::Interval& iv : out) {
      const core::Interval c{std::max(iv.tNear, keep.tNear), std::min(iv.tFar, keep.tFar)};
      if (c.tNear < c.tFar) out[w++] = c;
    }
    out.resize(w);
    if (clipSurfaces && !out.empty()) clipByMeshes(ray, out);
  }

  /// Cuts `out` to the parts inside (or outside) the closed clip meshes: every crossing
  /// along the ray toggles inside/outside; the ray origin is inside when the number of
  /// crossings ahead of it is odd. Cut at the exact hit distances.
  void clipByMeshes(const core::Ray& ray, std::vector<core::Interval>& out) const {
    constexpr int kMaxCrossings = 256;
    std::array<double, kMaxCrossings> hits;
    int n = 0;
    double tMin = 0.0;
    while (n < kMaxCrossings) {
      const accel::SurfaceHit hit =
          clipSurfaces->intersect(ray, tMin, std::numeric_limits<double>::infinity());
      if (!hit.hit()) break;
      hits[std::size_t(n++)] = hit.t;
      tMin = hit.t + surfaceEpsilon;
    }
    const bool keepInside = scene.clipMeshes.front().keepInside;
    // Kept stretches [a, b) between crossings, in order.
    std::vector<core::Interval>& kept = m_clipScratch;
    kept.clear();
    bool inside = (n % 2) == 1;
    double a = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double b = i < n ? hits[std::size_t(i)] : std::numeric_limits<double>::infinity();
      if (inside == keepInside && a < b) kept.push_back({a, b});
      inside = !inside;
      a = b;
    }
    std::vector<core::Interval>& result = m_clipResult;
    result.clear();
    for (const core::Interval& iv : out)
      for (const core::Interval& k : kept) {
        const core::Interval c{std::max(iv.tNear, k.tNear), std::min(iv.tFar, k.tFar)};
        if (c.tNear < c.tFar) result.push_back(c);
      }
    out.swap(result);
  }
  // Per-thread scratch, so clipping allocates only while the buffers grow.
  static thread_local std::vector<core::Interval> m_clipScratch, m_clipResult;

  /// First step of the reference integrator: half a voxel whatever the scene's step, so the
  /// reference depends on the optics alone and its first levels resolve the trilinear ramps.
  double referenceStep() const {
    return 0.5 * scene.volume->fields->voxelSize();
  }

  /// Transparency of the volume alone from p towards a light (unlit integrator `shadow`).
  double volumeTransparency(volume::VolumeIntegrator& shadow, const DVec3& p, const DVec3& toLight,
                            double distance, std::vector<core::Interval>& scratch) const {
    const core::Ray r{p, toLight};
    regions->intervals(r, 0.0, distance, scratch);
    if (!scene.clipPlanes.empty() || clipSurfaces) clipIntervals(r, scratch);
    core::TransmittanceAccumulator acc;  // T alone: optical depth summed, one exp per ray
    core::RayCounters counters;
    for (const core::Interval& iv : scratch) {
      shadow.integrate(r, iv, shadowMarch, acc, counters);
      if (counters.terminatedEarly) return 0.0;
    }
    return acc.transparency();
  }

  /// Shadow fields: per light, the volume's transparency towards it at grid points over
  /// the volume's box (paper section 2: s = opacity accumulated from the light).
  void buildShadowFields() {
    const Box3 box = scene.volume->fields->worldBounds();
    const DVec3 extent = box.upper - box.lower;
    const double longest = std::max({extent.x, extent.y, extent.z});
    const int res = std::max(2, scene.shadows.fieldResolution);
    for (const core::Light& light : scene.lights) {
      ShadowField f;
      f.box = box;
      for (int k = 0; k < 3; ++k) {
        f.n[k] = std::max(2, int(std::ceil(res * extent[k] / longest)) + 1);
        f.spacing[k] = extent[k] / (f.n[k] - 1);
      }
      f.transparency.assign(std::size_t(f.n[0]) * f.n[1] * f.n[2], 1.0f);
      core::parallelForTiles(f.n[0], f.n[1] * f.n[2], 16, 0, [&](const core::TileRect& t) {
        const std::unique_ptr<volume::VolumeIntegrator> shadow = makeIntegrator();
        std::vector<core::Interval> scratch;
        for (int yz = t.y0; yz < t.y1; ++yz)
          for (int x = t.x0; x < t.x1; ++x) {
            const int y = yz % f.n[1], z = yz / f.n[1];
            const DVec3 p = box.lower + DVec3(x, y, z) * f.spacing;
            DVec3 l;
            double d;
            light.toLight(p, l, d);
            f.transparency[(std::size_t(z) * f.n[1] + y) * f.n[0] + x] =
                float(volumeTransparency(*shadow, p, l, d, scratch));
          }
      });
      shadowFields.push_back(std::move(f));
    }
  }

  /// Shading normal of a hit: interpolated vertex normals when the mesh has them, else
  /// the geometric normal; unit (zero only for degenerate input).
  Vec3 hitNormal(const accel::SurfaceHit& hit) const {
    const MeshInstance& inst = scene.meshes[hit.meshId];
    Vec3 n = hit.geometricNormal;
    if (!inst.mesh.normals.empty()) {
      const std::uint32_t* idx = &inst.mesh.indices[3 * std::size_t(hit.primId)];
      n = (1.0f - hit.u - hit.v) * inst.mesh.normals[idx[0]] + hit.u * inst.mesh.normals[idx[1]] +
          hit.v * inst.mesh.normals[idx[2]];
    }
    const float len = glm::length(n);
    return len > 0.0f ? n / len : Vec3(0.0f);
  }

  /// Shaded colour of a surface hit: the headlight Lambert term without scene lights,
  /// else ambient + Lambert + Blinn-Phong per light, each light shadowed by `vis`.
  Vec3 shadeSurface(const accel::SurfaceHit& hit, const core::Ray& ray,
                    volume::LightVisibility* vis) const {
    const MeshInstance& inst = scene.meshes[hit.meshId];
    const Vec3 n = hitNormal(hit);
    if (scene.lights.empty()) {
      const float cosine = glm::length(n) > 0.0f ? std::abs(glm::dot(n, Vec3(ray.direction))) : 1.0f;
      return inst.color * (kAmbient + (1.0f - kAmbient) * cosine);
    }
    const Material& m = inst.material;
    DVec3 normal(n);
    const DVec3 toEye = -ray.direction;
    if (m.twoSided && glm::dot(normal, toEye) < 0.0) normal = -normal;
    const DVec3 p = ray.origin + hit.t * ray.direction;
    DVec3 shadowOrigin = p;
    if (vis) {  // see kShadowLift
      const std::uint32_t* idx = &inst.mesh.indices[3 * std::size_t(hit.primId)];
      const DVec3 v0(inst.mesh.positions[idx[0]]), v1(inst.mesh.positions[idx[1]]),
          v2(inst.mesh.positions[idx[2]]);
      shadowOrigin = (1.0 - double(hit.u) - double(hit.v)) * v0 + double(hit.u) * v1 +
                     double(hit.v) * v2 +
                     kShadowLift * std::max({maxAbs(v0), maxAbs(v1), maxAbs(v2)}) * normal;
    }
    DVec3 c = DVec3(inst.color) * m.ambient;
    for (std::size_t i = 0; i < scene.lights.size(); ++i) {
      const core::Light& light = scene.lights[i];
      DVec3 l;
      double d;
      light.toLight(p, l, d);
      const double cosine = glm::dot(normal, l);
      if (!(cosine > 0.0)) continue;
      DVec3 radiance = light.radiance(d);
      // Lifted along the lit side's normal so the shadow ray leaves this surface.
      if (vis) radiance *= vis->visibility(shadowOrigin, i, l, d);
      c += DVec3(inst.color) * (m.diffuse * cosine) * radiance;
      if (m.specular > 0.0) {
        const DVec3 h = glm::normalize(l + toEye);
        const double ch = glm::dot(normal, h);
        if (ch > 0.0) c += m.specular * std::pow(ch, m.shininess) * radiance * DVec3(m.specularColor);
      }
    }
    return Vec3(c);
  }
};

thread_local std::vector<core::Interval> Renderer::Impl::m_clipScratch;
thread_local std::vector<core::Interval> Renderer::Impl::m_clipResult;

/// Per-thread shadow queries: surfaces by Embree (opaque ones block, semi-transparent ones
/// let 1 - opacity through) and the volume by a march at the shadow step, or a lookup in
/// the light's shadow field. Owns its unlit integrator (the primary one is mid-ray).
class Renderer::Impl::ShadowTracer final : public volume::LightVisibility {
 public:
  explicit ShadowTracer(const Renderer::Impl& impl) : m_impl(impl) {
    const Scene& s = impl.scene;
    if (s.volume) m_volume = impl.makeIntegrator();
  }

  double visibility(const DVec3& p, std::size_t light, const DVec3& toLight,
                    double distance) override {
    ++rays;
    double t = 1.0;
    if (m_impl.surfaces) {
      const core::Ray r{p, toLight};
      double tMin = kShadowTMin * maxAbs(p);
      for (int layer = 0; layer < kMaxShadowLayers; ++layer) {
        const accel::SurfaceHit hit = m_impl.surfaces->intersect(r, tMin, distance);
        if (!hit.hit()) break;
        const double opacity = m_impl.scene.meshes[hit.meshId].material.opacity;
        if (opacity >= 1.0 || layer + 1 == kMaxShadowLayers) return 0.0;
        t *= 1.0 - opacity;
        tMin = hit.t + m_impl.surfaceEpsilon;
      }
    }
    if (m_volume) {
      if (!m_impl.shadowFields.empty() && m_impl.shadowFields[light].contains(p))
        t *= m_impl.shadowFields[light].lookup(p);
      else
        t *= m_impl.volumeTransparency(*m_volume, p, toLight, distance, m_scratch);
    }
    return t;
  }

  std::uint64_t rays = 0;

 private:
  const Renderer::Impl& m_impl;
  std::unique_ptr<volume::VolumeIntegrator> m_volume;
  std::vector<core::Interval> m_scratch;
};

Renderer::Renderer(const Scene& scene) {
  const auto start = Clock::now();
  m_impl = std::make_unique<Impl>(scene);
  m_buildSeconds = secondsSince(start);
}

Renderer::~Renderer() = default;

const SceneEffects& Renderer::effects() const { return m_impl->effects; }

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
        std::unique_ptr<Impl::ShadowTracer> shadows;
        if (impl.shadowed() && !scene.lights.empty())
          shadows = std::make_unique<Impl::ShadowTracer>(impl);
        std::unique_ptr<volume::VolumeIntegrator> integrator;
        std::optional<volume::VolumeLighting> lighting = impl.lighting;
        if (scene.volume) {
          integrator = impl.makeIntegrator();
          integrator->setVoxelReads(
              scene.integrator.voxelAccess == VoxelAccess::Bricks    ? volume::VolumeIntegrator::VoxelReads::Bricks
              : scene.integrator.voxelAccess == VoxelAccess::NanoVdb ? volume::VolumeIntegrator::VoxelReads::NanoVdb
                                                                     : volume::VolumeIntegrator::VoxelReads::OpenVdb);
          if (lighting) {
            lighting->visibility = shadows.get();
            integrator->setLighting(&*lighting);  // the lit kernel, for this whole tile
          }
        }
        std::vector<core::Interval> intervals;
        // One ray through image point (px, py); the pixel filter (pixel_filtering.h) decides
        // which rays a pixel takes. With tf.compositor the volume feeds the tensor filter.
        const auto traceRay = [&](double px, double py, const TensorFrame& tf) {
            TracedRay traced;
            const core::Ray ray = camera.generateRay(px, py);
            core::FrontToBack acc;
            core::RayCounters counters;
            double tStart = 0.0;
            for (int layer = 0;; ++layer) {
              accel::SurfaceHit hit;
              if (impl.surfaces) {
                hit = impl.surfaces->intersect(ray, tStart, std::numeric_limits<double>::infinity());
                ++stats.surfaceQueries;
                if (hit.hit()) ++stats.surfaceHits;
              }
              if (integrator) {
                // The next surface ends this stretch of volume (t < t_hit).
                impl.rayIntervals(ray, tStart, hit.t, intervals);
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
                  if (tf.compositor) {
                    volume::integrateTensorInterval(*integrator, *tf.stencil, iv, impl.march,
                                                    *tf.compositor, counters);
                    if (counters.terminatedEarly) break;
                    continue;
                  }
                  integrator->integrate(ray, iv, impl.march, acc, counters);
                  if (counters.terminatedEarly) break;
                }
              }
              if (!hit.hit() || counters.terminatedEarly) break;
              if (tf.compositor) {  // eq. (29) covers the volume only: the caller traces rays
                traced.surface = true;
                break;
              }
              const double opacity = scene.meshes[hit.meshId].material.opacity;
              const Vec3 shade = impl.shadeSurface(hit, ray, shadows.get());
              if (opacity >= 1.0 || layer + 1 >= kMaxSurfaceLayers) {
                // Opaque surface: C += c_surface * T, T = 0.
                core::OpticalSample surface;
                surface.color = shade;
                surface.extinction = std::numeric_limits<double>::infinity();
                acc.composite(surface, 1.0);
                break;
              }
              // Semi-transparent: "over" with premultiplied colour c o and transparency 1 - o.
              acc.compositeSegment(DVec3(shade) * opacity, 1.0 - opacity);
              ++stats.surfaceLayers;
              tStart = hit.t + impl.surfaceEpsilon;
            }
            traced.color = acc.color();
            traced.transparency = acc.transparency();
            traced.logTransparency = acc.logTransparency();
            traced.counters = counters;
            stats.samples += counters.samples;
            stats.subdivisions += counters.subdivisions;
            stats.earlyTerminations += counters.terminatedEarly;
            stats.depthCapHits += counters.hitDepthCap;
            stats.sampleCapHits += counters.hitSampleCap;
            stats.degenerateSteps += counters.degenerateStep;
            return traced;
        };
        const auto store = [&](int x, int y, const FilteredPixel& px) {
          const int fx = x - rect.x0, fy = y - rect.y0;
          film.setPixel(fx, fy, Vec3(px.color), float(-std::expm1(px.logTransparency)),
                        float(px.transparency));
          film.setAovs(fx, fy, float(px.samples), float(px.subdivisions));
        };
        if (impl.filter.neighbourAdaptive()) {
          // The neighbour rule needs the centre rays around each pixel: per tile, with a border.
          impl.filter.shadeTile(tile, traceRay, stats, store);
        } else {
          for (int y = tile.y0; y < tile.y1; ++y)
            for (int x = tile.x0; x < tile.x1; ++x) {
              if (impl.filter.trivial()) {  // the single centre ray, as without a filter
                const TracedRay r = traceRay(x + 0.5, y + 0.5, TensorFrame{});
                ++stats.rays;
                store(x, y, {r.color, r.transparency, r.logTransparency, r.counters.samples,
                             r.counters.subdivisions});
              } else {
                store(x, y, impl.filter.shade(x, y, traceRay, stats));
              }
            }
        }
        if (integrator) stats.gradientEvaluations = integrator->gradientEvaluations();
        if (shadows) stats.shadowRays = shadows->rays;
        std::lock_guard<std::mutex> lock(statsMutex);
        result.stats += stats;
        if (integrator) result.kernel = integrator->kernelFeatures(impl.march).name();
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
  impl.rayIntervals(ray, 0.0, tHit, intervals);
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
