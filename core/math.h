// GLM aliases shared by every module, so module headers speak one vocabulary of
// vector types. Single precision for positions and colours stored per pixel; the
// compositor accumulates in double (see front_to_back.h) because T can underflow float.
#pragma once

#include <glm/glm.hpp>

namespace mfrt {

using Vec2 = glm::vec2;
using Vec3 = glm::vec3;
using Vec4 = glm::vec4;
using DVec3 = glm::dvec3;
using DVec4 = glm::dvec4;
using IVec2 = glm::ivec2;
using IVec3 = glm::ivec3;
using Mat3 = glm::mat3;
using Mat4 = glm::mat4;
using DMat4 = glm::dmat4;

/// Axis-aligned box, inclusive bounds (world or index space, as the owner says).
struct Box3 {
  DVec3 lower{0.0};
  DVec3 upper{-1.0};  // default box is empty
  constexpr bool empty() const {
    return upper.x < lower.x || upper.y < lower.y || upper.z < lower.z;
  }
};

}  // namespace mfrt
