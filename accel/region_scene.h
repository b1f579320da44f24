// The volume's occupied regions (boxes) as Embree user geometry, so that one traversal
// gives a ray its ordered, disjoint occupied intervals. Today the volume hands one box
// (its active bounds); empty-space skipping will hand the boxes of visible tree nodes.
#pragma once

#include <memory>
#include <vector>

#include "core/interval.h"
#include "core/math.h"
#include "core/ray.h"

namespace mfrt::accel {

class Device;

/// Immutable after construction; intervals() is thread-safe.
class RegionScene {
 public:
  /// `boxes` in world space; empty boxes are ignored.
  RegionScene(const Device& device, std::vector<Box3> boxes);
  ~RegionScene();
  RegionScene(const RegionScene&) = delete;
  RegionScene& operator=(const RegionScene&) = delete;

  /// Replaces `out` with the sorted, disjoint union of the ray's intervals through the
  /// boxes, clipped to [tMin, tMax]; overlapping or touching intervals are merged.
  /// Reuses `out`'s storage (keep one vector per thread to avoid allocation).
  void intervals(const core::Ray& ray, double tMin, double tMax,
                 std::vector<core::Interval>& out) const;

  std::size_t boxCount() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace mfrt::accel
