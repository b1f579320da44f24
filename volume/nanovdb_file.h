// NanoVDB files (.nvdb, NanoVDB's own IO format, uncompressed): read wherever a .vdb is read
// (scene files, `mfrt info`), written by `mfrt convert -o X.nvdb`. A .nvdb keeps each grid's
// name, class, index-to-world transform, values and active states; OpenVDB grid metadata
// (units, creator, ...) has no place in it. NanoVDB types stay in nanovdb_file.cpp.
#pragma once

#include <string>

namespace mfrt::volume {

/// True when the file at `path` starts with NanoVDB's magic number (either byte order);
/// false for a missing or short file.
bool isNanoVdbFile(const std::string& path);

/// True for output paths that end in ".nvdb" (any case): `mfrt convert` writes NanoVDB there.
bool isNanoVdbPath(const std::string& path);

}  // namespace mfrt::volume
