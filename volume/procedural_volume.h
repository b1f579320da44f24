// Procedural fields built into a sparse OpenVDB grid at load time, so the default scene
// and the tests need no downloaded data. Each kind is analytic, so tests can compare
// renders against closed-form integrals.
#pragma once

#include <string>
#include <vector>

#include "core/math.h"

namespace mfrt::volume {

/// One Gaussian blob: value = density * exp(-|x - center|^2 / radius^2).
struct Blob {
  DVec3 center{0.0};  ///< world units
  double radius = 1.0;   ///< world units
  double density = 1.0;  ///< field value at the centre
};

/// What to build; `kind` selects the field, the other members parameterise it.
struct ProceduralDesc {
  enum class Kind { Blobs, Box, MarschnerLobb } kind = Kind::Blobs;
  std::string name = "density";
  double voxelSize = 0.05;  ///< world units per voxel edge
  /// Blobs: sum of Gaussians, active where the value exceeds `cutoff`.
  std::vector<Blob> blobs;
  double cutoff = 1e-3;
  /// Box: constant `value` on the world box [lower, upper] (voxel centres inside), else 0.
  /// MarschnerLobb: the classic test signal on [lower, upper] mapped to [-1, 1]^3.
  DVec3 lower{-1.0}, upper{1.0};
  double value = 1.0;
};

}  // namespace mfrt::volume
