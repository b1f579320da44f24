// Derived quantities of the scene model; see scene.h.
#include "scenes/scene.h"

#include "volume/volume.h"

namespace mfrt::scenes {

double Scene::worldStep() const {
  return integrator.stepVoxels * (volume ? volume->fields->voxelSize() : 1.0);
}

double Scene::worldOpacityUnit() const {
  if (integrator.opacityUnit) return *integrator.opacityUnit;
  return volume ? volume->fields->voxelSize() : 1.0;
}

}  // namespace mfrt::scenes
