// Procedural fields built into a sparse OpenVDB grid at load time, so the default scene,
// the sample scenes and the tests need no downloaded data. Each kind is analytic, so tests
// can compare renders against closed-form integrals. Label (spheres) and packed kinds build
// integer grids, so masked sub-fields and label tables run on real integer voxels.
#pragma once

#include <cstdint>
#include <memory>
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

/// One labelled sphere of a `Spheres` field.
struct LabelSphere {
  DVec3 center{0.0};      ///< world units
  double radius = 1.0;    ///< world units
  std::int64_t label = 1; ///< integer value of voxels inside (later spheres win)
};

struct ProceduralDesc;

/// One part of a `Pack` field: `field` quantised to `bits` bits over [lo, hi] and stored at
/// bit `shift` of the integer voxel: ((round((clamp(f, lo, hi) - lo) / (hi - lo) (2^bits - 1))) << shift.
struct PackPart {
  std::shared_ptr<const ProceduralDesc> field;
  int shift = 0;     ///< bit position, >= 0
  int bits = 8;      ///< width, [1, 32]; shift + bits <= 53 (exact through double)
  double lo = 0.0;   ///< field value mapped to code 0
  double hi = 1.0;   ///< field value mapped to code 2^bits - 1
};

/// What to build; `kind` selects the field, the other members parameterise it.
struct ProceduralDesc {
  enum class Kind { Blobs, Box, MarschnerLobb, Spheres, Ramp, Pack } kind = Kind::Blobs;
  std::string name = "density";
  double voxelSize = 0.05;  ///< world units per voxel edge
  /// Blobs: sum of Gaussians, active where the value exceeds `cutoff`.
  std::vector<Blob> blobs;
  double cutoff = 1e-3;
  /// Box: constant `value` on the world box [lower, upper] (voxel centres inside), else 0.
  /// MarschnerLobb: the classic test signal on [lower, upper] mapped to [-1, 1]^3.
  /// Ramp: on [lower, upper], value = clamp(dot(x - origin, direction) / length, 0, 1).
  DVec3 lower{-1.0}, upper{1.0};
  double value = 1.0;
  /// Ramp: origin (world), direction (normalised at load), length (world units, > 0).
  DVec3 origin{0.0}, direction{1.0, 0.0, 0.0};
  double length = 1.0;
  /// Spheres: integer label field, 0 (inactive) outside every sphere.
  std::vector<LabelSphere> spheres;
  /// Pack: integer voxel assembled from quantised parts (e.g. rgba8 in one int32).
  std::vector<PackPart> parts;

  /// True for kinds that build integer grids (Spheres, Pack).
  bool integer() const { return kind == Kind::Spheres || kind == Kind::Pack; }
  /// The kind's scene-file name ("blobs", "box", ...).
  const char* kindName() const;
};

}  // namespace mfrt::volume
