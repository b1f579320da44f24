// Pinhole perspective and orthographic cameras. Rays get unit directions so that the
// ray parameter is a world length (steps, opacity units and clip distances share it).
// Pixel (0,0) is the top-left corner of the image; y grows downwards.
#pragma once

#include "core/math.h"
#include "core/ray.h"

namespace mfrt::core {

enum class Projection { Perspective, Orthographic };

/// Immutable after construction; generateRay is const and thread-safe.
class Camera {
 public:
  struct Desc {
    Projection projection = Projection::Perspective;
    DVec3 position{0.0, 0.0, 5.0};
    DVec3 lookAt{0.0};
    DVec3 up{0.0, 1.0, 0.0};
    double verticalFovDegrees = 40.0;  ///< perspective: full vertical angle
    double frameWidth = 2.0;           ///< orthographic: width of the view in world units
    int width = 640;                   ///< pixels
    int height = 480;                  ///< pixels
  };

  /// Throws SceneError when position == lookAt, up is parallel to the view, or sizes invalid.
  explicit Camera(const Desc& desc);
  Camera() : Camera(Desc{}) {}

  /// Ray through image point (x, y) in pixels (continuous; pixel centres at +0.5).
  Ray generateRay(double x, double y) const;

  const Desc& desc() const { return m_desc; }
  int width() const { return m_desc.width; }
  int height() const { return m_desc.height; }
  /// Copy with a different resolution (keeps the vertical field of view / frame width).
  Camera withResolution(int width, int height) const;

  /// Camera space from world space as pbrt-v4 defines it (its cameraFromWorld, written to EXR
  /// as worldToCamera): the eye at the origin, x right, y up, z forward (left-handed);
  /// p_camera = M p_world for column vectors (glm's m[column][row]).
  DMat4 worldToCamera() const;
  /// Normalised device coordinates from world space, OpenEXR's worldToNDC: after the
  /// homogeneous divide x and y run over [0, 1] across the image, (0, 0) its top-left corner,
  /// (1, 1) its bottom-right, y down; z is pbrt's perspective depth (near 0.01, far 1000,
  /// 0 at near, 1 at far) or, orthographic, the camera-space z.
  DMat4 worldToNdc() const;

 private:
  Desc m_desc;
  DVec3 m_forward, m_right, m_upOrtho;  // orthonormal camera frame
  double m_halfHeight = 1.0;  // perspective: tan(fov/2); ortho: half frame height
  double m_halfWidth = 1.0;
};

}  // namespace mfrt::core
