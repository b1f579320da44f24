// NanoVDB file IO on OpenVDB grids (private to mfrt::volume: OpenVDB types). See nanovdb_file.h.
#pragma once

#include <openvdb/openvdb.h>

#include <ostream>
#include <string>
#include <vector>

namespace mfrt::volume {

/// Every grid of the .nvdb file at `path`, in file order, as OpenVDB grids. The segment
/// headers are checked against the file size before anything is allocated, each grid is
/// validated by NanoVDB (structure and checksum) before it is converted; a corrupt, truncated
/// or foreign file is an IoError naming `path`, a compressed one (ZIP, Blosc: not in this
/// build) an UnsupportedError.
std::vector<openvdb::GridBase::Ptr> readNanoVdbGrids(const std::string& path);

/// Writes `grids` (float, double, int32, int64, vec3 or bool) as one uncompressed NanoVDB
/// segment with full checksums to `os` (any stream: staged in memory, no seeks on `os`);
/// `path` names the output in errors (UnsupportedError for other types). The caller checks
/// the stream.
void writeNanoVdbGrids(std::ostream& os, const openvdb::GridPtrVec& grids, const std::string& path);

}  // namespace mfrt::volume
