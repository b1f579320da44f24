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
#include "volume/volume_partition.h"

namespace mfrt::volume {
namespace {

/// Dense voxels beyond which the sweep refuses (8 bytes each: 2 GiB).
constexpr std::size_t kMaxSweptVoxels = std::size_t{1} << 28;

/// Active index box of the fields `classifier` reads, widened by one voxel (their
/// interpolation support); empty when they hold no active voxel. Under a volume partition
/// (data-parallel), the union over the processes of each one's active voxels inside its own
/// brick (a clipped grid also holds ghost voxels): the box one process finds (collective).
openvdb::CoordBBox sourceBox(const Volume& volume, const VolumeClassifier& classifier,
                             const VolumePartition* partition) {
  openvdb::CoordBBox box;
  for (std::size_t s = 0; s < CascadedDecoder::kSlotCount; ++s) {
    const int f = classifier.slotField(s);
    if (f == VolumeClassifier::kNoField) continue;
    const FieldStorage& fs = volume.impl().fields[std::size_t(f)];
    openvdb::CoordBBox b = fs.floatGrid ? fs.floatGrid->evalActiveVoxelBoundingBox()
                                        : fs.intGrid->evalActiveVoxelBoundingBox();
    if (partition && !b.empty()) {
      // The box of the active voxels in the brick is the box of the rank's active voxels cut
      // by the brick: an extreme voxel of the whole volume lies in some brick, so the union
      // over the ranks is the whole volume's box.
      b.intersect(openvdb::CoordBBox(openvdb::Coord(partition->lower.x, partition->lower.y, partition->lower.z),
                                     openvdb::Coord(partition->upper.x - 1, partition->upper.y - 1,
                                                    partition->upper.z - 1)));
    }
    if (!b.empty()) box.expand(b);
  }
  if (partition && partition->unionBox) {
    IVec3 lower(box.min().x(), box.min().y(), box.min().z()), upper(box.max().x(), box.max().y(), box.max().z());
    partition->unionBox(lower, upper);
    box = openvdb::CoordBBox(openvdb::Coord(lower.x, lower.y, lower.z), openvdb::Coord(upper.x, upper.y, upper.z));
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

  const std::shared_ptr<const VolumePartition> partition = volumePartition();
  const openvdb::CoordBBox box = sourceBox(volume, opacitySource, partition.get());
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
  // The parts of the box (coordinates from box.min()) this process computes and keeps: it
  // computes the voxels of its brick (`own`) and keeps the brick with the ghost layer (`kept`,
  // what its other fields hold); one process owns and keeps the whole box. [lo, hi) per axis.
  struct Range {
    std::size_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    std::size_t dim(int k) const { return hi[k] - lo[k]; }
    std::size_t size() const { return dim(0) * dim(1) * dim(2); }
    bool contains(const std::size_t* p) const {
      return p[0] >= lo[0] && p[0] < hi[0] && p[1] >= lo[1] && p[1] < hi[1] && p[2] >= lo[2] && p[2] < hi[2];
    }
    std::size_t at(const std::size_t* p) const {
      return ((p[2] - lo[2]) * dim(1) + (p[1] - lo[1])) * dim(0) + (p[0] - lo[0]);
    }
  };
  const auto rangeOf = [&](const IVec3& lower, const IVec3& upperInclusive) {
    Range r;
    for (int k = 0; k < 3; ++k) {
      const long long lo = std::max<long long>(0, (long long)lower[k] - box.min()[k]);
      const long long hi = std::min<long long>((long long)n[k], (long long)upperInclusive[k] - box.min()[k] + 1);
      r.lo[k] = std::size_t(std::min<long long>(lo, (long long)n[k]));
      r.hi[k] = std::size_t(std::max<long long>(hi, (long long)r.lo[k]));
    }
    return r;
  };
  Range own, kept;
  for (int k = 0; k < 3; ++k) own.hi[k] = kept.hi[k] = n[k];
  if (partition && total > 0) {
    own = rangeOf(partition->lower, partition->upper - IVec3(1));
    kept = rangeOf(partition->readLower(), partition->readUpper());
  }

  // Extinction at every voxel centre of the box the process owns, through the decoder
  // (per-thread integrators).
  std::vector<float> kappa(own.size(), 0.0f), transparency(kept.size(), 1.0f);
  if (total > 0) {
    if (own.size() > 0)
      core::parallelForTiles(int(own.dim(0)), int(own.dim(1) * own.dim(2)), 16, settings.threads,
                             [&](const core::TileRect& t) {
        VolumeIntegrator integrator(volume, opacitySource, settings.model);
        for (int yz = t.y0; yz < t.y1; ++yz)
          for (int x = t.x0; x < t.x1; ++x) {
            const std::size_t y = std::size_t(yz) % own.dim(1), z = std::size_t(yz) / own.dim(1);
            const std::size_t p[3] = {own.lo[0] + std::size_t(x), own.lo[1] + y, own.lo[2] + z};
            const openvdb::Vec3d w = xform.indexToWorld(openvdb::Vec3d(
                box.min().x() + double(p[0]), box.min().y() + double(p[1]), box.min().z() + double(p[2])));
            const double k = integrator.sampleAt(DVec3(w.x(), w.y(), w.z())).extinction;
            kappa[own.at(p)] = k >= 0.0 ? float(std::min(k, 3.0e38)) : 0.0f;
          }
      });

    // The sweep, slice by slice from the light's side: T = T_up exp(-(k_up + k) L / 2), with
    // T_up and k_up bilinear at the point one step upstream in the previous slice; outside
    // the box the volume is empty and unshadowed (T = 1, k = 0). Each slice is held whole
    // (b fastest); under a partition each process computes its own voxels of it, the others
    // 0, and the slice is summed over the processes (x + 0 = x: every process then holds the
    // one process's slice to the bit), so a process holds its part of the box and 4 slices.
    const std::size_t slice = n[b] * n[c];
    std::vector<float> kPrev(slice), kHere(slice), tPrev(slice), tHere(slice);
    std::size_t p[3];
    const auto point = [&](std::size_t ia, std::size_t ib, std::size_t ic) -> const std::size_t* {
      p[a] = ia;
      p[b] = ib;
      p[c] = ic;
      return p;
    };
    const auto sum = [&](std::vector<float>& v) {
      if (partition && partition->sumFloats) partition->sumFloats(v.data(), v.size());
    };
    const bool forward = step[a] > 0.0;
    for (std::size_t s = 0; s < n[a]; ++s) {
      const std::size_t ia = forward ? s : n[a] - 1 - s;
      // This slice's extinction, whole.
      std::fill(kHere.begin(), kHere.end(), 0.0f);
      for (std::size_t ic = 0; ic < n[c]; ++ic)
        for (std::size_t ib = 0; ib < n[b]; ++ib)
          if (const std::size_t* q = point(ia, ib, ic); own.contains(q)) kHere[ic * n[b] + ib] = kappa[own.at(q)];
      sum(kHere);
      for (std::size_t ic = 0; ic < n[c]; ++ic)
        for (std::size_t ib = 0; ib < n[b]; ++ib) {
          const std::size_t here = ic * n[b] + ib;
          if (!own.contains(point(ia, ib, ic))) {
            tHere[here] = 0.0f;
            continue;
          }
          if (s == 0) {  // the first slice sees the light through half a segment of its own extinction
            tHere[here] = float(std::exp(-0.5 * kHere[here] * segment));
            continue;
          }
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
            const std::size_t u = std::size_t(jc) * n[b] + std::size_t(jb);
            tUp += w * tPrev[u];
            kUp += w * kPrev[u];
          }
          tHere[here] = float(tUp * std::exp(-0.5 * (kUp + kHere[here]) * segment));
        }
      sum(tHere);
      for (std::size_t ic = 0; ic < n[c]; ++ic)
        for (std::size_t ib = 0; ib < n[b]; ++ib)
          if (const std::size_t* q = point(ia, ib, ic); kept.contains(q))
            transparency[kept.at(q)] = tHere[ic * n[b] + ib];
      std::swap(kPrev, kHere);
      std::swap(tPrev, tHere);
    }
  }

  // s = 1 - T on the stored topology (leaves are disjoint: safe in parallel).
  openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid->tree());
  leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, std::size_t) {
    for (auto it = leaf.beginValueOn(); it; ++it) {
      const openvdb::Coord d = it.getCoord() - box.min();
      float s = 0.0f;
      if (total > 0 && d.x() >= 0 && d.y() >= 0 && d.z() >= 0) {
        // Beyond the kept box (a partitioned process: the dilation past its ghost layer,
        // which no march reads) the field stays 0.
        const std::size_t q[3] = {std::size_t(d.x()), std::size_t(d.y()), std::size_t(d.z())};
        if (kept.contains(q)) s = std::clamp(1.0f - transparency[kept.at(q)], 0.0f, 1.0f);
      }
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
