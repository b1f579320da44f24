// Fields whose index-to-world transforms differ (issue 18): each is sampled at its own index
// point for the same world point. A density at half the resolution of the volume's reference
// lattice, and a colour field shifted by half a voxel, render as the same data resampled
// onto the reference lattice (exact resamplings: fine cells nest in coarse ones, and
// trilinear interpolation reproduces a linear field), and skipping stays conservative.
// Per-voxel classification across lattices is refused with the fields named.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include <unistd.h>

#include "core/errors.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "tests/volume/grid_files.h"
#include "volume/volume.h"
#include "volume/volume_partition.h"

namespace mfrt::scenes {
namespace {

namespace fs = std::filesystem;

const std::string& latticeDir() {
  static const std::string dir = [] {
    const fs::path d = fs::temp_directory_path() / ("mfrt_lattices_" + std::to_string(::getpid()));
    fs::create_directories(d);
    testing::writeLatticeVdbs(d.string());
    return d.string();
  }();
  return dir;
}

/// Fields in order (the first fixes the reference lattice): {name, file}. Colour from c
/// (linear in [0.2, 0.8]), opacity from d; 16-bit tables.
std::string latticeScene(const std::string& first, const std::string& firstFile, const std::string& second,
                         const std::string& secondFile, const char* order = "interpolateThenClassify") {
  return std::string(R"({
    "camera": {"position": [0.3, 0.4, 3.0], "lookAt": [0, 0, 0], "fovY": 45, "resolution": [40, 30]},
    "filter": {"samples": 1},
    "volume": {
      "fields": [{"name": ")") + first + R"(", "file": ")" + firstFile + R"(", "grid": ")" + first + R"("},
                 {"name": ")" + second + R"(", "file": ")" + secondFile + R"(", "grid": ")" + second + R"("}],
      "classification": ")" + order + R"(",
      "decoder": {
        "L0": {"field": "d", "table": {"range": [0, 1], "bits": 16, "rgba": [[0, 1, 1, 1, 0], [1, 1, 1, 1, 0.4]]}},
        "L1": {"field": "c", "table": {"range": [0, 1], "bits": 16, "rgba": [[0, 0, 1, 0, 1], [1, 1, 0, 0.5, 1]]}},
        "op10": ["first", "first", "first", "second"]
      }
    },
    "output": {"path": "x.exr"}
  })";
}

RenderResult renderText(const std::string& text) {
  const Scene scene = parseScene(text, latticeDir() + "/scene.json");
  return Renderer(scene).render(RenderOptions{2, 8, {}, 0.0});
}

/// Largest difference of any RGBA or T value, and how much of the frame is seen at all.
double largestDifference(const core::Film& a, const core::Film& b, double& coverage) {
  double worst = 0.0;
  coverage = 0.0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) {
      const Vec4 p = a.rgba(x, y), q = b.rgba(x, y);
      for (int k = 0; k < 4; ++k) worst = std::max(worst, double(std::abs(p[k] - q[k])));
      worst = std::max(worst, double(std::abs(a.transparency(x, y) - b.transparency(x, y))));
      coverage = std::max(coverage, double(p.w));
    }
  return worst;
}

// The only differences left are float rounding of the resampled voxels (about 1e-7), which
// can move a sample across a table entry: at 16 bits one entry is 1/65535 of the colour ramp
// (1.5e-5) or 0.4/65535 of the opacity, and a pixel sums few such samples (weights <= 1).
constexpr double kTolerance = 5e-5;

TEST(FieldLattices, HalfResolutionDensityRendersAsItsResamplingOnTheReferenceLattice) {
  // The coarse density is the mapped field here: it also feeds empty-space skipping, whose
  // block ranges must cover every reference block its voxels reach.
  const RenderResult mapped = renderText(latticeScene("c", "colour.vdb", "d", "density_coarse.vdb"));
  const RenderResult common = renderText(latticeScene("c", "colour.vdb", "d", "density_fine.vdb"));
  double coverage = 0.0;
  const double worst = largestDifference(mapped.film, common.film, coverage);
  EXPECT_LE(worst, kTolerance);
  EXPECT_GT(coverage, 0.5);  // the blob is seen, densely
  EXPECT_GT(mapped.stats.skippedBlocks, 0u);  // skipping was on and skipped something
  // Skipping off gives the same image bit for bit: the ranges of the mapped field were conservative.
  const Scene off = parseScene(latticeScene("c", "colour.vdb", "d", "density_coarse.vdb"), latticeDir() + "/scene.json");
  Scene noSkip = off;
  noSkip.integrator.emptySpaceSkipping = EmptySpaceSkipping::Off;
  const RenderResult unskipped = Renderer(noSkip).render(RenderOptions{2, 8, {}, 0.0});
  double ignored = 0.0;
  EXPECT_EQ(largestDifference(mapped.film, unskipped.film, ignored), 0.0);
}

TEST(FieldLattices, ColourShiftedByHalfAVoxelRendersAsTheSameLinearFieldUnshifted) {
  const RenderResult mapped = renderText(latticeScene("d", "density_fine.vdb", "c", "colour_shifted.vdb"));
  const RenderResult common = renderText(latticeScene("d", "density_fine.vdb", "c", "colour.vdb"));
  double coverage = 0.0;
  EXPECT_LE(largestDifference(mapped.film, common.film, coverage), kTolerance);
  EXPECT_GT(coverage, 0.5);
}

TEST(FieldLattices, PerVoxelClassificationAcrossLatticesIsRefusedNamingBoth) {
  for (const char* order : {"classifyThenInterpolate"}) {
    try {
      parseScene(latticeScene("c", "colour.vdb", "d", "density_coarse.vdb", order), latticeDir() + "/scene.json");
      FAIL() << "no error";
    } catch (const UnsupportedError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("/volume/decoder"), std::string::npos) << what;
      EXPECT_NE(what.find("field 'd' (voxel size [0.1, 0.1, 0.1])"), std::string::npos) << what;
      EXPECT_NE(what.find("than field 'c' (voxel size [0.05, 0.05, 0.05]"), std::string::npos) << what;
      EXPECT_NE(what.find("interpolateThenClassify"), std::string::npos) << what;
    }
  }
}

// A rank of a data-parallel render clips every file to its brick of the reference lattice,
// the wrong box for a field on another lattice: refused, naming the field and the way out.
TEST(FieldLattices, DataParallelBricksRefuseAFieldOnAnotherLattice) {
  auto part = std::make_shared<volume::VolumePartition>();
  part->lower = IVec3(-8);
  part->upper = IVec3(8);
  volume::setVolumePartition(part);
  try {
    parseScene(latticeScene("d", "density_fine.vdb", "c", "colour_shifted.vdb"), latticeDir() + "/scene.json");
    ADD_FAILURE() << "no error";
  } catch (const UnsupportedError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("colour_shifted.vdb"), std::string::npos) << what;
    EXPECT_NE(what.find("--distribute image"), std::string::npos) << what;
  }
  // The same fields on one lattice load under the partition.
  EXPECT_NO_THROW(parseScene(latticeScene("d", "density_fine.vdb", "c", "colour.vdb"), latticeDir() + "/scene.json"));
  volume::setVolumePartition(nullptr);
}

}  // namespace
}  // namespace mfrt::scenes
