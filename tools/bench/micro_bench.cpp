// Micro-benchmarks of the pieces one pixel costs (not tests): the raw OpenVDB trilinear
// sampling floor, a full volume sample (sampling + classification + extinction) through
// the integrator on the same grid and rays, the NanoVDB trilinear floor, one front-to-back composite step, and the
// Embree queries (occupied intervals, closest surface). Items/s are samples or queries.
// Run: build/tools/bench/mfrt_micro_bench [--benchmark_min_time=0.5]
#include <benchmark/benchmark.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#include <nanovdb/util/OpenToNanoVDB.h>
#include <nanovdb/util/SampleFromVoxels.h>

#include <array>
#include <random>

#include "accel/device.h"
#include "accel/region_scene.h"
#include "accel/surface_scene.h"
#include "core/front_to_back.h"
#include "scenes/mesh_loader.h"
#include "volume/brick_grid.h"
#include "volume/cascaded_decoder.h"
#include "volume/openvdb_interop.h"
#include "volume/volume_classifier.h"
#include "volume/volume_integrator.h"

namespace mfrt {
namespace {

constexpr double kVoxel = 0.02;
constexpr int kRaysPerIteration = 64;

/// A dense Gaussian blob (radius 0.5) in a float grid of voxel 0.02: 100^3 active voxels.
openvdb::FloatGrid::Ptr blobGrid() {
  static openvdb::FloatGrid::Ptr grid = [] {
    openvdb::initialize();
    auto g = openvdb::FloatGrid::create(0.0f);
    g->setName("density");
    g->setTransform(openvdb::math::Transform::createLinearTransform(kVoxel));
    auto acc = g->getAccessor();
    for (int z = -50; z <= 50; ++z)
      for (int y = -50; y <= 50; ++y)
        for (int x = -50; x <= 50; ++x) {
          const double r2 = (x * x + y * y + z * z) * kVoxel * kVoxel;
          acc.setValue(openvdb::Coord(x, y, z), float(std::exp(-r2 / 0.25)));
        }
    return g;
  }();
  return grid;
}

/// Rays through the blob, origins on a sphere of radius 2 aimed near the centre.
std::vector<core::Ray> rays() {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<core::Ray> out;
  for (int i = 0; i < kRaysPerIteration; ++i) {
    const DVec3 o = 2.0 * glm::normalize(DVec3(u(rng), u(rng), u(rng)));
    const DVec3 target(0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng));
    out.push_back({o, glm::normalize(target - o)});
  }
  return out;
}

/// The raw-read floor: `read(x, y, z)` (index space) at half-voxel steps along every ray
/// through the blob, counted as items.
template <class Read>
void sampleAlongRays(benchmark::State& state, const Read& read) {
  const auto grid = blobGrid();
  const auto rs = rays();
  const double step = 0.5;  // voxels
  std::int64_t samples = 0;
  for (auto _ : state) {
    float sum = 0.0f;
    for (const core::Ray& r : rs) {
      const openvdb::Vec3d o = grid->transform().worldToIndex(openvdb::Vec3d(r.origin.x, r.origin.y, r.origin.z));
      for (double t = 50.0; t < 150.0; t += step) {  // index units through the blob
        sum += read(o.x() + t * r.direction.x, o.y() + t * r.direction.y, o.z() + t * r.direction.z);
        ++samples;
      }
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(samples);
}

void BM_RawOpenVdbTrilinear(benchmark::State& state) {
  auto acc = blobGrid()->getConstAccessor();
  sampleAlongRays(state, [&acc](double x, double y, double z) {
    return openvdb::tools::BoxSampler::sample(acc, openvdb::Vec3d(x, y, z));
  });
}
BENCHMARK(BM_RawOpenVdbTrilinear);

/// The same floor through NanoVDB (the read-only, pointer-free layout of the same grid).
void BM_RawNanoVdbTrilinear(benchmark::State& state) {
  const auto handle = nanovdb::openToNanoVDB(*blobGrid());
  auto acc = handle.grid<float>()->getAccessor();
  auto sampler = nanovdb::createSampler<1>(acc);
  sampleAlongRays(state, [&sampler](double x, double y, double z) {
    return sampler(nanovdb::Vec3f(float(x), float(y), float(z)));
  });
}
BENCHMARK(BM_RawNanoVdbTrilinear);

/// The same floor through mfrt's bricks (volume/brick_grid.h: block table, eight loads).
void BM_RawBrickTrilinear(benchmark::State& state) {
  const auto bricks = volume::BrickGrid::build(*blobGrid(), std::size_t{1} << 30);
  sampleAlongRays(state, [&bricks](double x, double y, double z) { return bricks->sample(x, y, z); });
}
BENCHMARK(BM_RawBrickTrilinear);

/// The integrator's samples along every ray through the blob at the raw reads' half-voxel
/// step (no early termination), counted as items and labelled with the kernel used.
void marchThroughBlob(benchmark::State& state, volume::VolumeIntegrator& integrator) {
  core::MarchSettings settings;
  settings.step = 0.5 * kVoxel;
  settings.terminationTransparency = 0.0;
  const auto rs = rays();
  std::int64_t samples = 0;
  for (auto _ : state) {
    for (const core::Ray& r : rs) {
      core::FrontToBack acc;
      core::RayCounters counters;
      integrator.integrate(r, {50.0 * kVoxel, 150.0 * kVoxel}, settings, acc, counters);
      samples += std::int64_t(counters.samples);
      benchmark::DoNotOptimize(acc.transparency());
    }
  }
  state.SetItemsProcessed(samples);
  state.SetLabel(integrator.kernelFeatures(settings).name());
}

/// A full unlit sample (reads, 1D table, memoised optics, linear-span composite) through the
/// integrator; argument 0: voxel reads from bricks (default), 1: NanoVDB (the landed reads);
/// argument 2 (simd): the packet kernel (volume/packet_march.h, the default where it applies:
/// fixed step, bricks, unlit or lit by the same field) or 0 for the scalar double kernel.
void BM_VolumeSampleThroughIntegrator(benchmark::State& state) {
  const auto volume = volume::volumeFromGrids({{"density", blobGrid()}});
  volume::CascadedDecoder::Tables tables;
  tables[0] = volume::LookupTable::fromControlPoints(
      0.0, 1.0, std::vector<volume::LookupTable::RgbaPoint>{{0.0, Vec4(0.2f, 0.4f, 1.0f, 0.0f)}, {1.0, Vec4(1.0f, 0.8f, 0.3f, 0.05f)}});
  const volume::VolumeClassifier classifier(*volume, std::make_shared<volume::CascadedDecoder>(tables),
                                            {0, -1, -1, -1}, volume::ClassificationOrder::InterpolateThenClassify);
  volume::OpticalModel model;
  model.opacityUnit = kVoxel;
  volume::VolumeIntegrator integrator(*volume, classifier, model);
  integrator.setVoxelReads(state.range(0) == 0 ? volume::VolumeIntegrator::VoxelReads::Bricks
                                               : volume::VolumeIntegrator::VoxelReads::NanoVdb);
  integrator.setPacketKernel(state.range(2) != 0);
  // Argument 1 of the lit variant: a headlight with normal-weighted modulation (eq. 14-15).
  core::Light light;
  volume::VolumeLighting lighting;
  if (state.range(1)) {
    lighting.lights = &light;
    lighting.lightCount = 1;
    integrator.setLighting(&lighting);
  }
  marchThroughBlob(state, integrator);
}
BENCHMARK(BM_VolumeSampleThroughIntegrator)
    ->ArgNames({"nanovdb", "lit", "simd"})
    ->Args({0, 0, 1})
    ->Args({0, 0, 0})
    ->Args({1, 0, 0})
    ->Args({0, 1, 1})
    ->Args({0, 1, 0})
    ->Args({1, 1, 0});

/// The eq. (1) decoder's unlit sample through the integrator on the same grid, rays and step
/// as the rows above, so its rate reads against the same raw-read floor in the same run:
/// argument 0, the fields decoded (1, 2 or 4 copies of the blob, one table each, combined by
/// max-colour / complement-alpha operators); argument 1, the classification order (0:
/// interpolate then classify, 1: classify then interpolate, Theorem 1). A single field in the
/// first order takes the 1D transfer-function path, the rows above.
void BM_DecoderSampleThroughIntegrator(benchmark::State& state) {
  const int fields = int(state.range(0));
  std::vector<std::pair<std::string, openvdb::GridBase::ConstPtr>> grids;
  for (int i = 0; i < fields; ++i) grids.emplace_back("f" + std::to_string(i), blobGrid());
  const auto volume = volume::volumeFromGrids(grids);
  volume::CascadedDecoder::Tables tables;
  std::array<int, 4> slots{-1, -1, -1, -1};
  const Vec3 colours[4] = {{1.0f, 0.2f, 0.1f}, {0.1f, 0.3f, 1.0f}, {0.2f, 1.0f, 0.2f}, {1.0f, 1.0f, 1.0f}};
  for (int i = 0; i < fields; ++i) {
    tables[std::size_t(i)] = volume::LookupTable::fromControlPoints(
        0.0, 1.0, std::vector<volume::LookupTable::RgbaPoint>{{0.0, Vec4(colours[i], 0.0f)}, {1.0, Vec4(colours[i], 0.05f)}});
    slots[std::size_t(i)] = i;
  }
  const auto op = volume::RgbaOperator::maxColorComplementAlpha();
  const volume::VolumeClassifier classifier(
      *volume, std::make_shared<volume::CascadedDecoder>(tables, op, op, op), slots,
      state.range(1) ? volume::ClassificationOrder::ClassifyThenInterpolate
                     : volume::ClassificationOrder::InterpolateThenClassify);
  volume::OpticalModel model;
  model.opacityUnit = kVoxel;
  volume::VolumeIntegrator integrator(*volume, classifier, model);
  marchThroughBlob(state, integrator);
}
BENCHMARK(BM_DecoderSampleThroughIntegrator)
    ->ArgNames({"fields", "classifyFirst"})
    ->Args({1, 1})
    ->Args({2, 0})
    ->Args({2, 1})
    ->Args({4, 0})
    ->Args({4, 1});

void BM_CompositeStep(benchmark::State& state) {
  std::vector<core::OpticalSample> samples(1024);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (auto& s : samples) s = {Vec3(float(u(rng))), 5.0 * u(rng)};
  for (auto _ : state) {
    core::FrontToBack acc;
    for (const auto& s : samples) acc.composite(s, 0.01);
    benchmark::DoNotOptimize(acc.color());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * 1024);
}
BENCHMARK(BM_CompositeStep);

void BM_IntervalQuery(benchmark::State& state) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Box3> boxes;
  for (int i = 0; i < state.range(0); ++i) {
    const DVec3 lo(u(rng), u(rng), u(rng));
    boxes.push_back({lo, lo + DVec3(0.16)});
  }
  accel::Device device;
  accel::RegionScene scene(device, boxes);
  const auto rs = rays();
  std::vector<core::Interval> out;
  for (auto _ : state)
    for (const core::Ray& r : rs) {
      scene.intervals(r, 0.0, 1e30, out);
      benchmark::DoNotOptimize(out.data());
    }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * kRaysPerIteration);
}
BENCHMARK(BM_IntervalQuery)->Arg(1)->Arg(100)->Arg(10000);

void BM_SurfaceQuery(benchmark::State& state) {
  const core::TriangleMesh torus = scenes::makeTorus(0.8, 0.2, 96, 48);
  accel::Device device;
  accel::SurfaceScene scene(device, {&torus});
  const auto rs = rays();
  for (auto _ : state)
    for (const core::Ray& r : rs) benchmark::DoNotOptimize(scene.intersect(r, 0.0, 1e30).t);
  state.SetItemsProcessed(std::int64_t(state.iterations()) * kRaysPerIteration);
}
BENCHMARK(BM_SurfaceQuery);

}  // namespace
}  // namespace mfrt

BENCHMARK_MAIN();
