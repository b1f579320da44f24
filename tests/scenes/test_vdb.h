// Writes small .vdb files for tests, so loader tests need no downloaded data.
#pragma once

#include <string>

namespace mfrt::testing {

/// Writes a file with a float grid "density" (a 4^3 block of 1.0 at the origin) and a
/// float grid "temperature" (0.5 on the same block).
void writeTestVdb(const std::string& path);

}  // namespace mfrt::testing
