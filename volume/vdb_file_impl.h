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
/// `uniqueNames`, when given, receives each grid's unique name as stored in its descriptor
/// (file order; a repeated name carries OpenVDB's suffix), which io::File's readGrid takes.
void checkVdbStructure(std::istream& in, std::uint64_t size, const std::string& path,
                       std::vector<std::string>* uniqueNames = nullptr);

/// Every grid of the .vdb file at `path` in file (write) order, duplicates kept, read after
/// checkVdbStructure from a stream that throws at end of file; OpenVDB, iostream and
/// allocation errors become IoError naming the file.
std::vector<openvdb::GridBase::Ptr> readVdbGrids(const std::string& path);

/// readVdbGrids with every grid clipped to the inclusive index box `clip` (data-parallel
/// bricks, volume_partition.h): the topology read with delayed loading (readVdbTopology), then
/// clipGridToBox, so only the voxel values of the leaves that meet the box are ever read.
/// (.nvdb files are read whole, then clipped.)
std::vector<openvdb::GridBase::Ptr> readVdbGridsClipped(const std::string& path,
                                                        const openvdb::CoordBBox& clip);

/// Makes every voxel of `grid` outside the inclusive index box `box` inactive background, as
/// Tree::clip does, but without creating nodes: whole nodes outside become background tiles
/// (their values never read), leaves across the faces are clipped, tiles across the faces are
/// kept whole (a tile is one value; what it holds outside the box is still the grid's own).
void clipGridToBox(openvdb::GridBase& grid, const openvdb::CoordBBox& box);

/// The grids of `path` in file order with their topology (active voxel masks, tiles) but no
/// voxel values: io::File's delayed loading, buffers left in the (memory-mapped) file. Only
/// for counting active voxels; reading a value loads its leaf. (.nvdb: read whole.)
std::vector<openvdb::GridBase::Ptr> readVdbTopology(const std::string& path);

}  // namespace mfrt::volume
