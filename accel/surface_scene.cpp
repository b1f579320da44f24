// Embree triangle geometry for the embedded meshes; see surface_scene.h.
#include "accel/surface_scene.h"

#include <cstring>

#include "accel/embree_impl.h"
#include "accel/fp_guard.h"
#include "core/errors.h"

namespace mfrt::accel {

struct SurfaceScene::Impl {
  RTCScene scene = nullptr;
};

SurfaceScene::SurfaceScene(const Device& device,
                           const std::vector<const core::TriangleMesh*>& meshes)
    : m_impl(std::make_unique<Impl>()) {
  RTCDevice dev = device.impl().device;
  m_impl->scene = rtcNewScene(dev);
  // Robust mode: no cracks between triangles sharing an edge (grazing rays all hit).
  rtcSetSceneFlags(m_impl->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(m_impl->scene, RTC_BUILD_QUALITY_HIGH);
  for (std::size_t id = 0; id < meshes.size(); ++id) {
    const core::TriangleMesh& mesh = *meshes[id];
    RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    // New (Embree-owned, padded) buffers rather than shared ones: Embree may read 16
    // bytes past the last vertex.
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
        mesh.positions.size()));
    auto* indices = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(std::uint32_t),
        mesh.triangleCount()));
    if (!vertices || !indices) {
      rtcReleaseGeometry(geom);
      device.checkErrors("creating mesh buffers");
      throw Error("Embree could not allocate mesh buffers");
    }
    std::memcpy(vertices, mesh.positions.data(), mesh.positions.size() * sizeof(Vec3));
    std::memcpy(indices, mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t));
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(m_impl->scene, geom, unsigned(id));
    rtcReleaseGeometry(geom);
  }
  {
    const FpExceptionMask mask;  // the host may trap FP exceptions; Embree must not (fp_guard.h)
    rtcCommitScene(m_impl->scene);
  }
  device.checkErrors("building the surface scene");
}

SurfaceScene::~SurfaceScene() {
  if (m_impl && m_impl->scene) rtcReleaseScene(m_impl->scene);
}

SurfaceHit SurfaceScene::intersect(const core::Ray& ray, double tMin, double tMax) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = float(ray.origin.x);
  rh.ray.org_y = float(ray.origin.y);
  rh.ray.org_z = float(ray.origin.z);
  rh.ray.dir_x = float(ray.direction.x);
  rh.ray.dir_y = float(ray.direction.y);
  rh.ray.dir_z = float(ray.direction.z);
  rh.ray.tnear = float(tMin);
  rh.ray.tfar = tMax < double(std::numeric_limits<float>::max())
                    ? float(tMax)
                    : std::numeric_limits<float>::infinity();
  rh.ray.time = 0.0f;
  rh.ray.mask = ~0u;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  {
    const FpExceptionMask mask;
    rtcIntersect1(m_impl->scene, &context, &rh);
  }
  SurfaceHit hit;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    hit.t = rh.ray.tfar;
    hit.meshId = rh.hit.geomID;
    hit.primId = rh.hit.primID;
    hit.geometricNormal = Vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
    hit.u = rh.hit.u;
    hit.v = rh.hit.v;
  }
  return hit;
}

}  // namespace mfrt::accel
