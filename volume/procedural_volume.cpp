// Builders of the procedural fields of procedural_volume.h, straight into sparse OpenVDB
// grids. Float kinds give FloatGrids; label spheres and packed parts give Int64Grids, so
// the integer/mask path is exercised without files. Errors are SceneErrors, thrown once
// at load time.
#include <openvdb/openvdb.h>

#include <cmath>
#include <limits>
#include <string>

#include "core/errors.h"
#include "volume/procedural_volume.h"
#include "volume/volume_impl.h"

namespace mfrt::volume {
namespace {

double marschnerLobb(const DVec3& p) {
  // Marschner & Lobb 1994, alpha = 0.25, f_M = 6: values in [0, 1].
  constexpr double kAlpha = 0.25, kFm = 6.0, kPi = 3.14159265358979323846;
  const double r = std::sqrt(p.x * p.x + p.y * p.y);
  const double rho = std::cos(2.0 * kPi * kFm * std::cos(kPi * r * 0.5));
  return (1.0 - std::sin(kPi * p.z * 0.5) + kAlpha * (1.0 + rho)) / (2.0 * (1.0 + kAlpha));
}

/// World box [lo, hi] the kind is evaluated on (voxel centres inside are visited).
void evaluationBox(const ProceduralDesc& desc, DVec3& lo, DVec3& hi) {
  const std::string what = std::string("procedural ") + desc.kindName() + ": ";
  lo = desc.lower;
  hi = desc.upper;
  const auto reset = [&] {
    lo = DVec3(std::numeric_limits<double>::max());
    hi = -lo;
  };
  switch (desc.kind) {
    case ProceduralDesc::Kind::Blobs:
      if (desc.blobs.empty()) throw SceneError(what + "no blobs given");
      reset();
      for (const Blob& b : desc.blobs) {
        if (!(b.radius > 0.0)) throw SceneError(what + "radius must be > 0");
        // Beyond 3 radii exp(-9) ~ 1e-4 of the peak: below any sensible cut-off.
        lo = glm::min(lo, b.center - 3.0 * b.radius);
        hi = glm::max(hi, b.center + 3.0 * b.radius);
      }
      break;
    case ProceduralDesc::Kind::Spheres:
      if (desc.spheres.empty()) throw SceneError(what + "no spheres given");
      reset();
      for (const LabelSphere& s : desc.spheres) {
        if (!(s.radius > 0.0)) throw SceneError(what + "radius must be > 0");
        lo = glm::min(lo, s.center - s.radius);
        hi = glm::max(hi, s.center + s.radius);
      }
      break;
    case ProceduralDesc::Kind::Pack:
      if (desc.parts.empty()) throw SceneError(what + "no parts given");
      reset();
      for (const PackPart& p : desc.parts) {
        if (!p.field) throw SceneError(what + "part without a field");
        if (p.field->integer()) throw SceneError(what + "parts must be float kinds");
        if (std::abs(p.field->voxelSize - desc.voxelSize) > 1e-12 * desc.voxelSize)
          throw SceneError(what + "parts must have the pack's voxelSize");
        if (p.bits < 1 || p.bits > 32 || p.shift < 0 || p.shift + p.bits > 53)
          throw SceneError(what + "part bits must be in [1, 32] with shift + bits <= 53");
        if (!(p.lo < p.hi)) throw SceneError(what + "part range must have lo < hi");
        DVec3 l, h;
        evaluationBox(*p.field, l, h);
        lo = glm::min(lo, l);
        hi = glm::max(hi, h);
      }
      break;
    case ProceduralDesc::Kind::Ramp:
      if (!(glm::length(desc.direction) > 0.0)) throw SceneError(what + "direction must be non-zero");
      if (!(desc.length > 0.0)) throw SceneError(what + "length must be > 0");
      break;
    default:
      break;
  }
  if (!(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z))
    throw SceneError(what + "empty box (lower must be below upper)");
}

/// Value of a float kind at world point p; `active` false where the voxel stays inactive.
double evaluate(const ProceduralDesc& desc, const DVec3& p, const DVec3& lo, const DVec3& hi,
                bool& active) {
  active = true;
  switch (desc.kind) {
    case ProceduralDesc::Kind::Blobs: {
      double v = 0.0;
      for (const Blob& b : desc.blobs) {
        const DVec3 d = p - b.center;
        v += b.density * std::exp(-glm::dot(d, d) / (b.radius * b.radius));
      }
      active = v >= desc.cutoff;
      return v;
    }
    case ProceduralDesc::Kind::Box: return desc.value;
    case ProceduralDesc::Kind::MarschnerLobb: return marschnerLobb(2.0 * (p - lo) / (hi - lo) - 1.0);
    case ProceduralDesc::Kind::Ramp: {
      const double s = glm::dot(p - desc.origin, glm::normalize(desc.direction)) / desc.length;
      return s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
    }
    case ProceduralDesc::Kind::Spheres: {
      std::int64_t label = 0;
      for (const LabelSphere& s : desc.spheres) {
        const DVec3 d = p - s.center;
        if (glm::dot(d, d) <= s.radius * s.radius) label = s.label;
      }
      active = label != 0;
      return double(label);
    }
    case ProceduralDesc::Kind::Pack: {
      std::uint64_t code = 0;
      active = false;
      for (const PackPart& part : desc.parts) {
        DVec3 l, h;
        l = part.field->lower;
        h = part.field->upper;
        const bool inBox = part.field->kind == ProceduralDesc::Kind::Blobs ||
                           (p.x >= l.x && p.y >= l.y && p.z >= l.z && p.x <= h.x && p.y <= h.y &&
                            p.z <= h.z);
        if (!inBox) continue;
        bool partActive = true;
        double v = evaluate(*part.field, p, l, h, partActive);
        if (!partActive) continue;
        active = true;
        v = (glm::clamp(v, part.lo, part.hi) - part.lo) / (part.hi - part.lo);
        const std::uint64_t ones = (std::uint64_t{1} << part.bits) - 1u;
        code |= std::uint64_t(std::floor(v * double(ones) + 0.5)) << part.shift;
      }
      return double(code);
    }
  }
  return 0.0;
}

template <class GridT, class ToValue>
typename GridT::Ptr fill(const ProceduralDesc& desc, ToValue toValue) {
  DVec3 lo, hi;
  evaluationBox(desc, lo, hi);
  auto grid = GridT::create(typename GridT::ValueType(0));
  grid->setTransform(openvdb::math::Transform::createLinearTransform(desc.voxelSize));
  grid->setName(desc.name);
  auto acc = grid->getAccessor();
  // Index bounds in double first: a huge box or tiny voxel would overflow int (UB) before
  // the voxel-count check could reject it (found by the scene fuzzer).
  const DVec3 d0 = glm::ceil(lo / desc.voxelSize), d1 = glm::floor(hi / desc.voxelSize);
  const DVec3 extent = glm::max(d1 - d0 + 1.0, DVec3(0.0));
  const double voxels = extent.x * extent.y * extent.z;
  constexpr double kIndexLimit = 1.0e9;  // |index| well inside int, OpenVDB's Coord
  if (!(voxels <= 2.0e9) || !(glm::all(glm::lessThan(glm::abs(d0), DVec3(kIndexLimit))) &&
                              glm::all(glm::lessThan(glm::abs(d1), DVec3(kIndexLimit)))))
    throw SceneError(std::string("procedural ") + desc.kindName() + ": " +
                     std::to_string(voxels) + " voxels is too many, or the box is too far "
                     "from the origin in voxels; raise voxelSize");
  const IVec3 i0(d0), i1(d1);
  for (int z = i0.z; z <= i1.z; ++z)
    for (int y = i0.y; y <= i1.y; ++y)
      for (int x = i0.x; x <= i1.x; ++x) {
        const DVec3 p = DVec3(x, y, z) * desc.voxelSize;
        bool active = true;
        const double v = evaluate(desc, p, lo, hi, active);
        if (active) acc.setValue(openvdb::Coord(x, y, z), toValue(v));
      }
  grid->pruneGrid();
  return grid;
}

}  // namespace

const char* ProceduralDesc::kindName() const {
  switch (kind) {
    case Kind::Blobs: return "blobs";
    case Kind::Box: return "box";
    case Kind::MarschnerLobb: return "marschnerLobb";
    case Kind::Spheres: return "spheres";
    case Kind::Ramp: return "ramp";
    case Kind::Pack: return "pack";
  }
  return "?";
}

openvdb::GridBase::Ptr buildProceduralGrid(const ProceduralDesc& desc) {
  initializeOpenVdb();
  if (!(desc.voxelSize > 0.0)) throw SceneError("procedural volume: voxelSize must be > 0");
  if (desc.integer())
    return fill<openvdb::Int64Grid>(desc, [](double v) { return std::int64_t(std::llround(v)); });
  return fill<openvdb::FloatGrid>(desc, [](double v) { return float(v); });
}

}  // namespace mfrt::volume
