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

 private:
  Desc m_desc;
  DVec3 m_forward, m_right, m_upOrtho;  // orthonormal camera frame
  double m_halfHeight = 1.0;  // perspective: tan(fov/2); ortho: half frame height
  double m_halfWidth = 1.0;
};

}  // namespace mfrt::core
