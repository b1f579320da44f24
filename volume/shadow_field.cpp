// Shadow-field sweep; see shadow_field.h.
#include "volume/shadow_field.h"

#include <openvdb/tools/Morphology.h>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "core/errors.h"
#include "core/parallel.h"
#include "volume/volume.h"
#include "volume/volume_classifier.h"
#include "volume/volume_integrator.h"
#include "volume/volume_impl.h"

namespace mfrt::volume {
namespace {

/// Dense voxels beyond which the sweep refuses (8 bytes each: 2 GiB).
constexpr std::size_t kMaxSweptVoxels = std::size_t{1} << 28;

/// Active index box of the fields `classifier` reads, widened by one voxel (their
/// interpolation support); empty when they hold no active voxel.
openvdb::CoordBBox sourceBox(const Volume& volume, const VolumeClassifier& classifier) {
  openvdb::CoordBBox box;
  for (std::size_t s = 0; s < CascadedDecoder::kSlotCount; ++s) {
    const int f = classifier.slotField(s);
    if (f == VolumeClassifier::kNoField) continue;
    const FieldStorage& fs = volume.impl().fields[std::size_t(f)];
    const openvdb::CoordBBox b = fs.floatGrid ? fs.floatGrid->evalActiveVoxelBoundingBox()
                                              : fs.intGrid->evalActiveVoxelBoundingBox();
    if (!b.empty()) box.expand(b);
  }
  if (!box.empty()) box.expand(1);
  return box;
}

/// The topology the stored field keeps: the source fields' active voxels, one voxel wider.
openvdb::FloatGrid::Ptr shadowTopology(const Volume& volume, const VolumeClassifier& classifier) {
  openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(0.0f);
  grid->setTransform(volume.impl().transform->copy());
  for (std::size_t s = 0; s < CascadedDecoder::kSlotCount; ++s) {
    const int f = classifier.slotField(s);
    if (f == VolumeClassifier::kNoField) continue;
    const FieldStorage& fs = volume.impl().fields[std::size_t(f)];
    if (fs.floatGrid) grid->tree().topologyUnion(fs.floatGrid->tree());
    else grid->tree().topologyUnion(fs.intGrid->tree());
  }
  openvdb::tools::dilateActiveValues(grid->tree(), 1, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                     openvdb::tools::EXPAND_TILES);
  grid->tree().voxelizeActiveTiles();
  return grid;
}


/// The grid of the shadow field named `fieldName` over `volume` (see withShadowField), and in
/// `source` its description.
openvdb::FloatGrid::Ptr shadowGrid(const Volume& volume, const std::string& fieldName,
                                   const VolumeClassifier& opacitySource,
                                   const ShadowFieldSettings& settings, ShadowFieldStats* stats,
                                   std::string& sourceText) {
  const openvdb::math::Transform& xform = *volume.impl().transform;
  const std::string name = "shadow field '" + fieldName + "'";
  // The sweep runs on the reference lattice over the union of the source fields' trees.
  for (std::size_t s = 0; s < CascadedDecoder::kSlotCount; ++s) {
    const int f = opacitySource.slotField(s);
    if (f != VolumeClassifier::kNoField && !volume.impl().fields[std::size_t(f)].onReferenceLattice)
      throw UnsupportedError(name + ": field '" + volume.field(std::size_t(f)).name +
                             "' lies on another lattice (index-to-world transform) than field '" +
                             volume.field(0).name + "'; shadow fields need their source fields on one lattice");
  }
  // The light's direction in index space; its major axis a is the sweep axis, and one
  // sweep step moves one slice along a: index offset `step` (step[a] = +-1), world length
  // `segment` (the direction is unit in world space).
  const DVec3 d = settings.lightDirection;
  if (!(glm::length(d) > 0.0) || !std::isfinite(glm::length(d)))
    throw SceneError(name + ": the light direction must be a finite non-zero vector");
  const openvdb::Vec3d o = xform.worldToIndex(openvdb::Vec3d(0.0));
  const DVec3 unit = glm::normalize(d);
  const openvdb::Vec3d di = xform.worldToIndex(openvdb::Vec3d(unit.x, unit.y, unit.z)) - o;
  int a = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(di[k]) > std::abs(di[a])) a = k;
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  const double major = std::abs(di[a]);
  const openvdb::Vec3d step = di / major;
  const double segment = 1.0 / major;

  const openvdb::CoordBBox box = sourceBox(volume, opacitySource);
  openvdb::FloatGrid::Ptr grid = shadowTopology(volume, opacitySource);
  std::size_t n[3] = {0, 0, 0};
  std::size_t total = 0;
  if (!box.empty()) {
    for (int k = 0; k < 3; ++k) n[k] = std::size_t(box.dim()[k]);
    if (double(n[0]) * double(n[1]) * double(n[2]) > double(kMaxSweptVoxels))
      throw SceneError(name + ": the volume's box of " + std::to_string(n[0]) + "x" +
                       std::to_string(n[1]) + "x" + std::to_string(n[2]) +
                       " voxels is too large for a shadow field (limit 2^28 voxels)");
    total = n[0] * n[1] * n[2];
  }
  const auto at = [&](std::size_t x, std::size_t y, std::size_t z) {
    return (z * n[1] + y) * n[0] + x;
  };

  // Extinction at every voxel centre of the box, through the decoder (per-thread integrators).
  std::vector<float> kappa(total, 0.0f), transparency(total, 1.0f);
  if (total > 0) {
    core::parallelForTiles(int(n[0]), int(n[1] * n[2]), 16, settings.threads,
                           [&](const core::TileRect& t) {
      VolumeIntegrator integrator(volume, opacitySource, settings.model);
      for (int yz = t.y0; yz < t.y1; ++yz)
        for (int x = t.x0; x < t.x1; ++x) {
          const std::size_t y = std::size_t(yz) % n[1], z = std::size_t(yz) / n[1];
          const openvdb::Vec3d w = xform.indexToWorld(openvdb::Vec3d(
              box.min().x() + double(x), box.min().y() + double(y), box.min().z() + double(z)));
          const double k = integrator.sampleAt(DVec3(w.x(), w.y(), w.z())).extinction;
          kappa[at(std::size_t(x), y, z)] = k >= 0.0 ? float(std::min(k, 3.0e38)) : 0.0f;
        }
    });

    // The sweep, slice by slice from the light's side: T = T_up exp(-(k_up + k) L / 2), with
    // T_up and k_up bilinear at the point one step upstream in the previous slice; outside
    // the box the volume is empty and unshadowed (T = 1, k = 0).
    std::size_t coord[3];
    const auto index = [&](std::size_t ia, std::size_t ib, std::size_t ic) {
      coord[a] = ia;
      coord[b] = ib;
      coord[c] = ic;
      return at(coord[0], coord[1], coord[2]);
    };
    const bool forward = step[a] > 0.0;
    // The first slice sees the light through half a segment of its own extinction.
    const std::size_t first = forward ? 0 : n[a] - 1;
    for (std::size_t ic = 0; ic < n[c]; ++ic)
      for (std::size_t ib = 0; ib < n[b]; ++ib) {
        const std::size_t here = index(first, ib, ic);
        transparency[here] = float(std::exp(-0.5 * kappa[here] * segment));
      }
    for (std::size_t s = 1; s < n[a]; ++s) {
      const std::size_t ia = forward ? s : n[a] - 1 - s;
      const std::size_t up = forward ? ia - 1 : ia + 1;
      for (std::size_t ic = 0; ic < n[c]; ++ic)
        for (std::size_t ib = 0; ib < n[b]; ++ib) {
          const double pb = double(ib) - step[b], pc = double(ic) - step[c];
          const double fb = std::floor(pb), fc = std::floor(pc);
          const double wb = pb - fb, wc = pc - fc;
          double tUp = 0.0, kUp = 0.0;
          for (int corner = 0; corner < 4; ++corner) {
            const double jb = fb + (corner & 1), jc = fc + (corner >> 1);
            const double w = ((corner & 1) ? wb : 1.0 - wb) * ((corner >> 1) ? wc : 1.0 - wc);
            if (jb < 0.0 || jc < 0.0 || jb >= double(n[b]) || jc >= double(n[c])) {
              tUp += w;  // outside: T = 1, k = 0
              continue;
            }
            const std::size_t u = index(up, std::size_t(jb), std::size_t(jc));
            tUp += w * transparency[u];
            kUp += w * kappa[u];
          }
          const std::size_t here = index(ia, ib, ic);
          transparency[here] = float(tUp * std::exp(-0.5 * (kUp + kappa[here]) * segment));
        }
    }
  }

  // s = 1 - T on the stored topology (leaves are disjoint: safe in parallel).
  openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid->tree());
  leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, std::size_t) {
    for (auto it = leaf.beginValueOn(); it; ++it) {
      const openvdb::Coord p = it.getCoord() - box.min();
      float s = 0.0f;
      if (total > 0 && p.x() >= 0 && p.y() >= 0 && p.z() >= 0 && std::size_t(p.x()) < n[0] &&
          std::size_t(p.y()) < n[1] && std::size_t(p.z()) < n[2])
        s = std::clamp(
            1.0f - transparency[at(std::size_t(p.x()), std::size_t(p.y()), std::size_t(p.z()))],
            0.0f, 1.0f);
      it.setValue(s);
    }
  });
  if (stats) {
    stats->sweptVoxels = total;
    stats->storedVoxels = std::size_t(grid->activeVoxelCount());
  }
  std::ostringstream source;
  source << "shadow:(" << unit.x << ", " << unit.y << ", " << unit.z << ")";
  sourceText = source.str();
  return grid;
}

}  // namespace

std::shared_ptr<const Volume> withShadowField(const Volume& volume, std::size_t field,
                                              const VolumeClassifier& opacitySource,
                                              const ShadowFieldSettings& settings,
                                              ShadowFieldStats* stats) {
  std::string source;
  openvdb::FloatGrid::Ptr grid =
      shadowGrid(volume, volume.field(field).name, opacitySource, settings, stats, source);
  return VolumeBuilderAccess::withFloatField(volume, field, grid, source);
}

std::shared_ptr<const Volume> withShadowFields(const Volume& base, const std::vector<ShadowFieldSpec>& specs,
                                               const VolumeClassifier& opacitySource,
                                               std::size_t* failed) {
  if (specs.empty()) throw SceneError("withShadowFields: no shadow field to add");
  // Every grid from `base` first (the opacity source reads base's fields), then inserted.
  std::vector<openvdb::FloatGrid::Ptr> grids;
  std::vector<std::string> sources(specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (failed) *failed = i;
    if (i > 0 && !(specs[i].index > specs[i - 1].index))
      throw SceneError("shadow field '" + specs[i].name + "': field indices must ascend");
    grids.push_back(shadowGrid(base, specs[i].name, opacitySource, specs[i].settings, nullptr, sources[i]));
  }
  std::shared_ptr<const Volume> volume;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (failed) *failed = i;
    volume = VolumeBuilderAccess::withInsertedFloatField(volume ? *volume : base, specs[i].index,
                                                         specs[i].name, grids[i], sources[i]);
  }
  return volume;
}

}  // namespace mfrt::volume
