// volume::readImageFile and `mfrt convert`'s use of it: NRRD, MetaImage, MGH/MGZ and VTI files
// written here byte by byte (zlib for the compressed variants) with known voxel values and
// index-to-world transforms, read back; values are checked exactly, world positions of voxel
// centres to 1e-9 (the headers hold decimal text or float32, the products are exact or
// nearly). Malformed headers must name the file and the key.
#include "volume/image_formats.h"

#include <gtest/gtest.h>
#include <nifti2_io.h>
#include <unistd.h>
#include <zlib.h>

#include <openvdb/openvdb.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "core/errors.h"
#include "volume/volume_convert.h"

namespace {

namespace fs = std::filesystem;
using namespace mfrt;
using volume::ImageSample;
using volume::ImageVolume;

constexpr double kWorldTol = 1e-9;

class ImageFormats : public ::testing::Test {
 protected:
  void SetUp() override {
    m_dir = fs::temp_directory_path() /
            ("mfrt-image-formats-" + std::to_string(::getpid()) + "-" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
  }
  void TearDown() override { fs::remove_all(m_dir); }
  std::string path(const std::string& name) const { return (m_dir / name).string(); }
  std::string write(const std::string& name, const std::string& bytes) const {
    std::ofstream out(path(name), std::ios::binary);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    return path(name);
  }
  fs::path m_dir;
};

bool hostBig() {
  const std::uint16_t one = 1;
  return *reinterpret_cast<const unsigned char*>(&one) == 0;
}

/// `values` as T in the given byte order.
template <typename T>
std::string pack(const std::vector<double>& values, bool big) {
  std::string out;
  for (double d : values) {
    const T v = T(d);
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big != hostBig()) std::reverse(b, b + sizeof(T));
    out.append(b, sizeof(T));
  }
  return out;
}

/// zlib (windowBits 15) or gzip (31) compression of `data`.
std::string deflateBytes(const std::string& data, int windowBits) {
  z_stream z{};
  EXPECT_EQ(deflateInit2(&z, 6, Z_DEFLATED, windowBits, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&z, uLong(data.size())) + 32, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = uInt(data.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = uInt(out.size());
  EXPECT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

std::string base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned n = (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8 | (unsigned char)in[i + 2];
    for (int s = 18; s >= 0; s -= 6) out += k[(n >> s) & 63];
  }
  if (i < in.size()) {
    unsigned n = (unsigned char)in[i] << 16;
    if (i + 1 < in.size()) n |= (unsigned char)in[i + 1] << 8;
    out += k[(n >> 18) & 63];
    out += k[(n >> 12) & 63];
    out += i + 1 < in.size() ? k[(n >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

/// Voxel n of an image, decoded independently of the reader.
double valueAt(const ImageVolume& v, std::size_t n) {
  const auto get = [&](auto tag) {
    using T = decltype(tag);
    char b[sizeof(T)];
    std::memcpy(b, v.bytes->data() + n * sizeof(T), sizeof(T));
    if (v.bigEndian != hostBig()) std::reverse(b, b + sizeof(T));
    T x;
    std::memcpy(&x, b, sizeof(T));
    return double(x);
  };
  switch (v.sample) {
    case ImageSample::I8: return get(std::int8_t());
    case ImageSample::U8: return get(std::uint8_t());
    case ImageSample::I16: return get(std::int16_t());
    case ImageSample::U16: return get(std::uint16_t());
    case ImageSample::I32: return get(std::int32_t());
    case ImageSample::U32: return get(std::uint32_t());
    case ImageSample::I64: return get(std::int64_t());
    case ImageSample::U64: return get(std::uint64_t());
    case ImageSample::F32: return get(float());
    case ImageSample::F64: return get(double());
  }
  return 0.0;
}

DVec3 worldOf(const ImageVolume& v, DVec3 ijk) {
  DVec3 w;
  for (int r = 0; r < 3; ++r)
    w[r] = v.indexToWorld[r][0] * ijk.x + v.indexToWorld[r][1] * ijk.y + v.indexToWorld[r][2] * ijk.z + v.indexToWorld[r][3];
  return w;
}

/// 3x2x2 voxels with value 100 x + 10 y + z - 50 (negative ones for signed types).
const IVec3 kDims(3, 2, 2);
std::vector<double> knownValues(bool signedType = true) {
  std::vector<double> v;
  for (int z = 0; z < kDims.z; ++z)
    for (int y = 0; y < kDims.y; ++y)
      for (int x = 0; x < kDims.x; ++x) v.push_back(100.0 * x + 10.0 * y + z - (signedType ? 50.0 : 0.0));
  return v;
}

void expectValues(const ImageVolume& v, const std::vector<double>& expected) {
  ASSERT_EQ(v.dims, kDims);
  for (std::size_t n = 0; n < expected.size(); ++n) EXPECT_EQ(valueAt(v, n), expected[n]) << "voxel " << n;
}

/// World of voxel ijk from an axis-vector (columns) and origin description.
DVec3 affine(const DVec3 axes[3], const DVec3& origin, DVec3 ijk) {
  return origin + axes[0] * ijk.x + axes[1] * ijk.y + axes[2] * ijk.z;
}

void expectTransform(const ImageVolume& v, const DVec3 axes[3], const DVec3& origin) {
  for (DVec3 ijk : {DVec3(0, 0, 0), DVec3(1, 0, 0), DVec3(0, 1, 0), DVec3(0, 0, 1), DVec3(2, 1, 1)}) {
    const DVec3 w = worldOf(v, ijk), e = affine(axes, origin, ijk);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(w[a], e[a], kWorldTol) << "voxel " << ijk.x << "," << ijk.y << "," << ijk.z;
  }
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// ---------------------------------------------------------------------------------------
// NRRD

TEST_F(ImageFormats, NrrdRawBigEndianInt16InLpsSpaceBecomesRas) {
  const std::vector<double> values = knownValues();
  const std::string file = write("a.nrrd",
      "NRRD0004\n# a comment\ntype: short\ndimension: 3\nspace: left-posterior-superior\n"
      "sizes: 3 2 2\nspace directions: (0,2,0) (-1.5,0,0) (0,0,3)\nspace origin: (10,-20,5)\n"
      "endian: big\nencoding: raw\nspace units: \"mm\" \"mm\" \"mm\"\nmeta:=data\n\n" +
      pack<std::int16_t>(values, true));
  const ImageVolume v = volume::readImageFile(file);
  expectValues(v, values);
  EXPECT_TRUE(v.integer);
  EXPECT_EQ(v.units, "mm");
  EXPECT_EQ(v.format, "nrrd raw");
  // LPS -> RAS negates world x and y.
  const DVec3 axes[3] = {DVec3(0, -2, 0), DVec3(1.5, 0, 0), DVec3(0, 0, 3)};
  expectTransform(v, axes, DVec3(-10, 20, 5));
}

TEST_F(ImageFormats, NrrdDetachedGzipFloatAndAsciiWithSpacings) {
  const std::vector<double> values = knownValues();
  write("a.raw.gz", deflateBytes(pack<float>(values, false), 31));
  const std::string nhdr = write("a.nhdr",
      "NRRD0005\ntype: float\ndimension: 3\nsizes: 3 2 2\nspacings: 0.5 0.25 2\nendian: little\n"
      "encoding: gzip\ndata file: a.raw.gz\n");
  const ImageVolume g = volume::readImageFile(nhdr);
  expectValues(g, values);
  EXPECT_FALSE(g.integer);
  const DVec3 axes[3] = {DVec3(0.5, 0, 0), DVec3(0, 0.25, 0), DVec3(0, 0, 2)};
  expectTransform(g, axes, DVec3(0.0));

  std::string text;
  for (double x : knownValues(false)) text += std::to_string(int(x)) + " ";
  const std::string ascii = write("b.nrrd",
      "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 3 2 2\nspace: RAS\nspace directions: (1,0,0) (0,1,0) (0,0,1)\n"
      "encoding: ascii\n\n" + text + "\n");
  const ImageVolume a = volume::readImageFile(ascii);
  expectValues(a, knownValues(false));
  EXPECT_TRUE(a.integer);
}

TEST_F(ImageFormats, NrrdMalformedHeadersNameTheFileAndTheField) {
  const std::string head = "NRRD0004\ntype: float\ndimension: 3\n";
  const std::string data = pack<float>(knownValues(), false);
  const std::string badSizes = write("s.nrrd", head + "sizes: 3 2 -2\nendian: little\nencoding: raw\n\n" + data);
  std::string e = errorOf([&] { volume::readImageFile(badSizes); });
  EXPECT_NE(e.find(badSizes + ": line 4: field 'sizes'"), std::string::npos) << e;
  const std::string noType = write("t.nrrd", "NRRD0004\ndimension: 3\nsizes: 3 2 2\nencoding: raw\n\n" + data);
  e = errorOf([&] { volume::readImageFile(noType); });
  EXPECT_NE(e.find(noType + ": NRRD header has no 'type' field"), std::string::npos) << e;
  const std::string noEndian = write("e.nrrd", head + "sizes: 3 2 2\nencoding: raw\n\n" + data);
  e = errorOf([&] { volume::readImageFile(noEndian); });
  EXPECT_NE(e.find("no 'endian' field"), std::string::npos) << e;
  const std::string shortData = write("d.nrrd", head + "sizes: 3 2 2\nendian: little\nencoding: raw\n\n" + data.substr(4));
  e = errorOf([&] { volume::readImageFile(shortData); });
  EXPECT_NE(e.find(shortData + ": the data after the header has 44 bytes"), std::string::npos) << e;
  const std::string fourD = write("f.nrrd", "NRRD0004\ntype: float\ndimension: 4\nsizes: 2 3 2 2\n\n");
  EXPECT_THROW(volume::readImageFile(fourD), UnsupportedError);
  const std::string bz = write("z.nrrd", head + "sizes: 3 2 2\nendian: little\nencoding: bzip2\n\n" + data);
  e = errorOf([&] { volume::readImageFile(bz); });
  EXPECT_NE(e.find("line 6: field 'encoding': bzip2 is not supported"), std::string::npos) << e;
  const std::string notNrrd = write("n.nrrd", "hello\n");
  e = errorOf([&] { volume::readImageFile(notNrrd); });
  EXPECT_NE(e.find(notNrrd + ": line 1: not a NRRD file"), std::string::npos) << e;
}

// ---------------------------------------------------------------------------------------
// MetaImage

TEST_F(ImageFormats, MetaImageLocalRawMsbUInt16WithTransformMatrix) {
  const std::vector<double> values = knownValues(false);
  const std::string file = write("a.mha",
      "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = True\n"
      "CompressedData = False\nTransformMatrix = 0 1 0 -1 0 0 0 0 1\nOffset = 1 2 3\n"
      "ElementSpacing = 0.5 2 1.25\nDimSize = 3 2 2\nAnatomicalOrientation = RAI\n"
      "ElementType = MET_USHORT\nElementDataFile = LOCAL\n" + pack<std::uint16_t>(values, true));
  const ImageVolume v = volume::readImageFile(file);
  expectValues(v, values);
  // Row a of TransformMatrix is index axis a's direction (LPS), scaled by its spacing; then
  // LPS -> RAS negates world x and y.
  const DVec3 axes[3] = {DVec3(0, -0.5, 0), DVec3(2, 0, 0), DVec3(0, 0, 1.25)};
  expectTransform(v, axes, DVec3(-1, -2, 3));
  EXPECT_EQ(v.format, "metaimage raw");
}

TEST_F(ImageFormats, MetaImageDetachedDoubleAndCompressedFloatAndAscii) {
  const std::vector<double> values = knownValues();
  write("a.raw", pack<double>(values, false));
  const std::string mhd = write("a.mhd",
      "NDims = 3\nDimSize = 3 2 2\nElementType = MET_DOUBLE\nElementDataFile = a.raw\n");
  const ImageVolume d = volume::readImageFile(mhd);
  expectValues(d, values);
  const DVec3 unit[3] = {DVec3(-1, 0, 0), DVec3(0, -1, 0), DVec3(0, 0, 1)};
  expectTransform(d, unit, DVec3(0.0));

  const std::string zdata = deflateBytes(pack<float>(values, false), 15);
  const std::string mha = write("z.mha",
      "NDims = 3\nDimSize = 3 2 2\nElementType = MET_FLOAT\nCompressedData = True\nCompressedDataSize = " +
      std::to_string(zdata.size()) + "\nElementDataFile = LOCAL\n" + zdata);
  const ImageVolume z = volume::readImageFile(mha);
  expectValues(z, values);
  EXPECT_EQ(z.format, "metaimage zlib");

  std::string text;
  for (double x : values) text += std::to_string(int(x)) + "\n";
  const std::string ascii = write("t.mha",
      "NDims = 3\nDimSize = 3 2 2\nElementType = MET_SHORT\nBinaryData = False\nElementDataFile = LOCAL\n" + text);
  const ImageVolume t = volume::readImageFile(ascii);
  expectValues(t, values);
  EXPECT_TRUE(t.integer);
}

TEST_F(ImageFormats, MetaImageMalformedHeadersNameTheFileAndTheKey) {
  const std::string data = pack<float>(knownValues(), false);
  const std::string noDims = write("a.mha", "NDims = 3\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n" + data);
  std::string e = errorOf([&] { volume::readImageFile(noDims); });
  EXPECT_NE(e.find(noDims + ": MetaImage header has no 'DimSize' key"), std::string::npos) << e;
  const std::string badSpacing = write("b.mha",
      "NDims = 3\nDimSize = 3 2 2\nElementSpacing = 1 0 1\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n" + data);
  e = errorOf([&] { volume::readImageFile(badSpacing); });
  EXPECT_NE(e.find(badSpacing + ": line 3: 'elementspacing'"), std::string::npos) << e;
  const std::string rgb = write("c.mha",
      "NDims = 3\nDimSize = 3 2 2\nElementNumberOfChannels = 3\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n");
  EXPECT_THROW(volume::readImageFile(rgb), UnsupportedError);
  const std::string list = write("d.mhd",
      "NDims = 3\nDimSize = 3 2 2\nElementType = MET_FLOAT\nElementDataFile = LIST\n");
  e = errorOf([&] { volume::readImageFile(list); });
  EXPECT_NE(e.find("several data files"), std::string::npos) << e;
  const std::string missing = write("e.mhd", "NDims = 3\nDimSize = 3 2 2\nElementType = MET_FLOAT\nElementDataFile = nothere.raw\n");
  e = errorOf([&] { volume::readImageFile(missing); });
  EXPECT_NE(e.find("nothere.raw: no such file"), std::string::npos) << e;
  const std::string shortData = write("f.mha", "NDims = 3\nDimSize = 3 2 2\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n" + data.substr(8));
  e = errorOf([&] { volume::readImageFile(shortData); });
  EXPECT_NE(e.find(shortData + ": the data after the header has 40 bytes, expected 48"), std::string::npos) << e;
}

// ---------------------------------------------------------------------------------------
// MGH / MGZ

/// An MGH header (big-endian), 284 bytes, then the voxels.
std::string mgh(int type, int frames, const std::string& voxels, bool goodRas, const float delta[3],
                const float mdc[9], const float c[3]) {
  std::string h;
  const auto i32 = [&](std::int32_t x) { h += pack<std::int32_t>({double(x)}, true); };
  const auto f32 = [&](float x) { h += pack<float>({double(x)}, true); };
  i32(1);
  i32(kDims.x), i32(kDims.y), i32(kDims.z), i32(frames), i32(type), i32(0);
  h += pack<std::int16_t>({goodRas ? 1.0 : 0.0}, true);
  for (int i = 0; i < 3; ++i) f32(delta[i]);
  for (int i = 0; i < 9; ++i) f32(mdc[i]);
  for (int i = 0; i < 3; ++i) f32(c[i]);
  h.resize(284, '\0');
  return h + voxels;
}

TEST_F(ImageFormats, MgzAndMghGiveFreeSurfersVox2Ras) {
  const std::vector<double> values = knownValues();
  const float delta[3] = {2.0f, 0.5f, 1.5f};
  const float mdc[9] = {-1, 0, 0, 0, 0, -1, 0, 1, 0};  // x_ras, y_ras, z_ras: LIA
  const float c[3] = {4.0f, -8.0f, 12.5f};
  const std::string file = write("a.mgz", deflateBytes(mgh(4, 1, pack<std::int16_t>(values, true), true, delta, mdc, c), 31));
  const ImageVolume v = volume::readImageFile(file);
  expectValues(v, values);
  EXPECT_EQ(v.format, "mgz");
  // vox2ras = [Mdc D | c - Mdc D dims/2]: voxel dims/2 (1.5, 1, 1) is at c_ras.
  const DVec3 axes[3] = {DVec3(-2, 0, 0), DVec3(0, 0, -0.5), DVec3(0, 1.5, 0)};
  const DVec3 origin = DVec3(4, -8, 12.5) - affine(axes, DVec3(0.0), DVec3(1.5, 1.0, 1.0));
  expectTransform(v, axes, origin);

  const std::string plain = write("b.mgh", mgh(3, 1, pack<float>(values, true), true, delta, mdc, c) + "trailing tags");
  const ImageVolume f = volume::readImageFile(plain);
  expectValues(f, values);
  expectTransform(f, axes, origin);
  EXPECT_FALSE(f.integer);

  const std::string u8 = write("c.mgh", mgh(0, 1, pack<std::uint8_t>(knownValues(false), true), false, delta, mdc, c));
  const ImageVolume b = volume::readImageFile(u8);
  expectValues(b, knownValues(false));
  const DVec3 lia[3] = {DVec3(-1, 0, 0), DVec3(0, 0, -1), DVec3(0, 1, 0)};  // no goodRASFlag: 1 mm LIA, centred
  expectTransform(b, lia, -affine(lia, DVec3(0.0), DVec3(1.5, 1.0, 1.0)));
}

TEST_F(ImageFormats, MghErrorsNameTheFileAndTheByte) {
  const float delta[3] = {1, 1, 1}, mdc[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, c[3] = {0, 0, 0};
  const std::string frames = write("f.mgz", deflateBytes(mgh(3, 2, "", true, delta, mdc, c), 31));
  std::string e = errorOf([&] { volume::readImageFile(frames); });
  EXPECT_NE(e.find(frames + ": byte 16: 2 frames"), std::string::npos) << e;
  const std::string shortData = write("s.mgh", mgh(3, 1, std::string(20, '\0'), true, delta, mdc, c));
  e = errorOf([&] { volume::readImageFile(shortData); });
  EXPECT_NE(e.find(shortData + ": 304 bytes, expected at least 284 + 48"), std::string::npos) << e;
  const std::string notGz = write("n.mgz", mgh(3, 1, pack<float>(knownValues(), true), true, delta, mdc, c));
  e = errorOf([&] { volume::readImageFile(notGz); });
  EXPECT_NE(e.find(notGz + ": not gzip data"), std::string::npos) << e;
  const std::string badType = write("t.mgh", mgh(2, 1, std::string(96, '\0'), true, delta, mdc, c));
  e = errorOf([&] { volume::readImageFile(badType); });
  EXPECT_NE(e.find(badType + ": byte 20: MGH data type 2 is not supported"), std::string::npos) << e;
}

// ---------------------------------------------------------------------------------------
// VTI

std::string vti(const std::string& rootAttrs, const std::string& arrays, const std::string& appended = "",
                const std::string& extent = "2 4 0 1 -1 0") {
  return "<?xml version=\"1.0\"?>\n<!-- written by a test -->\n<VTKFile type=\"ImageData\" version=\"1.0\" " + rootAttrs +
         ">\n  <ImageData WholeExtent=\"" + extent + "\" Origin=\"1 2 3\" Spacing=\"0.5 2 1.5\" "
         "Direction=\"0 -1 0 1 0 0 0 0 1\">\n    <Piece Extent=\"" + extent + "\">\n      <PointData Scalars=\"density\">\n" +
         arrays + "      </PointData>\n      <CellData/>\n    </Piece>\n  </ImageData>\n" +
         (appended.empty() ? "" : "  <AppendedData encoding=\"" + appended) + "</VTKFile>\n";
}

/// world = Origin + Direction (Spacing (extent start + ijk)); Direction row-major.
void expectVtiTransform(const ImageVolume& v) {
  const DVec3 axes[3] = {DVec3(0, 1, 0) * 0.5, DVec3(-1, 0, 0) * 2.0, DVec3(0, 0, 1) * 1.5};
  expectTransform(v, axes, affine(axes, DVec3(1, 2, 3), DVec3(2, 0, -1)));
}

TEST_F(ImageFormats, VtiAsciiBinaryAppendedRawAndBase64Zlib) {
  const std::vector<double> values = knownValues();
  std::string text;
  for (double x : values) text += std::to_string(int(x)) + " ";
  const std::string ascii = write("a.vti", vti("byte_order=\"LittleEndian\"",
      "<DataArray type=\"Int32\" Name=\"density\" format=\"ascii\">\n" + text + "\n</DataArray>\n"));
  const ImageVolume a = volume::readImageFile(ascii);
  expectValues(a, values);
  expectVtiTransform(a);

  // Inline binary, big-endian, UInt64 header: header and data base64-encoded separately (VTK).
  const std::string data16 = pack<std::int16_t>(values, true);
  const std::string binary = write("b.vti", vti("byte_order=\"BigEndian\" header_type=\"UInt64\"",
      "<DataArray type=\"Int16\" Name=\"other\" format=\"binary\">" +
      base64(pack<std::uint64_t>({double(data16.size())}, true)) + base64(data16) + "</DataArray>\n"
      "<DataArray type=\"Float32\" Name=\"density\" format=\"ascii\">" + text + "</DataArray>\n"));
  const ImageVolume b = volume::readImageFile(binary, "other");
  expectValues(b, values);
  EXPECT_EQ(b.sample, ImageSample::I16);
  const ImageVolume bs = volume::readImageFile(binary, "nosuch");  // falls back to the active Scalars
  EXPECT_EQ(bs.sample, ImageSample::F64);

  // Appended raw: two arrays, the second at an offset.
  const std::string d64 = pack<double>(values, false), d8 = pack<std::uint8_t>(knownValues(false), false);
  const std::string block1 = pack<std::uint32_t>({double(d8.size())}, false) + d8;
  const std::string block2 = pack<std::uint32_t>({double(d64.size())}, false) + d64;
  const std::string raw = write("c.vti", vti("byte_order=\"LittleEndian\"",
      "<DataArray type=\"UInt8\" Name=\"mask\" format=\"appended\" offset=\"0\"/>\n"
      "<DataArray type=\"Float64\" Name=\"density\" format=\"appended\" offset=\"" + std::to_string(block1.size()) + "\"/>\n",
      "raw\">\n   _" + block1 + block2 + "\n  </AppendedData>\n"));
  const ImageVolume c = volume::readImageFile(raw, "density");
  expectValues(c, values);
  EXPECT_EQ(c.format, "vti appended raw");
  expectVtiTransform(c);
  expectValues(volume::readImageFile(raw, "mask"), knownValues(false));

  // Appended base64, zlib-compressed in two blocks (32 + 16 bytes), UInt32 header.
  const std::string f32 = pack<float>(values, false);
  const std::string z0 = deflateBytes(f32.substr(0, 32), 15), z1 = deflateBytes(f32.substr(32), 15);
  const std::string header = pack<std::uint32_t>({2, 32, 16, double(z0.size()), double(z1.size())}, false);
  const std::string zlib = write("d.vti", vti("byte_order=\"LittleEndian\" compressor=\"vtkZLibDataCompressor\"",
      "<DataArray type=\"Float32\" Name=\"density\" format=\"appended\" offset=\"0\"/>\n",
      "base64\">_" + base64(header) + base64(z0 + z1) + "</AppendedData>\n"));
  const ImageVolume d = volume::readImageFile(zlib);
  expectValues(d, values);
  EXPECT_EQ(d.format, "vti appended base64 zlib");
}

TEST_F(ImageFormats, VtiRefusalsNameTheFileAndTheElement) {
  const std::string text = "1 2 3 4 5 6 7 8 9 10 11 12";
  const std::string lz4 = write("a.vti", vti("compressor=\"vtkLZ4DataCompressor\"",
      "<DataArray type=\"Float32\" Name=\"density\" format=\"ascii\">" + text + "</DataArray>\n"));
  std::string e = errorOf([&] { volume::readImageFile(lz4); });
  EXPECT_NE(e.find(lz4 + ": <VTKFile> at byte"), std::string::npos) << e;
  EXPECT_NE(e.find("compressor 'vtkLZ4DataCompressor' is not supported"), std::string::npos) << e;
  const std::string vec = write("b.vti", vti("",
      "<DataArray type=\"Float32\" Name=\"density\" NumberOfComponents=\"3\" format=\"ascii\">" + text + "</DataArray>\n"));
  e = errorOf([&] { volume::readImageFile(vec); });
  EXPECT_NE(e.find("<DataArray> at byte"), std::string::npos) << e;
  EXPECT_NE(e.find("(Name 'density'): NumberOfComponents 3"), std::string::npos) << e;
  const std::string count = write("c.vti", vti("",
      "<DataArray type=\"Float32\" Name=\"density\" format=\"ascii\">1 2 3</DataArray>\n"));
  e = errorOf([&] { volume::readImageFile(count); });
  EXPECT_NE(e.find("has 3 values, expected 12"), std::string::npos) << e;
  const std::string poly = write("d.vti", "<VTKFile type=\"PolyData\"></VTKFile>");
  EXPECT_THROW(volume::readImageFile(poly), UnsupportedError);
  const std::string broken = write("e.vti", "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1 0 1\"></Piece>");
  e = errorOf([&] { volume::readImageFile(broken); });
  EXPECT_NE(e.find(broken + ": byte "), std::string::npos) << e;
  EXPECT_NE(e.find("malformed XML"), std::string::npos) << e;
}

// ---------------------------------------------------------------------------------------
// through mfrt convert: grids, transforms and values as OpenVDB sees them

TEST_F(ImageFormats, ConvertWritesEachFormatAsAGridWithItsTransform) {
  openvdb::initialize();
  const std::vector<double> values = knownValues();
  const std::string nrrd = write("a.nrrd",
      "NRRD0004\ntype: int\ndimension: 3\nspace: RAS\nsizes: 3 2 2\nspace directions: (0.5,0,0) (0,2,0) (0,0,1.5)\n"
      "space origin: (1,2,3)\nendian: little\nencoding: gzip\n\n" + deflateBytes(pack<std::int32_t>(values, false), 31));
  const std::string mha = write("b.mha",
      "NDims = 3\nDimSize = 3 2 2\nElementSpacing = 0.5 2 1.5\nOffset = -1 -2 3\nTransformMatrix = -1 0 0 0 -1 0 0 0 1\n"
      "ElementType = MET_FLOAT\n"
      "ElementDataFile = LOCAL\n" + pack<float>(values, false));
  const float delta[3] = {0.5f, 2.0f, 1.5f}, mdc[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const float c[3] = {1.0f + 0.75f, 2.0f + 2.0f, 3.0f + 1.5f};  // centre (1.5, 1, 1) -> origin (1, 2, 3)
  const std::string mgz = write("c.mgz", deflateBytes(mgh(1, 1, pack<std::int32_t>(values, true), true, delta, mdc, c), 31));
  const std::string out = path("all.vdb");
  const std::vector<volume::ConvertedGrid> grids = volume::convertToVdb(
      {{"n", nrrd}, {"m", mha}, {"g", mgz}}, out, volume::ConvertOptions{});
  ASSERT_EQ(grids.size(), 3u);
  EXPECT_EQ(grids[0].sourceFormat, "nrrd gzip");
  EXPECT_EQ(grids[1].sourceFormat, "metaimage raw");
  EXPECT_EQ(grids[2].sourceFormat, "mgz");
  EXPECT_EQ(grids[0].valueType, "int32");
  EXPECT_EQ(grids[1].valueType, "float");
  openvdb::io::File f(out);
  f.open();
  for (const char* name : {"n", "m", "g"}) {
    const openvdb::GridBase::Ptr base = f.readGrid(name);
    const openvdb::math::Transform& t = base->transform();
    const openvdb::Vec3d w = t.indexToWorld(openvdb::Vec3d(2, 1, 1));
    EXPECT_NEAR(w.x(), 1.0 + 2 * 0.5, kWorldTol) << name;
    EXPECT_NEAR(w.y(), 2.0 + 2.0, kWorldTol) << name;
    EXPECT_NEAR(w.z(), 3.0 + 1.5, kWorldTol) << name;
    std::size_t n = 0;
    for (int z = 0; z < kDims.z; ++z)
      for (int y = 0; y < kDims.y; ++y)
        for (int x = 0; x < kDims.x; ++x, ++n) {
          const openvdb::Coord ijk(x, y, z);
          const double got = std::string(name) == "m"
                                 ? double(openvdb::gridPtrCast<openvdb::FloatGrid>(base)->tree().getValue(ijk))
                                 : double(openvdb::gridPtrCast<openvdb::Int32Grid>(base)->tree().getValue(ijk));
          EXPECT_EQ(got, values[n]) << name << " voxel " << n;
        }
  }
  f.close();
}

TEST_F(ImageFormats, ConvertNamesAVtiArrayByTheGridName) {
  openvdb::initialize();
  const std::string text = "0 1 2 3 4 5 6 7 8 9 10 11";
  const std::string file = write("a.vti", vti("",
      "<DataArray type=\"Float32\" Name=\"density\" format=\"ascii\">" + text + "</DataArray>\n"
      "<DataArray type=\"Float32\" Name=\"temperature\" format=\"ascii\">" + text + "</DataArray>\n"));
  const std::vector<volume::ConvertedGrid> grids = volume::convertToVdb(
      {{"density", file}, {"temperature", file}}, path("a.vdb"), volume::ConvertOptions{});
  EXPECT_EQ(grids[1].activeVoxels, 11u);
  std::string e = errorOf([&] {
    volume::convertToVdb({{"heat", write("b.vti", vti("",
        "<DataArray type=\"Float32\" Name=\"a\" format=\"ascii\">" + text + "</DataArray>\n"
        "<DataArray type=\"Float32\" Name=\"b\" format=\"ascii\">" + text + "</DataArray>\n"))}},
                         path("b.vdb"), volume::ConvertOptions{});
  });
  EXPECT_NE(e.find("several arrays ('a', 'b') and none is named 'heat'"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(path("b.vdb")));
}

// Real data: the ITK head T1 of ../shared/data (a NIfTI with an axis-permuting sform) written
// again as a gzip NRRD in LPS space (directions and origin from the sform, x and y negated)
// and as a zlib MetaImage (LPS too); all three convert to grids with the same transform (to
// 1e-6 of the largest entry, the float precision of the NIfTI header) and the same voxels.
TEST_F(ImageFormats, RealScanRoundTripsThroughNrrdAndMetaImage) {
  const fs::path file = fs::path(MFRT_SHARED_DATA_DIR) / "nifti" / "KmeansTest_T1UCharRaw.nii.gz";
  if (!fs::exists(file)) GTEST_SKIP() << "sample data not present (needs ../shared/data): " << file;
  openvdb::initialize();
  nifti_set_debug_level(0);
  nifti_image* nim = nifti_image_read(file.string().c_str(), 1);
  ASSERT_NE(nim, nullptr);
  ASSERT_TRUE(nim->datatype == NIFTI_TYPE_UINT8 || nim->datatype == NIFTI_TYPE_INT16) << nim->datatype;
  const bool u8 = nim->datatype == NIFTI_TYPE_UINT8;
  ASSERT_GT(nim->sform_code, 0);
  // The library hands the voxels over in host byte order.
  const std::string voxels(static_cast<const char*>(nim->data), std::size_t(nim->nvox) * std::size_t(nim->nbyper));
  const std::string endian = hostBig() ? "big" : "little";
  const auto lps = [&](int r, int c) { return (r < 2 ? -1.0 : 1.0) * nim->sto_xyz.m[r][c]; };
  std::ostringstream dirs, origin, tm, offset, spacing;
  dirs.precision(17), origin.precision(17), tm.precision(17), offset.precision(17), spacing.precision(17);
  for (int c = 0; c < 3; ++c) {
    dirs << (c ? " (" : "(") << lps(0, c) << "," << lps(1, c) << "," << lps(2, c) << ")";
    const double len = std::sqrt(lps(0, c) * lps(0, c) + lps(1, c) * lps(1, c) + lps(2, c) * lps(2, c));
    spacing << (c ? " " : "") << len;
    for (int r = 0; r < 3; ++r) tm << (c || r ? " " : "") << lps(r, c) / len;
  }
  origin << "(" << lps(0, 3) << "," << lps(1, 3) << "," << lps(2, 3) << ")";
  offset << lps(0, 3) << " " << lps(1, 3) << " " << lps(2, 3);
  const std::string sizes = std::to_string(nim->nx) + " " + std::to_string(nim->ny) + " " + std::to_string(nim->nz);
  const std::string nrrd = write("t1.nrrd", "NRRD0004\ntype: " + std::string(u8 ? "uchar" : "short") +
                                              "\ndimension: 3\nspace: left-posterior-superior\nendian: " + endian + "\nsizes: " +
                                              sizes + "\nspace directions: " + dirs.str() + "\nspace origin: " + origin.str() +
                                              "\nencoding: gzip\n\n" + deflateBytes(voxels, 31));
  const std::string z = deflateBytes(voxels, 15);
  const std::string mha = write("t1.mha", "NDims = 3\nDimSize = " + sizes + "\nElementSpacing = " + spacing.str() +
                                            "\nOffset = " + offset.str() + "\nTransformMatrix = " + tm.str() +
                                            "\nElementType = " + (u8 ? "MET_UCHAR" : "MET_SHORT") +
                                            "\nElementByteOrderMSB = " + (hostBig() ? "True" : "False") +
                                            "\nCompressedData = True\nElementDataFile = LOCAL\n" + z);
  nifti_image_free(nim);
  const std::vector<volume::ConvertedGrid> grids =
      volume::convertToVdb({{"nii", file.string()}, {"nrrd", nrrd}, {"mha", mha}}, path("t1.vdb"), volume::ConvertOptions{});
  ASSERT_EQ(grids.size(), 3u);  // convertToVdb itself refuses inputs whose transforms differ (1e-6)
  EXPECT_EQ(grids[0].activeVoxels, grids[1].activeVoxels);
  EXPECT_EQ(grids[0].activeVoxels, grids[2].activeVoxels);
  EXPECT_EQ(grids[0].maxValue, grids[1].maxValue);
  openvdb::io::File f(path("t1.vdb"));
  f.open();
  const auto a = openvdb::gridPtrCast<openvdb::Int32Grid>(f.readGrid("nii"));
  const auto b = openvdb::gridPtrCast<openvdb::Int32Grid>(f.readGrid("nrrd"));
  const auto c = openvdb::gridPtrCast<openvdb::Int32Grid>(f.readGrid("mha"));
  f.close();
  std::size_t differing = 0;
  for (auto it = a->cbeginValueOn(); it; ++it)
    differing += b->tree().getValue(it.getCoord()) != *it || c->tree().getValue(it.getCoord()) != *it;
  EXPECT_EQ(differing, 0u);
  const openvdb::Vec3d p(17, 23, 31);
  for (const auto& g : {b, c}) {
    const openvdb::Vec3d w = g->transform().indexToWorld(p), e = a->transform().indexToWorld(p);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(w[k], e[k], 1e-4);
  }
}

}  // namespace
