// libFuzzer harness: parseScene on arbitrary text. The scene's folder is an empty temp
// directory, so relative volume/mesh paths miss (IoError) instead of reading project data.
#include <cstdint>
#include <filesystem>
#include <string>

#include "core/errors.h"
#include "scenes/scene_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string folder = [] {
    const auto d = std::filesystem::temp_directory_path() / "mfrt_fuzz_scene";
    std::filesystem::create_directories(d);
    return d.string();
  }();
  try {
    mfrt::scenes::parseScene(std::string(reinterpret_cast<const char*>(data), size),
                             folder + "/fuzz.json");
  } catch (const mfrt::Error&) {
  }
  return 0;
}
