// See host_rays.h. A host ray is validated once per batch, then taken into mfrt's scene space
// (placement, view depth, unit direction) and traced by the frame's RayTracer. The calling
// thread gets flush-to-zero for the call, as the frame's TBB workers have it, so a host thread
// computes the same bits as a frame's worker.
#include "scenes/host_rays.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>

#include "core/errors.h"
#include "core/parallel.h"
#include "core/ray.h"
#include "scenes/frame_setup.h"
#include "scenes/mfrt.h"
#include "scenes/ray_tracer.h"
#include "scenes/renderer.h"

namespace mfrt {
namespace {

/// A direction this close to unit length (|d|^2 within it of 1) is used as given: an mfrt
/// camera's directions are unit up to rounding, and renormalising them would change bits.
constexpr double kUnitTolerance = 1e-12;

/// Host rays per task when a batch is split over threads (each task makes its own tracer).
constexpr std::size_t kRaysPerTask = 256;

bool finite(const DVec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

/// The calling thread computes with FTZ/DAZ for the call, as TBB workers do; restored after.
class FlushDenormalsScope {
 public:
  FlushDenormalsScope() : m_previous(core::flushDenormalsToZero()) { core::setFlushDenormalsToZero(true); }
  ~FlushDenormalsScope() { core::setFlushDenormalsToZero(m_previous); }
  FlushDenormalsScope(const FlushDenormalsScope&) = delete;
  FlushDenormalsScope& operator=(const FlushDenormalsScope&) = delete;

 private:
  bool m_previous;
};

[[noreturn]] void rayError(std::size_t i, const std::string& what) {
  throw SceneError("host ray " + std::to_string(i) + ": " + what);
}

/// The shortest direction (largest |component|) toScene can normalise under flush-to-zero:
/// its squared length stays a normal double.
constexpr double kMinDirection = 0x1p-60;

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

/// One of a ray's vectors: every component finite, |component| <= 2^60 (for the origin:
/// within what Embree accepts; for the direction: its squared length cannot overflow), and a
/// direction not shorter than 2^-60. `space` says where the vector is, when it is not the
/// host's own (after the placement's inverse).
void checkVector(std::size_t i, const char* name, const DVec3& v, bool direction, const char* space) {
  static const char* const kAxis[] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    const std::string component = std::string(name) + " component " + std::to_string(a) + " (" + kAxis[a] + ")";
    if (!std::isfinite(v[a])) rayError(i, component + " is not finite (" + number(v[a]) + ")" + space);
    if (std::abs(v[a]) > core::kMaxRayOrigin)
      rayError(i, component + " = " + number(v[a]) + space + " is beyond +-1.15e+18 (2^60)" +
                      (direction ? ": scale the direction down (any non-zero length will do)"
                                 : " world units, where the ray tracer (Embree, single precision) "
                                   "cannot start rays; move the origin closer along the ray"));
  }
  if (direction) {
    const double largest = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    if (largest == 0.0) rayError(i, std::string(name) + " is zero" + space);
    if (largest < kMinDirection)
      rayError(i, std::string(name) + " (" + number(v.x) + ", " + number(v.y) + ", " + number(v.z) + ")" +
                      space + " is shorter than 2^-60 (8.7e-19) in every component: too short to normalise; "
                      "scale it up (any non-zero length will do)");
  }
}

void validate(const HostRay* rays, std::size_t count, const RayQueryOptions& options) {
  if (count > 0 && !rays) throw SceneError("host rays: null ray array for " + std::to_string(count) + " rays");
  const bool viewDepth = options.farDepth == DepthSpace::View;
  if (viewDepth && !(finite(options.viewAxis) && glm::length(options.viewAxis) > 0.0))
    throw SceneError("host rays: RayQueryOptions::viewAxis must be a finite non-zero vector");
  const bool placed = !options.placement.identity();
  const DMat4& toObject = options.placement.worldToObject();
  for (std::size_t i = 0; i < count; ++i) {
    const HostRay& r = rays[i];
    checkVector(i, "origin", r.origin, false, "");
    checkVector(i, "direction", r.direction, true, "");
    // What Embree sees is the ray in the volume's object space.
    if (placed) {
      const char* space = " in the volume's object space (after the placement's inverse)";
      checkVector(i, "origin", DVec3(toObject * DVec4(r.origin, 1.0)), false, space);
      checkVector(i, "direction", DVec3(toObject * DVec4(r.direction, 0.0)), true, space);
    }
    if (!(r.tNear >= 0.0) || std::isinf(r.tNear)) rayError(i, "tNear must be finite and >= 0");
    if (std::isnan(r.tFar)) rayError(i, "tFar is NaN");
    if (viewDepth && std::isfinite(r.tFar) && !(glm::dot(r.direction, options.viewAxis) > 0.0))
      rayError(i, "a finite view depth on a ray that does not point along the view axis");
  }
}

/// A host ray in mfrt's scene space: unit direction, t in scene units.
struct SceneRay {
  core::Ray ray;
  double tNear, tFar;
};

SceneRay toScene(const HostRay& host, const RayQueryOptions& options) {
  SceneRay s{{host.origin, host.direction}, host.tNear, host.tFar};
  if (options.farDepth == DepthSpace::View && std::isfinite(s.tFar))
    s.tFar /= glm::dot(host.direction, glm::normalize(options.viewAxis));
  if (!options.placement.identity()) {
    const DMat4& m = options.placement.worldToObject();
    s.ray.origin = DVec3(m * DVec4(host.origin, 1.0));
    s.ray.direction = DVec3(m * DVec4(host.direction, 0.0));
  }
  // Scale t with the direction so that t is a scene length: the march's grid and opacity
  // unit are in scene units.
  const double length2 = glm::dot(s.ray.direction, s.ray.direction);
  if (std::abs(length2 - 1.0) > kUnitTolerance) {
    const double length = std::sqrt(length2);
    s.ray.direction /= length;
    s.tNear *= length;
    s.tFar *= length;
  }
  return s;
}

}  // namespace

HostTransform::HostTransform(const DMat4& objectToWorld) : m_objectToWorld(objectToWorld) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(objectToWorld[c][r]))
        throw SceneError("host transform: element [" + std::to_string(r) + "][" + std::to_string(c) +
                         "] is not finite");
  if (objectToWorld[0][3] != 0.0 || objectToWorld[1][3] != 0.0 || objectToWorld[2][3] != 0.0 ||
      objectToWorld[3][3] != 1.0)
    throw SceneError("host transform: not affine (the last row must be 0 0 0 1)");
  const double det = glm::determinant(glm::dmat3(objectToWorld));
  const double scale = glm::length(DVec3(objectToWorld[0])) * glm::length(DVec3(objectToWorld[1])) *
                       glm::length(DVec3(objectToWorld[2]));
  if (!(std::abs(det) > 1e-12 * scale))
    throw SceneError("host transform: singular (determinant " + std::to_string(det) + ")");
  m_worldToObject = glm::inverse(objectToWorld);
  m_identity = objectToWorld == DMat4(1.0);
}

HostRayTracer::HostRayTracer(const SceneRenderer& renderer)
    : m_renderer(renderer.renderer()),
      m_tracer(std::make_unique<scenes::RayTracer>(m_renderer.frame(), 0.0)) {}

HostRayTracer::~HostRayTracer() = default;

namespace {
/// What both batch queries check before writing anything: every ray, and the output array.
void checkBatch(const HostRay* rays, std::size_t count, const void* out, const RayQueryOptions& options) {
  validate(rays, count, options);
  if (count > 0 && !out) throw SceneError("host rays: null output array");
}
}  // namespace

void HostRayTracer::trace(const HostRay* rays, std::size_t count, VolumeSegment* out,
                          const RayQueryOptions& options) {
  checkBatch(rays, count, out, options);
  const FlushDenormalsScope ftz;
  for (std::size_t i = 0; i < count; ++i) {
    const SceneRay s = toScene(rays[i], options);
    const scenes::TracedRay t = m_tracer->traceSegment(s.ray, s.tNear, s.tFar, m_stats);
    ++m_stats.rays;
    VolumeSegment& v = out[i];
    v.color = t.color;
    v.transparency = t.transparency;
    v.logTransparency = t.logTransparency;
    v.samples = t.counters.samples;
    v.subdivisions = t.counters.subdivisions;
    v.terminated = t.counters.terminatedEarly;
  }
}

void HostRayTracer::transmittance(const HostRay* rays, std::size_t count, double* out,
                                  const RayQueryOptions& options) {
  checkBatch(rays, count, out, options);
  const FlushDenormalsScope ftz;
  for (std::size_t i = 0; i < count; ++i) {
    const SceneRay s = toScene(rays[i], options);
    out[i] = m_tracer->transmittance(s.ray, s.tNear, s.tFar);
  }
}

core::RenderStats HostRayTracer::stats() const {
  core::RenderStats s = m_stats;
  m_tracer->addTracerCounts(s);
  return s;
}

// ---------------------------------------------------------------------------------------
// Batches on a SceneRenderer: one tracer on the calling thread, or one per task of
// kRaysPerTask rays over a TBB arena. Rays are independent, so the split changes no bit.

namespace {

template <class Output, class Call>
RenderStats runBatch(const SceneRenderer& renderer, const HostRay* rays, std::size_t count,
                     Output* out, const RayQueryOptions& options, Call call) {
  validate(rays, count, options);
  if (count > 0 && !out) throw SceneError("host rays: null output array");
  if (options.threads == 1 || count <= kRaysPerTask) {
    HostRayTracer tracer(renderer);
    call(tracer, rays, count, out);
    return tracer.stats();
  }
  RenderStats total;
  std::mutex statsMutex;
  const std::size_t tasks = (count + kRaysPerTask - 1) / kRaysPerTask;
  // One row of tasks, one task per "tile" (parallelForTiles covers int extents).
  core::parallelForTiles(int(tasks), 1, 1, options.threads, [&](const core::TileRect& t) {
    HostRayTracer tracer(renderer);
    for (int task = t.x0; task < t.x1; ++task) {
      const std::size_t begin = std::size_t(task) * kRaysPerTask;
      const std::size_t n = std::min(kRaysPerTask, count - begin);
      call(tracer, rays + begin, n, out + begin);
    }
    const RenderStats stats = tracer.stats();
    std::lock_guard<std::mutex> lock(statsMutex);
    total += stats;
  });
  return total;
}

}  // namespace

RenderStats SceneRenderer::traceRays(const HostRay* rays, std::size_t count, VolumeSegment* out,
                                     const RayQueryOptions& options) const {
  return runBatch(*this, rays, count, out, options,
                  [&](HostRayTracer& tracer, const HostRay* r, std::size_t n, VolumeSegment* o) {
                    tracer.trace(r, n, o, options);
                  });
}

RenderStats SceneRenderer::transmittance(const HostRay* rays, std::size_t count, double* out,
                                         const RayQueryOptions& options) const {
  return runBatch(*this, rays, count, out, options,
                  [&](HostRayTracer& tracer, const HostRay* r, std::size_t n, double* o) {
                    tracer.transmittance(r, n, o, options);
                  });
}

}  // namespace mfrt
