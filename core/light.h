// Light sources shared by the volume's normal-weighted modulation (eq. 15) and surface
// shading: directional and point lights with a colour and an intensity. A plain value type
// in core, so volume/ and scenes/ speak the same light without depending on each other.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>

#include "core/math.h"

namespace mfrt::core {

/// Most lights a scene may have (the lit kernel keeps them on the stack).
constexpr std::size_t kMaxLights = 8;

/// A light; immutable after load, shared read-only between threads.
struct Light {
  enum class Kind { Directional, Point } kind = Kind::Directional;
  DVec3 direction{0.0, -1.0, 0.0};  ///< directional: unit direction the light travels, world
  DVec3 position{0.0};              ///< point: world position
  Vec3 color{1.0f};                 ///< linear rgb in [0, 1]
  double intensity = 1.0;           ///< directional: irradiance scale; point: at distance 1

  /// Unit vector from world point `p` towards the light, and the distance to it (world
  /// units; +inf for a directional light).
  void toLight(const DVec3& p, DVec3& l, double& distance) const {
    if (kind == Kind::Directional) {
      l = -direction;
      distance = std::numeric_limits<double>::infinity();
      return;
    }
    const DVec3 d = position - p;
    distance = glm::length(d);
    l = distance > 0.0 ? d / distance : DVec3(0.0, 0.0, 1.0);
  }

  /// Incident radiance (rgb) at `distance` from the light: colour x intensity, with the
  /// inverse-square fall-off for point lights.
  DVec3 radiance(double distance) const {
    const DVec3 c = DVec3(color) * intensity;
    if (kind == Kind::Directional) return c;
    return c / std::max(distance * distance, 1e-12);
  }
};

/// One light as seen from a shading point: direction to it and the radiance that arrives
/// (already attenuated by shadows).
struct LightSample {
  DVec3 toLight{0.0};   ///< unit, world
  DVec3 radiance{0.0};  ///< rgb
};

}  // namespace mfrt::core
