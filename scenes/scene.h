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
#include "core/image_writer.h"
#include "core/light.h"
#include "core/ray_marcher.h"
#include "core/math.h"
#include "core/triangle_mesh.h"
#include "volume/optical_model.h"
#include "volume/emission.h"
#include "volume/shading.h"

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
  /// Normal-weighted modulation (eq. 14-15) under the scene's lights; empty = unlit (the
  /// unlit kernel: no gradient is computed).
  std::optional<volume::NwmSettings> lighting;
  /// Blackbody emission from a temperature field (volume/emission.h); empty = none (the
  /// kernels without emission code).
  std::optional<volume::BlackbodyEmission> emission;
};

/// Surface material (docs/scene-format.md, "meshes[].material"). Without scene lights a
/// surface keeps the headlight Lambert term (15 % ambient) of earlier versions.
struct Material {
  double opacity = 1.0;    ///< < 1: composited in depth order, the ray continues behind it
  double ambient = 0.15;   ///< share of `color` shown without light
  double diffuse = 1.0;    ///< Lambert weight under scene lights
  double specular = 0.0;   ///< Blinn-Phong weight under scene lights
  Vec3 specularColor{1.0f};
  double shininess = 32.0;  ///< Blinn-Phong exponent
  bool twoSided = true;     ///< shade the back face with the flipped normal
};

/// A triangle mesh with its material.
struct MeshInstance {
  core::TriangleMesh mesh;  ///< world space, validated
  Vec3 color{0.8f};         ///< diffuse albedo, rgb in [0, 1]
  Material material;
  std::string source;
};

/// A clip plane: the volume is kept where dot(x - point, normal) >= 0 and removed on the
/// other side (VTK's convention); surfaces are not clipped.
struct ClipPlane {
  DVec3 point{0.0};           ///< world
  DVec3 normal{0.0, 0.0, 1.0};  ///< world, unit, points into the kept half-space
};

/// A closed clip mesh: the volume is kept inside it (`keepInside`) or outside it. Inside is
/// decided by the parity of crossings along each ray, so the mesh must be closed.
struct ClipMesh {
  core::TriangleMesh mesh;  ///< world space, validated
  bool keepInside = false;
  std::string source;
};

/// How lights are shadowed (docs/scene-format.md, "shadows").
struct ShadowSettings {
  enum class Method {
    None,   ///< unshadowed lights
    Rays,   ///< a shadow ray per light per shaded point: surfaces (Embree) and volume (march)
    Field,  ///< the volume part from a shadow field per light precomputed at build time
  } method = Method::None;
  double stepVoxels = 2.0;  ///< shadow-ray march step, voxels of the volume
  int fieldResolution = 64; ///< shadow field: grid points along the longest box edge
  /// How shadow rays find the occupied volume (scenes/shadow_skipping.h).
  enum class Skipping {
    Auto,    ///< the boxes where the query is expected to save more samples than it costs
    Boxes,   ///< the primary rays' occupied boxes (integrator.emptySpaceSkipping)
    Bounds,  ///< the one box around them: no query, empty samples marched
  } skipping = Skipping::Auto;
};

/// How rays find the parts of the volume worth integrating (ray setup through Embree).
enum class EmptySpaceSkipping {
  Decoder,  ///< boxes of 8^3 blocks whose decoded opacity bound is > 0 (default)
  Bounds,   ///< the volume's bounding box only
  Off,      ///< march from the ray origin to the far side of the bounding box
};

/// Which voxel layout the fast sampling path reads (the values are the same).
enum class VoxelAccess {
  Bricks,   ///< dense 9^3 bricks built at load (default; eight loads, no tree descent)
  NanoVdb,  ///< NanoVDB copies built at load (pointer-free read-only tree)
  OpenVdb,  ///< OpenVDB's own accessors (for comparison)
};

/// Which sampling kernel the volume uses (volume/kernel_features.h).
enum class KernelChoice {
  Specialised,  ///< compiled for exactly the scene's effects (default)
  AllEffects,   ///< every effect compiled in, switched at run time (measures unused effects)
};

/// Integrator settings (see docs/scene-format.md, "integrator").
struct IntegratorSettings {
  double stepVoxels = 0.5;  ///< base step, in voxels of the volume
  std::optional<double> opacityUnit;  ///< world units; default one voxel of the volume
  volume::OpticalModel::Kind opacityModel = volume::OpticalModel::Kind::Opacity;
  double extinctionScale = 1.0;  ///< per world unit, for the extinction model
  double transparencyThreshold = 0.1;  ///< epsilon of section 5, for adaptive subdivision
  int maxSubdivisionDepth = 0;         ///< 0 = fixed step
  /// "adaptive": which rule halves spans (core/ray_marcher.h); the paper's by default.
  core::AdaptiveRule adaptiveRule = core::AdaptiveRule::TransparencyDifference;
  double errorTolerance = 1e-3;  ///< "errorTolerance": estimated error per ray (ErrorEstimate)
  /// "featureVoxels": ErrorEstimate, unlit: spans longer than this whose samples stay below
  /// half their block's extinction bound are halved (thin features); 0 disables.
  double featureVoxels = 2.0;
  long long maxSamplesPerRay = 1 << 20;
  double terminationTransparency = 1e-4;  ///< early ray termination cut-off; 0 disables
  bool riemann = false;  ///< quadrature "riemann": constant samples over whole steps (vdb_render's)
  EmptySpaceSkipping emptySpaceSkipping = EmptySpaceSkipping::Decoder;
  VoxelAccess voxelAccess = VoxelAccess::Bricks;
  KernelChoice kernel = KernelChoice::Specialised;
  /// "simd": unlit fixed-step single-field intervals take the packet kernel (SIMD, float;
  /// volume/packet_march.h); false: the scalar double-precision kernel everywhere.
  bool simd = true;
};

/// Image-plane filter (section 6): explicit N x N supersampling with a box, tent or Gaussian
/// kernel (optionally only where neighbouring pixels differ), or the single-ray tensor filter
/// of eq. (29) (any camera; docs/tensor_filter.md).
struct FilterSettings {
  enum class Type { Box, Tent, Gaussian, Tensor } type = Type::Box;
  int samples = 1;        ///< N: N x N explicit rays (tensor: rays of a fallback pixel)
  double sigma = 0.5;     ///< Gaussian / tensor standard deviation, pixels
  double radius = 0.0;    ///< explicit support half-width, pixels; 0 = per type default
  /// Tensor: |ln(T(N)/T(r))| above which (at any depth) the second-order expansion is not
  /// trusted and the pixel is traced explicitly; smaller values make it adaptive.
  double maxCorrection = 1.0;
  /// Explicit kernels: adaptive image-plane sampling by the neighbour rule (the threshold
  /// rule of section 5 across the image plane). Each pixel's centre ray is traced; a pixel
  /// whose centre differs from a 4-neighbour's by at least this (max of |dT| and the
  /// premultiplied |dR|, |dG|, |dB|) is traced with the N x N kernel, the others keep the
  /// centre ray. Unset: every pixel takes the N x N kernel.
  std::optional<double> neighbourThreshold;

  /// The filter of a scene file without a `filter` key (docs/scene-format.md): anti-aliased
  /// edges by the neighbour rule, box kernel, 3 x 3 rays where a pixel's centre ray differs
  /// from a 4-neighbour's by at least 0.05, one ray elsewhere. FilterSettings{} (scenes built
  /// in code, or a `filter` object) is one centre ray per pixel.
  static FilterSettings sceneFileDefault() {
    FilterSettings f;
    f.samples = kSceneFileDefaultSamples;
    f.neighbourThreshold = kSceneFileDefaultNeighbourThreshold;
    return f;
  }
  static constexpr int kSceneFileDefaultSamples = 3;
  static constexpr double kSceneFileDefaultNeighbourThreshold = 0.05;
};

/// Where and what to write.
struct OutputSettings {
  std::string path = "mfrt.png";  ///< format by extension (core/image_writer.h); resolved against the scene folder
  core::AovSet aovs;
  /// .png/.tga: straight alpha (true) or composited over the background without alpha (false).
  bool alpha = true;
  core::DisplayAlpha displayAlpha() const {
    return alpha ? core::DisplayAlpha::Straight : core::DisplayAlpha::OverBackground;
  }
};

/// A complete, validated scene.
struct Scene {
  core::Camera camera;
  std::optional<VolumeDesc> volume;
  std::vector<MeshInstance> meshes;
  std::vector<core::Light> lights;  ///< at most core::kMaxLights
  ShadowSettings shadows;
  std::vector<ClipPlane> clipPlanes;
  std::vector<ClipMesh> clipMeshes;
  Vec3 background{0.0f};
  IntegratorSettings integrator;
  FilterSettings filter;
  OutputSettings output;
  std::string sourcePath;  ///< the scene file, empty when built in code

  /// World step along rays, from integrator.stepVoxels and the volume's voxel size.
  double worldStep() const;
  /// Opacity unit in world units (integrator.opacityUnit or one voxel).
  double worldOpacityUnit() const;
};

}  // namespace mfrt::scenes
