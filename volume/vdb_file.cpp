// .vdb reading behind a structure check; see vdb_file_impl.h. The layout mirrored here is
// OpenVDB's io::Archive / io::Stream reading order (file format versions 213-224): header,
// file MetaMap, grid count, then per grid a GridDescriptor followed by the grid (compression
// flags, MetaMap, transform, tree).
#include "volume/vdb_file_impl.h"

#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/io/File.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/io/Stream.h>
#include <openvdb/points/StreamCompression.h>

#include <algorithm>
#include <array>
#include <bitset>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <new>

#include "core/errors.h"
#include "volume/nanovdb_file.h"
#include "volume/nanovdb_file_impl.h"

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

  /// Prefixes every later failure (the tree walk names its grid); empty for none.
  void setContext(std::string context) { m_context = std::move(context); }

  [[noreturn]] void fail(const std::string& what) const {
    throw IoError(m_path + ": corrupt or truncated .vdb file: " + m_context + what + " (at byte " +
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
  std::string m_context;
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

/// What a grid's metadata says of GridBase::saveFloatAsHalf() (the "is_saved_as_half_float"
/// entry; the last one read wins, as MetaMap::insertMeta replaces).
enum class HalfFlag { Absent, False, True, Unknown };

/// MetaMap::readMeta: a count, then name, type name, byte count and value per entry. Registered
/// fixed-size types read their own size (TypedMetadata ignores the byte count), strings and
/// unknown types the byte count.
void checkMetaMap(Reader& r, const char* what, HalfFlag* half = nullptr) {
  const std::uint32_t count = r.value<std::uint32_t>(what);
  // Each entry takes at least 12 bytes (two empty strings and a byte count).
  if (std::uint64_t(count) * 12 > r.left())
    r.fail(std::string(what) + ": " + std::to_string(count) + " entries cannot fit");
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::string name = r.string("metadata name", 64);
    const std::string type = r.string("metadata type name");
    const std::uint32_t numBytes = r.value<std::uint32_t>("metadata size");
    if (half && name == openvdb::GridBase::META_SAVE_HALF_FLOAT) {
      // Only a BoolMetadata of 0 or 1 has a value this walker can be sure of (asBool()).
      if (type == openvdb::BoolMetadata::staticTypeName() &&
          openvdb::Metadata::isRegisteredType(type)) {
        const auto v = r.value<std::uint8_t>("metadata value");
        *half = v == 0 ? HalfFlag::False : v == 1 ? HalfFlag::True : HalfFlag::Unknown;
        continue;
      }
      *half = HalfFlag::Unknown;
    }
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


// ---- The grid tree (Grid::readTopology, then Grid::readBuffers, from the same stream) ----
//
// Modelled: the standard 5-4-3 trees of the registered value types below, file format versions
// 222 (node-mask compression) and later (OpenVDB 10 reads any later one as 224), read by io::Stream (no delayed loading, no
// clipping: every node's values are read into memory). The tree, then, is
//   int32 buffer count; root background (a full value); uint32 tile count, child count;
//   per tile: int32 x3, a full value, a bool; per child: int32 x3, then its 5-node topology:
//     child mask, value mask (32768 bits each), its values (below), then each child (4-node):
//     child mask, value mask (4096 bits each), its values, then each leaf's value mask (512
//     bits; a mask tree's leaf stores its bits here);
// then the buffers, per root child in the RootNode's std::map order (a later entry with the
// same origin replaces an earlier one; tiles are read first) and depth first within it, per
// leaf: value mask, then its values (float-like trees); value mask, origin, the bits (bool
// trees); the bits, origin (mask trees). A node's values (io::readCompressedValues):
//   int8 flag; one full inactive value if the flag is 2, 4 or 5, a second if 5; a selection
//   mask of the node's size if 3, 4 or 5; then `count` values, count = the value mask's on
//   bits under COMPRESS_ACTIVE_MASK unless the flag is 6, else the node size; stored as halves
//   for real types of a half-float grid (and then nothing at all if count is 0), as a blosc
//   chunk if COMPRESS_BLOSC, else a zip chunk if COMPRESS_ZIP (int64 n: n > 0 compressed
//   bytes follow, n <= 0 -n raw bytes that must be exactly count values), else raw.
// Anything else (other types or configurations, point grids with multi-pass buffers, string
// trees, versions before 222, an uncertain half-float flag, an unknown transform map) is not walked.

/// Value sizes of a modelled tree type: a full value, a half-float value (0: not a real type).
struct TreeModel {
  enum class Leaf { Values, Bool, Mask };
  std::uint32_t valueBytes;
  std::uint32_t halfBytes;
  Leaf leaf;
};

bool modelOf(const std::string& treeType, TreeModel& out) {
  using L = TreeModel::Leaf;
  static const std::pair<const char*, TreeModel> kModels[] = {
      {"Tree_float_5_4_3", {4, 2, L::Values}},  {"Tree_double_5_4_3", {8, 2, L::Values}},
      {"Tree_int32_5_4_3", {4, 0, L::Values}},  {"Tree_int64_5_4_3", {8, 0, L::Values}},
      {"Tree_vec3i_5_4_3", {12, 0, L::Values}}, {"Tree_vec3s_5_4_3", {12, 6, L::Values}},
      {"Tree_vec3d_5_4_3", {24, 6, L::Values}}, {"Tree_bool_5_4_3", {1, 0, L::Bool}},
      {"Tree_mask_5_4_3", {1, 0, L::Mask}}};
  for (const auto& [name, model] : kModels)
    if (treeType == name) {
      out = model;
      return true;
    }
  return false;
}

/// Skips a math::MapBase::read of a registered map type; false for a type not modelled (the
/// position is then unspecified).
bool skipMap(Reader& r, const std::string& type, bool nested) {
  static const std::pair<const char*, std::uint64_t> kSizes[] = {
      {"AffineMap", 128},          {"UnitaryMap", 128},        {"ScaleMap", 120},
      {"UniformScaleMap", 120},    {"TranslationMap", 24},     {"ScaleTranslateMap", 144},
      {"UniformScaleTranslateMap", 144}};
  for (const auto& [name, bytes] : kSizes)
    if (type == name) {
      r.skip(bytes, "transform");
      return true;
    }
  if (type == "NonlinearFrustumMap" && !nested) {
    r.skip(48 + 16, "frustum transform");  // bounding box (Vec3d x2), taper, depth
    return skipMap(r, r.string("frustum's second map type name"), true);
  }
  return false;
}

std::uint64_t bitsOn(const std::string& mask) {
  std::uint64_t n = 0;
  for (const char c : mask) n += std::bitset<8>(static_cast<unsigned char>(c)).count();
  return n;
}

class TreeWalker {
 public:
  TreeWalker(Reader& r, const TreeModel& model, std::uint32_t compression, bool half)
      : m_r(r), m_model(model), m_compression(compression), m_half(half) {}

  void topology() {
    m_r.skip(4, "tree buffer count");
    m_r.skip(m_model.valueBytes, "tree background");
    const auto tiles = m_r.value<std::uint32_t>("root tile count");
    const auto children = m_r.value<std::uint32_t>("root child count");
    if (std::uint64_t(tiles) * (13 + m_model.valueBytes) > m_r.left())
      fail(std::to_string(tiles) + " root tiles cannot fit");
    // A child takes at least its origin, two masks and a value flag.
    if (std::uint64_t(children) * (12 + 2 * 4096 + 1) > m_r.left())
      fail(std::to_string(children) + " root children cannot fit");
    if (tiles == 0 && children == 0) return;  // RootNode::readTopology stops here
    for (std::uint32_t i = 0; i < tiles; ++i) {
      m_table[origin()] = -1;
      m_r.skip(m_model.valueBytes + 1, "root tile");
    }
    for (std::uint32_t i = 0; i < children; ++i) {
      const Key key = origin();
      m_leaves.emplace_back();
      internal(5, m_leaves.back());
      m_table[key] = std::int64_t(m_leaves.size() - 1);
    }
  }

  void buffers() {
    for (const auto& [key, index] : m_table) {
      if (index < 0) continue;
      for (const std::uint16_t active : m_leaves[std::size_t(index)]) leafBuffers(active);
    }
  }

 private:
  using Key = std::array<std::int32_t, 3>;

  [[noreturn]] void fail(const std::string& what) const { m_r.fail(what); }

  /// A root child's or tile's origin. Beyond +-2^30 OpenVDB's own bounding-box arithmetic
  /// overflows int32 (the node spans 4096 voxels); volume.cpp refuses such boxes anyway.
  Key origin() {
    constexpr std::int32_t kMaxOrigin = std::int32_t(1) << 30;
    Key k{};
    for (auto& c : k) c = m_r.value<std::int32_t>("node origin");
    for (const std::int32_t c : k)
      if (c < -kMaxOrigin || c > kMaxOrigin)
        fail("a node origin (" + std::to_string(k[0]) + ", " + std::to_string(k[1]) + ", " +
             std::to_string(k[2]) + ") lies beyond the index range +-2^30");
    return k;
  }

  /// An internal node of 2^(3 log2Dim) slots: masks, values, children (4-nodes or leaves).
  void internal(unsigned log2Dim, std::vector<std::uint16_t>& leaves) {
    const std::uint64_t slots = std::uint64_t(1) << (3 * log2Dim);
    const std::string childMask = m_r.bytes(slots / 8, "internal node child mask");
    const std::string valueMask = m_r.bytes(slots / 8, "internal node value mask");
    values(slots, bitsOn(valueMask), "internal node");
    const std::uint64_t children = bitsOn(childMask);
    for (std::uint64_t i = 0; i < children; ++i) {
      if (log2Dim == 5) {
        internal(4, leaves);
      } else {
        // Leaf topology: the value mask (for a mask tree, its bits).
        leaves.push_back(std::uint16_t(bitsOn(m_r.bytes(64, "leaf value mask"))));
      }
    }
  }

  void leafBuffers(std::uint16_t topologyActive) {
    switch (m_model.leaf) {
      case TreeModel::Leaf::Bool:
        m_r.skip(64 + 12 + 64, "bool leaf buffers");  // value mask, origin, bits
        return;
      case TreeModel::Leaf::Mask:
        m_r.skip(64 + 12, "mask leaf buffers");  // bits, origin
        return;
      case TreeModel::Leaf::Values:
        break;
    }
    // OpenVDB counts active values with the mask it holds: the one just read, or (from a
    // seekable stream) the topology's. Valid files store the same mask twice.
    const std::uint64_t active = bitsOn(m_r.bytes(64, "leaf value mask"));
    if (active != topologyActive)
      fail("a leaf's value mask in the buffers differs from its topology");
    values(512, active, "leaf node");
  }

  void values(std::uint64_t slots, std::uint64_t active, const char* node) {
    const auto flag = std::int8_t(m_r.value<std::uint8_t>("node value flag"));
    if (flag == 2 || flag == 4 || flag == 5) m_r.skip(m_model.valueBytes, "inactive value");
    if (flag == 5) m_r.skip(m_model.valueBytes, "inactive value");
    if (flag == 3 || flag == 4 || flag == 5) m_r.skip(slots / 8, "selection mask");
    const bool maskCompressed = (m_compression & openvdb::io::COMPRESS_ACTIVE_MASK) != 0;
    const std::uint64_t count = maskCompressed && flag != 6 ? active : slots;
    const bool halves = m_half && m_model.halfBytes != 0;
    if (halves && count == 0) return;  // HalfReader reads nothing
    const std::uint64_t bytes = count * (halves ? m_model.halfBytes : m_model.valueBytes);
    if (!(m_compression & (openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ZIP))) {
      m_r.skip(bytes, std::string(node) + " values");
      return;
    }
    const auto n = m_r.value<std::int64_t>("chunk size");
    if (n > 0) {
      m_r.skip(std::uint64_t(n), std::string(node) + " compressed values");
      return;
    }
    const std::uint64_t raw = std::uint64_t(0) - std::uint64_t(n);
    // OpenVDB 10.0.1 reads the raw bytes into a buffer of `bytes` before it compares.
    if (raw != bytes)
      fail(std::string(node) + " stores an uncompressed chunk of " + std::to_string(raw) +
           " bytes where its " + std::to_string(count) + " values take " +
           std::to_string(bytes));
    m_r.skip(raw, std::string(node) + " uncompressed values");
  }

  Reader& m_r;
  TreeModel m_model;
  std::uint32_t m_compression;
  bool m_half;
  std::map<Key, std::int64_t> m_table;  // RootNode::mTable: -1 a tile, else m_leaves index
  std::vector<std::vector<std::uint16_t>> m_leaves;  // per root child, its leaves' active counts
};

/// Inside a catch: the exception in flight as the IoError a reader of `path` throws (mfrt's
/// own errors pass through). Shared by every OpenVDB file reader here.
[[noreturn]] void rethrowAsReadError(const std::string& path) {
  try {
    throw;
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
}

}  // namespace

void checkVdbStructure(std::istream& in, std::uint64_t size, const std::string& path,
                       std::vector<std::string>* uniqueNames) {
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
    const std::string gridName = r.string("grid name");
    if (uniqueNames) uniqueNames->push_back(gridName);
    std::string treeType = r.string("grid type name");
    const std::string halfSuffix = "_HalfFloat";  // io::GridDescriptor's, for half-float grids
    const bool halfInType = treeType.size() > halfSuffix.size() &&
                            treeType.compare(treeType.size() - halfSuffix.size(),
                                             halfSuffix.size(), halfSuffix) == 0;
    if (halfInType) treeType.resize(treeType.size() - halfSuffix.size());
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
    std::uint32_t compression = 0;
    if (version >= openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION)
      compression = r.value<std::uint32_t>("grid compression flags");  // io::getDataCompression
    HalfFlag halfMeta = HalfFlag::Absent;
    checkMetaMap(r, "grid metadata count", &halfMeta);
    const std::string mapType = r.string("transform type name");
    const std::string shown = gridName.empty() ? "#" + std::to_string(g) : gridName;
    // The tree walk (see TreeWalker), for the grids and versions it models. The half-float flag
    // OpenVDB reads the tree with is the metadata's (readMeta replaces the descriptor's); a
    // descriptor type with the half suffix but no metadata entry is left to OpenVDB.
    // Versions after 224 are walked too: OpenVDB 10 only warns about them and reads them as
    // 224 (its format checks are all "older than"); skipping them let a fuzzed version through.
    TreeModel model{};
    const bool deep =
        version >= openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION && modelOf(treeType, model) &&
        halfMeta != HalfFlag::Unknown && !(halfMeta == HalfFlag::Absent && halfInType) &&
        skipMap(r, mapType, false);
    if (deep && !instance) {
      r.setContext("grid '" + shown + "': ");  // every failure in the tree names the grid
      TreeWalker tree(r, model, compression, halfMeta == HalfFlag::True);
      tree.topology();
      if (hasOffsets && r.pos() != std::uint64_t(blockPos))
        r.fail("its tree topology ends at byte " + std::to_string(r.pos()) +
               ", its descriptor's block position is " + std::to_string(blockPos));
      tree.buffers();
      if (hasOffsets && r.pos() != std::uint64_t(endPos))
        r.fail("its tree ends at byte " + std::to_string(r.pos()) +
               ", its descriptor's end position is " + std::to_string(endPos));
      r.setContext({});
      continue;  // the next descriptor follows (io::Stream reads on from here)
    }
    if (deep && !hasOffsets) continue;  // an instance: no tree, the next grid follows
    if (!hasOffsets) break;  // without offsets the tree's end (the next grid) is unknown
    if (r.pos() > std::uint64_t(blockPos))
      r.fail("grid header runs past its tree");
    r.seek(std::uint64_t(endPos), "grid end position");
  }
}

std::vector<openvdb::GridBase::Ptr> readVdbGrids(const std::string& path) {
  if (isNanoVdbFile(path)) return readNanoVdbGrids(path);  // .nvdb (nanovdb_file.h)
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
  } catch (...) {
    rethrowAsReadError(path);
  }
  return out;
}

namespace {

/// Reads the grids of `path` through io::File in file order (the unique names of the structure
/// check), each by `read(file, name)`; errors as readVdbGrids gives them.
template <class Read>
std::vector<openvdb::GridBase::Ptr> readEachGrid(const std::string& path, bool delayLoad, Read read) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw IoError(path + ": cannot read volume file: " + ec.message());
  std::vector<openvdb::GridBase::Ptr> out;
  try {
    std::vector<std::string> names;
    {
      std::ifstream in(path, std::ios::binary);
      if (!in) throw IoError(path + ": cannot open volume file");
      checkVdbStructure(in, size, path, &names);
    }
    openvdb::io::File file(path);
    file.setCopyMaxBytes(0);  // delayed loading reads the file itself, no private copy in /tmp
    file.open(delayLoad);
    for (const std::string& unique : names)
      out.push_back(read(file, openvdb::io::GridDescriptor::nameAsString(unique)));
    file.close();
  } catch (...) {
    rethrowAsReadError(path);
  }
  return out;
}

}  // namespace

namespace {

/// clipGridToBox for one grid type: whole nodes outside the box become background tiles
/// without their values being read, leaves across its faces are clipped voxel by voxel, tiles
/// outside it become background. (OpenVDB's own Tree::clip, which io::File's clipped readGrid
/// also applies, fills the background tiles that cross the box's faces with new leaves: a
/// sparse grid cut by a plane grew to gigabytes of background leaves along it.)
template <class GridT>
void clipTyped(GridT& grid, const openvdb::CoordBBox& box) {
  using ValueT = typename GridT::ValueType;
  auto& tree = grid.tree();
  const ValueT background = tree.background();
  std::vector<openvdb::Coord> outside[4];  // by the level of the tile that replaces the node
  for (auto upper = tree.root().beginChildOn(); upper; ++upper) {
    if (!box.hasOverlap(upper->getNodeBoundingBox())) {
      outside[3].push_back(upper->origin());
      continue;
    }
    for (auto lower = upper->beginChildOn(); lower; ++lower) {
      if (!box.hasOverlap(lower->getNodeBoundingBox())) {
        outside[2].push_back(lower->origin());
        continue;
      }
      for (auto leaf = lower->beginChildOn(); leaf; ++leaf) {
        const openvdb::CoordBBox nodeBox = leaf->getNodeBoundingBox();
        if (!box.hasOverlap(nodeBox)) outside[1].push_back(leaf->origin());
        else if (!box.isInside(nodeBox)) leaf->clip(box, background);  // reads this leaf's values
      }
    }
  }
  for (int level = 1; level <= 3; ++level)
    for (const openvdb::Coord& o : outside[level]) tree.addTile(openvdb::Index(level), o, background, false);
  // Tiles wholly outside the box; tiles across its faces keep their one value.
  auto it = tree.beginValueAll();
  it.setMaxDepth(GridT::TreeType::RootNodeType::LEVEL - 1);
  for (; it; ++it)
    if (it.isTileValue() && !box.hasOverlap(it.getBoundingBox()) && (it.isValueOn() || *it != background)) {
      it.setValue(background);
      it.setValueOff();
    }
}

}  // namespace

void clipGridToBox(openvdb::GridBase& grid, const openvdb::CoordBBox& box) {
  using Types = openvdb::TypeList<openvdb::FloatGrid, openvdb::DoubleGrid, openvdb::Int32Grid,
                                  openvdb::Int64Grid, openvdb::BoolGrid, openvdb::Vec3SGrid,
                                  openvdb::Vec3DGrid, openvdb::Vec3IGrid>;
  // Other types (mask grids: bits, no leaf buffers to spare) are clipped by OpenVDB.
  if (!grid.apply<Types>([&](auto& typed) { clipTyped(typed, box); })) grid.clip(box);
}

std::vector<openvdb::GridBase::Ptr> readVdbGridsClipped(const std::string& path,
                                                        const openvdb::CoordBBox& clip) {
  std::vector<openvdb::GridBase::Ptr> grids =
      isNanoVdbFile(path) ? readNanoVdbGrids(path) : readVdbTopology(path);
  // Leaves outside the box are dropped unread; those inside load from the mapped file when
  // first read (delayed loading).
  for (const auto& g : grids) clipGridToBox(*g, clip);
  return grids;
}

std::vector<openvdb::GridBase::Ptr> readVdbTopology(const std::string& path) {
  if (isNanoVdbFile(path)) return readNanoVdbGrids(path);
  return readEachGrid(path, /*delayLoad=*/true, [](openvdb::io::File& file, const std::string& name) {
    return file.readGrid(name);
  });
}

}  // namespace mfrt::volume
