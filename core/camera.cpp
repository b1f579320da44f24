// Camera frame construction and ray generation; see camera.h.
#include "core/camera.h"

#include <cmath>
#include <string>

#include "core/errors.h"

namespace mfrt::core {

Camera::Camera(const Desc& desc) : m_desc(desc) {
  if (desc.width <= 0 || desc.height <= 0)
    throw SceneError("camera resolution must be positive, got " + std::to_string(desc.width) +
                     "x" + std::to_string(desc.height));
  const DVec3 view = desc.lookAt - desc.position;
  if (!(glm::length(view) > 0.0)) throw SceneError("camera position equals lookAt");
  m_forward = glm::normalize(view);
  const DVec3 right = glm::cross(m_forward, desc.up);
  if (!(glm::length(right) > 1e-12 * glm::length(desc.up)))
    throw SceneError("camera up vector is zero or parallel to the view direction");
  m_right = glm::normalize(right);
  m_upOrtho = glm::cross(m_right, m_forward);
  const double aspect = double(desc.width) / double(desc.height);
  if (desc.projection == Projection::Perspective) {
    if (!(desc.verticalFovDegrees > 0.0 && desc.verticalFovDegrees < 180.0))
      throw SceneError("camera fov must be in (0, 180) degrees");
    m_halfHeight = std::tan(glm::radians(desc.verticalFovDegrees) * 0.5);
    m_halfWidth = m_halfHeight * aspect;
  } else {
    if (!(desc.frameWidth > 0.0)) throw SceneError("camera frameWidth must be positive");
    m_halfWidth = desc.frameWidth * 0.5;
    m_halfHeight = m_halfWidth / aspect;
  }
}

Ray Camera::generateRay(double x, double y) const {
  // Normalised device coordinates in [-1, 1], y up.
  const double u = 2.0 * x / m_desc.width - 1.0;
  const double v = 1.0 - 2.0 * y / m_desc.height;
  Ray ray;
  if (m_desc.projection == Projection::Perspective) {
    ray.origin = m_desc.position;
    ray.direction = glm::normalize(m_forward + u * m_halfWidth * m_right +
                                   v * m_halfHeight * m_upOrtho);
  } else {
    ray.origin = m_desc.position + u * m_halfWidth * m_right + v * m_halfHeight * m_upOrtho;
    ray.direction = m_forward;
  }
  return ray;
}

Camera Camera::withResolution(int width, int height) const {
  Desc d = m_desc;
  d.width = width;
  d.height = height;
  return Camera(d);
}

}  // namespace mfrt::core
