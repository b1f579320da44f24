// The paper's shadow field (section 2): "the opacity accumulated at the voxel position, when
// the volume is illuminated by the light sources", stored as one more field of the volume so
// the decoder can combine it, e.g. L1(s) = (1 - s, 1 - s, 1 - s, 1) with *sh = (x, x, x, x):
// c' = (1 - s) c. Computed once at load for a directional light by one sweep through the
// volume in slices across the light (Behrens & Ratering's slice-by-slice accumulation, the
// paper's ref. [12]): each voxel's transparency towards the light is the transparency at the
// point one slice upstream (bilinear in the previous slice) times the segment between them.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "core/math.h"
#include "volume/optical_model.h"

namespace mfrt::volume {

class Volume;
class VolumeClassifier;

struct ShadowFieldSettings {
  DVec3 lightDirection{0.0, -1.0, 0.0};  ///< unit direction the light travels, world
  OpticalModel model;                    ///< how the decoded opacity becomes extinction
  int threads = 0;                       ///< 0 = all cores
};

/// What the sweep did, for messages and tests.
struct ShadowFieldStats {
  std::size_t sweptVoxels = 0;   ///< voxels of the dense box swept across the light
  std::size_t storedVoxels = 0;  ///< active voxels of the stored field
};

/// `volume` with field `field` replaced by the shadow field s = 1 - T, T the transparency
/// from the light (outside the volume's box) to each voxel centre through the volume as
/// `opacitySource` classifies it (a classifier over `volume` whose decoder leaves out the
/// shadow field itself). Stored on the voxels the source fields occupy, widened by one voxel
/// for interpolation; 0 (unshadowed) elsewhere. The segment between slices is integrated
/// with the trapezoidal rule in extinction (exact for extinction linear along it, eq. 18).
/// Throws SceneError for a degenerate direction or a box beyond 2^31 voxels.
std::shared_ptr<const Volume> withShadowField(const Volume& volume, std::size_t field,
                                              const VolumeClassifier& opacitySource,
                                              const ShadowFieldSettings& settings,
                                              ShadowFieldStats* stats = nullptr);

/// One shadow field to add: its name, its position in the final volume and its light.
struct ShadowFieldSpec {
  std::string name;
  std::size_t index = 0;  ///< field index in the result (the specs' indices ascending)
  ShadowFieldSettings settings;
};

/// `base` with one new shadow field per spec, each computed once from `base` as
/// `opacitySource` (a classifier over `base` whose decoder reads no shadow field) classifies
/// it, exactly as withShadowField computes it, and inserted at its index: the scene loader's
/// construction in dependency order (source fields, decoder, lights, then the shadow fields).
/// Throws SceneError as withShadowField, or for a taken name or an index out of order, with
/// `*failed` (when given) the index of the spec it was computing.
std::shared_ptr<const Volume> withShadowFields(const Volume& base, const std::vector<ShadowFieldSpec>& specs,
                                               const VolumeClassifier& opacitySource,
                                               std::size_t* failed = nullptr);

}  // namespace mfrt::volume
