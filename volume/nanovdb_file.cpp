// See nanovdb_file.h and nanovdb_file_impl.h. NanoVDB's reader trusts every size it reads (a
// grid's byte size is allocated before it is read; a name of size 0 reads past its buffer),
// so the segment headers are walked here first, against the file size, the way
// vdb_file.cpp walks a .vdb.
#include "volume/nanovdb_file_impl.h"
#include "volume/nanovdb_file.h"

#include <nanovdb/util/GridValidator.h>
#include <nanovdb/util/IO.h>
#include <nanovdb/util/NanoToOpenVDB.h>
#include <nanovdb/util/OpenToNanoVDB.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <sstream>

#include "core/errors.h"

namespace mfrt::volume {
namespace {

std::string nvdbError(const std::string& path, const std::string& what) {
  return path + ": corrupt or truncated .nvdb file: " + what;
}

/// Walks every segment (header, grid metadata and names, grid bytes) against the file's size.
void checkNanoVdbStructure(std::istream& in, std::uint64_t size, const std::string& path) {
  std::uint64_t pos = 0;
  int segment = 0;
  const auto read = [&](void* dst, std::uint64_t n, const std::string& what) {
    if (n > size - pos)
      throw IoError(nvdbError(path, what + " needs " + std::to_string(n) + " bytes at byte " + std::to_string(pos) +
                                        ", " + std::to_string(size - pos) + " are left"));
    in.read(static_cast<char*>(dst), std::streamsize(n));
    if (!in) throw IoError(nvdbError(path, "cannot read " + what));
    pos += n;
  };
  while (pos < size) {
    nanovdb::io::Header header;
    read(&header, sizeof header, "segment " + std::to_string(segment) + " header");
    if (header.magic == nanovdb::io::reverseEndianness(NANOVDB_MAGIC_NUMBER))
      throw UnsupportedError(path + ": .nvdb file of the other byte order");
    if (header.magic != NANOVDB_MAGIC_NUMBER)
      throw IoError(nvdbError(path, "no NanoVDB magic number at byte " + std::to_string(pos - sizeof header)));
    if (header.version.getMajor() != NANOVDB_MAJOR_VERSION_NUMBER)
      throw UnsupportedError(path + ": NanoVDB file format " + std::string(header.version.c_str()) +
                             "; this build reads major version " + std::to_string(NANOVDB_MAJOR_VERSION_NUMBER));
    if (header.codec != nanovdb::io::Codec::NONE)
      throw UnsupportedError(path + ": compressed .nvdb (" +
                             std::string(unsigned(header.codec) < 3 ? nanovdb::io::toStr(header.codec) : "unknown codec") +
                             "); this build reads uncompressed NanoVDB (write it with Codec::NONE, as mfrt convert does)");
    if (header.gridCount == 0) throw IoError(nvdbError(path, "a segment with no grids"));
    std::vector<std::uint64_t> gridBytes;
    for (int g = 0; g < header.gridCount; ++g) {
      nanovdb::io::MetaData m;
      const std::string what = "grid " + std::to_string(gridBytes.size()) + " of segment " + std::to_string(segment);
      read(&m, sizeof m, what + " metadata");
      if (m.nameSize == 0) throw IoError(nvdbError(path, what + " has a name of 0 bytes"));
      std::string name(m.nameSize, '\0');
      read(name.data(), m.nameSize, what + " name");
      if (name.back() != '\0') throw IoError(nvdbError(path, what + " name is not terminated"));
      if (m.gridSize != m.fileSize || m.gridSize < sizeof(nanovdb::GridData))
        throw IoError(nvdbError(path, what + " claims " + std::to_string(m.gridSize) + " bytes in memory and " +
                                          std::to_string(m.fileSize) + " on disk (uncompressed: equal, and at least a grid header)"));
      gridBytes.push_back(m.fileSize);
    }
    for (std::size_t g = 0; g < gridBytes.size(); ++g) {
      if (gridBytes[g] > size - pos)
        throw IoError(nvdbError(path, "grid " + std::to_string(g) + " of segment " + std::to_string(segment) +
                                          " claims " + std::to_string(gridBytes[g]) + " bytes, " +
                                          std::to_string(size - pos) + " are left"));
      in.seekg(std::streamoff(gridBytes[g]), std::ios::cur);
      pos += gridBytes[g];
    }
    ++segment;
  }
}

}  // namespace

bool isNanoVdbFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::uint64_t magic = 0;
  if (!in.read(reinterpret_cast<char*>(&magic), sizeof magic)) return false;
  return magic == NANOVDB_MAGIC_NUMBER || magic == nanovdb::io::reverseEndianness(NANOVDB_MAGIC_NUMBER);
}

bool isNanoVdbPath(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".nvdb";
}

std::vector<openvdb::GridBase::Ptr> readNanoVdbGrids(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw IoError(path + ": cannot read volume file: " + ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open volume file");
  std::vector<openvdb::GridBase::Ptr> out;
  try {
    checkNanoVdbStructure(in, size, path);
    in.clear();
    in.seekg(0);
    const auto handles = nanovdb::io::readGrids<nanovdb::HostBuffer>(in);
    for (std::size_t i = 0; i < handles.size(); ++i) {
      const nanovdb::GridMetaData* meta = handles[i].gridMetaData();
      if (!meta || !meta->isValid())
        throw IoError(nvdbError(path, "grid " + std::to_string(i) + " has no valid grid header"));
      // Structure, offsets and checksum, before the tree is walked by the conversion.
      const auto valid = [&](const auto* grid) { return grid && nanovdb::isValid(*grid, /*detailed=*/true); };
      bool ok = true;
      switch (meta->gridType()) {
        case nanovdb::GridType::Float: ok = valid(handles[i].grid<float>()); break;
        case nanovdb::GridType::Double: ok = valid(handles[i].grid<double>()); break;
        case nanovdb::GridType::Int32: ok = valid(handles[i].grid<std::int32_t>()); break;
        case nanovdb::GridType::Int64: ok = valid(handles[i].grid<std::int64_t>()); break;
        case nanovdb::GridType::Vec3f: ok = valid(handles[i].grid<nanovdb::Vec3f>()); break;
        case nanovdb::GridType::Vec3d: ok = valid(handles[i].grid<nanovdb::Vec3d>()); break;
        case nanovdb::GridType::Boolean: ok = valid(handles[i].grid<bool>()); break;
        default:
          throw UnsupportedError(path + ": grid " + std::to_string(i) + " ('" + meta->shortGridName() +
                                 "') has NanoVDB type " + nanovdb::toStr(meta->gridType()) +
                                 " (mfrt reads float, double, int32, int64, vec3 and bool grids)");
      }
      if (!ok) throw IoError(nvdbError(path, "grid " + std::to_string(i) + " ('" + meta->shortGridName() +
                                                 "') fails NanoVDB's validation (structure or checksum)"));
      out.push_back(nanovdb::nanoToOpenVDB(handles[i]));
    }
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw IoError(path + ": cannot read NanoVDB file (corrupt?): it claims more memory than is available");
  } catch (const std::exception& e) {
    throw IoError(path + ": cannot read NanoVDB file (corrupt?): " + e.what());
  }
  return out;
}

void writeNanoVdbGrids(std::ostream& os, const openvdb::GridPtrVec& grids, const std::string& path) {
  std::vector<nanovdb::GridHandle<nanovdb::HostBuffer>> handles;
  for (const openvdb::GridBase::Ptr& g : grids) {
    try {
      handles.push_back(nanovdb::openToNanoVDB<nanovdb::HostBuffer>(g, nanovdb::StatsMode::Default,
                                                                     nanovdb::ChecksumMode::Full));
    } catch (const std::exception& e) {
      throw UnsupportedError(path + ": grid '" + g->getName() + "' (" + g->valueType() +
                             ") cannot be written as NanoVDB: " + e.what());
    }
  }
  // NanoVDB's writer seeks back to fill in the header: staged in memory, so that devices and
  // FIFOs (written in place) take it too.
  // It first seeks past the segment header, which a string stream only allows up to its end:
  // the header's bytes are there already.
  nanovdb::io::Segment segment(nanovdb::io::Codec::NONE);
  for (const auto& h : handles) segment.add(h);
  std::stringstream staged(std::string(std::size_t(segment.memUsage()), '\0'),
                           std::ios::in | std::ios::out | std::ios::binary);
  staged.seekp(0);
  nanovdb::io::writeGrids<nanovdb::HostBuffer>(staged, handles, nanovdb::io::Codec::NONE);
  if (!staged) throw IoError(path + ": writing failed: NanoVDB could not stage the grids");
  os << staged.rdbuf();
}

}  // namespace mfrt::volume
