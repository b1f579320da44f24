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

DMat4 Camera::worldToCamera() const {
  // Rows right, up, forward with the eye's translation; glm stores columns, m[c][r].
  DMat4 m(1.0);
  const DVec3 rows[3] = {m_right, m_upOrtho, m_forward};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m[c][r] = rows[r][c];
    m[3][r] = -glm::dot(rows[r], m_desc.position);
  }
  return m;
}

DMat4 Camera::worldToNdc() const {
  // From camera space (x right, y up, z forward): the image plane spans x in
  // [-halfWidth, halfWidth] z (perspective) or [-halfWidth, halfWidth] (orthographic), so
  // ndc_x = 1/2 + x / (2 halfWidth w), ndc_y = 1/2 - y / (2 halfHeight w), with w = z or 1.
  DMat4 p(0.0);  // p[c][r]
  const double sx = 0.5 / m_halfWidth, sy = -0.5 / m_halfHeight;
  p[0][0] = sx;
  p[1][1] = sy;
  if (m_desc.projection == Projection::Perspective) {
    // pbrt's Perspective(): z' = f (z - n) / (z (f - n)), here with n = 0.01, f = 1000.
    constexpr double n = 1e-2, f = 1000.0;
    p[2][0] = 0.5;  // + w/2 after the divide
    p[2][1] = 0.5;
    p[2][2] = f / (f - n);
    p[3][2] = -f * n / (f - n);
    p[2][3] = 1.0;  // w = z
  } else {
    p[3][0] = 0.5;
    p[3][1] = 0.5;
    p[2][2] = 1.0;
    p[3][3] = 1.0;
  }
  return p * worldToCamera();
}

Camera Camera::withResolution(int width, int height) const {
  Desc d = m_desc;
  d.width = width;
  d.height = height;
  return Camera(d);
}

}  // namespace mfrt::core
