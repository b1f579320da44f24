// How the decoder's opacity becomes extinction: the one optical choice shared by the
// integrator, the decoder shadow field (shadow_field.h) and the scene model. Its own header so
// that those do not include the whole integrator to name it (one concept per header).
#pragma once

namespace mfrt::volume {

/// How the decoder's opacity becomes extinction (see docs/compositing.md).
struct OpticalModel {
  enum class Kind {
    Opacity,     ///< decoded alpha is the opacity of a slab `opacityUnit` thick
    Extinction,  ///< decoded alpha times `extinctionScale` is sigma per world unit
  } kind = Kind::Opacity;
  double opacityUnit = 1.0;      ///< world units (scene default: one voxel)
  double extinctionScale = 1.0;  ///< per world unit
};

}  // namespace mfrt::volume
