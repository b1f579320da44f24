// libFuzzer harness: the volume loader on arbitrary bytes as a .vdb file: list the grids,
// then add every grid as a field by index (the path the scene loader takes) and build.
#include <cstdint>
#include <string>

#include "core/errors.h"
#include "fuzz_common.h"
#include "volume/volume.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = mfrt::fuzz::writeTemp(data, size, ".vdb");
  try {
    const auto names = mfrt::volume::VolumeBuilder::gridNames(path);
    mfrt::volume::VolumeBuilder builder;
    for (std::size_t i = 0; i < names.size() && i < 8; ++i) {
      mfrt::volume::FieldDesc desc;
      desc.name = "f" + std::to_string(i);
      desc.file = path;
      desc.gridIndex = int(i);
      try {
        builder.add(desc);
      } catch (const mfrt::SceneError&) {  // e.g. vec3 grid without a component
      } catch (const mfrt::UnsupportedError&) {
      }
    }
    if (!names.empty()) builder.build();
  } catch (const mfrt::Error&) {
  }
  return 0;
}
