// libFuzzer harness: `mfrt convert`'s readers (volume::convertToVdb) on arbitrary bytes. The
// first byte picks the reader: even = a NIfTI-1/2 single file (.nii) of the remaining bytes,
// odd = a raw file whose layout (dims 1..16 each, voxel type, byte order, header bytes,
// spacing, --float, background) comes from the next six bytes. Memory is limited to 256 MiB
// (--max-memory), so a header claiming gigabytes must be refused, not allocated.
#include <cstdint>
#include <string>

#include "core/errors.h"
#include "core/memory_budget.h"
#include "fuzz_common.h"
#include "volume/volume_convert.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace mfrt::volume;
  if (size < 1) return 0;
  static const bool limited = [] {
    mfrt::core::setMemoryLimit(std::uint64_t(256) << 20);
    return true;
  }();
  (void)limited;
  ConvertOptions options;
  std::string path;
  if ((data[0] & 1) == 0) {
    path = mfrt::fuzz::writeTemp(data + 1, size - 1, ".nii");
    options.forceFloat = (data[0] & 2) != 0;
  } else {
    if (size < 7) return 0;
    options.hasRawLayout = true;
    RawLayout& raw = options.raw;
    raw.dims = mfrt::IVec3(1 + (data[1] & 15), 1 + (data[1] >> 4), 1 + (data[2] & 15));
    raw.type = RawVoxelType((data[2] >> 4) % 8);
    raw.bigEndian = (data[3] & 1) != 0;
    raw.headerBytes = data[3] >> 4;
    raw.spacing = mfrt::DVec3(data[4] == 0 ? 0.0 : 256.0 / data[4], 1.0, data[4] & 1 ? -1.0 : 1.0);
    options.forceFloat = (data[5] & 1) != 0;
    options.background = double(std::int8_t(data[6]));
    path = mfrt::fuzz::writeTemp(data + 7, size - 7, ".raw");
  }
  static const std::string out = path.substr(0, path.find_last_of('.')) + "_out.vdb";
  try {
    convertToVdb({ConvertInput{"d", path}}, out, options);
  } catch (const mfrt::Error&) {
  }
  return 0;
}
