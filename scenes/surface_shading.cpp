// See surface_shading.h.
#include "scenes/surface_shading.h"

#include <algorithm>
#include <cmath>

#include "volume/shading.h"

namespace mfrt::scenes {
namespace {

double maxAbs(const DVec3& v) { return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}); }

}  // namespace

Vec3 hitNormal(const Scene& scene, const accel::SurfaceHit& hit) {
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

Vec3 shadeSurface(const Scene& scene, const accel::SurfaceHit& hit, const core::Ray& ray,
                  volume::LightVisibility* vis) {
  const MeshInstance& inst = scene.meshes[hit.meshId];
  const Vec3 n = hitNormal(scene, hit);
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

}  // namespace mfrt::scenes
