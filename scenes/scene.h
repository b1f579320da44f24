// The scene model: everything a frame needs, already loaded and validated (volumes
// read, meshes imported and checked), so the renderer never fails on bad input. Built
// by the scene-file loader (scene_loader.h) or directly in code by an embedding program.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/film.h"
#include "core/math.h"
#include "core/triangle_mesh.h"
#include "volume/volume_integrator.h"

namespace mfrt::volume {
struct BlockRanges;
class Volume;
class VolumeClassifier;
}  // namespace mfrt::volume

namespace mfrt::scenes {

/// A multi-field volume and how it is classified (docs/scene-format.md, "Multi-field
/// volumes and the decoder"). The single-field shorthand is a one-field volume whose
/// decoder has only L0 (the transfer function), interpolated then classified.
struct VolumeDesc {
  std::shared_ptr<const volume::Volume> fields;  ///< named fields, one shared transform
  std::shared_ptr<const volume::VolumeClassifier> classifier;  ///< eq. (1) decoder + order
  std::string source;  ///< file path(s) or "procedural:<kind>", for metadata and messages
  /// Per-field value ranges of 8^3 blocks, computed once at load for empty-space skipping;
  /// empty = the renderer computes them (volumes built in code).
  std::shared_ptr<const volume::BlockRanges> blockRanges;
};

/// A triangle mesh with a constant colour; shading is a headlight Lambert term.
struct MeshInstance {
  core::TriangleMesh mesh;  ///< world space, validated
  Vec3 color{0.8f};
  std::string source;
};

/// How rays find the parts of the volume worth integrating (ray setup through Embree).
enum class EmptySpaceSkipping {
  Decoder,  ///< boxes of 8^3 blocks whose decoded opacity bound is > 0 (default)
  Bounds,   ///< the volume's bounding box only
  Off,      ///< march from the ray origin to the far side of the bounding box
};

/// Integrator settings (see docs/scene-format.md, "integrator").
struct IntegratorSettings {
  double stepVoxels = 0.5;  ///< base step, in voxels of the volume
  std::optional<double> opacityUnit;  ///< world units; default one voxel of the volume
  volume::OpticalModel::Kind opacityModel = volume::OpticalModel::Kind::Opacity;
  double extinctionScale = 1.0;  ///< per world unit, for the extinction model
  double transparencyThreshold = 0.1;  ///< epsilon of section 5, for adaptive subdivision
  int maxSubdivisionDepth = 0;         ///< 0 = fixed step
  long long maxSamplesPerRay = 1 << 20;
  double terminationTransparency = 1e-4;  ///< early ray termination cut-off; 0 disables
  EmptySpaceSkipping emptySpaceSkipping = EmptySpaceSkipping::Decoder;
};

/// Where and what to write.
struct OutputSettings {
  std::string path = "mfrt.png";  ///< .png or .exr; resolved against the scene folder
  core::AovSet aovs;
};

/// A complete, validated scene.
struct Scene {
  core::Camera camera;
  std::optional<VolumeDesc> volume;
  std::vector<MeshInstance> meshes;
  Vec3 background{0.0f};
  IntegratorSettings integrator;
  OutputSettings output;
  std::string sourcePath;  ///< the scene file, empty when built in code

  /// World step along rays, from integrator.stepVoxels and the volume's voxel size.
  double worldStep() const;
  /// Opacity unit in world units (integrator.opacityUnit or one voxel).
  double worldOpacityUnit() const;
};

}  // namespace mfrt::scenes
