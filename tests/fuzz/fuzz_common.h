// Shared helpers of the libFuzzer harnesses: the loaders take file paths, so each input is
// written to a per-process file in /dev/shm (or /tmp) first. Errors of the mfrt hierarchy are
// the expected outcome for bad input; anything else escaping, or a crash, is a finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace mfrt::fuzz {

/// Writes `size` bytes to a per-process temp file ending in `ext`; returns its path.
inline std::string writeTemp(const std::uint8_t* data, std::size_t size, const std::string& ext) {
  static const std::string dir =
      std::filesystem::exists("/dev/shm") ? std::string("/dev/shm") : std::string("/tmp");
  const std::string path = dir + "/mfrt_fuzz_" + std::to_string(::getpid()) + ext;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size) std::fwrite(data, 1, size, f);
  std::fclose(f);
  return path;
}

}  // namespace mfrt::fuzz
