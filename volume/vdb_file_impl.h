// Reading .vdb files with a structure check first (private to mfrt::volume: OpenVDB types).
// OpenVDB allocates sizes it reads from the file (strings, metadata blobs, descriptor
// vectors) before it can know they are wrong; checkVdbStructure walks the same structure
// and refuses a length, count or offset that the file's size cannot hold, so a corrupt file
// gives an IoError instead of a multi-gigabyte allocation or (a raw blosc/zip chunk longer
// than its node's buffer, which OpenVDB 10.0.1 reads before it checks) a heap overflow.
// What it does not cover is in tests/hardcases/README.md (case 19).
#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>
#include <istream>
#include <string>
#include <vector>

namespace mfrt::volume {

/// Walks the header, the file metadata, the grid descriptors and each grid's compression
/// flags, metadata and transform type name of the .vdb data in `in` (`size` bytes), checking
/// every length and count against the bytes left and the descriptors' stream offsets against
/// the file, and walks the tree (topology, then buffers) of each grid of a standard 5-4-3 type
/// (format version 222 on), refusing any chunk an OpenVDB node buffer cannot take exactly (see
/// vdb_file.cpp, TreeWalker); throws IoError naming `path` (and the grid, for the tree) and the
/// byte position on the first violation. Leaves `in` at an unspecified position (clear and
/// seek before reading it again).
void checkVdbStructure(std::istream& in, std::uint64_t size, const std::string& path);

/// Every grid of the .vdb file at `path` in file (write) order, duplicates kept, read after
/// checkVdbStructure from a stream that throws at end of file; OpenVDB, iostream and
/// allocation errors become IoError naming the file.
std::vector<openvdb::GridBase::Ptr> readVdbGrids(const std::string& path);

}  // namespace mfrt::volume
