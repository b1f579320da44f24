// .vdb reading behind a structure check; see vdb_file_impl.h. The layout mirrored here is
// OpenVDB's io::Archive / io::Stream reading order (file format versions 213-224): header,
// file MetaMap, grid count, then per grid a GridDescriptor followed by the grid (compression
// flags, MetaMap, transform, tree).
#include "volume/vdb_file_impl.h"

#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/io/Stream.h>
#include <openvdb/points/StreamCompression.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <new>

#include "core/errors.h"

namespace mfrt::volume {
namespace {

constexpr std::uint32_t kOldestVersion = openvdb::OPENVDB_FILE_VERSION_ROOTNODE_MAP;  // 213
constexpr std::size_t kUuidChars = 36;  // ASCII, from format version 218 on
constexpr std::uint32_t kNoCompressedSizes = std::numeric_limits<std::uint32_t>::max();
/// Smallest share of the file a leaf node takes: its 64-byte value mask in the buffers.
constexpr std::uint64_t kLeafMaskBytes = 64;

/// Sequential reads with the position and the bytes left; any length beyond them is corrupt.
class Reader {
 public:
  Reader(std::istream& in, std::uint64_t size, const std::string& path)
      : m_in(in), m_size(size), m_path(path) {}

  std::uint64_t pos() const { return m_pos; }
  std::uint64_t left() const { return m_size - m_pos; }
  std::uint64_t size() const { return m_size; }

  [[noreturn]] void fail(const std::string& what) const {
    throw IoError(m_path + ": corrupt or truncated .vdb file: " + what + " (at byte " +
                  std::to_string(m_pos) + " of " + std::to_string(m_size) + ")");
  }

  void need(std::uint64_t n, const std::string& what) const {
    if (n > left())
      fail(what + " claims " + std::to_string(n) + " bytes, " + std::to_string(left()) +
           " are left");
  }

  template <class T>
  T value(const char* what) {
    need(sizeof(T), what);
    T v{};
    m_in.read(reinterpret_cast<char*>(&v), sizeof(T));
    if (!m_in) fail(std::string("cannot read ") + what);
    m_pos += sizeof(T);
    return v;
  }

  std::string bytes(std::uint64_t n, const std::string& what) {
    need(n, what);
    std::string s(std::size_t(n), '\0');
    if (n) m_in.read(s.data(), std::streamsize(n));
    if (!m_in) fail("cannot read " + what);
    m_pos += n;
    return s;
  }

  void skip(std::uint64_t n, const std::string& what) {
    need(n, what);
    m_in.seekg(std::streamoff(n), std::ios::cur);
    if (!m_in) fail("cannot seek past " + what);
    m_pos += n;
  }

  /// An OpenVDB string (uint32 length, bytes); returns at most `keep` bytes of it.
  std::string string(const char* what, std::uint64_t keep = 256) {
    const std::uint32_t n = value<std::uint32_t>(what);
    if (n <= keep) return bytes(n, what);
    skip(n, what);
    return {};
  }

  /// Skips an OpenVDB string; returns its length.
  std::uint32_t skipString(const char* what) {
    const std::uint32_t n = value<std::uint32_t>(what);
    skip(n, what);
    return n;
  }

  void seek(std::uint64_t p, const char* what) {
    if (p > m_size) fail(std::string(what) + " points past the end of the file");
    m_in.clear();
    m_in.seekg(std::streamoff(p), std::ios::beg);
    if (!m_in) fail(std::string("cannot seek to ") + what);
    m_pos = p;
  }

 private:
  std::istream& m_in;
  std::uint64_t m_size;
  const std::string& m_path;
  std::uint64_t m_pos = 0;
};

/// io::DelayedLoadMetadata::readValue: a leaf count, a (blosc or raw) int8 mask per leaf and
/// optionally (blosc or raw) int64 compressed sizes per leaf, each vector resized to the count.
void checkDelayedLoad(Reader& r, std::uint32_t numBytes) {
  if (numBytes == 0) return;
  const std::uint64_t start = r.pos();
  r.need(numBytes, "delayed-load metadata");
  const std::uint32_t count = r.value<std::uint32_t>("delayed-load leaf count");
  // One entry per leaf node; every leaf stores at least its value mask later in the file.
  if (std::uint64_t(count) * kLeafMaskBytes > r.size())
    r.fail("delayed-load metadata claims " + std::to_string(count) + " leaf nodes");
  const auto vectorOf = [&](std::uint32_t bytes, std::uint64_t elementSize, const char* what) {
    if (bytes == 0) {
      r.skip(std::uint64_t(count) * elementSize, what);
      return;
    }
    // A blosc chunk: its 16-byte header's uncompressed size (OpenVDB reserves that much) is
    // the vector's, or BLOSC_PAD_BYTES for a small vector padded with zeros before compression.
    if (bytes < 16) r.fail(std::string(what) + ": blosc chunk shorter than its header");
    const std::string header = r.bytes(16, what);
    std::uint32_t nbytes = 0;
    std::memcpy(&nbytes, header.data() + 4, 4);
    const std::uint64_t want = std::uint64_t(count) * elementSize;
    if (nbytes < want ||
        nbytes > std::max<std::uint64_t>(want, openvdb::compression::BLOSC_PAD_BYTES))
      r.fail(std::string(what) + ": blosc chunk of " + std::to_string(nbytes) +
             " bytes for " + std::to_string(count) + " leaf nodes");
    r.skip(bytes - 16, what);
  };
  vectorOf(r.value<std::uint32_t>("delayed-load mask size"), 1, "delayed-load masks");
  const std::uint32_t sizes = r.value<std::uint32_t>("delayed-load sizes size");
  if (sizes != kNoCompressedSizes) vectorOf(sizes, 8, "delayed-load compressed sizes");
  const std::uint64_t used = r.pos() - start;
  if (used < numBytes) r.skip(numBytes - used, "delayed-load metadata");
}

/// MetaMap::readMeta: a count, then name, type name, byte count and value per entry. Registered
/// fixed-size types read their own size (TypedMetadata ignores the byte count), strings and
/// unknown types the byte count.
void checkMetaMap(Reader& r, const char* what) {
  const std::uint32_t count = r.value<std::uint32_t>(what);
  // Each entry takes at least 12 bytes (two empty strings and a byte count).
  if (std::uint64_t(count) * 12 > r.left())
    r.fail(std::string(what) + ": " + std::to_string(count) + " entries cannot fit");
  for (std::uint32_t i = 0; i < count; ++i) {
    r.string("metadata name", 0);
    const std::string type = r.string("metadata type name");
    const std::uint32_t numBytes = r.value<std::uint32_t>("metadata size");
    if (type == openvdb::io::DelayedLoadMetadata::staticTypeName() &&
        openvdb::Metadata::isRegisteredType(type)) {
      checkDelayedLoad(r, numBytes);
    } else if (type != openvdb::StringMetadata::staticTypeName() &&
               openvdb::Metadata::isRegisteredType(type)) {
      r.skip(openvdb::Metadata::createMetadata(type)->size(), "metadata value");
    } else {
      r.skip(numBytes, "metadata value");
    }
  }
}

}  // namespace

void checkVdbStructure(std::istream& in, std::uint64_t size, const std::string& path) {
  Reader r(in, size, path);
  if (size < 8 || r.value<std::int64_t>("magic number") != openvdb::OPENVDB_MAGIC)
    throw IoError(path + ": not a .vdb file (wrong magic number)");
  const std::uint32_t version = r.value<std::uint32_t>("file format version");
  if (version < kOldestVersion)
    throw IoError(path + ": .vdb file format version " + std::to_string(version) +
                  " is older than the oldest supported (" + std::to_string(kOldestVersion) +
                  ") or the file is corrupt");
  r.skip(8, "library version");
  bool hasOffsets = r.value<std::uint8_t>("grid offsets flag") != 0;
  if (version >= openvdb::OPENVDB_FILE_VERSION_SELECTIVE_COMPRESSION &&
      version < openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION)
    r.skip(1, "compression flag");
  r.skip(version >= openvdb::OPENVDB_FILE_VERSION_BOOST_UUID ? kUuidChars : 16, "uuid");
  checkMetaMap(r, "file metadata count");
  const std::int32_t gridCount = r.value<std::int32_t>("grid count");
  // A descriptor alone takes 3 strings and 3 offsets (36 bytes).
  if (gridCount < 0 || std::uint64_t(gridCount) * 36 > r.left())
    r.fail("grid count " + std::to_string(gridCount) + " cannot fit");
  for (std::int32_t g = 0; g < gridCount; ++g) {
    // GridDescriptor::read.
    r.string("grid name", 0);
    r.string("grid type name");
    // An instance (a grid sharing an earlier grid's tree) has no tree and no block position.
    const bool instance = version >= openvdb::OPENVDB_FILE_VERSION_GRID_INSTANCING &&
                          r.skipString("instance parent name") > 0;
    const auto gridPos = r.value<std::int64_t>("grid position");
    auto blockPos = r.value<std::int64_t>("grid block position");
    const auto endPos = r.value<std::int64_t>("grid end position");
    const auto here = std::int64_t(r.pos());
    if (instance && blockPos == 0) blockPos = endPos;
    if (hasOffsets) {
      // io::File seeks to these; written by a seekable stream they bracket the grid exactly.
      if (gridPos != here || blockPos < gridPos || endPos < blockPos ||
          std::uint64_t(endPos) > size)
        r.fail("grid " + std::to_string(g) + " has inconsistent stream offsets (grid " +
               std::to_string(gridPos) + ", blocks " + std::to_string(blockPos) + ", end " +
               std::to_string(endPos) + ")");
    }
    // Archive::readGrid up to the tree: compression flags, metadata, transform type name.
    if (version >= openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION)
      r.skip(4, "grid compression flags");
    checkMetaMap(r, "grid metadata count");
    r.string("transform type name");
    if (!hasOffsets) break;  // without offsets the tree's end (the next grid) is unknown
    if (r.pos() > std::uint64_t(blockPos)) r.fail("grid header runs past its tree");
    r.seek(std::uint64_t(endPos), "grid end position");
  }
}

std::vector<openvdb::GridBase::Ptr> readVdbGrids(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw IoError(path + ": cannot read volume file: " + ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open volume file");
  std::vector<openvdb::GridBase::Ptr> out;
  try {
    checkVdbStructure(in, size, path);
    in.clear();
    in.seekg(0);
    // Reading past the end throws: a count that outruns the data stops at the file's end
    // instead of looping over a failed stream.
    in.exceptions(std::ios::badbit | std::ios::failbit | std::ios::eofbit);
    // io::Stream keeps the grids in file (write) order, duplicates included;
    // io::File::getGrids() would sort them by name. Indices follow `mfrt info`.
    openvdb::io::Stream stream(in, /*delayLoad=*/false);
    if (openvdb::GridPtrVecPtr grids = stream.getGrids()) out.assign(grids->begin(), grids->end());
  } catch (const Error&) {
    throw;
  } catch (const openvdb::Exception& e) {
    throw IoError(path + ": cannot read OpenVDB file: " + e.what());
  } catch (const std::ios_base::failure&) {
    throw IoError(path + ": cannot read OpenVDB file: truncated or corrupt (read past the end)");
  } catch (const std::bad_alloc&) {
    throw IoError(path + ": cannot read OpenVDB file (corrupt?): it claims more memory than "
                         "is available");
  } catch (const std::exception& e) {
    // Corrupt headers can make OpenVDB/Boost throw std::length_error, ...
    throw IoError(path + ": cannot read OpenVDB file (corrupt?): " + e.what());
  }
  return out;
}

}  // namespace mfrt::volume
