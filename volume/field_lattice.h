// Private to volume/*.cpp: fields whose index-to-world transforms differ (issue 18: a density
// at one resolution and a temperature at half of it, grids placed at different origins). The
// volume's first field fixes the reference lattice (march steps in voxels, block ranges,
// extinction bounds); a field on another lattice is sampled at its own index point for the
// same world point, p_f = A p + b, an affine map composed once at load. Fields on the
// reference lattice are never mapped, so their reads keep their bits.
#pragma once

#include <openvdb/openvdb.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/math.h"

namespace mfrt::volume {

/// The affine map from one lattice's index space to another's (the reference's to a field's,
/// or back). Immutable value; identity() when the transforms are equal.
class LatticeMap {
 public:
  LatticeMap() = default;
  /// p_to = to.worldToIndex(from.indexToWorld(p_from)), composed in double.
  LatticeMap(const openvdb::math::Transform& from, const openvdb::math::Transform& to) {
    m_identity = from == to;
    if (m_identity) return;
    const auto map = [&](const openvdb::Vec3d& p) { return to.worldToIndex(from.indexToWorld(p)); };
    m_offset = map(openvdb::Vec3d(0.0));
    for (int j = 0; j < 3; ++j) {
      openvdb::Vec3d e(0.0);
      e[j] = 1.0;
      m_column[j] = map(e) - m_offset;
    }
  }

  bool identity() const { return m_identity; }

  /// The index point of p (index space of `from`) in the index space of `to`.
  openvdb::Vec3d operator()(const openvdb::Vec3d& p) const {
    return m_offset + p.x() * m_column[0] + p.y() * m_column[1] + p.z() * m_column[2];
  }
  /// The image of index-space vector v (no offset).
  openvdb::Vec3d vector(const openvdb::Vec3d& v) const {
    return v.x() * m_column[0] + v.y() * m_column[1] + v.z() * m_column[2];
  }

 private:
  bool m_identity = true;
  openvdb::Vec3d m_offset{0.0};
  openvdb::Vec3d m_column[3] = {openvdb::Vec3d(1, 0, 0), openvdb::Vec3d(0, 1, 0), openvdb::Vec3d(0, 0, 1)};
};

/// The reference cells whose samples can read a voxel of `voxels` (a box of a field's index
/// space; `toReference` maps the field's index space to the reference's): a sample reads
/// voxels floor(q) and floor(q) + 1 at its field point q, so the points that read the box lie
/// in (min - 1, max + 1); their reference images' cells floor(p), as an inclusive box (widened
/// by a thousandth of a voxel against rounding of the maps).
inline openvdb::CoordBBox referenceCellsReading(const openvdb::CoordBBox& voxels, const LatticeMap& toReference) {
  constexpr double kSlack = 1e-3;
  openvdb::Vec3d lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (int corner = 0; corner < 8; ++corner) {
    openvdb::Vec3d q;
    for (int a = 0; a < 3; ++a)
      q[a] = (corner >> a & 1) ? voxels.max()[a] + 1.0 + kSlack : voxels.min()[a] - 1.0 - kSlack;
    const openvdb::Vec3d p = toReference(q);
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  const auto cell = [](double v) { return int(std::floor(std::clamp(v, -1e9, 1e9))); };
  return openvdb::CoordBBox(openvdb::Coord(cell(lo.x()), cell(lo.y()), cell(lo.z())),
                            openvdb::Coord(cell(hi.x()), cell(hi.y()), cell(hi.z())));
}

}  // namespace mfrt::volume
