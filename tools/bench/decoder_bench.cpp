// Decoded samples per second of the volume sampling path: the single-field 1D transfer
// function (trilinear + one table, the fast path) against the eq. (1) decoder with 1, 2
// and 4 fields in both classification orders. Rays cross procedural blob fields (voxel
// 0.03) at a half-voxel step with early termination off, so every sample is decoded.
// Run: build/tools/bench/mfrt_decoder_bench [--benchmark_min_time=1]
#include <benchmark/benchmark.h>

#include <memory>

#include "volume/volume.h"
#include "volume/volume_classifier.h"
#include "volume/volume_integrator.h"

namespace mfrt::volume {
namespace {

std::shared_ptr<const Volume> benchVolume() {
  static const std::shared_ptr<const Volume> v = [] {
    VolumeBuilder b;
    const DVec3 centres[4] = {{-0.2, 0, 0}, {0.2, 0, 0}, {0, 0.2, 0}, {0, -0.2, 0.1}};
    for (int i = 0; i < 4; ++i) {
      FieldDesc f;
      f.name = "f" + std::to_string(i);
      ProceduralDesc p;
      p.voxelSize = 0.03;
      p.cutoff = 0.01;
      p.blobs = {{centres[i], 0.45, 1.0}};
      f.procedural = p;
      b.add(f);
    }
    return b.build();
  }();
  return v;
}

LookupTable table(const Vec3& rgb) {
  return LookupTable::fromControlPoints(0.0, 1.0, std::vector<LookupTable::ColorPoint>{{0.0, rgb}},
                                        std::vector<LookupTable::OpacityPoint>{{0.0, 0.0f}, {1.0, 0.02f}});
}

void decodeRays(benchmark::State& state, int fields, ClassificationOrder order) {
  const auto volume = benchVolume();
  CascadedDecoder::Tables t;
  std::array<int, 4> slots{-1, -1, -1, -1};
  const Vec3 colours[4] = {{1, 0.2f, 0.1f}, {0.1f, 0.3f, 1}, {0.2f, 1, 0.2f}, {1, 1, 1}};
  for (int i = 0; i < fields; ++i) {
    t[std::size_t(i)] = table(colours[i]);
    slots[std::size_t(i)] = i;
  }
  const VolumeClassifier classifier(*volume, std::make_shared<CascadedDecoder>(
                                                 t, RgbaOperator::maxColorComplementAlpha(),
                                                 RgbaOperator::maxColorComplementAlpha(),
                                                 RgbaOperator::maxColorComplementAlpha()),
                                    slots, order);
  VolumeIntegrator integrator(*volume, classifier, OpticalModel{OpticalModel::Kind::Opacity, 0.03, 1.0});
  core::MarchSettings settings;
  settings.step = 0.015;
  settings.terminationTransparency = 0.0;
  std::uint64_t samples = 0;
  int k = 0;
  for (auto _ : state) {
    core::Ray ray;
    ray.origin = DVec3(-1.0, -0.4 + 0.8 * ((k * 37) % 101) / 100.0, -0.4 + 0.8 * ((k * 61) % 103) / 102.0);
    ray.direction = DVec3(1.0, 0.0, 0.0);
    ++k;
    core::FrontToBack acc;
    core::RayCounters counters;
    integrator.integrate(ray, core::Interval{0.2, 1.8}, settings, acc, counters);
    benchmark::DoNotOptimize(acc);
    samples += counters.samples;
  }
  state.counters["samples/s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
  state.SetLabel(integrator.usesSingleFieldPath() ? "1D transfer function (fast path)" : "decoder");
}

void BM_TransferFunction1D(benchmark::State& s) { decodeRays(s, 1, ClassificationOrder::InterpolateThenClassify); }
void BM_Decoder1_ClassifyThenInterpolate(benchmark::State& s) { decodeRays(s, 1, ClassificationOrder::ClassifyThenInterpolate); }
void BM_Decoder2_InterpolateThenClassify(benchmark::State& s) { decodeRays(s, 2, ClassificationOrder::InterpolateThenClassify); }
void BM_Decoder2_ClassifyThenInterpolate(benchmark::State& s) { decodeRays(s, 2, ClassificationOrder::ClassifyThenInterpolate); }
void BM_Decoder4_InterpolateThenClassify(benchmark::State& s) { decodeRays(s, 4, ClassificationOrder::InterpolateThenClassify); }
void BM_Decoder4_ClassifyThenInterpolate(benchmark::State& s) { decodeRays(s, 4, ClassificationOrder::ClassifyThenInterpolate); }
BENCHMARK(BM_TransferFunction1D);
BENCHMARK(BM_Decoder1_ClassifyThenInterpolate);
BENCHMARK(BM_Decoder2_InterpolateThenClassify);
BENCHMARK(BM_Decoder2_ClassifyThenInterpolate);
BENCHMARK(BM_Decoder4_InterpolateThenClassify);
BENCHMARK(BM_Decoder4_ClassifyThenInterpolate);

}  // namespace
}  // namespace mfrt::volume

BENCHMARK_MAIN();
