// See image_formats.h. Every reader ends in the same checks (three positive dimensions, the
// data size against the dimensions and type, finite index-to-world entries): what is
// peculiar to a format is its header. Errors name the file and the header key (NRRD and
// MetaImage: with its line), the XML element (VTI) or the byte offset (MGH).
//
// World frames: NIfTI and MGH are RAS (+x right, +y anterior, +z superior), and mfrt's
// converted medical volumes keep that frame, so NRRD files in an anatomical `space` (LPS, LAS)
// and MetaImage files (ITK's frame, LPS) are turned into RAS by negating the world axes that
// differ; NRRD's non-anatomical spaces and VTI are kept as written.
#include "volume/image_formats.h"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/errors.h"
#include "core/memory_budget.h"
#include "core/output_file.h"

namespace mfrt::volume {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------
// shared helpers

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

bool endsWith(const std::string& s, const char* suffix) {
  const std::size_t n = std::strlen(suffix);
  return s.size() >= n && lower(s.substr(s.size() - n)) == suffix;
}

int sampleBytes(ImageSample s) {
  switch (s) {
    case ImageSample::I8:
    case ImageSample::U8: return 1;
    case ImageSample::I16:
    case ImageSample::U16: return 2;
    case ImageSample::I32:
    case ImageSample::U32:
    case ImageSample::F32: return 4;
    case ImageSample::I64:
    case ImageSample::U64:
    case ImageSample::F64: return 8;
  }
  return 1;
}

bool hostBigEndian() {
  const std::uint16_t one = 1;
  return *reinterpret_cast<const unsigned char*>(&one) == 0;
}

void requireFile(const std::string& path, const std::string& what) {
  const std::string kind = core::describeNonRegularFile(path);
  if (!kind.empty()) throw IoError(path + ": " + what + " is " + kind + " (expected a regular file)");
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(path + ": no such file" + (what == "input" ? "" : " (" + what + ")"));
}

/// The whole file, after a memory check.
std::string readWholeFile(const std::string& path, const std::string& what) {
  requireFile(path, what);
  std::error_code ec;
  const std::uint64_t size = fs::file_size(path, ec);
  if (ec) throw IoError(path + ": cannot read the file size: " + ec.message());
  core::requireMemory(double(size), path + ": the file's " + std::to_string(size) + " bytes");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open for reading: " + std::strerror(errno));
  std::string bytes(std::size_t(size), '\0');
  if (size) in.read(bytes.data(), std::streamsize(size));
  if (!in) throw IoError(path + ": read failed after " + std::to_string(in.gcount()) + " bytes");
  return bytes;
}

/// zlib or gzip data (detected from its header; concatenated gzip members too), inflated.
/// `expected` > 0: the size the data must inflate to exactly; 0: unknown (checked against the
/// memory limit as it grows). `what` names the data in messages.
std::vector<unsigned char> inflateAll(const unsigned char* data, std::size_t size, std::size_t expected,
                                      const std::string& path, const std::string& what) {
  std::vector<unsigned char> out(expected ? expected : std::max<std::size_t>(size * 4, 4096));
  z_stream z{};
  if (inflateInit2(&z, 15 + 32) != Z_OK) throw IoError(path + ": cannot initialise zlib");
  z.next_in = const_cast<unsigned char*>(data);
  z.avail_in = 0;
  std::size_t inPos = 0, outPos = 0;
  int rc = Z_OK;
  for (;;) {
    if (z.avail_in == 0 && inPos < size) {
      const std::size_t n = std::min<std::size_t>(size - inPos, 1u << 30);
      z.next_in = const_cast<unsigned char*>(data + inPos);
      z.avail_in = uInt(n);
      inPos += n;
    }
    if (outPos == out.size()) {
      if (expected) {  // more data than the header says
        inflateEnd(&z);
        throw IoError(path + ": " + what + " inflates to more than the " + std::to_string(expected) +
                      " bytes its header describes");
      }
      core::requireMemory(double(out.size()) * 2.0, path + ": inflating " + what);
      out.resize(out.size() * 2);
    }
    const std::size_t room = std::min<std::size_t>(out.size() - outPos, 1u << 30);
    z.next_out = out.data() + outPos;
    z.avail_out = uInt(room);
    rc = inflate(&z, Z_NO_FLUSH);
    outPos += room - z.avail_out;
    if (rc == Z_STREAM_END) {
      // Another gzip member may follow (concatenated .gz files are one file to gzip).
      const std::size_t left = z.avail_in + (size - inPos);
      if (left >= 2 && z.next_in[0] == 0x1f && z.next_in[1] == 0x8b) {
        inflateReset(&z);
        continue;
      }
      break;
    }
    if (rc != Z_OK && rc != Z_BUF_ERROR) break;
    if (rc == Z_BUF_ERROR && z.avail_in == 0 && inPos >= size) break;  // input ended early
  }
  const std::string msg = z.msg ? z.msg : "";
  inflateEnd(&z);
  if (rc != Z_STREAM_END)
    throw IoError(path + ": " + what + " is not valid zlib/gzip data" +
                  (rc == Z_BUF_ERROR ? std::string(" (truncated after ") + std::to_string(outPos) + " bytes)"
                                     : (msg.empty() ? std::string() : " (" + msg + ")")));
  if (expected && outPos != expected)
    throw IoError(path + ": " + what + " inflates to " + std::to_string(outPos) + " bytes, expected " +
                  std::to_string(expected));
  out.resize(outPos);
  return out;
}

/// `count` whitespace-separated numbers from text, decoded into host-order float64 voxels
/// (the reader keeps the declared type's integer flag). `what` names the data.
std::shared_ptr<std::vector<unsigned char>> parseAscii(const char* begin, const char* end, std::size_t count,
                                                       const std::string& path, const std::string& what) {
  core::requireMemory(double(count) * 8.0, path + ": the " + what + " as float64 values");
  auto bytes = std::make_shared<std::vector<unsigned char>>(count * 8);
  std::size_t n = 0;
  const char* p = begin;
  while (p < end) {
    while (p < end && (std::isspace(static_cast<unsigned char>(*p)) || *p == ',')) ++p;
    if (p >= end) break;
    const char* q = p;
    while (q < end && !std::isspace(static_cast<unsigned char>(*q)) && *q != ',') ++q;
    const std::string token(p, q);
    char* stop = nullptr;
    const double v = std::strtod(token.c_str(), &stop);
    if (token.empty() || *stop != '\0')
      throw IoError(path + ": " + what + ": value " + std::to_string(n) + " '" + token.substr(0, 32) +
                    "' is not a number");
    if (n == count)
      throw IoError(path + ": " + what + " has more than the " + std::to_string(count) + " values the header describes");
    std::memcpy(bytes->data() + 8 * n, &v, 8);
    ++n;
    p = q;
  }
  if (n != count)
    throw IoError(path + ": " + what + " has " + std::to_string(n) + " values, expected " + std::to_string(count));
  return bytes;
}

/// Decodes hex digit pairs (NRRD "hex" encoding) into `count` bytes.
std::shared_ptr<std::vector<unsigned char>> parseHex(const char* begin, const char* end, std::size_t count,
                                                     const std::string& path) {
  auto bytes = std::make_shared<std::vector<unsigned char>>(count);
  std::size_t n = 0;
  int half = -1;
  for (const char* p = begin; p < end; ++p) {
    const unsigned char c = static_cast<unsigned char>(*p);
    if (std::isspace(c)) continue;
    if (!std::isxdigit(c)) throw IoError(path + ": hex data: '" + std::string(1, char(c)) + "' is not a hex digit");
    const int v = std::isdigit(c) ? c - '0' : std::tolower(c) - 'a' + 10;
    if (half < 0) {
      half = v;
      continue;
    }
    if (n == count) throw IoError(path + ": hex data is longer than the " + std::to_string(count) + " bytes described");
    (*bytes)[n++] = static_cast<unsigned char>(half * 16 + v);
    half = -1;
  }
  if (n != count || half >= 0)
    throw IoError(path + ": hex data has " + std::to_string(n) + " bytes, expected " + std::to_string(count));
  return bytes;
}

/// Numbers of a header value ("1 2 3", "(1,2,3)"); false when a token is not a number.
bool parseNumbers(const std::string& text, std::vector<double>& out) {
  std::string s = text;
  for (char& c : s)
    if (c == '(' || c == ')' || c == ',') c = ' ';
  std::istringstream in(s);
  std::string token;
  out.clear();
  while (in >> token) {
    char* stop = nullptr;
    const double v = std::strtod(token.c_str(), &stop);
    if (*stop != '\0') return false;
    out.push_back(v);
  }
  return true;
}

/// Fills the matrix from three axis vectors (world direction times spacing) and the origin.
void setMatrix(ImageVolume& v, const DVec3 axes[3], const DVec3& origin) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) v.indexToWorld[r][c] = axes[c][r];
    v.indexToWorld[r][3] = origin[r];
  }
}

/// Negates world rows (LPS -> RAS: x and y).
void flipWorld(ImageVolume& v, bool x, bool y, bool z) {
  const bool flip[3] = {x, y, z};
  for (int r = 0; r < 3; ++r)
    if (flip[r])
      for (int c = 0; c < 4; ++c) v.indexToWorld[r][c] = -v.indexToWorld[r][c] + 0.0;
}

std::uint64_t voxelCount(const IVec3& d) { return std::uint64_t(d.x) * std::uint64_t(d.y) * std::uint64_t(d.z); }

/// The final checks every reader shares.
void finish(ImageVolume& v, const std::string& path) {
  if (v.dims.x < 1 || v.dims.y < 1 || v.dims.z < 1)
    throw IoError(path + ": dimensions " + std::to_string(v.dims.x) + "x" + std::to_string(v.dims.y) + "x" +
                  std::to_string(v.dims.z) + " are not valid");
  const std::uint64_t expect = voxelCount(v.dims) * std::uint64_t(sampleBytes(v.sample));
  if (!v.bytes || v.bytes->size() != expect)
    throw IoError(path + ": the voxel data has " + std::to_string(v.bytes ? v.bytes->size() : 0) +
                  " bytes, expected " + std::to_string(expect));
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c)
      if (!std::isfinite(v.indexToWorld[r][c]))
        throw IoError(path + ": the index-to-world matrix (" + v.transformSource + ") is not finite");
}

/// Text header lines of NRRD and MetaImage: position after the line and its number.
struct Line {
  std::string text;
  int number = 0;
};

// ---------------------------------------------------------------------------------------
// NRRD (teem's format, http://teem.sourceforge.net/nrrd/format.html)

bool nrrdType(const std::string& t, ImageSample& s) {
  static const std::map<std::string, ImageSample> kTypes = {
      {"signed char", ImageSample::I8}, {"int8", ImageSample::I8}, {"int8_t", ImageSample::I8},
      {"uchar", ImageSample::U8}, {"unsigned char", ImageSample::U8}, {"uint8", ImageSample::U8},
      {"uint8_t", ImageSample::U8}, {"short", ImageSample::I16}, {"short int", ImageSample::I16},
      {"signed short", ImageSample::I16}, {"signed short int", ImageSample::I16}, {"int16", ImageSample::I16},
      {"int16_t", ImageSample::I16}, {"ushort", ImageSample::U16}, {"unsigned short", ImageSample::U16},
      {"unsigned short int", ImageSample::U16}, {"uint16", ImageSample::U16}, {"uint16_t", ImageSample::U16},
      {"int", ImageSample::I32}, {"signed int", ImageSample::I32}, {"int32", ImageSample::I32},
      {"int32_t", ImageSample::I32}, {"uint", ImageSample::U32}, {"unsigned int", ImageSample::U32},
      {"uint32", ImageSample::U32}, {"uint32_t", ImageSample::U32}, {"longlong", ImageSample::I64},
      {"long long", ImageSample::I64}, {"long long int", ImageSample::I64}, {"signed long long", ImageSample::I64},
      {"signed long long int", ImageSample::I64}, {"int64", ImageSample::I64}, {"int64_t", ImageSample::I64},
      {"ulonglong", ImageSample::U64}, {"unsigned long long", ImageSample::U64},
      {"unsigned long long int", ImageSample::U64}, {"uint64", ImageSample::U64}, {"uint64_t", ImageSample::U64},
      {"float", ImageSample::F32}, {"double", ImageSample::F64}};
  const auto it = kTypes.find(lower(t));
  if (it == kTypes.end()) return false;
  s = it->second;
  return true;
}

ImageVolume readNrrd(const std::string& path) {
  const std::string file = readWholeFile(path, "input");
  // Header lines up to the first empty line (attached data follows it) or the end (.nhdr).
  std::vector<Line> lines;
  std::size_t pos = 0;
  int number = 0;
  bool blank = false;
  while (pos < file.size()) {
    std::size_t eol = file.find('\n', pos);
    const bool last = eol == std::string::npos;
    if (last) eol = file.size();
    std::string text = file.substr(pos, eol - pos);
    if (!text.empty() && text.back() == '\r') text.pop_back();
    pos = last ? eol : eol + 1;
    ++number;
    if (text.empty()) {
      blank = true;
      break;
    }
    lines.push_back({text, number});
    if (number > 100000) break;
  }
  if (lines.empty() || lines[0].text.compare(0, 7, "NRRD000") != 0 || lines[0].text.size() != 8)
    throw IoError(path + ": line 1: not a NRRD file (expected the magic 'NRRD0001'..'NRRD0005')");

  std::map<std::string, Line> fields;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::string& t = lines[i].text;
    if (t[0] == '#') continue;
    if (t.find(":=") != std::string::npos) continue;  // key/value pair: not ours
    const std::size_t colon = t.find(": ");
    if (colon == std::string::npos)
      throw IoError(path + ": line " + std::to_string(lines[i].number) + ": expected 'field: value', got '" +
                    t.substr(0, 60) + "'");
    std::string key = lower(t.substr(0, colon));
    if (key == "datafile") key = "data file";
    if (key == "centerings") key = "centers";
    if (fields.count(key))
      throw IoError(path + ": line " + std::to_string(lines[i].number) + ": field '" + key + "' given twice");
    fields[key] = {trim(t.substr(colon + 2)), lines[i].number};
  }
  const auto at = [&](const std::string& key) {
    return path + ": line " + std::to_string(fields[key].number) + ": field '" + key + "'";
  };
  const auto require = [&](const std::string& key) -> const std::string& {
    if (!fields.count(key)) throw IoError(path + ": NRRD header has no '" + key + "' field");
    return fields[key].text;
  };

  ImageVolume v;
  if (!nrrdType(require("type"), v.sample)) {
    if (lower(fields["type"].text) == "block")
      throw UnsupportedError(at("type") + ": 'block' samples are not supported; expected a scalar type");
    throw IoError(at("type") + ": '" + fields["type"].text + "' is not a NRRD type (expected e.g. uchar, short, "
                  "ushort, int, float, double)");
  }
  v.integer = v.sample != ImageSample::F32 && v.sample != ImageSample::F64;
  const std::string dimension = require("dimension");
  if (dimension != "3")
    throw UnsupportedError(at("dimension") + ": " + dimension + "; expected 3 (one scalar 3-D volume)");
  std::vector<double> n;
  if (!parseNumbers(require("sizes"), n) || n.size() != 3 ||
      std::any_of(n.begin(), n.end(), [](double x) { return !(x >= 1 && x <= (1 << 30) && x == std::floor(x)); }))
    throw IoError(at("sizes") + ": '" + fields["sizes"].text + "': expected three positive integers");
  v.dims = IVec3(int(n[0]), int(n[1]), int(n[2]));

  // Space: directions and origin (orientation) or spacings (axis-aligned, origin 0).
  DVec3 axes[3] = {DVec3(1, 0, 0), DVec3(0, 1, 0), DVec3(0, 0, 1)};
  DVec3 origin(0.0);
  std::string space;
  if (fields.count("space")) {
    space = lower(fields["space"].text);
    static const std::map<std::string, std::string> kAlias = {
        {"ras", "right-anterior-superior"}, {"las", "left-anterior-superior"}, {"lps", "left-posterior-superior"}};
    if (kAlias.count(space)) space = kAlias.at(space);
    const bool known = space == "right-anterior-superior" || space == "left-anterior-superior" ||
                       space == "left-posterior-superior" || space == "scanner-xyz" ||
                       space == "3d-right-handed" || space == "3d-left-handed";
    if (!known)
      throw UnsupportedError(at("space") + ": '" + fields["space"].text + "' is not supported; expected a 3-D space "
                             "(right-anterior-superior, left-anterior-superior, left-posterior-superior, "
                             "scanner-xyz, 3D-right-handed, 3D-left-handed)");
  }
  if (fields.count("space dimension") && fields["space dimension"].text != "3")
    throw UnsupportedError(at("space dimension") + ": " + fields["space dimension"].text + "; expected 3");
  if (fields.count("space directions")) {
    std::string s = fields["space directions"].text;
    std::vector<std::string> vecs;
    std::size_t p = 0;
    while ((p = s.find_first_not_of(" \t", p)) != std::string::npos) {
      if (s.compare(p, 4, "none") == 0) {
        vecs.push_back("none");
        p += 4;
        continue;
      }
      const std::size_t close = s.find(')', p);
      if (s[p] != '(' || close == std::string::npos) {
        vecs.clear();
        vecs.push_back("?");
        break;
      }
      vecs.push_back(s.substr(p, close + 1 - p));
      p = close + 1;
    }
    if (vecs.size() != 3 || std::find(vecs.begin(), vecs.end(), "?") != vecs.end())
      throw IoError(at("space directions") + ": '" + s + "': expected three vectors (x,y,z)");
    for (int a = 0; a < 3; ++a) {
      if (vecs[a] == "none")
        throw UnsupportedError(at("space directions") + ": axis " + std::to_string(a) +
                               " is 'none' (not spatial); expected three spatial axes");
      std::vector<double> c;
      if (!parseNumbers(vecs[a], c) || c.size() != 3)
        throw IoError(at("space directions") + ": '" + vecs[a] + "': expected a vector of three numbers");
      axes[a] = DVec3(c[0], c[1], c[2]);
    }
    v.transformSource = "space directions";
  } else if (fields.count("spacings")) {
    std::vector<double> s;
    if (!parseNumbers(lower(fields["spacings"].text), s) || s.size() != 3)
      throw IoError(at("spacings") + ": '" + fields["spacings"].text + "': expected three numbers");
    for (int a = 0; a < 3; ++a) axes[a][a] = std::isfinite(s[a]) ? s[a] : 1.0;  // NaN: unknown
    v.transformSource = "spacings";
  } else {
    v.transformSource = "none (unit spacing)";
  }
  if (fields.count("space origin")) {
    std::vector<double> c;
    if (!parseNumbers(fields["space origin"].text, c) || c.size() != 3)
      throw IoError(at("space origin") + ": '" + fields["space origin"].text + "': expected (x,y,z)");
    origin = DVec3(c[0], c[1], c[2]);
    v.transformSource += ", space origin";
  }
  for (int a = 0; a < 3; ++a)
    if (!(glm::length(axes[a]) > 0.0))
      throw IoError(path + ": axis " + std::to_string(a) + " of the NRRD header has a zero or non-finite step (" +
                    v.transformSource + ")");
  setMatrix(v, axes, origin);
  if (space == "left-posterior-superior") {
    flipWorld(v, true, true, false);
    v.transformSource += " (LPS -> RAS)";
  } else if (space == "left-anterior-superior") {
    flipWorld(v, true, false, false);
    v.transformSource += " (LAS -> RAS)";
  }
  if (fields.count("space units")) {
    std::string u = fields["space units"].text;
    u.erase(std::remove(u.begin(), u.end(), '"'), u.end());
    std::istringstream in(u);
    std::string a, b, c;
    if (in >> a >> b >> c && a == b && b == c) v.units = a;
  }

  // Encoding and byte order.
  std::string encoding = lower(require("encoding"));
  if (encoding == "gz") encoding = "gzip";
  if (encoding == "text" || encoding == "txt") encoding = "ascii";
  if (encoding == "bz2" || encoding == "bzip2")
    throw UnsupportedError(at("encoding") + ": bzip2 is not supported; expected raw, gzip, ascii or hex");
  if (encoding != "raw" && encoding != "gzip" && encoding != "ascii" && encoding != "hex")
    throw IoError(at("encoding") + ": '" + fields["encoding"].text + "': expected raw, gzip, ascii or hex");
  const int bytesPer = sampleBytes(v.sample);
  if (bytesPer > 1 && (encoding == "raw" || encoding == "gzip" || encoding == "hex")) {
    const std::string e = lower(require("endian"));
    if (e != "little" && e != "big") throw IoError(at("endian") + ": '" + fields["endian"].text + "': expected little or big");
    v.bigEndian = e == "big";
  }
  v.format = "nrrd " + encoding;

  // The data: after the blank line, or in the detached "data file".
  std::string detached;
  const std::string* data = &file;
  std::size_t start = pos;
  if (fields.count("data file")) {
    const std::string name = fields["data file"].text;
    if (name.rfind("LIST", 0) == 0 || name.find('%') != std::string::npos || name.find(' ') != std::string::npos)
      throw UnsupportedError(at("data file") + ": '" + name + "': several data files are not supported; "
                             "expected one file name");
    const fs::path dp = fs::path(name).is_absolute() ? fs::path(name) : fs::path(path).parent_path() / name;
    detached = readWholeFile(dp.string(), "the data file of " + path);
    data = &detached;
    start = 0;
  } else if (!blank) {
    throw IoError(path + ": NRRD header has no 'data file' field and no data after it (expected an empty line "
                  "and the data, or 'data file: NAME' in a .nhdr)");
  }
  const auto skipValue = [&](const std::string& key) -> long long {
    if (!fields.count(key)) return 0;
    char* stop = nullptr;
    const long long x = std::strtoll(fields[key].text.c_str(), &stop, 10);
    if (*stop != '\0' || x < -1 || (x == -1 && key == "line skip"))
      throw IoError(at(key) + ": '" + fields[key].text + "': expected an integer >= 0" +
                    (key == "byte skip" ? " (or -1)" : ""));
    return x;
  };
  for (long long l = skipValue("line skip"); l > 0; --l) {
    const std::size_t eol = data->find('\n', start);
    if (eol == std::string::npos) throw IoError(at("line skip") + ": the data has fewer lines than it skips");
    start = eol + 1;
  }
  const long long byteSkip = skipValue("byte skip");
  const std::uint64_t count = voxelCount(v.dims);
  const std::uint64_t rawBytes = count * std::uint64_t(bytesPer);
  const auto take = [&](const unsigned char* p, std::size_t size, long long skip, const std::string& what) {
    std::uint64_t from = 0;
    if (skip == -1) {
      if (size < rawBytes) throw IoError(path + ": " + what + " has " + std::to_string(size) + " bytes, expected at least " + std::to_string(rawBytes));
      from = size - rawBytes;
    } else {
      from = std::uint64_t(skip);
    }
    if (size < from || size - from != rawBytes)
      throw IoError(path + ": " + what + " has " + std::to_string(size) + " bytes" +
                    (from ? " (" + std::to_string(from) + " skipped)" : std::string()) + ", expected " +
                    std::to_string(rawBytes) + " (sizes " + fields["sizes"].text + " x " + std::to_string(bytesPer) +
                    " bytes of " + fields["type"].text + ")");
    return std::make_shared<std::vector<unsigned char>>(p + from, p + size);
  };
  const auto* base = reinterpret_cast<const unsigned char*>(data->data()) + start;
  const std::size_t size = data->size() - start;
  const std::string what = fields.count("data file") ? "the data file" : "the data after the header";
  core::requireMemory(double(rawBytes), path + ": the NRRD voxel data (" + std::to_string(rawBytes) + " bytes)");
  if (encoding == "raw") {
    v.bytes = take(base, size, byteSkip, what);
  } else if (encoding == "gzip") {
    if (byteSkip == -1) throw UnsupportedError(at("byte skip") + ": -1 is only defined for raw encoding");
    const std::vector<unsigned char> inflated = inflateAll(base, size, 0, path, what + " (gzip)");
    v.bytes = take(inflated.data(), inflated.size(), byteSkip, what + " (inflated)");
  } else {
    if (byteSkip != 0) throw UnsupportedError(at("byte skip") + ": not supported with " + encoding + " encoding");
    const char* b = reinterpret_cast<const char*>(base);
    if (encoding == "hex") {
      v.bytes = parseHex(b, b + size, std::size_t(rawBytes), path);
    } else {
      v.bytes = parseAscii(b, b + size, std::size_t(count), path, what + " (ascii)");
      v.sample = ImageSample::F64;
      v.bigEndian = hostBigEndian();
    }
  }
  finish(v, path);
  return v;
}

// ---------------------------------------------------------------------------------------
// MetaImage (ITK's MetaIO, https://itk.org/Wiki/ITK/MetaIO/Documentation)

bool metaType(const std::string& t, ImageSample& s) {
  static const std::map<std::string, ImageSample> kTypes = {
      {"MET_CHAR", ImageSample::I8}, {"MET_UCHAR", ImageSample::U8}, {"MET_SHORT", ImageSample::I16},
      {"MET_USHORT", ImageSample::U16}, {"MET_INT", ImageSample::I32}, {"MET_UINT", ImageSample::U32},
      {"MET_LONG", ImageSample::I32}, {"MET_ULONG", ImageSample::U32}, {"MET_LONG_LONG", ImageSample::I64},
      {"MET_ULONG_LONG", ImageSample::U64}, {"MET_FLOAT", ImageSample::F32}, {"MET_DOUBLE", ImageSample::F64}};
  const auto it = kTypes.find(t);
  if (it == kTypes.end()) return false;
  s = it->second;
  return true;
}

ImageVolume readMetaImage(const std::string& path) {
  const std::string file = readWholeFile(path, "input");
  std::map<std::string, Line> keys;  // lower-case key
  std::size_t pos = 0;
  int number = 0;
  bool sawDataFile = false;
  while (pos < file.size() && !sawDataFile) {
    std::size_t eol = file.find('\n', pos);
    if (eol == std::string::npos) eol = file.size();
    std::string text = file.substr(pos, eol - pos);
    if (!text.empty() && text.back() == '\r') text.pop_back();
    pos = std::min(file.size(), eol + 1);
    ++number;
    if (trim(text).empty()) continue;
    const std::size_t eq = text.find('=');
    if (eq == std::string::npos || number > 10000)
      throw IoError(path + ": line " + std::to_string(number) + ": expected 'Key = Value', got '" +
                    text.substr(0, 60) + "'" + (number == 1 ? " (not a MetaImage header)" : ""));
    const std::string key = lower(trim(text.substr(0, eq)));
    keys[key] = {trim(text.substr(eq + 1)), number};
    sawDataFile = key == "elementdatafile";  // always the last key; LOCAL data follows it
  }
  const auto at = [&](const std::string& key) {
    return path + ": line " + std::to_string(keys[key].number) + ": '" + key + "'";
  };
  const auto has = [&](const std::string& key) { return keys.count(key) > 0; };
  const auto require = [&](const std::string& key, const char* name) -> const std::string& {
    if (!has(key)) throw IoError(path + ": MetaImage header has no '" + std::string(name) + "' key");
    return keys[key].text;
  };
  const auto boolean = [&](const std::string& key, bool fallback) {
    if (!has(key)) return fallback;
    const std::string b = lower(keys[key].text);
    if (b == "true" || b == "1") return true;
    if (b == "false" || b == "0") return false;
    throw IoError(at(key) + ": '" + keys[key].text + "': expected True or False");
  };
  const auto numbers = [&](const std::string& key, std::size_t n) {
    std::vector<double> x;
    if (!parseNumbers(keys[key].text, x) || x.size() != n)
      throw IoError(at(key) + ": '" + keys[key].text + "': expected " + std::to_string(n) + " numbers");
    return x;
  };
  if (!sawDataFile) throw IoError(path + ": MetaImage header has no 'ElementDataFile' key (it must be the last key)");
  if (has("objecttype") && lower(keys["objecttype"].text) != "image")
    throw UnsupportedError(at("objecttype") + ": '" + keys["objecttype"].text + "'; expected Image");
  const std::string ndims = require("ndims", "NDims");
  if (ndims != "3") throw UnsupportedError(at("ndims") + ": " + ndims + "; expected 3 (one scalar 3-D volume)");
  ImageVolume v;
  require("dimsize", "DimSize");
  const std::vector<double> d = numbers("dimsize", 3);
  for (double x : d)
    if (!(x >= 1 && x <= (1 << 30) && x == std::floor(x)))
      throw IoError(at("dimsize") + ": '" + keys["dimsize"].text + "': expected three positive integers");
  v.dims = IVec3(int(d[0]), int(d[1]), int(d[2]));
  if (!metaType(require("elementtype", "ElementType"), v.sample))
    throw UnsupportedError(at("elementtype") + ": '" + keys["elementtype"].text + "' is not supported; expected "
                           "MET_CHAR, MET_UCHAR, MET_SHORT, MET_USHORT, MET_INT, MET_UINT, MET_LONG_LONG, "
                           "MET_ULONG_LONG, MET_FLOAT or MET_DOUBLE");
  v.integer = v.sample != ImageSample::F32 && v.sample != ImageSample::F64;
  if (has("elementnumberofchannels") && keys["elementnumberofchannels"].text != "1")
    throw UnsupportedError(at("elementnumberofchannels") + ": " + keys["elementnumberofchannels"].text +
                           " channels; expected 1 (scalar voxels)");
  if (has("elementbyteordermsb") && has("binarydatabyteordermsb") &&
      boolean("elementbyteordermsb", false) != boolean("binarydatabyteordermsb", false))
    throw IoError(at("binarydatabyteordermsb") + ": contradicts ElementByteOrderMSB");
  v.bigEndian = boolean("elementbyteordermsb", boolean("binarydatabyteordermsb", false));

  DVec3 spacing(1.0), origin(0.0);
  if (has("elementspacing")) {
    const std::vector<double> s = numbers("elementspacing", 3);
    spacing = DVec3(s[0], s[1], s[2]);
  }
  v.transformSource = "ElementSpacing";
  for (const char* key : {"offset", "position", "origin"})
    if (has(key)) {
      const std::vector<double> o = numbers(key, 3);
      origin = DVec3(o[0], o[1], o[2]);
      v.transformSource += std::string(", ") + (key[0] == 'o' && key[1] == 'f' ? "Offset" : key[0] == 'p' ? "Position" : "Origin");
      break;
    }
  DVec3 axes[3] = {DVec3(1, 0, 0), DVec3(0, 1, 0), DVec3(0, 0, 1)};
  for (const char* key : {"transformmatrix", "rotation", "orientation"})
    if (has(key)) {
      const std::vector<double> m = numbers(key, 9);
      // Row a of the matrix is the world direction of index axis a (ITK MetaImageIO).
      for (int a = 0; a < 3; ++a) axes[a] = DVec3(m[3 * a], m[3 * a + 1], m[3 * a + 2]);
      v.transformSource += std::string(", ") + (key[0] == 't' ? "TransformMatrix" : key[0] == 'r' ? "Rotation" : "Orientation");
      break;
    }
  for (int a = 0; a < 3; ++a) {
    if (!(spacing[a] > 0.0) || !std::isfinite(spacing[a]))
      throw IoError(at("elementspacing") + ": '" + keys["elementspacing"].text + "': expected three positive numbers");
    axes[a] *= spacing[a];
  }
  setMatrix(v, axes, origin);
  flipWorld(v, true, true, false);  // ITK's physical frame is LPS
  v.transformSource += " (LPS -> RAS)";

  const bool binary = boolean("binarydata", true);
  const bool compressed = boolean("compresseddata", false);
  if (!binary && compressed) throw IoError(at("compresseddata") + ": True with BinaryData = False");
  v.format = std::string("metaimage ") + (!binary ? "ascii" : compressed ? "zlib" : "raw");

  const std::string dataFile = keys["elementdatafile"].text;
  std::string detached;
  const std::string* data = &file;
  std::size_t start = pos;
  if (lower(dataFile) != "local") {
    if (dataFile.rfind("LIST", 0) == 0 || dataFile.find('%') != std::string::npos ||
        dataFile.find(' ') != std::string::npos)
      throw UnsupportedError(at("elementdatafile") + ": '" + dataFile + "': several data files (one per slice) "
                             "are not supported; expected LOCAL or one file name");
    const fs::path dp = fs::path(dataFile).is_absolute() ? fs::path(dataFile) : fs::path(path).parent_path() / dataFile;
    detached = readWholeFile(dp.string(), "the data file of " + path);
    data = &detached;
    start = 0;
  }
  long long headerSize = 0;
  if (has("headersize")) {
    char* stop = nullptr;
    headerSize = std::strtoll(keys["headersize"].text.c_str(), &stop, 10);
    if (*stop != '\0' || headerSize < -1) throw IoError(at("headersize") + ": '" + keys["headersize"].text + "': expected an integer >= -1");
  }
  const std::uint64_t count = voxelCount(v.dims);
  const std::uint64_t rawBytes = count * std::uint64_t(sampleBytes(v.sample));
  const unsigned char* base = reinterpret_cast<const unsigned char*>(data->data()) + start;
  std::size_t size = data->size() - start;
  const std::string what = lower(dataFile) == "local" ? "the data after the header" : "the data file " + dataFile;
  if (headerSize == -1) {
    if (compressed || !binary) throw UnsupportedError(at("headersize") + ": -1 is only supported for raw binary data");
    if (size < rawBytes) throw IoError(path + ": " + what + " has " + std::to_string(size) + " bytes, expected at least " + std::to_string(rawBytes));
    base += size - rawBytes;
    size = std::size_t(rawBytes);
  } else if (headerSize > 0) {
    if (std::uint64_t(headerSize) > size) throw IoError(at("headersize") + ": " + std::to_string(headerSize) + " bytes, the data has " + std::to_string(size));
    base += headerSize;
    size -= std::size_t(headerSize);
  }
  core::requireMemory(double(rawBytes), path + ": the MetaImage voxel data (" + std::to_string(rawBytes) + " bytes)");
  if (!binary) {
    const char* b = reinterpret_cast<const char*>(base);
    v.bytes = parseAscii(b, b + size, std::size_t(count), path, what + " (ASCII)");
    v.sample = ImageSample::F64;
    v.bigEndian = hostBigEndian();
  } else if (compressed) {
    if (has("compresseddatasize")) {
      char* stop = nullptr;
      const long long c = std::strtoll(keys["compresseddatasize"].text.c_str(), &stop, 10);
      if (*stop != '\0' || c < 1 || std::uint64_t(c) > size)
        throw IoError(at("compresseddatasize") + ": '" + keys["compresseddatasize"].text + "': expected a size of at most the " +
                      std::to_string(size) + " bytes there are");
      size = std::size_t(c);
    }
    v.bytes = std::make_shared<std::vector<unsigned char>>(
        inflateAll(base, size, std::size_t(rawBytes), path, what + " (CompressedData)"));
  } else {
    if (size != rawBytes)
      throw IoError(path + ": " + what + " has " + std::to_string(size) + " bytes, expected " + std::to_string(rawBytes) +
                    " (DimSize " + keys["dimsize"].text + " x " + std::to_string(sampleBytes(v.sample)) + " bytes of " +
                    keys["elementtype"].text + ")");
    v.bytes = std::make_shared<std::vector<unsigned char>>(base, base + size);
  }
  v.units = "mm";  // MetaIO has no unit key; ITK's physical space is in mm
  finish(v, path);
  return v;
}

// ---------------------------------------------------------------------------------------
// FreeSurfer MGH (.mgh, gzip-compressed .mgz): a 284-byte big-endian header, then the voxels

ImageVolume readMgh(const std::string& path) {
  const std::string raw = readWholeFile(path, "input");
  std::vector<unsigned char> inflated;
  const unsigned char* p = reinterpret_cast<const unsigned char*>(raw.data());
  std::size_t size = raw.size();
  const bool gz = size >= 2 && p[0] == 0x1f && p[1] == 0x8b;
  if (gz) {
    inflated = inflateAll(p, size, 0, path, "the gzip stream");
    p = inflated.data();
    size = inflated.size();
  } else if (endsWith(path, ".mgz") || endsWith(path, ".gz")) {
    throw IoError(path + ": not gzip data (an .mgz is a gzip-compressed MGH file)");
  }
  constexpr std::size_t kHeader = 284;
  const std::string where = gz ? " (inflated)" : "";
  if (size < kHeader)
    throw IoError(path + ": " + std::to_string(size) + " bytes" + where + ", shorter than the 284-byte MGH header");
  const auto i32 = [&](std::size_t off) {
    std::uint32_t u = (std::uint32_t(p[off]) << 24) | (std::uint32_t(p[off + 1]) << 16) |
                      (std::uint32_t(p[off + 2]) << 8) | std::uint32_t(p[off + 3]);
    std::int32_t s;
    std::memcpy(&s, &u, 4);
    return s;
  };
  const auto f32 = [&](std::size_t off) {
    const std::int32_t s = i32(off);
    float f;
    std::memcpy(&f, &s, 4);
    return double(f);
  };
  const std::int32_t version = i32(0);
  if (version != 1)
    throw IoError(path + ": byte 0: MGH version " + std::to_string(version) + ", expected 1 (not an MGH file" +
                  std::string(gz ? ")" : "; an .mgz must be gzip-compressed)"));
  ImageVolume v;
  const std::int32_t w = i32(4), h = i32(8), d = i32(12), frames = i32(16), type = i32(20);
  if (w < 1 || h < 1 || d < 1 || w > (1 << 30) || h > (1 << 30) || d > (1 << 30))
    throw IoError(path + ": bytes 4-15: MGH dimensions " + std::to_string(w) + "x" + std::to_string(h) + "x" +
                  std::to_string(d) + " are not valid");
  v.dims = IVec3(w, h, d);
  if (frames != 1)
    throw UnsupportedError(path + ": byte 16: " + std::to_string(frames) + " frames; expected one 3-D volume (nframes 1)");
  switch (type) {
    case 0: v.sample = ImageSample::U8; break;
    case 1: v.sample = ImageSample::I32; break;
    case 3: v.sample = ImageSample::F32; v.integer = false; break;
    case 4: v.sample = ImageSample::I16; break;
    default:
      throw UnsupportedError(path + ": byte 20: MGH data type " + std::to_string(type) +
                             " is not supported; expected 0 (uchar), 1 (int), 3 (float) or 4 (short)");
  }
  v.bigEndian = true;
  // vox2ras: Mdc columns are the direction cosines, scaled by the voxel size; the centre voxel
  // (dims / 2, not rounded) sits at c_ras (FreeSurfer's convention).
  const int goodRas = (int(p[28]) << 8) | int(p[29]);
  DVec3 delta(1.0), c(0.0);
  DVec3 axes[3] = {DVec3(-1, 0, 0), DVec3(0, 0, -1), DVec3(0, 1, 0)};  // FreeSurfer's default: LIA
  if (goodRas > 0 && goodRas < 0x8000) {
    delta = DVec3(f32(30), f32(34), f32(38));
    for (int a = 0; a < 3; ++a) axes[a] = DVec3(f32(42 + 12 * a), f32(46 + 12 * a), f32(50 + 12 * a));
    c = DVec3(f32(78), f32(82), f32(86));
    v.transformSource = "goodRASFlag: xsize, Mdc, c_ras";
    for (int a = 0; a < 3; ++a)
      if (!(delta[a] > 0.0) || !std::isfinite(delta[a]))
        throw IoError(path + ": bytes 30-41: MGH voxel size " + std::to_string(delta.x) + ", " +
                      std::to_string(delta.y) + ", " + std::to_string(delta.z) + ": expected positive numbers");
  } else {
    v.transformSource = "no goodRASFlag: FreeSurfer's default (LIA, 1 mm, centred)";
  }
  DVec3 centreOffset(0.0);
  for (int a = 0; a < 3; ++a) {
    axes[a] *= delta[a];
    centreOffset += axes[a] * (double(v.dims[a]) / 2.0);
  }
  setMatrix(v, axes, c - centreOffset);
  v.units = "mm";
  v.format = gz ? "mgz" : "mgh";
  const std::uint64_t rawBytes = voxelCount(v.dims) * std::uint64_t(sampleBytes(v.sample));
  if (size - kHeader < rawBytes)
    throw IoError(path + ": " + std::to_string(size) + " bytes" + where + ", expected at least 284 + " +
                  std::to_string(rawBytes) + " (" + std::to_string(w) + "x" + std::to_string(h) + "x" +
                  std::to_string(d) + " voxels of type " + std::to_string(type) + ")");
  v.bytes = std::make_shared<std::vector<unsigned char>>(p + kHeader, p + kHeader + rawBytes);  // optional tags after
  finish(v, path);
  return v;
}

// ---------------------------------------------------------------------------------------
// VTK XML image data (.vti), https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html

/// One XML element of the small parser below: its name, attributes and text extent.
struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attributes;
  int parent = -1;
  std::size_t offset = 0;          ///< byte offset of its start tag
  std::size_t textBegin = 0, textEnd = 0;  ///< its content (between start and end tag)
};

/// Element tree of `xml` up to (and including the start tag of) <AppendedData>; `appended` is
/// set to the byte after its '_' marker (npos without one). Enough XML for VTK's writers:
/// elements, attributes in single or double quotes, comments, declarations, the five entities.
std::vector<XmlElement> parseXml(const std::string& xml, const std::string& path, std::size_t& appended) {
  std::vector<XmlElement> out;
  std::vector<int> stack;
  appended = std::string::npos;
  std::size_t p = 0;
  const auto fail = [&](std::size_t at, const std::string& what) {
    throw IoError(path + ": byte " + std::to_string(at) + ": malformed XML: " + what);
  };
  const auto decode = [](std::string s) {
    static const std::pair<const char*, char> kEntities[] = {{"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}, {"&amp;", '&'}};
    for (const auto& e : kEntities)
      for (std::size_t i; (i = s.find(e.first)) != std::string::npos;) s.replace(i, std::strlen(e.first), 1, e.second);
    return s;
  };
  while ((p = xml.find('<', p)) != std::string::npos) {
    if (xml.compare(p, 4, "<!--") == 0) {
      const std::size_t e = xml.find("-->", p);
      if (e == std::string::npos) fail(p, "unterminated comment");
      p = e + 3;
      continue;
    }
    if (xml.compare(p, 2, "<?") == 0 || xml.compare(p, 2, "<!") == 0) {
      const std::size_t e = xml.find('>', p);
      if (e == std::string::npos) fail(p, "unterminated declaration");
      p = e + 1;
      continue;
    }
    if (xml.compare(p, 2, "</") == 0) {
      const std::size_t e = xml.find('>', p);
      if (e == std::string::npos) fail(p, "unterminated end tag");
      const std::string name = trim(xml.substr(p + 2, e - p - 2));
      if (stack.empty() || out[std::size_t(stack.back())].name != name)
        fail(p, "</" + name + "> does not close " + (stack.empty() ? std::string("any element") : "<" + out[std::size_t(stack.back())].name + ">"));
      out[std::size_t(stack.back())].textEnd = p;
      stack.pop_back();
      p = e + 1;
      continue;
    }
    XmlElement el;
    el.offset = p;
    el.parent = stack.empty() ? -1 : stack.back();
    std::size_t q = p + 1;
    while (q < xml.size() && !std::isspace(static_cast<unsigned char>(xml[q])) && xml[q] != '>' && xml[q] != '/') ++q;
    el.name = xml.substr(p + 1, q - p - 1);
    if (el.name.empty()) fail(p, "a tag without a name");
    bool selfClosing = false;
    for (;;) {
      while (q < xml.size() && std::isspace(static_cast<unsigned char>(xml[q]))) ++q;
      if (q >= xml.size()) fail(p, "unterminated <" + el.name + ">");
      if (xml[q] == '>') { ++q; break; }
      if (xml.compare(q, 2, "/>") == 0) { q += 2; selfClosing = true; break; }
      const std::size_t eq = xml.find('=', q);
      if (eq == std::string::npos) fail(q, "attribute without a value in <" + el.name + ">");
      const std::string key = trim(xml.substr(q, eq - q));
      std::size_t v = eq + 1;
      while (v < xml.size() && std::isspace(static_cast<unsigned char>(xml[v]))) ++v;
      if (v >= xml.size() || (xml[v] != '"' && xml[v] != '\'')) fail(v, "attribute '" + key + "' of <" + el.name + "> is not quoted");
      const std::size_t close = xml.find(xml[v], v + 1);
      if (close == std::string::npos) fail(v, "unterminated attribute '" + key + "'");
      el.attributes[key] = decode(xml.substr(v + 1, close - v - 1));
      q = close + 1;
    }
    el.textBegin = el.textEnd = q;
    out.push_back(el);
    if (!selfClosing) stack.push_back(int(out.size() - 1));
    p = q;
    if (el.name == "AppendedData") {
      const std::size_t u = xml.find('_', q);
      if (u == std::string::npos) fail(q, "<AppendedData> without its '_' marker");
      appended = u + 1;
      break;
    }
    if (out.size() > 100000) fail(p, "more than 100000 elements");
  }
  return out;
}

std::string base64Decode(const char* begin, const char* end, const std::string& path, const std::string& what) {
  std::string out;
  out.reserve(std::size_t(end - begin) / 4 * 3);
  unsigned int buf = 0;
  int bits = 0;
  for (const char* p = begin; p < end; ++p) {
    const char c = *p;
    int v;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    else if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    else if (c >= '0' && c <= '9') v = c - '0' + 52;
    else if (c == '+') v = 62;
    else if (c == '/') v = 63;
    else if (c == '=' || std::isspace(static_cast<unsigned char>(c))) continue;
    else throw IoError(path + ": " + what + ": '" + std::string(1, c) + "' is not base64");
    buf = (buf << 6) | unsigned(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(char((buf >> bits) & 0xff));
    }
  }
  return out;
}

ImageVolume readVti(const std::string& path, const std::string& preferredArray) {
  const std::string xml = readWholeFile(path, "input");
  std::size_t appended = std::string::npos;
  const std::vector<XmlElement> el = parseXml(xml, path, appended);
  const auto where = [&](const XmlElement& e) {
    return path + ": <" + e.name + "> at byte " + std::to_string(e.offset);
  };
  if (el.empty() || el[0].name != "VTKFile") throw IoError(path + ": not a VTK XML file (expected <VTKFile> first)");
  const XmlElement& root = el[0];
  const auto attr = [&](const XmlElement& e, const std::string& key, const std::string& fallback = std::string()) {
    const auto it = e.attributes.find(key);
    return it == e.attributes.end() ? fallback : it->second;
  };
  if (attr(root, "type") != "ImageData")
    throw UnsupportedError(where(root) + ": type '" + attr(root, "type") + "'; expected ImageData (.vti)");
  const std::string order = attr(root, "byte_order", "LittleEndian");
  if (order != "LittleEndian" && order != "BigEndian")
    throw IoError(where(root) + ": byte_order '" + order + "': expected LittleEndian or BigEndian");
  const std::string headerType = attr(root, "header_type", "UInt32");
  if (headerType != "UInt32" && headerType != "UInt64")
    throw IoError(where(root) + ": header_type '" + headerType + "': expected UInt32 or UInt64");
  const std::string compressor = attr(root, "compressor");
  if (!compressor.empty() && compressor != "vtkZLibDataCompressor")
    throw UnsupportedError(where(root) + ": compressor '" + compressor +
                           "' is not supported; expected none or vtkZLibDataCompressor");
  const bool big = order == "BigEndian";
  const int wordBytes = headerType == "UInt64" ? 8 : 4;

  const auto child = [&](int parent, const std::string& name) {
    std::vector<int> found;
    for (std::size_t i = 0; i < el.size(); ++i)
      if (el[i].parent == parent && el[i].name == name) found.push_back(int(i));
    return found;
  };
  const std::vector<int> images = child(0, "ImageData");
  if (images.size() != 1) throw IoError(where(root) + ": expected one <ImageData>, found " + std::to_string(images.size()));
  const XmlElement& image = el[std::size_t(images[0])];
  std::vector<double> whole, originV{0, 0, 0}, spacingV{1, 1, 1}, dir{1, 0, 0, 0, 1, 0, 0, 0, 1};
  if (!parseNumbers(attr(image, "WholeExtent"), whole) || whole.size() != 6)
    throw IoError(where(image) + ": WholeExtent '" + attr(image, "WholeExtent") + "': expected six integers x0 x1 y0 y1 z0 z1");
  if (image.attributes.count("Origin") && (!parseNumbers(attr(image, "Origin"), originV) || originV.size() != 3))
    throw IoError(where(image) + ": Origin '" + attr(image, "Origin") + "': expected three numbers");
  if (image.attributes.count("Spacing") && (!parseNumbers(attr(image, "Spacing"), spacingV) || spacingV.size() != 3))
    throw IoError(where(image) + ": Spacing '" + attr(image, "Spacing") + "': expected three numbers");
  if (image.attributes.count("Direction") && (!parseNumbers(attr(image, "Direction"), dir) || dir.size() != 9))
    throw IoError(where(image) + ": Direction '" + attr(image, "Direction") + "': expected nine numbers");
  ImageVolume v;
  for (int a = 0; a < 3; ++a) {
    const double lo = whole[2 * a], hi = whole[2 * a + 1];
    if (lo != std::floor(lo) || hi != std::floor(hi) || hi < lo || hi - lo >= (1 << 30))
      throw IoError(where(image) + ": WholeExtent '" + attr(image, "WholeExtent") + "': expected integers with x0 <= x1, ...");
    v.dims[a] = int(hi - lo + 1);
  }
  // world = Origin + Direction * (Spacing * (extent start + ijk)); Direction is row-major.
  DVec3 axes[3];
  for (int a = 0; a < 3; ++a) axes[a] = DVec3(dir[a], dir[3 + a], dir[6 + a]) * spacingV[a];
  DVec3 origin(originV[0], originV[1], originV[2]);
  for (int a = 0; a < 3; ++a) origin += axes[a] * whole[2 * a];
  setMatrix(v, axes, origin);
  v.transformSource = image.attributes.count("Direction") ? "Origin, Spacing, Direction" : "Origin, Spacing";

  const std::vector<int> pieces = child(images[0], "Piece");
  if (pieces.size() != 1)
    throw UnsupportedError(where(image) + ": " + std::to_string(pieces.size()) + " <Piece> elements; expected one "
                           "piece covering the WholeExtent");
  const XmlElement& piece = el[std::size_t(pieces[0])];
  std::vector<double> extent;
  if (!parseNumbers(attr(piece, "Extent"), extent) || extent != whole)
    throw UnsupportedError(where(piece) + ": Extent '" + attr(piece, "Extent") + "' differs from the WholeExtent; "
                           "expected one piece covering it");
  const std::vector<int> pointData = child(pieces[0], "PointData");
  std::vector<int> arrays = pointData.empty() ? std::vector<int>{} : child(pointData[0], "DataArray");
  if (arrays.empty()) {
    const std::vector<int> cellData = child(pieces[0], "CellData");
    if (!cellData.empty() && !child(cellData[0], "DataArray").empty())
      throw UnsupportedError(where(piece) + ": only <CellData> arrays; expected <PointData> (values at the points, "
                             "which are mfrt's voxel centres)");
    throw IoError(where(piece) + ": no <PointData> <DataArray>");
  }
  // The array: the one named like the output grid, else the PointData's active Scalars, else the only one.
  int chosen = -1;
  std::string names;
  for (int a : arrays) {
    names += (names.empty() ? "'" : ", '") + attr(el[std::size_t(a)], "Name") + "'";
    if (!preferredArray.empty() && attr(el[std::size_t(a)], "Name") == preferredArray) chosen = a;
  }
  const std::string scalars = attr(el[std::size_t(pointData[0])], "Scalars");
  if (chosen < 0 && !scalars.empty())
    for (int a : arrays)
      if (attr(el[std::size_t(a)], "Name") == scalars) chosen = a;
  if (chosen < 0 && arrays.size() == 1) chosen = arrays[0];
  if (chosen < 0)
    throw IoError(where(el[std::size_t(pointData[0])]) + ": several arrays (" + names + ") and none is named '" +
                  preferredArray + "' or is the active Scalars; name the grid after the array (NAME=FILE)");
  const XmlElement& array = el[std::size_t(chosen)];
  const std::string arrayWhere = where(array) + " (Name '" + attr(array, "Name") + "')";
  static const std::map<std::string, ImageSample> kTypes = {
      {"Int8", ImageSample::I8}, {"UInt8", ImageSample::U8}, {"Int16", ImageSample::I16}, {"UInt16", ImageSample::U16},
      {"Int32", ImageSample::I32}, {"UInt32", ImageSample::U32}, {"Int64", ImageSample::I64}, {"UInt64", ImageSample::U64},
      {"Float32", ImageSample::F32}, {"Float64", ImageSample::F64}};
  const std::string type = attr(array, "type");
  if (!kTypes.count(type))
    throw UnsupportedError(arrayWhere + ": type '" + type + "' is not supported; expected Int8..UInt64, Float32, Float64");
  v.sample = kTypes.at(type);
  v.integer = v.sample != ImageSample::F32 && v.sample != ImageSample::F64;
  const std::string components = attr(array, "NumberOfComponents", "1");
  if (components != "1")
    throw UnsupportedError(arrayWhere + ": NumberOfComponents " + components + "; expected 1 (scalar values)");
  v.bigEndian = big;
  const std::uint64_t count = voxelCount(v.dims);
  const std::uint64_t rawBytes = count * std::uint64_t(sampleBytes(v.sample));
  core::requireMemory(double(rawBytes), path + ": the VTI array (" + std::to_string(rawBytes) + " bytes)");

  const std::string format = attr(array, "format", "ascii");
  const auto word = [&](const std::string& bytes, std::size_t at) -> std::uint64_t {
    unsigned char b[8] = {};
    std::memcpy(b, bytes.data() + at, std::size_t(wordBytes));
    if (big != hostBigEndian()) std::reverse(b, b + wordBytes);
    if (wordBytes == 4) {
      std::uint32_t x;
      std::memcpy(&x, b, 4);
      return x;
    }
    std::uint64_t x;
    std::memcpy(&x, b, 8);
    return x;
  };
  // A binary block: [byte count | compression header] then data; base64 per block (VTK
  // encodes the header and the data separately), or raw bytes in the appended section.
  const auto readBlock = [&](const char* p, const char* end, bool base64) {
    const auto take = [&](std::size_t bytes, std::string& out) {
      if (base64) {
        const std::size_t chars = (bytes + 2) / 3 * 4;
        if (std::size_t(end - p) < chars) throw IoError(arrayWhere + ": the base64 data ends early");
        out = base64Decode(p, p + chars, path, arrayWhere);
        p += chars;
        if (out.size() < bytes) throw IoError(arrayWhere + ": the base64 data ends early");
        out.resize(bytes);
      } else {
        if (std::size_t(end - p) < bytes) throw IoError(arrayWhere + ": the appended data ends early (" +
                                                        std::to_string(end - p) + " bytes left, " + std::to_string(bytes) + " needed)");
        out.assign(p, bytes);
        p += bytes;
      }
    };
    if (base64)  // inline data may start after whitespace
      while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
    std::string header, body;
    if (compressor.empty()) {
      take(std::size_t(wordBytes), header);
      const std::uint64_t n = word(header, 0);
      if (n != rawBytes)
        throw IoError(arrayWhere + ": the block holds " + std::to_string(n) + " bytes, expected " + std::to_string(rawBytes) +
                      " (" + std::to_string(v.dims.x) + "x" + std::to_string(v.dims.y) + "x" + std::to_string(v.dims.z) + " " + type + ")");
      if (base64)
        while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
      take(std::size_t(n), body);
      return std::make_shared<std::vector<unsigned char>>(body.begin(), body.end());
    }
    std::string first;
    take(std::size_t(3 * wordBytes), first);
    const std::uint64_t blocks = word(first, 0), blockSize = word(first, std::size_t(wordBytes)),
                        lastSize = word(first, std::size_t(2 * wordBytes));
    const std::uint64_t total = blocks == 0 ? 0 : (blocks - 1) * blockSize + (lastSize ? lastSize : blockSize);
    if (total != rawBytes || blocks > (std::uint64_t(1) << 24))
      throw IoError(arrayWhere + ": the compressed blocks hold " + std::to_string(total) + " bytes, expected " + std::to_string(rawBytes));
    std::string sizes;
    if (base64) {
      // The whole header (3 + blocks words) was one base64 block: re-read it from its start.
      p -= (3 * wordBytes + 2) / 3 * 4;
      take(std::size_t((3 + blocks) * std::uint64_t(wordBytes)), sizes);
      sizes.erase(0, std::size_t(3 * wordBytes));
      while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
    } else {
      take(std::size_t(blocks * std::uint64_t(wordBytes)), sizes);
    }
    std::uint64_t compressedTotal = 0;
    for (std::uint64_t b = 0; b < blocks; ++b) compressedTotal += word(sizes, std::size_t(b * std::uint64_t(wordBytes)));
    if (compressedTotal > std::uint64_t(end - p))  // base64: chars, more than the bytes they hold
      throw IoError(arrayWhere + ": the compressed blocks claim " + std::to_string(compressedTotal) + " bytes, more than the file has");
    std::string compressed;
    take(std::size_t(compressedTotal), compressed);
    auto out = std::make_shared<std::vector<unsigned char>>();
    out->reserve(std::size_t(rawBytes));
    std::size_t at = 0;
    for (std::uint64_t b = 0; b < blocks; ++b) {
      const std::size_t cs = std::size_t(word(sizes, std::size_t(b * std::uint64_t(wordBytes))));
      const std::size_t us = std::size_t(b + 1 == blocks && lastSize ? lastSize : blockSize);
      const std::vector<unsigned char> part = inflateAll(reinterpret_cast<const unsigned char*>(compressed.data()) + at, cs, us,
                                                         path, arrayWhere + " block " + std::to_string(b));
      out->insert(out->end(), part.begin(), part.end());
      at += cs;
    }
    return out;
  };

  if (format == "ascii") {
    v.bytes = parseAscii(xml.data() + array.textBegin, xml.data() + array.textEnd, std::size_t(count), path, arrayWhere);
    v.sample = ImageSample::F64;
    v.bigEndian = hostBigEndian();
  } else if (format == "binary") {
    v.bytes = readBlock(xml.data() + array.textBegin, xml.data() + array.textEnd, true);
  } else if (format == "appended") {
    if (appended == std::string::npos) throw IoError(arrayWhere + ": format 'appended' but the file has no <AppendedData>");
    const XmlElement& data = el.back();
    const std::string encoding = attr(data, "encoding", "raw");
    if (encoding != "raw" && encoding != "base64")
      throw IoError(where(data) + ": encoding '" + encoding + "': expected raw or base64");
    char* stop = nullptr;
    const std::string offsetText = attr(array, "offset");
    const unsigned long long offset = std::strtoull(offsetText.c_str(), &stop, 10);
    if (offsetText.empty() || *stop != '\0' || offset > xml.size() - appended)
      throw IoError(arrayWhere + ": offset '" + offsetText + "': expected a position inside the appended data");
    v.bytes = readBlock(xml.data() + appended + offset, xml.data() + xml.size(), encoding == "base64");
  } else {
    throw IoError(arrayWhere + ": format '" + format + "': expected ascii, binary or appended");
  }
  v.format = "vti " + format + (format == "appended" ? " " + attr(el.back(), "encoding", "raw") : std::string()) +
             (compressor.empty() || format == "ascii" ? "" : " zlib");
  finish(v, path);
  return v;
}

}  // namespace

ImageFormat imageFormatOfPath(const std::string& path) {
  if (endsWith(path, ".nrrd") || endsWith(path, ".nhdr")) return ImageFormat::Nrrd;
  if (endsWith(path, ".mha") || endsWith(path, ".mhd")) return ImageFormat::MetaImage;
  if (endsWith(path, ".mgh") || endsWith(path, ".mgz") || endsWith(path, ".mgh.gz")) return ImageFormat::Mgh;
  if (endsWith(path, ".vti")) return ImageFormat::Vti;
  return ImageFormat::None;
}

ImageVolume readImageFile(const std::string& path, const std::string& preferredArray) {
  switch (imageFormatOfPath(path)) {
    case ImageFormat::Nrrd: return readNrrd(path);
    case ImageFormat::MetaImage: return readMetaImage(path);
    case ImageFormat::Mgh: return readMgh(path);
    case ImageFormat::Vti: return readVti(path, preferredArray);
    case ImageFormat::None: break;
  }
  throw UnsupportedError(path + ": not a .nrrd, .nhdr, .mha, .mhd, .mgh, .mgz or .vti file");
}

}  // namespace mfrt::volume
