// Scanner volumes into sparse OpenVDB grids. Each input's bytes are read into memory with its
// index-to-world matrix, checked against the first input, then decoded voxel by voxel into an
// Int32Grid or FloatGrid skipping background voxels. NIfTI headers go through Debian's nifti2
// library, never a parser of our own; the voxel bytes are read through its znz stream rather
// than nifti_image_load, which zeroes stored NaN/Inf floats before we could count them.
#include "volume/volume_convert.h"

#include <nifti2_io.h>
#include <unistd.h>

#include <openvdb/openvdb.h>

#include <algorithm>
#include <cerrno>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <set>
#include <sstream>
#include <type_traits>

#include "core/errors.h"
#include "volume/image_formats.h"
#include "volume/nanovdb_file.h"
#include "volume/nanovdb_file_impl.h"
#include "core/memory_budget.h"
#include "core/output_file.h"

namespace mfrt::volume {
namespace {

namespace fs = std::filesystem;

/// The voxel types of both readers.
enum class Sample { I8, U8, I16, U16, I32, U32, I64, U64, F32, F64 };

/// One input read into memory, x fastest, then y, then z, as its file stores it: values are
/// decoded (byte order, type, NIfTI scaling) one at a time while the sparse grid is built, so
/// a conversion holds the file's bytes and the grid, never a dense array of doubles (8x a
/// uint8 file: 1024^3 zeros took 10 GB; issue 19).
struct DenseVolume {
  IVec3 dims{0};
  std::shared_ptr<const void> owner;  ///< the nifti_image or the raw bytes
  const unsigned char* data = nullptr;
  std::size_t count = 0;
  Sample sample = Sample::U8;
  int bytesPer = 1;
  bool swap = false;
  bool scaled = false;
  double slope = 1.0, inter = 0.0;
  bool integer = true;
  openvdb::math::Mat4d indexToWorld;  // OpenVDB convention: world = [i j k 1] * M
  std::string transformSource;
  std::string format;
  std::string units;
  double minValue = 0.0, maxValue = 0.0;  // over finite values
  std::uint64_t nanCount = 0, infCount = 0, overflowCount = 0;  // written as the background
  std::vector<std::string> warnings;  // header repairs, for the report

  template <typename T>
  double decode(std::size_t n) const {
    unsigned char tmp[sizeof(T)];
    std::memcpy(tmp, data + n * sizeof(T), sizeof(T));
    if (swap) std::reverse(tmp, tmp + sizeof(T));
    T value;
    std::memcpy(&value, tmp, sizeof(T));
    return double(value);
  }
  double at(std::size_t n) const {
    double x = 0.0;
    switch (sample) {
      case Sample::I8: x = decode<std::int8_t>(n); break;
      case Sample::U8: x = decode<std::uint8_t>(n); break;
      case Sample::I16: x = decode<std::int16_t>(n); break;
      case Sample::U16: x = decode<std::uint16_t>(n); break;
      case Sample::I32: x = decode<std::int32_t>(n); break;
      case Sample::U32: x = decode<std::uint32_t>(n); break;
      case Sample::I64: x = decode<std::int64_t>(n); break;
      case Sample::U64: x = decode<std::uint64_t>(n); break;
      case Sample::F32: x = decode<float>(n); break;
      case Sample::F64: x = decode<double>(n); break;
    }
    return scaled ? slope * x + inter : x;
  }
};

std::string dimsText(const IVec3& d) {
  return std::to_string(d.x) + "x" + std::to_string(d.y) + "x" + std::to_string(d.z);
}

std::string matrixText(const openvdb::math::Mat4d& m) {
  // Printed as ijk -> xyz rows (the NIfTI convention), which is the transpose of OpenVDB's.
  std::ostringstream out;
  out.precision(6);
  out << "[";
  for (int r = 0; r < 3; ++r) {
    out << (r ? "; " : "");
    for (int c = 0; c < 4; ++c) out << (c ? " " : "") << m(c, r) + 0.0;  // + 0.0: no "-0"
  }
  out << "]";
  return out.str();
}

void requireReadable(const std::string& path) {
  std::error_code ec;
  const std::string kind = core::describeNonRegularFile(path);
  if (!kind.empty()) throw IoError(path + ": input is " + kind + " (expected a regular file)");
  if (!fs::exists(path, ec)) throw IoError(path + ": no such file");
}

/// Finite value range and the counts of NaN, Inf and beyond-float values (all inputs alike;
/// integers never exceed the float range, so only scaled or float64 values can).
void computeRange(DenseVolume& v) {
  bool any = false;
  for (std::size_t n = 0; n < v.count; ++n) {
    const double x = v.at(n);
    if (!std::isfinite(x) || std::abs(x) > double(std::numeric_limits<float>::max())) {
      ++(std::isnan(x) ? v.nanCount : std::isinf(x) ? v.infCount : v.overflowCount);
      continue;
    }
    if (!any || x < v.minValue) v.minValue = x;
    if (!any || x > v.maxValue) v.maxValue = x;
    any = true;
  }
}

/// Refuses an index-to-world matrix OpenVDB cannot use (zero, NaN or singular 3x3 part):
/// createLinearTransform would throw ArithmeticError, an "internal error" (issue 19).
void checkTransform(const std::string& path, const std::string& source,
                    const openvdb::math::Mat4d& m) {
  bool finite = true;
  double scale = 0.0;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      finite = finite && std::isfinite(m(r, c));
      if (c < 3 && r < 3) scale = std::max(scale, std::abs(m(r, c)));
    }
  const double det = m.getMat3().det();
  if (!finite || !(scale > 0.0) || !(std::abs(det) > 1e-12 * scale * scale * scale))
    throw IoError(path + ": the " + source + " index-to-world matrix " + matrixText(m) +
                  (finite ? " is singular" : " is not finite") +
                  "; expected three independent voxel axes (fix the header's " + source +
                  (source == "sform" ? ", or set sform_code 0 to use the qform)" : ")"));
}

// ---------------------------------------------------------------------------------------
// NIfTI

struct NiftiDeleter {
  void operator()(nifti_image* nim) const { nifti_image_free(nim); }
};

std::string niftiUnits(int code) {
  switch (code) {
    case NIFTI_UNITS_METER: return "m";
    case NIFTI_UNITS_MM: return "mm";
    case NIFTI_UNITS_MICRON: return "um";
    default: return "";
  }
}

/// pixdim[1..3] as stored: nifti_image_read turns a zero or non-finite one into 1 and the
/// qform then uses 1 for a negative one, so the checks need the header's own values.
bool storedPixdim(const std::string& path, bool swapped, double out[3]) {
  int version = 0;
  void* header = nifti_read_header(path.c_str(), &version, 0);  // in the file's byte order
  if (!header) return false;
  if (swapped) swap_nifti_header(header, version);
  if (version == 2) {
    const auto* h = static_cast<const nifti_2_header*>(header);
    for (int a = 0; a < 3; ++a) out[a] = h->pixdim[a + 1];
  } else {
    const auto* h = static_cast<const nifti_1_header*>(header);
    for (int a = 0; a < 3; ++a) out[a] = h->pixdim[a + 1];
  }
  std::free(header);
  return true;
}

std::string numberText(double x) {
  std::ostringstream out;
  out.precision(6);
  out << x;
  return out.str();
}

struct ZnzCloser {
  void operator()(znzFile f) const { znzclose(f); }
};

/// The voxel bytes of `nim` as the file stores them (byte order of the file): read through
/// nifti2's znz stream (plain or gzip, .nii or the .img of a pair), never nifti_image_load,
/// which replaces stored NaN/Inf floats by 0 (nifti_read_buffer) before they can be counted.
std::shared_ptr<std::vector<unsigned char>> readNiftiVoxelBytes(const std::string& path,
                                                                std::int64_t bytes) {
  nifti_image* opened = nullptr;
  std::unique_ptr<std::remove_pointer<znzFile>::type, ZnzCloser> fp(
      nifti_image_open(path.c_str(), const_cast<char*>("rb"), &opened));
  std::unique_ptr<nifti_image, NiftiDeleter> info(opened);
  if (!fp || !info) throw IoError(path + ": NIfTI header read but its voxel data file could not be opened");
  // znzseek returns the new offset for gzip, fseek's 0 for plain files; -1 on failure.
  if (info->iname_offset < 0 || znzseek(fp.get(), znz_off_t(info->iname_offset), SEEK_SET) < 0)
    throw IoError(path + ": cannot seek to the NIfTI voxel data at byte " + std::to_string(info->iname_offset) +
                  " (vox_offset beyond the file?)");
  // A plain file must hold the data before it is allocated (a header may claim gigabytes); a
  // gzip stream's length is unknown, so it grows as it is read and a short one fails early.
  const bool gz = nifti_is_gzfile(info->iname) != 0;
  if (!gz) {
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(info->iname, ec);
    if (!ec && size < std::uintmax_t(info->iname_offset) + std::uintmax_t(bytes))
      throw IoError(path + ": NIfTI voxel data needs " + std::to_string(bytes) + " bytes from offset " +
                    std::to_string(info->iname_offset) + ", but " + info->iname + " has " +
                    std::to_string(size) + " bytes (truncated file?)");
  }
  auto data = std::make_shared<std::vector<unsigned char>>();
  constexpr std::size_t kChunk = std::size_t(64) << 20;
  if (!gz) data->reserve(std::size_t(bytes));
  std::size_t got = 0;
  while (got < std::size_t(bytes)) {
    const std::size_t chunk = std::min<std::size_t>(std::size_t(bytes) - got, kChunk);
    data->resize(got + chunk);
    const std::size_t n = znzread(data->data() + got, 1, chunk, fp.get());
    got += n;
    if (n < chunk) break;
  }
  if (got != std::size_t(bytes))
    throw IoError(path + ": NIfTI voxel data is " + std::to_string(got) + " bytes from offset " +
                  std::to_string(info->iname_offset) + ", expected " + std::to_string(bytes) +
                  " (truncated file?)");
  return data;
}

DenseVolume readNifti(const std::string& path) {
  requireReadable(path);
  nifti_set_debug_level(0);  // the library would print to stderr; we report ourselves
  // Header first, then data, so the two failures get their own messages.
  std::unique_ptr<nifti_image, NiftiDeleter> nim(nifti_image_read(path.c_str(), 0));
  if (!nim) throw IoError(path + ": not a readable NIfTI-1/NIfTI-2 file (bad or missing header)");

  DenseVolume v;
  if (nim->nx < 1 || nim->ny < 1 || nim->nz < 1 || nim->nx > (1 << 30) || nim->ny > (1 << 30) ||
      nim->nz > (1 << 30))
    throw IoError(path + ": NIfTI dimensions " + std::to_string(nim->nx) + "x" +
                  std::to_string(nim->ny) + "x" + std::to_string(nim->nz) + " are not valid");
  v.dims = IVec3(int(nim->nx), int(nim->ny), int(nim->nz));
  const std::int64_t spatial = std::int64_t(nim->nx) * nim->ny * nim->nz;
  if (nim->nvox != spatial)
    throw UnsupportedError(path + ": NIfTI image has " + std::to_string(nim->nvox / spatial) +
                           " volumes (dims beyond x, y, z); expected one 3-D volume");

  switch (nim->datatype) {
    case NIFTI_TYPE_INT8: v.sample = Sample::I8; break;
    case NIFTI_TYPE_UINT8: v.sample = Sample::U8; break;
    case NIFTI_TYPE_INT16: v.sample = Sample::I16; break;
    case NIFTI_TYPE_UINT16: v.sample = Sample::U16; break;
    case NIFTI_TYPE_INT32: v.sample = Sample::I32; break;
    case NIFTI_TYPE_UINT32: v.sample = Sample::U32; break;
    case NIFTI_TYPE_INT64: v.sample = Sample::I64; break;
    case NIFTI_TYPE_UINT64: v.sample = Sample::U64; break;
    case NIFTI_TYPE_FLOAT32: v.sample = Sample::F32; v.integer = false; break;
    case NIFTI_TYPE_FLOAT64: v.sample = Sample::F64; v.integer = false; break;
    default:
      throw UnsupportedError(path + ": NIfTI data type " +
                             std::string(nifti_datatype_string(nim->datatype)) +
                             " is not supported; expected a real scalar type (int8..uint64, "
                             "float32, float64)");
  }
  if (nim->nifti_type == NIFTI_FTYPE_ASCII)
    throw UnsupportedError(path + ": ASCII NIfTI is not supported; expected a binary .nii, "
                                  ".nii.gz or .hdr/.img pair");
  v.count = std::size_t(spatial);
  v.bytesPer = nim->nbyper;
  // The header's value scaling (scl_slope = 0 means "none"): scaled data is real-valued.
  const double slope = nim->scl_slope, inter = nim->scl_inter;
  if (slope != 0.0 && std::isfinite(slope) && std::isfinite(inter) && (slope != 1.0 || inter != 0.0)) {
    v.scaled = true;
    v.slope = slope;
    v.inter = inter;
    v.integer = false;
  }

  // Index-to-world: the sform when present (sform_code > 0), else the qform (qform_code > 0),
  // else the pixel spacing alone (NIfTI "method 1").
  nifti_dmat44 m{};
  if (nim->sform_code > 0) {
    m = nim->sto_xyz;
    v.transformSource = "sform";
  } else {
    v.transformSource = nim->qform_code > 0 ? "qform" : "pixdim";
    // The qform and pixdim scaling take the voxel size from pixdim[1..3] as stored. Zero or
    // not finite: an error (no voxel size to repair it to; nifti2 silently used 1). Negative:
    // its absolute value with a warning, as nibabel's header check does ("pixdim[1,2,3]
    // should be positive; setting to abs of pixdim values"); the axis' sign is the qform's
    // qfac, not pixdim's (nifti2 silently used 1 there).
    double d[3] = {nim->dx, nim->dy, nim->dz};
    storedPixdim(path, nim->byteorder != nifti_short_order(), d);
    const std::string all = numberText(d[0]) + ", " + numberText(d[1]) + ", " + numberText(d[2]);
    for (int a = 0; a < 3; ++a) {
      const std::string which = "pixdim[" + std::to_string(a + 1) + "] = " + numberText(d[a]);
      if (!(d[a] != 0.0) || !std::isfinite(d[a]))
        throw IoError(path + ": " + which + ": a voxel size must be a finite non-zero number (pixdim[1..3] = " +
                      all + "; the " + v.transformSource +
                      " transform uses them); fix the header, or give an sform (sform_code > 0)");
      if (d[a] < 0.0) {
        v.warnings.push_back(which + " is negative; using its absolute value " + numberText(-d[a]) +
                             " as the voxel size (pixdim[1..3] = " + all + ")");
        d[a] = -d[a];
      }
    }
    if (v.transformSource == "qform") {
      m = nifti_quatern_to_dmat44(nim->quatern_b, nim->quatern_c, nim->quatern_d, nim->qoffset_x,
                                  nim->qoffset_y, nim->qoffset_z, d[0], d[1], d[2], nim->qfac);
    } else {
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m.m[r][c] = (r == c) ? (r < 3 ? d[r] : 1.0) : 0.0;
    }
  }
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v.indexToWorld(c, r) = (r < 3) ? m.m[r][c] : (c == 3 ? 1.0 : 0.0);
  checkTransform(path, v.transformSource, v.indexToWorld);
  v.format = (nim->nifti_type >= NIFTI_FTYPE_NIFTI2_1) ? "nifti-2" : "nifti-1";
  v.units = niftiUnits(nim->xyz_units);

  if (nim->nvox > 0 && nim->nbyper > 0)
    core::requireMemory(double(nim->nvox) * double(nim->nbyper),
                        path + ": the NIfTI voxel data (" + std::to_string(nim->nx) + "x" +
                            std::to_string(nim->ny) + "x" + std::to_string(nim->nz) + " x " +
                            std::to_string(nim->nbyper) + " bytes)");
  auto bytes = readNiftiVoxelBytes(path, std::int64_t(v.count) * v.bytesPer);
  v.swap = v.bytesPer > 1 && nim->byteorder != nifti_short_order();
  v.data = bytes->data();
  v.owner = bytes;
  computeRange(v);
  return v;
}

// ---------------------------------------------------------------------------------------
// raw

void checkRawLayout(const RawLayout& raw) {
  if (raw.dims.x < 1 || raw.dims.y < 1 || raw.dims.z < 1)
    throw SceneError("raw input: dimensions " + dimsText(raw.dims) +
                     " are not valid; expected three positive integers (--dims XxYxZ)");
  for (int a = 0; a < 3; ++a)
    if (!(raw.spacing[a] > 0.0) || !std::isfinite(raw.spacing[a]))
      throw SceneError("raw input: spacing must be three positive numbers (--spacing), got " +
                       std::to_string(raw.spacing.x) + "," + std::to_string(raw.spacing.y) + "," +
                       std::to_string(raw.spacing.z));
}

DenseVolume readRaw(const std::string& path, const RawLayout& raw) {
  requireReadable(path);
  checkRawLayout(raw);
  const std::uint64_t count = std::uint64_t(raw.dims.x) * raw.dims.y * raw.dims.z;
  const int bytesPer = rawVoxelBytes(raw.type);
  const std::uint64_t expected = raw.headerBytes + count * std::uint64_t(bytesPer);
  std::error_code ec;
  const std::uint64_t actual = fs::file_size(path, ec);
  if (ec) throw IoError(path + ": cannot read the file size: " + ec.message());
  if (actual != expected)
    throw IoError(path + ": raw file has " + std::to_string(actual) + " bytes, expected " +
                  (raw.headerBytes ? std::to_string(raw.headerBytes) + " + " : std::string()) +
                  dimsText(raw.dims) + " x " + std::to_string(bytesPer) + " (" +
                  rawVoxelTypeName(raw.type) + ") = " + std::to_string(expected) +
                  "; check --dims, --type and --header-bytes");

  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open for reading");
  in.seekg(std::streamoff(raw.headerBytes));
  core::requireMemory(double(count) * bytesPer, path + ": the raw voxel data (" +
                                                   std::to_string(count * std::uint64_t(bytesPer)) + " bytes)");
  auto bytesOwner = std::make_shared<std::vector<unsigned char>>(count * std::uint64_t(bytesPer));
  std::vector<unsigned char>& bytes = *bytesOwner;
  in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(bytes.size()));
  if (!in) throw IoError(path + ": read failed after " + std::to_string(in.gcount()) + " bytes");

  DenseVolume v;
  v.dims = raw.dims;
  v.count = count;
  v.bytesPer = bytesPer;
  const std::uint16_t one = 1;
  const bool hostBig = *reinterpret_cast<const unsigned char*>(&one) == 0;
  v.swap = bytesPer > 1 && (raw.bigEndian != hostBig);
  switch (raw.type) {
    case RawVoxelType::Int8: v.sample = Sample::I8; break;
    case RawVoxelType::UInt8: v.sample = Sample::U8; break;
    case RawVoxelType::Int16: v.sample = Sample::I16; break;
    case RawVoxelType::UInt16: v.sample = Sample::U16; break;
    case RawVoxelType::Int32: v.sample = Sample::I32; break;
    case RawVoxelType::UInt32: v.sample = Sample::U32; break;
    case RawVoxelType::Float32: v.sample = Sample::F32; v.integer = false; break;
    case RawVoxelType::Float64: v.sample = Sample::F64; v.integer = false; break;
  }
  v.data = bytes.data();
  v.owner = bytesOwner;
  v.indexToWorld = openvdb::math::Mat4d::identity();
  for (int a = 0; a < 3; ++a) {
    v.indexToWorld(a, a) = raw.spacing[a];
    v.indexToWorld(3, a) = raw.origin[a];
  }
  v.transformSource = "options";
  v.format = std::string("raw ") + rawVoxelTypeName(raw.type) +
             (bytesPer > 1 ? (raw.bigEndian ? "be" : "le") : "");
  v.units = raw.units;
  computeRange(v);
  return v;
}

// ---------------------------------------------------------------------------------------
// NRRD, MetaImage, MGH, VTI (image_formats.h)

DenseVolume readImage(const std::string& path, const std::string& gridName) {
  requireReadable(path);
  const ImageVolume image = readImageFile(path, gridName);
  DenseVolume v;
  v.dims = image.dims;
  v.count = std::size_t(image.dims.x) * std::size_t(image.dims.y) * std::size_t(image.dims.z);
  switch (image.sample) {
    case ImageSample::I8: v.sample = Sample::I8; break;
    case ImageSample::U8: v.sample = Sample::U8; break;
    case ImageSample::I16: v.sample = Sample::I16; break;
    case ImageSample::U16: v.sample = Sample::U16; break;
    case ImageSample::I32: v.sample = Sample::I32; break;
    case ImageSample::U32: v.sample = Sample::U32; break;
    case ImageSample::I64: v.sample = Sample::I64; break;
    case ImageSample::U64: v.sample = Sample::U64; break;
    case ImageSample::F32: v.sample = Sample::F32; break;
    case ImageSample::F64: v.sample = Sample::F64; break;
  }
  v.bytesPer = int(image.bytes->size() / std::max<std::size_t>(v.count, 1));
  const std::uint16_t one = 1;
  const bool hostBig = *reinterpret_cast<const unsigned char*>(&one) == 0;
  v.swap = v.bytesPer > 1 && image.bigEndian != hostBig;
  v.integer = image.integer;
  v.data = image.bytes->data();
  v.owner = image.bytes;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v.indexToWorld(c, r) = (r < 3) ? image.indexToWorld[r][c] : (c == 3 ? 1.0 : 0.0);
  v.transformSource = image.transformSource;
  checkTransform(path, image.transformSource, v.indexToWorld);
  v.format = image.format;
  v.units = image.units;
  computeRange(v);
  return v;
}

// ---------------------------------------------------------------------------------------
// grids

bool sameTransform(const openvdb::math::Mat4d& a, const openvdb::math::Mat4d& b) {
  double scale = 0.0;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) scale = std::max(scale, std::abs(a(r, c)));
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      if (std::abs(a(r, c) - b(r, c)) > 1e-6 * std::max(scale, 1.0)) return false;
  return true;
}

template <typename GridT>
typename GridT::Ptr buildGrid(const DenseVolume& v, double background) {
  using ValueT = typename GridT::ValueType;
  const ValueT bg = ValueT(background);
  auto grid = GridT::create(bg);
  auto acc = grid->getAccessor();
  std::size_t n = 0;
  for (int z = 0; z < v.dims.z; ++z)
    for (int y = 0; y < v.dims.y; ++y)
      for (int x = 0; x < v.dims.x; ++x) {
        const double d = v.at(n++);
        // NaN/Inf and finite values beyond float (scl_slope 1e38): the background, counted by
        // computeRange for the report.
        if (!std::isfinite(d) || std::abs(d) > double(std::numeric_limits<float>::max())) continue;
        const ValueT value = ValueT(d);
        if (value != bg) acc.setValue(openvdb::Coord(x, y, z), value);
      }
  return grid;
}

/// io::Archive's seekable stream writer (protected there), for a stream we check ourselves.
struct CheckedVdbWriter : openvdb::io::Archive {
  void writeTo(std::ostream& os, const openvdb::GridPtrVec& grids, const openvdb::MetaMap& meta,
               bool seekable) const {
    openvdb::io::Archive::write(os, grids, seekable, meta);
  }
};

openvdb::GridClass parseGridClass(const std::string& name) {
  if (name == "unknown") return openvdb::GRID_UNKNOWN;
  if (name == "fog" || name == "fog_volume") return openvdb::GRID_FOG_VOLUME;
  if (name == "level_set") return openvdb::GRID_LEVEL_SET;
  if (name == "staggered") return openvdb::GRID_STAGGERED;
  throw SceneError("convert: grid class '" + name +
                   "' is not one of unknown, fog, level_set, staggered");
}

/// Upper bound of the sparse grid's memory: OpenVDB allocates whole 8^3 leaves (4-byte
/// values plus masks), at most one per active voxel and at most the number of 8^3 blocks.
void requireGridMemory(const ConvertInput& input, const DenseVolume& v, double background) {
  std::uint64_t active = 0;
  const float bg = float(background);
  for (std::size_t n = 0; n < v.count; ++n) {
    const double d = v.at(n);
    active += std::isfinite(d) && std::abs(d) <= double(std::numeric_limits<float>::max()) &&
              float(d) != bg;
  }
  const double blocks = std::ceil(v.dims.x / 8.0) * std::ceil(v.dims.y / 8.0) * std::ceil(v.dims.z / 8.0);
  const double leaves = std::min(double(active), blocks);
  core::requireMemory(leaves * (512.0 * 4.0 + 160.0) + double(v.count) * v.bytesPer,
                      input.path + ": the sparse grid of " + std::to_string(active) +
                          " active voxels (with the input's " +
                          std::to_string(std::uint64_t(v.count) * v.bytesPer) + " bytes)");
}

openvdb::GridBase::Ptr makeGrid(const ConvertInput& input, const DenseVolume& v,
                                const ConvertOptions& options, ConvertedGrid& report) {
  requireGridMemory(input, v, options.background);
  openvdb::GridBase::Ptr grid;
  if (v.integer && !options.forceFloat) {
    constexpr double kLo = std::numeric_limits<std::int32_t>::min();
    constexpr double kHi = std::numeric_limits<std::int32_t>::max();
    if (v.minValue < kLo || v.maxValue > kHi)
      throw UnsupportedError(input.path + ": integer values span " + std::to_string(v.minValue) +
                             " .. " + std::to_string(v.maxValue) +
                             ", beyond int32; convert with --float");
    if (options.background != std::floor(options.background))
      throw SceneError("convert: --background " + std::to_string(options.background) +
                       " is not an integer, but " + input.path +
                       " has integer voxels (use an integer or --float)");
    grid = buildGrid<openvdb::Int32Grid>(v, options.background);
    report.valueType = "int32";
  } else {
    grid = buildGrid<openvdb::FloatGrid>(v, options.background);
    report.valueType = "float";
  }
  grid->setName(input.gridName);
  try {  // OpenVDB refuses scales it rounds to zero (--spacing 1e-300)
    grid->setTransform(openvdb::math::Transform::createLinearTransform(v.indexToWorld));
  } catch (const openvdb::Exception& e) {
    throw SceneError(input.path + ": the index-to-world matrix " + matrixText(v.indexToWorld) +
                     " is not usable (" + e.what() + "); expected voxel sizes OpenVDB can invert");
  }
  grid->setGridClass(parseGridClass(options.gridClass));
  grid->setCreator("mfrt convert");
  grid->setIsInWorldSpace(false);
  grid->insertMeta("source_file", openvdb::StringMetadata(input.path));
  grid->insertMeta("source_format", openvdb::StringMetadata(v.format));
  grid->insertMeta("source_transform", openvdb::StringMetadata(v.transformSource));
  grid->insertMeta("source_dims", openvdb::Vec3IMetadata(openvdb::Vec3i(v.dims.x, v.dims.y, v.dims.z)));
  if (!v.units.empty()) grid->insertMeta("units", openvdb::StringMetadata(v.units));

  report.name = input.gridName;
  report.sourcePath = input.path;
  report.sourceFormat = v.format;
  report.transformSource = v.transformSource;
  report.dims = v.dims;
  const openvdb::Vec3d vs = grid->transform().voxelSize();
  report.spacing = DVec3(vs.x(), vs.y(), vs.z());
  report.activeVoxels = grid->activeVoxelCount();
  report.minValue = v.minValue;
  report.maxValue = v.maxValue;
  report.nanVoxels = v.nanCount;
  report.infVoxels = v.infCount;
  report.beyondFloatVoxels = v.overflowCount;
  report.nonFiniteVoxels = v.nanCount + v.infCount + v.overflowCount;
  report.warnings = v.warnings;
  return grid;
}

}  // namespace

RawVoxelType parseRawVoxelType(const std::string& name) {
  if (name == "int8") return RawVoxelType::Int8;
  if (name == "uint8") return RawVoxelType::UInt8;
  if (name == "int16") return RawVoxelType::Int16;
  if (name == "uint16") return RawVoxelType::UInt16;
  if (name == "int32") return RawVoxelType::Int32;
  if (name == "uint32") return RawVoxelType::UInt32;
  if (name == "float32" || name == "float") return RawVoxelType::Float32;
  if (name == "float64" || name == "double") return RawVoxelType::Float64;
  throw SceneError("convert: voxel type '" + name +
                   "' is not one of int8, uint8, int16, uint16, int32, uint32, float32, float64");
}

const char* rawVoxelTypeName(RawVoxelType type) {
  switch (type) {
    case RawVoxelType::Int8: return "int8";
    case RawVoxelType::UInt8: return "uint8";
    case RawVoxelType::Int16: return "int16";
    case RawVoxelType::UInt16: return "uint16";
    case RawVoxelType::Int32: return "int32";
    case RawVoxelType::UInt32: return "uint32";
    case RawVoxelType::Float32: return "float32";
    case RawVoxelType::Float64: return "float64";
  }
  return "?";
}

int rawVoxelBytes(RawVoxelType type) {
  switch (type) {
    case RawVoxelType::Int8:
    case RawVoxelType::UInt8: return 1;
    case RawVoxelType::Int16:
    case RawVoxelType::UInt16: return 2;
    case RawVoxelType::Int32:
    case RawVoxelType::UInt32:
    case RawVoxelType::Float32: return 4;
    case RawVoxelType::Float64: return 8;
  }
  return 1;
}

bool isNiftiPath(const std::string& path) {
  auto endsWith = [&](const char* suffix) {
    const std::size_t n = std::strlen(suffix);
    if (path.size() < n) return false;
    return std::equal(path.end() - std::ptrdiff_t(n), path.end(), suffix, [](char a, char b) {
      return std::tolower(static_cast<unsigned char>(a)) == b;
    });
  };
  return endsWith(".nii") || endsWith(".nii.gz") || endsWith(".hdr") || endsWith(".hdr.gz");
}

bool hasImageHeader(const std::string& path) {
  return isNiftiPath(path) || imageFormatOfPath(path) != ImageFormat::None;
}

std::vector<ConvertedGrid> convertToVdb(const std::vector<ConvertInput>& inputs,
                                        const std::string& outputPath,
                                        const ConvertOptions& options) {
  if (inputs.empty()) throw SceneError("convert: no inputs given; expected NAME=FILE ...");
  if (outputPath.empty()) throw SceneError("convert: no output file given (-o FILE.vdb)");
  parseGridClass(options.gridClass);  // fail before reading anything
  std::set<std::string> names;
  for (const ConvertInput& in : inputs) {
    if (in.gridName.empty()) throw SceneError("convert: " + in.path + ": empty grid name");
    if (!names.insert(in.gridName).second)
      throw SceneError("convert: grid name '" + in.gridName +
                       "' given twice; each grid of one output needs its own name");
    if (!hasImageHeader(in.path) && !options.hasRawLayout)
      throw SceneError("convert: " + in.path +
                       ": not a NIfTI, NRRD, MetaImage, MGH or VTI file (.nii, .nii.gz, .hdr, .nrrd, "
                       ".nhdr, .mha, .mhd, .mgh, .mgz, .vti); a raw file needs --dims and --type");
  }
  if (options.hasRawLayout) checkRawLayout(options.raw);
  // The output's folder, kind (regular, symlink, device) and that it is no input, before
  // reading anything (core/output_file.h).
  const core::OutputTarget target = core::resolveOutputTarget(outputPath);
  {
    std::vector<std::string> paths;
    for (const ConvertInput& in : inputs) paths.push_back(in.path);
    core::checkOutputIsNotAnInput(target.target, paths);
  }

  openvdb::initialize();
  openvdb::GridPtrVec grids;
  std::vector<ConvertedGrid> reports;
  IVec3 firstDims{0};
  openvdb::math::Mat4d firstMatrix;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const ConvertInput& in = inputs[i];
    const DenseVolume v = isNiftiPath(in.path)                             ? readNifti(in.path)
                          : imageFormatOfPath(in.path) != ImageFormat::None ? readImage(in.path, in.gridName)
                                                                            : readRaw(in.path, options.raw);
    if (i == 0) {
      firstDims = v.dims;
      firstMatrix = v.indexToWorld;
    } else if (v.dims != firstDims || !sameTransform(v.indexToWorld, firstMatrix)) {
      throw SceneError("convert: " + in.path + " (" + dimsText(v.dims) + ", ijk->xyz " +
                       matrixText(v.indexToWorld) + ") does not match " + inputs[0].path + " (" +
                       dimsText(firstDims) + ", ijk->xyz " + matrixText(firstMatrix) +
                       "); all grids of one .vdb must share dimensions and transform");
    }
    ConvertedGrid report;
    grids.push_back(makeGrid(in, v, options, report));
    reports.push_back(report);
  }

  // Written through our own stream so that every failed write is seen (io::File::write does
  // not check its stream after writing: a full disk gave a truncated .vdb renamed into place).
  // Devices and FIFOs are written in place, without the seekable grid offsets.
  core::TemporaryOutput tmp(target);
  try {
    openvdb::MetaMap fileMeta;
    fileMeta.insertMeta("creator", openvdb::StringMetadata("mfrt convert"));
    std::ofstream file(tmp.path(), std::ios::binary | (target.inPlace ? std::ios::out
                                                                       : std::ios::out | std::ios::trunc));
    if (!file) throw IoError(outputPath + ": cannot open for writing: " + std::strerror(errno));
    if (isNanoVdbPath(outputPath)) writeNanoVdbGrids(file, grids, outputPath);  // nanovdb_file.h
    else CheckedVdbWriter().writeTo(file, grids, fileMeta, !target.inPlace);
    file.flush();
    if (!file) throw IoError(outputPath + ": writing failed: " + std::strerror(errno));
    file.close();
    if (file.fail()) throw IoError(outputPath + ": writing failed: " + std::strerror(errno));
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {  // openvdb::Exception or a stream failure
    throw IoError(outputPath + ": writing failed: " + e.what());
  }
  tmp.commit();
  return reports;
}

}  // namespace mfrt::volume
