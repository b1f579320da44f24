// Helpers shared by the hard-case tests: scene text, temp paths, small .vdb writers and
// running the mfrt binary. Test-only; OpenVDB is used directly to make hostile grids.
#pragma once

#include <cstdint>
#include <string>

#include "core/film.h"
#include "scenes/renderer.h"
#include "tests/support/films.h"

namespace mfrt::hardcases {

/// A fresh directory under the system temp dir, unique per test process and `name`.
std::string tempDir(const std::string& name);
/// Writes `text` to `path` (binary).
void writeFile(const std::string& path, const std::string& text);
/// Reads a whole file (binary); empty when missing.
std::string readFile(const std::string& path);
/// FNV-1a over a film's rgba and transparency buffers, bit for bit (tests/support/films.h).
using testing::hashFilm;

/// Render options for one thread.
inline scenes::RenderOptions oneThread() {
  scenes::RenderOptions o;
  o.threads = 1;
  return o;
}

/// Runs `command` through the shell; returns its exit code, stdout+stderr in `output`.
int run(const std::string& command, std::string& output);

}  // namespace mfrt::hardcases
