// libFuzzer harness: loadMeshFile on arbitrary bytes. The first byte picks the extension
// (even: .obj, odd: .ply) so one corpus covers both of the formats the scenes use.
#include <cstdint>
#include <string>

#include "core/errors.h"
#include "fuzz_common.h"
#include "scenes/mesh_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string path = mfrt::fuzz::writeTemp(data + 1, size - 1, (data[0] & 1) ? ".ply" : ".obj");
  try {
    mfrt::scenes::loadMeshFile(path);
  } catch (const mfrt::Error&) {
  }
  return 0;
}
