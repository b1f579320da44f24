// Issue 21's paper estimate (docs/distributed.md): the k-d brick decomposition of a real
// volume's node layout scaled up to about 2048^3, at many ranks, without rendering. Each 8^3
// block of the file becomes split^3 blocks of scale*8/split voxels (its active voxels spread
// evenly over them), so the occupancy pattern is the file's and the tree may split inside a
// scaled block. Prints the load balance (active voxels per brick) and, for an orthographic view
// along z of an image covering the volume, each brick's footprint (pixels its tight box covers)
// and the bytes compositing moves: direct send of the footprints, and of the whole image
// (what mfrt's --distribute data sends now). Usage:
//   mfrt_kd_scaling FILE.vdb GRID SCALE SPLIT IMAGE_EDGE RANKS...
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/kd_decomposition.h"
#include "volume/volume.h"
#include "volume/volume_layout.h"

using namespace mfrt;

int main(int argc, char** argv) {
  if (argc < 7) {
    std::fprintf(stderr, "usage: %s FILE.vdb GRID SCALE SPLIT IMAGE_EDGE RANKS...\n", argv[0]);
    return 2;
  }
  volume::FieldDesc desc;
  desc.name = "f";
  desc.file = argv[1];
  desc.grid = argv[2];
  const int scale = std::atoi(argv[3]), split = std::atoi(argv[4]), image = std::atoi(argv[5]);
  const auto vol = volume::makeSingleFieldVolume(desc);
  const volume::OccupiedLayout layout = volume::occupiedLayout(*vol);
  const int edge = volume::OccupiedLayout::kBlockSize * scale / split;  // voxels per scaled block
  if (edge * split != volume::OccupiedLayout::kBlockSize * scale) {
    std::fprintf(stderr, "8 * SCALE must be a multiple of SPLIT\n");
    return 2;
  }
  IVec3 lo(1 << 30), hi(-(1 << 30));
  std::uint64_t sourceVoxels = 0;
  for (const auto& b : layout.blocks) {
    lo = glm::min(lo, b.origin);
    hi = glm::max(hi, b.origin + IVec3(8));
    sourceVoxels += b.weight;
  }
  std::vector<core::WeightedBlock> blocks;
  const std::uint64_t per = std::uint64_t(scale) * scale * scale;
  for (const auto& b : layout.blocks) {
    const IVec3 o = (b.origin - lo) * scale;
    const std::uint64_t w = b.weight * per / (std::uint64_t(split) * split * split);
    for (int z = 0; z < split; ++z)
      for (int y = 0; y < split; ++y)
        for (int x = 0; x < split; ++x) blocks.push_back({o + IVec3(x, y, z) * edge, w});
  }
  const IVec3 extent = (hi - lo) * scale;
  std::uint64_t total = 0;
  for (const auto& b : blocks) total += b.weight;
  std::printf("source %s: %zu blocks, %llu active voxels, extent %d x %d x %d voxels\n", argv[1],
              layout.blocks.size(), (unsigned long long)sourceVoxels, hi.x - lo.x, hi.y - lo.y, hi.z - lo.z);
  std::printf("scaled x%d: %zu blocks of %d^3, %.3g active voxels, extent %d x %d x %d voxels\n", scale,
              blocks.size(), edge, double(total), extent.x, extent.y, extent.z);
  std::printf("| ranks | max/mean active voxels | min/mean | footprint pixels summed / image | direct send of footprints (16 B/px) | direct send of whole image (mfrt now, 56 B/ray) |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (int a = 6; a < argc; ++a) {
    const int n = std::atoi(argv[a]);
    const core::KdDecomposition kd = core::KdDecomposition::build(blocks, edge, n);
    std::uint64_t most = 0, least = ~0ull;
    double footprint = 0.0;
    for (const core::KdBrick& b : kd.bricks()) {
      most = std::max(most, b.weight);
      least = std::min(least, b.weight);
      if (b.blocks == 0) continue;
      // Orthographic along z, the image spanning the volume's larger x-y extent.
      const double span = double(std::max(extent.x, extent.y));
      const double px = double(b.blocksUpper.x - b.blocksLower.x) / span * image;
      const double py = double(b.blocksUpper.y - b.blocksLower.y) / span * image;
      footprint += px * py;
    }
    const double mean = double(total) / n;
    const double pixels = double(image) * image;
    std::printf("| %d | %.3f | %.3f | %.2f | %.1f MiB | %.1f GiB |\n", n, double(most) / mean, double(least) / mean,
                footprint / pixels, footprint * 16.0 / (1 << 20), n * pixels * 56.0 / (1 << 30));
  }
  return 0;
}
