// Embree user geometry over boxes. The intersect callback never reports a hit: it
// appends the box's interval (computed in double by core::intersectBox from the
// original ray) to a list carried in an extended intersect context, so a single
// rtcIntersect1 visits every box the ray crosses, in BVH order; we sort and merge after.
#include "accel/region_scene.h"

#include <algorithm>
#include <cmath>

#include "accel/embree_impl.h"
#include "accel/fp_guard.h"
#include "core/errors.h"
#include "core/ray_box.h"

namespace mfrt::accel {
namespace {

/// Embree passes our context pointer back to the callback; the base must come first.
struct CollectContext {
  RTCIntersectContext base;
  const core::Ray* ray;
  double tMin, tMax;
  const std::vector<Box3>* boxes;
  std::vector<core::Interval>* out;
};

float roundDown(double v) {
  const float f = float(v);
  return double(f) > v ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}
float roundUp(double v) {
  const float f = float(v);
  return double(f) < v ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}

void boxBounds(const RTCBoundsFunctionArguments* args) {
  const auto& boxes = *static_cast<const std::vector<Box3>*>(args->geometryUserPtr);
  const Box3& b = boxes[args->primID];
  // Conservative float bounds of the double box, so traversal never culls a box the
  // exact test would enter.
  args->bounds_o->lower_x = roundDown(b.lower.x);
  args->bounds_o->lower_y = roundDown(b.lower.y);
  args->bounds_o->lower_z = roundDown(b.lower.z);
  args->bounds_o->upper_x = roundUp(b.upper.x);
  args->bounds_o->upper_y = roundUp(b.upper.y);
  args->bounds_o->upper_z = roundUp(b.upper.z);
}

void boxIntersect(const RTCIntersectFunctionNArguments* args) {
  if (!args->valid[0]) return;
  auto* ctx = reinterpret_cast<CollectContext*>(args->context);
  const Box3& box = (*ctx->boxes)[args->primID];
  const core::Interval iv = core::intersectBox(*ctx->ray, box, ctx->tMin, ctx->tMax);
  if (!iv.empty()) ctx->out->push_back(iv);
}

void boxOccluded(const RTCOccludedFunctionNArguments*) {}

}  // namespace

struct RegionScene::Impl {
  RTCScene scene = nullptr;
  std::vector<Box3> boxes;
};

RegionScene::RegionScene(const Device& device, std::vector<Box3> boxes)
    : m_impl(std::make_unique<Impl>()) {
  boxes.erase(std::remove_if(boxes.begin(), boxes.end(), [](const Box3& b) { return b.empty(); }),
              boxes.end());
  m_impl->boxes = std::move(boxes);
  RTCDevice dev = device.impl().device;
  m_impl->scene = rtcNewScene(dev);
  if (!m_impl->boxes.empty()) {
    RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(geom, unsigned(m_impl->boxes.size()));
    rtcSetGeometryUserData(geom, &m_impl->boxes);
    rtcSetGeometryBoundsFunction(geom, boxBounds, nullptr);
    rtcSetGeometryIntersectFunction(geom, boxIntersect);
    rtcSetGeometryOccludedFunction(geom, boxOccluded);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(m_impl->scene, geom);
    rtcReleaseGeometry(geom);
  }
  {
    const FpExceptionMask mask;  // the host may trap FP exceptions; Embree must not (fp_guard.h)
    rtcCommitScene(m_impl->scene);
  }
  device.checkErrors("building the volume region scene");
}

RegionScene::~RegionScene() {
  if (m_impl && m_impl->scene) rtcReleaseScene(m_impl->scene);
}

std::size_t RegionScene::boxCount() const { return m_impl->boxes.size(); }

void RegionScene::intervals(const core::Ray& ray, double tMin, double tMax,
                            std::vector<core::Interval>& out) const {
  out.clear();
  if (m_impl->boxes.empty() || !(tMin <= tMax)) return;
  if (m_impl->boxes.size() == 1) {
    // The one box needs no traversal: the same double slab test the callback would run.
    const core::Interval iv = core::intersectBox(ray, m_impl->boxes.front(), tMin, tMax);
    if (!iv.empty()) out.push_back(iv);
    return;
  }
  CollectContext ctx;
  rtcInitIntersectContext(&ctx.base);
  ctx.ray = &ray;
  ctx.tMin = tMin;
  ctx.tMax = tMax;
  ctx.boxes = &m_impl->boxes;
  ctx.out = &out;
  RTCRayHit rh;
  rh.ray.org_x = float(ray.origin.x);
  rh.ray.org_y = float(ray.origin.y);
  rh.ray.org_z = float(ray.origin.z);
  rh.ray.dir_x = float(ray.direction.x);
  rh.ray.dir_y = float(ray.direction.y);
  rh.ray.dir_z = float(ray.direction.z);
  // Widen the float ray's range by an ulp each way; the exact clip is done in double.
  rh.ray.tnear = std::max(0.0f, roundDown(tMin));
  rh.ray.tfar = tMax < double(std::numeric_limits<float>::max())
                    ? roundUp(tMax)
                    : std::numeric_limits<float>::infinity();
  rh.ray.time = 0.0f;
  rh.ray.mask = ~0u;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  {
    const FpExceptionMask mask;
    rtcIntersect1(m_impl->scene, &ctx.base, &rh);
  }
  if (out.size() < 2) return;
  std::sort(out.begin(), out.end(),
            [](const core::Interval& a, const core::Interval& b) { return a.tNear < b.tNear; });
  std::size_t w = 0;
  for (std::size_t r = 1; r < out.size(); ++r) {
    if (out[r].tNear <= out[w].tFar)
      out[w].tFar = std::max(out[w].tFar, out[r].tFar);
    else
      out[++w] = out[r];
  }
  out.resize(w + 1);
}

}  // namespace mfrt::accel
