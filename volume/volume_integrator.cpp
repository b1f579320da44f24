// The hot loop's volume side. The ray is mapped into the reference lattice's index space once
// per interval, so a sample costs the voxel reads of its slots, the decoder and no transform;
// only a field on another lattice (field_lattice.h) maps each sample to its own index point.
// The kernel is a template over the classification order, picked once per interval: single-field trilinear (OpenVDB BoxSampler + one table, the 1D
// transfer function), or the general 8-neighbour path over up to four slots.
#include "volume/volume_integrator.h"

#include <nanovdb/NanoVDB.h>  // before its samplers, which use it without including it
#include <nanovdb/util/SampleFromVoxels.h>
#include <openvdb/tools/Interpolation.h>

#include <cmath>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>

#include "core/errors.h"
#include "core/optical_sample.h"
#include "volume/extinction_bounds.h"
#include "volume/packet_march.h"
#include "volume/field_lattice.h"
#include "volume/volume_classifier.h"
#include "volume/volume_impl.h"

namespace mfrt::volume {
namespace {

using Order = ClassificationOrder;
constexpr std::size_t kSlots = CascadedDecoder::kSlotCount;

/// Reads one slot's field at integer voxels through its own accessor.
struct SlotReader {
  std::optional<openvdb::FloatGrid::ConstAccessor> floatAcc;
  std::optional<openvdb::Int64Grid::ConstAccessor> intAcc;
  std::optional<MaskedField> mask;
  const BrickGrid* bricks = nullptr;  ///< the field's bricks: the cell's 8 voxel reads in one go
  /// Reference index space -> the field's (identity on the reference lattice).
  LatticeMap lattice;

  float read(const openvdb::Coord& c) {
    if (floatAcc) return floatAcc->getValue(c);
    return integerFieldValue(intAcc->getValue(c), mask);
  }
};

const openvdb::Coord kCorner[8] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                                   {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};

/// d(index)/d(world_j) of an affine transform, column j.
std::array<DVec3, 3> indexFromWorldOf(const openvdb::math::Transform& transform) {
  std::array<DVec3, 3> out{};
  const openvdb::Vec3d o = transform.worldToIndex(openvdb::Vec3d(0.0));
  for (int j = 0; j < 3; ++j) {
    openvdb::Vec3d e(0.0);
    e[j] = 1.0;
    const openvdb::Vec3d col = transform.worldToIndex(e) - o;
    out[std::size_t(j)] = DVec3(col.x(), col.y(), col.z());
  }
  return out;
}

/// The value of slot reader r's field (on its own lattice) at reference index point p: the
/// field's own cell and weights around its own index point, trilinear or nearest (ties to the
/// lower voxel, as nearestVoxel picks).
float valueOnOwnLattice(SlotReader& r, const openvdb::Vec3d& p, bool nearest, bool bricksAllowed) {
  const openvdb::Vec3d q = r.lattice(p);
  const openvdb::Vec3d fl(std::floor(q.x()), std::floor(q.y()), std::floor(q.z()));
  const openvdb::Coord base(int(fl.x()), int(fl.y()), int(fl.z()));
  const std::array<float, 8> w = trilinearWeights(Vec3(q.x() - fl.x(), q.y() - fl.y(), q.z() - fl.z()));
  float corner[8];
  const BrickGrid* b = bricksAllowed ? r.bricks : nullptr;
  if (b) b->cellCorners(q.x(), q.y(), q.z(), corner);
  else
    for (std::size_t i = 0; i < 8; ++i) corner[i] = r.read(base + kCorner[i]);
  if (nearest) {
    std::size_t k = 0;
    for (std::size_t i = 1; i < 8; ++i)
      if (w[i] > w[k]) k = i;
    return corner[k];
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < 8; ++i) sum += double(w[i]) * corner[i];
  return float(sum);
}

}  // namespace

void checkFieldLattices(const Volume& volume, const VolumeClassifier& classifier) {
  const Volume::Impl& impl = volume.impl();
  if (impl.oneLattice()) return;
  for (std::size_t s = 0; s < kSlots; ++s) {
    const int f = classifier.slotField(s);
    if (f == VolumeClassifier::kNoField || impl.fields[std::size_t(f)].onReferenceLattice) continue;
    const bool perVoxel = classifier.order() == Order::ClassifyThenInterpolate ||
                          (classifier.order() == Order::Mixed && (classifier.labelSlots() >> s & 1u));
    if (!perVoxel) continue;
    std::ostringstream own, ref;
    own << impl.fields[std::size_t(f)].transform->voxelSize();
    ref << impl.transform->voxelSize();
    throw UnsupportedError(
        "decoder slot L" + std::to_string(s) + ": field '" + volume.field(std::size_t(f)).name +
        "' (voxel size " + own.str() + ") lies on another lattice than field '" + volume.field(0).name +
        "' (voxel size " + ref.str() + ", the volume's reference lattice), and " +
        (classifier.order() == Order::Mixed ? "the mixed order classifies a label field"
                                            : "classifyThenInterpolate classifies every field") +
        " at the 8 voxels of one cell, which two lattices do not share; use \"interpolateThenClassify\" "
        "(each field sampled at its own index point), or resample the field onto the reference lattice");
  }
}

struct VolumeIntegrator::Impl {
  Impl(const Volume& v, const VolumeClassifier& c, const OpticalModel& m)
      : volume(v), transform(*v.impl().transform), classifier(c), decoder(c.decoder()), model(m) {
    checkFieldLattices(v, c);
    // d(index)/d(world_j), for turning index-space gradients into world ones (affine map).
    indexFromWorld = indexFromWorldOf(transform);
    int count = 0;
    bool oneLattice = true;  // every slot's field on the reference lattice
    for (std::size_t s = 0; s < kSlots; ++s) {
      const int f = c.slotField(s);
      if (f == VolumeClassifier::kNoField) continue;
      const FieldStorage& fs = v.impl().fields[std::size_t(f)];
      if (fs.floatGrid) slots[s].floatAcc.emplace(fs.floatGrid->getConstAccessor());
      else slots[s].intAcc.emplace(fs.intGrid->getConstAccessor());
      slots[s].mask = fs.mask;
      slots[s].bricks = fs.bricks.get();
      if (!fs.onReferenceLattice) {
        slots[s].lattice = LatticeMap(transform, *fs.transform);
        oneLattice = false;
      }
      active[count++] = s;
      singleSlot = s;
    }
    activeCount = count;
    const bool trilinear = !(c.nearestSlots() & (1u << singleSlot));
    // The fast paths read the field at the reference index point: its own lattice only.
    single = count == 1 && oneLattice && slots[singleSlot].floatAcc && trilinear &&
             (c.order() == Order::InterpolateThenClassify ||
              (c.order() == Order::Mixed && c.labelSlots() == 0));
    // One integer field, trilinear (the MNI T1 alone): the general interpolate-then-classify
    // path's arithmetic on the field's bricks, with the memoised optics below.
    singleInteger = count == 1 && oneLattice && slots[singleSlot].intAcc && trilinear && slots[singleSlot].bricks &&
                    (c.order() == Order::InterpolateThenClassify ||
                     (c.order() == Order::Mixed && c.labelSlots() == 0));
    if (single || singleInteger) {
      // Optics per table entry, computed once per classifier and model (shared by the
      // integrators of every tile): an unlit sample then spends no log1p on its opacity.
      const std::array<double, 3> key{double(int(model.kind)), model.opacityUnit,
                                      model.extinctionScale};
      optics = c.cachedOptics(key, [this] {
        const LookupTable& table = decoder.table(singleSlot);
        VolumeClassifier::OpticsTable entries(table.entryCount() + 1);
        entries.alphas.resize(entries.entries.size());
        for (std::size_t k = 0; k < entries.entries.size(); ++k) {
          // Exactly the per-sample path's optical(fromStraightRgba(lookup(v))).
          const ClassifiedSample cs =
              fromStraightRgba(k < table.entryCount() ? table.entry(k) : table.defaultRgba());
          entries.entries[k] = optical(Vec3(cs.color), cs.alpha);
          entries.alphas[k] = float(cs.alpha);
        }
        entries.fillArrays();
        return entries;
      });
    }
    setVoxelReads(VoxelReads::Bricks);
  }

  /// Index-space position of world point origin + t * direction, set per ray.
  void setRay(const core::Ray& ray) {
    const openvdb::Vec3d o(ray.origin.x, ray.origin.y, ray.origin.z);
    const openvdb::Vec3d d(ray.direction.x, ray.direction.y, ray.direction.z);
    indexOrigin = transform.worldToIndex(o);
    indexDirection = transform.worldToIndex(o + d) - indexOrigin;  // affine: exact map of d
    worldOrigin = ray.origin;
    worldDirection = ray.direction;
  }

  /// Binds the voxel reads of the single-field path (bricks, else NanoVDB, else OpenVDB).
  void setVoxelReads(VoxelReads reads) {
    nanoSampler.reset();
    nanoAccessor.reset();
    bricks = nullptr;
    packetBrickView.reset();
    bricksAllowed = reads == VoxelReads::Bricks;  // also for the gradient field's reads
    if (!single || reads == VoxelReads::OpenVdb) return;
    const FieldStorage& fs = volume.impl().fields[std::size_t(classifier.slotField(singleSlot))];
    if (reads == VoxelReads::Bricks && fs.bricks) {
      bricks = fs.bricks.get();
      return;
    }
    if (!fs.nanoGrid) return;
    nanoAccessor.emplace(fs.nanoGrid->grid<float>()->getAccessor());
    nanoSampler.emplace(nanovdb::createSampler<1>(*nanoAccessor));
  }

  VoxelReads voxelReads() const {
    if (bricks) return VoxelReads::Bricks;
    return nanoSampler ? VoxelReads::NanoVdb : VoxelReads::OpenVdb;
  }

  /// Binds the gradient field's reader (once per lighting change, outside the loop).
  void setLighting(const VolumeLighting* l) {
    lighting = l;
    if (!l) return;
    const int f = l->nwm.gradientField;
    const FieldStorage& fs = volume.impl().fields[std::size_t(f)];
    // The gradient field's own voxels (the reference's unless it lies on another lattice).
    const openvdb::Vec3d edges = fs.transform->voxelSize();
    gradientMethod = resolveGradientMethod(l->nwm.gradient, edges.x(), edges.y(), edges.z());
    if (f == gradientFieldIndex && gradientReader) return;
    gradientReader.emplace();
    gradientReader->lattice = fs.onReferenceLattice ? LatticeMap() : LatticeMap(transform, *fs.transform);
    gradientFromWorld = fs.onReferenceLattice ? indexFromWorld : indexFromWorldOf(*fs.transform);
    if (fs.floatGrid) gradientReader->floatAcc.emplace(fs.floatGrid->getConstAccessor());
    else gradientReader->intAcc.emplace(fs.intGrid->getConstAccessor());
    gradientReader->mask = fs.mask;
    gradientFieldIndex = f;
    gradientBricks = fs.bricks.get();
  }

  /// Binds the temperature field's reads (once, outside the loop).
  void setEmission(const BlackbodyEmission* e) {
    emission = e && e->table ? e : nullptr;
    temperatureReader.reset();
    temperatureBricks = nullptr;
    if (!emission) return;
    const FieldStorage& fs = volume.impl().fields[std::size_t(emission->temperatureField)];
    temperatureReader.emplace();
    if (fs.floatGrid) temperatureReader->floatAcc.emplace(fs.floatGrid->getConstAccessor());
    else temperatureReader->intAcc.emplace(fs.intGrid->getConstAccessor());
    temperatureReader->mask = fs.mask;
    temperatureReader->lattice = fs.onReferenceLattice ? LatticeMap() : LatticeMap(transform, *fs.transform);
    temperatureBricks = fs.bricks.get();
  }

  /// Trilinear temperature field value at reference index point p0 (its bricks when it has them).
  double temperatureAt(const openvdb::Vec3d& p0) {
    const openvdb::Vec3d p = temperatureReader->lattice.identity() ? p0 : temperatureReader->lattice(p0);
    const openvdb::Vec3d fl(std::floor(p.x()), std::floor(p.y()), std::floor(p.z()));
    const openvdb::Coord base(int(fl.x()), int(fl.y()), int(fl.z()));
    const std::array<float, 8> w =
        trilinearWeights(Vec3(p.x() - fl.x(), p.y() - fl.y(), p.z() - fl.z()));
    float corner[8];
    const BrickGrid* b = bricksAllowed ? temperatureBricks : nullptr;
    if (b) b->cellCorners(p.x(), p.y(), p.z(), corner);
    else
      for (std::size_t i = 0; i < 8; ++i) corner[i] = temperatureReader->read(base + kCorner[i]);
    double sum = 0.0;
    for (std::size_t i = 0; i < 8; ++i) sum += double(w[i]) * corner[i];
    return sum;
  }

  /// Adds the blackbody radiance at ray parameter t to an absorbing sample (emission.h).
  void addEmission(core::OpticalSample& o, double t) {
    if (!(o.extinction > 0.0)) return;
    const double kelvin = (temperatureAt(indexOrigin + t * indexDirection) - emission->temperatureOffset) *
                          emission->temperatureScale;
    o.color += (*emission->table)(kelvin);
  }

  /// `sampler` with the emission added: a separate kernel, chosen per interval, so a volume
  /// without emission runs the kernels it always ran.
  template <class S>
  auto emissive(S sampler) {
    return [this, sampler](double t) {
      core::OpticalSample o = sampler(t);
      addEmission(o, t);
      return o;
    };
  }

  /// Trilinear value of the gradient field at index point p.
  double gradientFieldValue(const openvdb::Vec3d& p) {
    const openvdb::Vec3d fl(std::floor(p.x()), std::floor(p.y()), std::floor(p.z()));
    const openvdb::Coord base(int(fl.x()), int(fl.y()), int(fl.z()));
    const std::array<float, 8> w =
        trilinearWeights(Vec3(p.x() - fl.x(), p.y() - fl.y(), p.z() - fl.z()));
    double sum = 0.0;
    for (std::size_t i = 0; i < 8; ++i) sum += double(w[i]) * gradientReader->read(base + kCorner[i]);
    return sum;
  }

  /// grad v of the gradient field at reference index point p0, world space (per world unit).
  DVec3 gradientWorld(const openvdb::Vec3d& p0) {
    ++gradientCount;
    // The gradient field's own index point (p0 itself on the reference lattice).
    const openvdb::Vec3d p = gradientReader->lattice.identity() ? p0 : gradientReader->lattice(p0);
    DVec3 gi(0.0);
    if (gradientMethod == GradientMethod::Analytic) {
      // Derivatives of the trilinear interpolant: d/dx of prod(w) swaps w_x for +-1.
      const openvdb::Vec3d fl(std::floor(p.x()), std::floor(p.y()), std::floor(p.z()));
      const openvdb::Coord base(int(fl.x()), int(fl.y()), int(fl.z()));
      const DVec3 u(p.x() - fl.x(), p.y() - fl.y(), p.z() - fl.z());
      // The cell's voxels from the field's bricks when it has them (the same values as the
      // accessor, without eight tree descents), else through the accessor.
      float corners[8];
      const BrickGrid* brickReads = bricksAllowed ? gradientBricks : nullptr;
      if (brickReads) brickReads->cellCorners(p.x(), p.y(), p.z(), corners);
      double v[8];  // kCorner order: bit 0 x, bit 1 y, bit 2 z
      for (int i = 0; i < 8; ++i)
        v[i] = brickReads ? double(corners[i]) : double(gradientReader->read(base + kCorner[i]));
      // Each component weighs the voxel differences along its axis (exact for float voxels),
      // so a flat cell has an exact zero gradient and no normal. The sum of the eight
      // products v_i dw_i instead leaves rounding (~1e-17) whose direction is noise, and a
      // plateau of equal voxels was shaded by a random normal (issue 16).
      const double x0 = 1.0 - u.x, y0 = 1.0 - u.y, z0 = 1.0 - u.z;
      gi.x = (y0 * z0) * (v[1] - v[0]) + (u.y * z0) * (v[3] - v[2]) + (y0 * u.z) * (v[5] - v[4]) +
             (u.y * u.z) * (v[7] - v[6]);
      gi.y = (x0 * z0) * (v[2] - v[0]) + (u.x * z0) * (v[3] - v[1]) + (x0 * u.z) * (v[6] - v[4]) +
             (u.x * u.z) * (v[7] - v[5]);
      gi.z = (x0 * y0) * (v[4] - v[0]) + (u.x * y0) * (v[5] - v[1]) + (x0 * u.y) * (v[6] - v[2]) +
             (u.x * u.y) * (v[7] - v[3]);
    } else {
      for (int k = 0; k < 3; ++k) {
        openvdb::Vec3d e(0.0);
        e[k] = 1.0;
        gi[k] = 0.5 * (gradientFieldValue(p + e) - gradientFieldValue(p - e));
      }
    }
    // Chain rule through the affine map: dv/dworld_j = sum_i dv/dindex_i d(index_i)/dworld_j.
    return DVec3(glm::dot(gradientFromWorld[0], gi), glm::dot(gradientFromWorld[1], gi),
                 glm::dot(gradientFromWorld[2], gi));
  }

  /// Normal-weighted modulation (eq. 14-15) of sample c at ray parameter t, index point p;
  /// light visibility (shadows) only in kernels compiled with it.
  template <class F>
  void shade(ClassifiedSample& c, const openvdb::Vec3d& p, double t) {
    const DVec3 g = gradientWorld(p);
    const DVec3 x = worldOrigin + t * worldDirection;
    std::array<core::LightSample, core::kMaxLights> ls;
    const std::size_t count = std::min(lighting->lightCount, core::kMaxLights);
    for (std::size_t i = 0; i < count; ++i) {
      const core::Light& light = lighting->lights[i];
      double distance = 0.0;
      light.toLight(x, ls[i].toLight, distance);
      ls[i].radiance = light.radiance(distance);
      if constexpr (F::shadowed) {
        if (!F::runtime || lighting->visibility)
          ls[i].radiance *= lighting->visibility->visibility(x, i, ls[i].toLight, distance);
      }
    }
    normalWeightedModulation(lighting->nwm, g, -worldDirection, ls.data(), count,
                             c.premultiplied, c.alpha);
    c.color = effectiveColor(c.premultiplied, c.alpha);
  }

  core::OpticalSample optical(const Vec3& color, double alpha) const {
    core::OpticalSample s;
    s.color = color;
    s.extinction = model.kind == OpticalModel::Kind::Opacity
                       ? core::extinctionFromOpacity(alpha, model.opacityUnit)
                       : alpha * model.extinctionScale;
    return s;
  }

  /// The single field's trilinear value at index point p, through the bound voxel reads.
  float singleValue(const openvdb::Vec3d& p) {
    if (bricks) return bricks->sample(p.x(), p.y(), p.z());
    if (nanoSampler) return (*nanoSampler)(nanovdb::Vec3d(p.x(), p.y(), p.z()));
    return openvdb::tools::BoxSampler::sample(*slots[singleSlot].floatAcc, p);
  }

  /// The 1D transfer function: trilinear value, one table (interpolate then classify).
  ClassifiedSample classifySingle(const openvdb::Vec3d& p) {
    return fromStraightRgba(decoder.table(singleSlot).lookup(singleValue(p)));
  }

  /// The single integer field's value at index point p exactly as classifyGeneral computes
  /// it (float trilinear weights, double sum in kCorner order), its voxels from its bricks.
  float singleIntegerValue(const openvdb::Vec3d& p) const {
    const openvdb::Vec3d fl(std::floor(p.x()), std::floor(p.y()), std::floor(p.z()));
    const std::array<float, 8> w =
        trilinearWeights(Vec3(p.x() - fl.x(), p.y() - fl.y(), p.z() - fl.z()));
    float corner[8];
    slots[singleSlot].bricks->cellCorners(p.x(), p.y(), p.z(), corner);
    double sum = 0.0;
    for (std::size_t i = 0; i < 8; ++i) sum += double(w[i]) * corner[i];
    return float(sum);
  }

  /// The optical sample of table entry k, exactly optical(fromStraightRgba(entry k)).
  const core::OpticalSample& opticalEntry(std::size_t k) const { return optics->entries[k]; }

  /// The general path: 8-voxel neighbourhood, per-slot interpolation, order O.
  template <Order O>
  ClassifiedSample classifyGeneral(const openvdb::Vec3d& p) {
    const openvdb::Vec3d fl(std::floor(p.x()), std::floor(p.y()), std::floor(p.z()));
    const openvdb::Coord base(int(fl.x()), int(fl.y()), int(fl.z()));
    Neighbourhood<8, kSlots> n;
    n.weights = trilinearWeights(Vec3(p.x() - fl.x(), p.y() - fl.y(), p.z() - fl.z()));
    const std::size_t k = nearestVoxel(n);
    std::array<float, kSlots> sample{};
    const std::uint32_t nearest = classifier.nearestSlots();
    const std::uint32_t labels = classifier.labelSlots();
    for (int a = 0; a < activeCount; ++a) {
      const std::size_t s = active[a];
      SlotReader& r = slots[s];
      if (!r.lattice.identity()) {
        // A field on another lattice: its own cell around its own index point (never a
        // per-voxel slot: checkFieldLattices refuses that at load).
        const float v = valueOnOwnLattice(r, p, nearest & (1u << s), bricksAllowed);
        sample[s] = v;
        if constexpr (O == Order::Mixed) {
          for (std::size_t i = 0; i < 8; ++i) n.fields[i][s] = v;
        }
        continue;
      }
      // A field with bricks hands over the cell's eight voxel reads at once (the same
      // values as its accessor, kCorner order); others are read voxel by voxel.
      float corner[8];
      const BrickGrid* cellBricks = bricksAllowed ? r.bricks : nullptr;
      if (cellBricks) cellBricks->cellCorners(p.x(), p.y(), p.z(), corner);
      const auto voxel = [&](std::size_t i) { return cellBricks ? corner[i] : r.read(base + kCorner[i]); };
      // Classify-then-interpolate decodes every voxel with its own values; mixed does so
      // for label fields only. Other fields are reconstructed in their own mode first.
      const bool perVoxel = O == Order::ClassifyThenInterpolate ||
                            (O == Order::Mixed && (labels & (1u << s)));
      if (perVoxel) {
        for (std::size_t i = 0; i < 8; ++i) n.fields[i][s] = voxel(i);
        continue;
      }
      float v;
      if (nearest & (1u << s)) {
        v = voxel(k);
      } else {
        double sum = 0.0;
        for (std::size_t i = 0; i < 8; ++i) sum += double(n.weights[i]) * voxel(i);
        v = float(sum);
      }
      sample[s] = v;
      if constexpr (O == Order::Mixed) {
        for (std::size_t i = 0; i < 8; ++i) n.fields[i][s] = v;  // same value at every voxel
      }
    }
    if constexpr (O == Order::InterpolateThenClassify) {
      return fromStraightRgba(decoder.decode(sample.data()));
    } else {
      return classifyThenInterpolate(n, decoder);  // eq. (10), colour eq. (25)
    }
  }

  /// Runs `body(classify)` with the classifier (index point -> ClassifiedSample) of the
  /// volume's path: the single-field one, or the general one compiled for its order. The one
  /// place the classification order is switched on (once per interval, not per sample).
  template <class Body>
  auto withClassify(Body&& body) {
    if (single) return body([this](const openvdb::Vec3d& p) { return classifySingle(p); });
    switch (classifier.order()) {
      case Order::ClassifyThenInterpolate:
        return body([this](const openvdb::Vec3d& p) {
          return classifyGeneral<Order::ClassifyThenInterpolate>(p);
        });
      case Order::Mixed:
        return body([this](const openvdb::Vec3d& p) { return classifyGeneral<Order::Mixed>(p); });
      default:
        return body([this](const openvdb::Vec3d& p) {
          return classifyGeneral<Order::InterpolateThenClassify>(p);
        });
    }
  }

  ClassifiedSample classifyIndex(const openvdb::Vec3d& p) {
    return withClassify([&p](auto classify) { return classify(p); });
  }

  /// The effects of the kernel for an interval marched with `settings` (kernel_features.h).
  KernelFeatures features(const core::MarchSettings& settings) const {
    KernelFeatures f;
    f.lit = lighting != nullptr;
    f.shadowed = f.lit && lighting->visibility != nullptr;
    f.adaptive = settings.maxSubdivisionDepth > 0;
    f.allCompiledIn = allEffectsCompiledIn;
    if (packetsApply(settings) || estimatedPacketsApply(settings))
      f.packet = std::string(packetTarget()) + "x" + std::to_string(packetLanes());
    return f;
  }

  /// The field's bricks as the packet kernel reads them, or null when it cannot (no bricks
  /// bound, or a path other than the single field's 1D transfer function).
  const BrickGrid* packetBricks() const {
    if (single) return bricks;
    if (singleInteger && bricksAllowed) return slots[singleSlot].bricks;
    return nullptr;
  }

  /// Whether intervals marched with `settings` into a FrontToBack take the packet kernel:
  /// enabled, no emission, fixed step (linear spans or the Riemann rule), the single field's
  /// bricks; unlit, or lit with the normal from the same field's bricks (litPacketsApply).
  /// Shadow rays (optical depth alone) likewise.
  bool packetsApply(const core::MarchSettings& settings) const {
    return packetsEnabled && !emission && !allEffectsCompiledIn && settings.maxSubdivisionDepth == 0 &&
           packetBricks() != nullptr && (!lighting || litPacketsApply());
  }

  /// Whether primary intervals marched with `settings` take the error-controlled packet
  /// kernel (marchEstimatedPackets): the scalar error-controlled rule with block bounds would
  /// run (unlit, AdaptiveRule::ErrorEstimate, extinction bounds bound), packets enabled, no
  /// emission, linear spans, the single field's bricks, at most kMaxPacketDepth halvings.
  bool estimatedPacketsApply(const core::MarchSettings& settings) const {
    return packetsEnabled && !emission && !allEffectsCompiledIn && !lighting && extinctionBounds &&
           settings.maxSubdivisionDepth > 0 && settings.maxSubdivisionDepth <= kMaxPacketDepth &&
           settings.adaptiveRule == core::AdaptiveRule::ErrorEstimate && !settings.riemann &&
           packetBricks() != nullptr;
  }

  /// Deepest subdivision the error-controlled packet kernel takes: a batch of W base spans
  /// holds at most W 2^depth leaves (4096 per base span here); deeper settings run scalar.
  static constexpr int kMaxPacketDepth = 12;

  /// The lit packet kernel reads the gradient from the bricks it reads the value from: the
  /// gradient field is the single field, on the reference lattice, read from its bricks.
  bool litPacketsApply() const {
    return lighting && lighting->lightCount <= core::kMaxLights && gradientReader &&
           gradientReader->lattice.identity() && bricksAllowed && gradientBricks == packetBricks() &&
           gradientFieldIndex == classifier.slotField(singleSlot) &&
           (gradientMethod == GradientMethod::Analytic || gradientMethod == GradientMethod::CentralDifference) &&
           optics && optics->alphas.size() == optics->entries.size();
  }

  /// The packet kernel's view of `interval` of the current (unit) ray.
  PacketInterval packetInterval(const core::Interval& interval, const core::MarchSettings& settings) {
    PacketInterval in;
    for (int a = 0; a < 3; ++a) {
      in.origin[a] = indexOrigin[a];
      in.direction[a] = indexDirection[a];
    }
    in.tNear = interval.tNear;
    in.tFar = interval.tFar;
    in.step = settings.step;
    in.phaseOrigin = settings.phaseOrigin;
    in.cutoff = settings.terminationTransparency;
    if (in.cutoff != logCutoffOf) {  // one log per cut-off, not per interval
      logCutoffOf = in.cutoff;
      logCutoff = in.cutoff > 0.0 ? float(std::log(in.cutoff)) : -std::numeric_limits<float>::infinity();
    }
    in.logCutoff = logCutoff;
    in.riemann = settings.riemann;
    return in;
  }

  /// Marches `interval` of the current (unit) ray with the packet kernel; false when the
  /// interval is one packetMarchApplies refuses (the caller then runs core::march).
  template <class Accumulator>
  bool marchPackets(const core::Interval& interval, const core::MarchSettings& settings,
                    Accumulator& acc, core::RayCounters& counters) {
    const PacketInterval in = packetInterval(interval, settings);
    const std::int64_t budget =
        std::max<std::int64_t>(settings.maxSamplesPerRay, 0) - std::int64_t(counters.samples);
    if (!packetMarchApplies(in, 0.0, budget)) return false;
    if (acc.transparencyBelow(in.cutoff)) {  // an earlier interval already terminated
      counters.terminatedEarly = true;
      return true;
    }
    bindPacketOptics();
    PacketResult r;
    if constexpr (std::is_same_v<Accumulator, core::TransmittanceAccumulator>) {
      r = volume::marchPackets(*packetBrickView, packetOptics, in, acc);  // unlit shadow rays
    } else {
      r = marchLitOrUnlitPackets(in, acc);
    }
    counters.samples += r.samples;
    counters.terminatedEarly = counters.terminatedEarly || r.terminatedEarly;
    return true;
  }

  /// Marches `interval` of the current (unit) ray by the error-controlled rule in packets;
  /// false when the interval is one packetMarchApplies refuses at the worst case's samples
  /// (every base span halved to the deepest level), and the caller runs core::march.
  /// `resumeAt`: NaN, or the grid point from which the scalar march does the rest, taking
  /// the samples in estimatedScratch.handedBack first (PacketResult::resumeAt).
  bool marchEstimatedPackets(const core::Interval& interval, const core::MarchSettings& settings,
                             core::FrontToBack& acc, core::RayCounters& counters, double& resumeAt) {
    const PacketInterval in = packetInterval(interval, settings);
    const std::int64_t budget =
        std::max<std::int64_t>(settings.maxSamplesPerRay, 0) - std::int64_t(counters.samples);
    if (!packetMarchApplies(in, 0.0, budget >> settings.maxSubdivisionDepth)) return false;
    if (acc.transparencyBelow(in.cutoff)) {  // an earlier interval already terminated
      counters.terminatedEarly = true;
      return true;
    }
    bindPacketOptics();
    PacketEstimate est;
    est.maxDepth = settings.maxSubdivisionDepth;
    // As core::march: the tolerance spread over errorLength, or this interval's length.
    const double errorLength = settings.errorLength > 0.0 ? settings.errorLength : in.tFar - in.tNear;
    est.tolerancePerLength = settings.errorTolerance / errorLength;
    est.featureLength = settings.featureLength;
    est.bounds = extinctionBounds.get();
    const PacketResult r = volume::marchEstimatedPackets(*packetBrickView, packetOptics, in, est, acc, estimatedScratch);
    counters.samples += r.samples;
    counters.subdivisions += r.subdivisions;
    counters.hitDepthCap = counters.hitDepthCap || r.hitDepthCap;
    counters.terminatedEarly = counters.terminatedEarly || r.terminatedEarly;
    resumeAt = r.resumeAt;
    return true;
  }

  /// The packet kernel's view of the bricks and the table, bound on first use.
  void bindPacketOptics() {
    if (packetBrickView) return;
    packetBrickView = packetBricks()->view();
    const LookupTable::IndexMap map = decoder.table(singleSlot).indexMap();
    packetOptics.lo = map.lo;
    packetOptics.scale = map.scale;
    packetOptics.limit = map.limit;
    packetOptics.below = std::int32_t(map.below);
    packetOptics.above = std::int32_t(map.above);
    packetOptics.packed = optics->packed.data();
  }

  /// A primary ray's interval in packets: unlit, or lit by eq. (14-15) (litPacketsApply).
  PacketResult marchLitOrUnlitPackets(const PacketInterval& in, core::FrontToBack& acc) {
    PacketLighting lit;
    if (lighting) {
      lit.nwm = &lighting->nwm;
      lit.lights = lighting->lights;
      lit.lightCount = lighting->lightCount;
      lit.visibility = lighting->visibility;
      lit.centralDifference = gradientMethod == GradientMethod::CentralDifference;
      for (int j = 0; j < 3; ++j) {
        for (int i = 0; i < 3; ++i) lit.gradientFromWorld[j][i] = gradientFromWorld[std::size_t(j)][i];
        lit.worldOrigin[j] = worldOrigin[j];
        lit.worldDirection[j] = worldDirection[j];
      }
      lit.alphas = optics->alphas.data();
      lit.opacityModel = model.kind == OpticalModel::Kind::Opacity;
      lit.opacityUnit = model.opacityUnit;
      lit.extinctionScale = model.extinctionScale;
    }
    const PacketResult r = volume::marchPackets(*packetBrickView, packetOptics, in, acc, lighting ? &lit : nullptr);
    gradientCount += r.shaded;
    return r;
  }

  /// Runs `body(sampler)` with the sampler (t -> OpticalSample) of the kernel for feature set
  /// F and the classification order: a template over both, so an effect F lacks has no code
  /// in the loop (the unlit kernel evaluates no gradient and queries no light).
  template <class F, class Body>
  auto withClassifier(Body&& body) {
    const auto make = [this](auto classify) {
      return [this, classify](double t) {
        const openvdb::Vec3d p = indexOrigin + t * indexDirection;
        ClassifiedSample c = classify(p);
        if constexpr (F::lit) {
          // A transparent sample stays transparent and black under eq. (14-15): no gradient.
          if ((!F::runtime || lighting) && c.alpha > 0.0) shade<F>(c, p, t);
        }
        return optical(Vec3(c.color), c.alpha);
      };
    };
    if constexpr (!F::lit) {
      if (singleInteger && bricksAllowed)
        return body([this](double t) {
          const openvdb::Vec3d p = indexOrigin + t * indexDirection;
          return opticalEntry(decoder.table(singleSlot).index(singleIntegerValue(p)));
        });
    }
    if (single) {
      if constexpr (!F::lit) {
        // Unlit 1D transfer function: value, table index, memoised optics (bit-identical).
        return body([this](double t) {
          const openvdb::Vec3d p = indexOrigin + t * indexDirection;
          return opticalEntry(decoder.table(singleSlot).index(singleValue(p)));
        });
      }
    }
    return withClassify([&](auto classify) { return body(make(classify)); });
  }

  /// The largest extinction any sample in [u, v] of the current ray can have, from the
  /// per-block bounds of the cells it reads (a sample at index point p reads cell floor(p)).
  struct BlockSpanBound {
    static constexpr bool kAvailable = true;
    const Impl* impl;
    core::SpanExtinctionBound operator()(double u, double v) const {
      const openvdb::Vec3d a = impl->indexOrigin + u * impl->indexDirection;
      const openvdb::Vec3d b = impl->indexOrigin + v * impl->indexDirection;
      const auto cell = [](double x) { return int(std::floor(x)); };
      const IVec3 lo(cell(std::min(a.x(), b.x())), cell(std::min(a.y(), b.y())), cell(std::min(a.z(), b.z())));
      const IVec3 hi(cell(std::max(a.x(), b.x())), cell(std::max(a.y(), b.y())), cell(std::max(a.z(), b.z())));
      bool oneBlock = false;
      const double kappa = impl->extinctionBounds->maxOverCells(lo, hi, oneBlock);
      return {kappa, oneBlock};
    }
  };

  const Volume& volume;
  const openvdb::math::Transform& transform;
  const VolumeClassifier& classifier;
  const CascadedDecoder& decoder;
  OpticalModel model;
  using NanoAccessor = nanovdb::NanoGrid<float>::AccessorType;
  using NanoSampler = nanovdb::SampleFromVoxels<NanoAccessor, 1, true>;
  std::optional<NanoAccessor> nanoAccessor;  // per integrator (its cache is not thread-safe)
  std::optional<NanoSampler> nanoSampler;    // refers to *nanoAccessor
  const BrickGrid* bricks = nullptr;         // the field's bricks, when bound
  std::shared_ptr<const VolumeClassifier::OpticsTable> optics;  // per table entry (single path)
  std::array<SlotReader, kSlots> slots;
  std::array<std::size_t, kSlots> active{};
  int activeCount = 0;
  std::size_t singleSlot = 0;
  bool single = false;
  bool singleInteger = false;  ///< one trilinear integer field with bricks (unlit fast path)
  openvdb::Vec3d indexOrigin, indexDirection;
  DVec3 worldOrigin{0.0}, worldDirection{0.0, 0.0, 1.0};
  std::array<DVec3, 3> indexFromWorld{};  ///< column j = d(index)/d(world_j)
  std::array<DVec3, 3> gradientFromWorld{};  ///< the same for the gradient field's own lattice
  const VolumeLighting* lighting = nullptr;
  std::optional<SlotReader> gradientReader;
  const BrickGrid* gradientBricks = nullptr;  // the gradient field's bricks, when it has them
  bool bricksAllowed = true;                  // VoxelReads::Bricks selected
  int gradientFieldIndex = -1;
  GradientMethod gradientMethod = GradientMethod::Analytic;  ///< lighting's, Auto resolved
  std::uint64_t gradientCount = 0;
  const BlackbodyEmission* emission = nullptr;
  std::optional<SlotReader> temperatureReader;
  const BrickGrid* temperatureBricks = nullptr;
  bool allEffectsCompiledIn = false;
  bool packetsEnabled = true;                  ///< setPacketKernel
  std::optional<BrickView> packetBrickView;    ///< bound on the first packet interval
  PacketOptics packetOptics;
  EstimatedMarchScratch estimatedScratch;     ///< marchEstimatedPackets' lists
  double logCutoffOf = -1.0;                   ///< the cut-off whose log logCutoff holds
  float logCutoff = 0.0f;
  std::shared_ptr<const ExtinctionBounds> extinctionBounds;  ///< for the error-controlled rule
};

VolumeIntegrator::VolumeIntegrator(const Volume& volume, const VolumeClassifier& classifier,
                                   const OpticalModel& model)
    : m_impl(std::make_unique<Impl>(volume, classifier, model)) {}

VolumeIntegrator::~VolumeIntegrator() = default;

bool VolumeIntegrator::usesSingleFieldPath() const { return m_impl->single; }

void VolumeIntegrator::setLighting(const VolumeLighting* lighting) { m_impl->setLighting(lighting); }

void VolumeIntegrator::setVoxelReads(VoxelReads reads) { m_impl->setVoxelReads(reads); }

void VolumeIntegrator::setEmission(const BlackbodyEmission* emission) { m_impl->setEmission(emission); }

void VolumeIntegrator::setUseNanoVdb(bool useNanoVdb) {
  m_impl->setVoxelReads(useNanoVdb ? VoxelReads::NanoVdb : VoxelReads::OpenVdb);
}

VolumeIntegrator::VoxelReads VolumeIntegrator::voxelReads() const { return m_impl->voxelReads(); }

std::uint64_t VolumeIntegrator::gradientEvaluations() const { return m_impl->gradientCount; }

void VolumeIntegrator::setAllEffectsCompiledIn(bool on) { m_impl->allEffectsCompiledIn = on; }

void VolumeIntegrator::setPacketKernel(bool on) { m_impl->packetsEnabled = on; }

void VolumeIntegrator::setExtinctionBounds(std::shared_ptr<const ExtinctionBounds> bounds) {
  m_impl->extinctionBounds = std::move(bounds);
}

KernelFeatures VolumeIntegrator::kernelFeatures(const core::MarchSettings& settings) const {
  return m_impl->features(settings);
}

namespace {
/// Steps and opacity units are world lengths, so the march needs a unit direction. Rays are
/// documented unit (core/ray.h), but an embedding caller's non-unit ray would otherwise
/// stretch every length by |d|: normalise it and map the interval to world lengths, once
/// per interval, so it gives the same image (hard case 16).
void toUnitRay(core::Ray& ray, core::Interval& interval) {
  const double len = glm::length(ray.direction);
  if (len == 1.0 || !(len > 0.0) || !std::isfinite(len)) return;
  ray.direction /= len;
  interval.tNear *= len;
  interval.tFar *= len;
}
}  // namespace

namespace {
template <class Accumulator, class Impl>
void integrateInto(Impl& impl, const core::Ray& ray, const core::Interval& interval,
                   const core::MarchSettings& intervalSettings, Accumulator& acc,
                   core::RayCounters& counters) {
  core::Ray unitRay = ray;
  core::Interval unitInterval = interval;
  toUnitRay(unitRay, unitInterval);
  impl.setRay(unitRay);
  core::MarchSettings settings = intervalSettings;
  double resumeAt = std::numeric_limits<double>::quiet_NaN();  // after the packets hand back
  if constexpr (std::is_same_v<Accumulator, core::FrontToBack>) {
    if (impl.packetsApply(settings) && impl.marchPackets(unitInterval, settings, acc, counters)) return;
    if (impl.estimatedPacketsApply(settings) &&
        impl.marchEstimatedPackets(unitInterval, settings, acc, counters, resumeAt)) {
      if (std::isnan(resumeAt)) return;
      // Dense matter: the scalar rule does the rest from that grid point, with the whole
      // interval's share per length (splitting at a grid point changes nothing else there).
      if (!(settings.errorLength > 0.0)) settings.errorLength = unitInterval.tFar - unitInterval.tNear;
      unitInterval.tNear = resumeAt;
    }
  } else if constexpr (std::is_same_v<Accumulator, core::TransmittanceAccumulator>) {
    // Shadow rays of an unlit kernel: optical depth alone, in packets.
    if (!impl.lighting && impl.packetsApply(settings) && impl.marchPackets(unitInterval, settings, acc, counters))
      return;
  }
  dispatchKernel(impl.features(settings), [&](auto features) {
    using F = decltype(features);
    impl.template withClassifier<F>([&](auto volumeSampler) {
      const auto run = [&](auto sampler) {
        if constexpr (F::adaptive && !F::lit) {
          // The error-controlled rule with block bounds (unlit: eq. 14 may raise opacity).
          if (impl.extinctionBounds && settings.adaptiveRule == core::AdaptiveRule::ErrorEstimate) {
            if constexpr (std::is_same_v<Accumulator, core::FrontToBack>) {
              if (!std::isnan(resumeAt)) {
                // The packets' base samples first, each counted once (the packet kernel
                // counted it when it took it). The same grid points, up to the last bit (the
                // packet kernel's target may fuse k step + origin): any other position the
                // march samples is a midpoint, at least step / 2^depth away.
                const std::vector<double>& taken = impl.estimatedScratch.handedBackT;
                const std::vector<core::OpticalSample>& optics = impl.estimatedScratch.handedBack;
                const double sameAs = 1e-9 * settings.step;
                std::size_t next = 0;
                const auto reuse = [&](double t) {
                  if (next < taken.size() && std::abs(t - taken[next]) <= sameAs) return optics[next++];
                  return sampler(t);
                };
                core::march<true>(unitInterval, settings, reuse, acc, counters, typename Impl::BlockSpanBound{&impl});
                counters.samples -= next;
                return;
              }
            }
            core::march<true>(unitInterval, settings, sampler, acc, counters,
                              typename Impl::BlockSpanBound{&impl});
            return;
          }
        }
        core::march<F::adaptive>(unitInterval, settings, sampler, acc, counters);
      };
      // Emission changes colour only: shadow rays (optical depth) never take its kernel.
      if constexpr (!std::is_same_v<Accumulator, core::TransmittanceAccumulator>) {
        if (impl.emission) return run(impl.emissive(volumeSampler));
      }
      run(volumeSampler);
    });
  });
}
}  // namespace

void VolumeIntegrator::integrate(const core::Ray& ray, const core::Interval& interval,
                                 const core::MarchSettings& settings, core::FrontToBack& acc,
                                 core::RayCounters& counters) {
  integrateInto(*m_impl, ray, interval, settings, acc, counters);
}

void VolumeIntegrator::integrate(const core::Ray& ray, const core::Interval& interval,
                                 const core::MarchSettings& settings,
                                 core::TransmittanceAccumulator& acc, core::RayCounters& counters) {
  integrateInto(*m_impl, ray, interval, settings, acc, counters);
}

void VolumeIntegrator::integrate(const core::Ray& ray, const core::Interval& interval,
                                 const core::MarchSettings& settings, core::RichardsonAccumulator& acc,
                                 core::RayCounters& counters) {
  integrateInto(*m_impl, ray, interval, settings, acc, counters);
  acc.endInterval();  // no merged leaf across the gap to the next interval
}

ClassifiedSample VolumeIntegrator::classifyAt(const DVec3& p) {
  return m_impl->classifyIndex(m_impl->transform.worldToIndex(openvdb::Vec3d(p.x, p.y, p.z)));
}

core::OpticalSample VolumeIntegrator::sampleAt(const DVec3& p) {
  const ClassifiedSample c = classifyAt(p);
  core::OpticalSample o = m_impl->optical(Vec3(c.color), c.alpha);
  if (m_impl->emission) {
    // addEmission samples the ray at t: a ray from p with t = 0.
    core::Ray ray;
    ray.origin = p;
    ray.direction = DVec3(0.0, 0.0, 1.0);
    m_impl->setRay(ray);
    m_impl->addEmission(o, 0.0);
  }
  return o;
}

core::ContinuumResult VolumeIntegrator::integrateReference(const core::Ray& ray,
                                                           const core::Interval& interval,
                                                           double initialStep, double tolerance) {
  Impl& impl = *m_impl;
  core::Ray unitRay = ray;
  core::Interval unitInterval = interval;
  toUnitRay(unitRay, unitInterval);
  impl.setRay(unitRay);
  // The reference refines by its own rule (continuum_reference.h), not the marcher's.
  core::MarchSettings fixedStep;
  fixedStep.maxSubdivisionDepth = 0;
  return dispatchKernel(impl.features(fixedStep), [&](auto features) {
    return impl.withClassifier<decltype(features)>([&](auto sampler) {
      if (impl.emission) return core::integrateContinuum(unitInterval, impl.emissive(sampler), initialStep, tolerance);
      return core::integrateContinuum(unitInterval, sampler, initialStep, tolerance);
    });
  });
}

}  // namespace mfrt::volume
