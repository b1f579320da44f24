// Surface shading at a mesh hit: the headlight Lambert term of a scene without lights, else
// ambient + Lambert + Blinn-Phong per light with each light's visibility asked of a
// volume::LightVisibility (light_visibility.h). Pure functions of the scene and the hit:
// thread-safe.
#pragma once

#include "accel/surface_scene.h"
#include "core/ray.h"
#include "scenes/scene.h"

namespace mfrt::volume {
class LightVisibility;
}

namespace mfrt::scenes {

/// Ambient share of the headlight Lambert term that shades surfaces without scene lights.
constexpr float kAmbient = 0.15f;

/// Shadow rays from a surface hit leave from its barycentric point (on the triangle's plane up
/// to double rounding, whatever the float error of Embree's t) lifted along the normal by
/// kShadowLift x the triangle's largest |coordinate|: 2^-20 is 8 float ulps, above the float
/// rounding of the shadow ray's origin and of Embree's float intersection with that triangle,
/// far below the features float geometry resolves there. (The scene-wide surfaceEpsilon,
/// 1e-5 x the scene's extent, is ~170 units at 1e7: shadow rays started above occluders that
/// close to a surface.)
constexpr double kShadowLift = 0x1p-20;

/// Shading normal of a hit on `scene.meshes[hit.meshId]`: interpolated vertex normals when
/// the mesh has them, else the geometric normal; unit, world space (zero only for degenerate
/// input).
Vec3 hitNormal(const Scene& scene, const accel::SurfaceHit& hit);

/// Shaded colour (straight, not premultiplied) of the surface hit of world-space `ray`;
/// each light shadowed by `visibility` (null: unshadowed).
Vec3 shadeSurface(const Scene& scene, const accel::SurfaceHit& hit, const core::Ray& ray,
                  volume::LightVisibility* visibility);

}  // namespace mfrt::scenes
