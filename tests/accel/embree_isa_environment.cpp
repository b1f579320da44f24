// The Embree ISA matrix: CTest runs the geometry tests once per ISA cap (MFRT_EMBREE_ISA,
// accel/device.h). Linked into those test programs, this environment skips every test when the
// CPU lacks the requested ISA (naming it) and checks that the device really runs a kernel of
// that width, so an AVX-512 machine also proves the AVX2 and SSE4.2 results.
#include <gtest/gtest.h>

#include <string>

#include "accel/device.h"

namespace {

/// True when this CPU can run Embree's kernels for `isa` (Embree's AVX-512 target is SKX).
bool cpuHas(const std::string& isa) {
  __builtin_cpu_init();
  if (isa == "sse4.2") return __builtin_cpu_supports("sse4.2");
  if (isa == "avx") return __builtin_cpu_supports("avx");
  if (isa == "avx2") return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (isa == "avx512")
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512cd") &&
           __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw") &&
           __builtin_cpu_supports("avx512vl");
  return false;
}

int expectedWidth(const std::string& isa) {
  if (isa == "avx512") return 16;
  if (isa == "avx" || isa == "avx2") return 8;
  return 4;
}

class EmbreeIsaEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    const std::string isa = mfrt::accel::Device::requestedIsa();
    if (isa.empty()) return;  // the CPU's own choice
    if (!cpuHas(isa)) GTEST_SKIP() << "Embree ISA " << isa << ": this CPU lacks it";
    const mfrt::accel::Device device;
    ASSERT_EQ(device.nativePacketWidth(), expectedWidth(isa))
        << "MFRT_EMBREE_ISA=" << isa << " did not select that ISA's kernels";
  }
};

::testing::Environment* const kEmbreeIsaEnvironment =
    ::testing::AddGlobalTestEnvironment(new EmbreeIsaEnvironment);

}  // namespace
