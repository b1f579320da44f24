// See volume_partition.h. One process-wide pointer: set by the MPI driver before a scene loads.
#include "volume/volume_partition.h"

#include <algorithm>

namespace mfrt::volume {
namespace {

std::shared_ptr<const VolumePartition> g_partition;
constexpr int kIndexLimit = 1 << 30;  // as core::KdBrick::kUnbounded

int clampIndex(long long v) { return int(std::clamp<long long>(v, -kIndexLimit, kIndexLimit)); }

}  // namespace

IVec3 VolumePartition::readLower() const {
  return IVec3(clampIndex((long long)lower.x - ghost), clampIndex((long long)lower.y - ghost),
               clampIndex((long long)lower.z - ghost));
}

IVec3 VolumePartition::readUpper() const {
  return IVec3(clampIndex((long long)upper.x - 1 + ghost), clampIndex((long long)upper.y - 1 + ghost),
               clampIndex((long long)upper.z - 1 + ghost));
}

void setVolumePartition(std::shared_ptr<const VolumePartition> partition) { g_partition = std::move(partition); }

std::shared_ptr<const VolumePartition> volumePartition() { return g_partition; }

}  // namespace mfrt::volume
