// Issue 19, hostile inputs beyond issue 9's hard cases: output paths that are devices,
// symlinks or an input; unchecked writes; temporary files left by signals; NIfTI headers
// with unusable transforms; NaN/Inf voxels at conversion; duplicate JSON keys; files that are
// not regular files; oversized scene and mesh files; memory estimates before allocation; the
// sample-cap warning. Mostly through the mfrt binary, as a user meets them.
// Index: tests/hardcases/README.md.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/image_writer.h"
#include "core/memory_budget.h"
#include "core/output_file.h"
#include "tests/hardcases/hardcase_util.h"
#include "volume/volume.h"
#include "volume/volume_impl.h"

namespace mfrt {
namespace {

namespace fs = std::filesystem;
using hardcases::readFile;
using hardcases::tempDir;
using hardcases::writeFile;

const std::string kBinary = MFRT_BINARY;

struct CliRun {
  int code = -1;
  std::string output;
};
CliRun mfrt(const std::string& args) {
  CliRun r;
  r.code = hardcases::run(kBinary + " " + args, r.output);
  return r;
}

#define EXPECT_CONTAINS(text, needle) \
  EXPECT_NE(std::string(text).find(needle), std::string::npos) << "lacks '" << (needle) << "' in:\n" << (text)

const char* kSphereScene = R"({ "camera": { "position": [0, 0, 3], "resolution": [16, 16] },
  "meshes": [ { "procedural": { "type": "sphere" } } ] })";

/// A NIfTI-1 single file (.nii): 348-byte header, 4 extension bytes, float32 data.
std::string nifti(int nx, int ny, int nz, const std::vector<float>& data, float pixdim = 1.0f,
                  const float* srow = nullptr, float slope = 0.0f) {
  std::string h(352, '\0');
  auto put32 = [&](int off, std::int32_t v) { std::memcpy(&h[off], &v, 4); };
  auto put16 = [&](int off, std::int16_t v) { std::memcpy(&h[off], &v, 2); };
  auto putf = [&](int off, float v) { std::memcpy(&h[off], &v, 4); };
  put32(0, 348);
  const std::int16_t dim[8] = {3, std::int16_t(nx), std::int16_t(ny), std::int16_t(nz), 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) put16(40 + 2 * i, dim[i]);
  put16(70, 16);  // NIFTI_TYPE_FLOAT32
  put16(72, 32);  // bitpix
  putf(76, 1.0f);  // pixdim[0] = qfac
  for (int i = 1; i <= 3; ++i) putf(76 + 4 * i, pixdim);
  putf(108, 352.0f);  // vox_offset
  putf(112, slope);   // scl_slope
  if (srow) {
    put16(254, 1);  // sform_code
    for (int i = 0; i < 12; ++i) putf(280 + 4 * i, srow[i]);
  }
  std::memcpy(&h[344], "n+1\0", 4);
  std::string bytes = h;
  bytes.append(reinterpret_cast<const char*>(data.data()), data.size() * sizeof(float));
  return bytes;
}

std::string raw(const std::vector<float>& data) {
  return std::string(reinterpret_cast<const char*>(data.data()), data.size() * sizeof(float));
}

// ---------------------------------------------------------------------------------------
// Output and data safety

TEST(HostileInput, SpecialFileOutputIsWrittenInPlaceNotReplaced) {
  const std::string dir = tempDir("i19_special");
  writeFile(dir + "/in.raw", raw(std::vector<float>(8, 1.0f)));
  // A character device (as root: our own null device; else a symlink to /dev/null, which
  // resolves to the device and must be written in place, never renamed over).
  std::string out = dir + "/fakenull";
  if (::geteuid() == 0) {
    ASSERT_EQ(::mknod(out.c_str(), S_IFCHR | 0666, makedev(1, 3)), 0) << std::strerror(errno);
  } else {
    fs::create_symlink("/dev/null", out);
  }
  const CliRun r = mfrt("convert -q --dims 2x2x2 --type float32 -o " + out + " d=" + dir + "/in.raw");
  EXPECT_EQ(r.code, 0) << r.output;
  struct stat st {};
  ASSERT_EQ(::stat(out.c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode)) << "the device was replaced by a regular file";
  // A FIFO is written in place too (a reader gets the bytes); with no reader the open would
  // block, so here only the kind check: a socket or block device is refused.
  const core::OutputTarget fifo = [&] {
    const std::string p = dir + "/pipe";
    ::mkfifo(p.c_str(), 0600);
    return core::resolveOutputTarget(p);
  }();
  EXPECT_TRUE(fifo.inPlace);
}

TEST(HostileInput, SymlinkedOutputKeepsTheLinkAndReplacesItsTarget) {
  const std::string dir = tempDir("i19_symlink");
  writeFile(dir + "/scene.json", kSphereScene);
  fs::create_directories(dir + "/real");
  writeFile(dir + "/real/target.exr", "old bytes");
  fs::create_symlink("real/target.exr", dir + "/link.exr");
  const CliRun r = mfrt("render -q " + dir + "/scene.json -o " + dir + "/link.exr");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::is_symlink(dir + "/link.exr"));
  const core::ImageData img = core::readImage(dir + "/real/target.exr");
  EXPECT_EQ(img.width, 16);
  int strays = 0;
  for (const auto& e : fs::directory_iterator(dir + "/real")) strays += e.path().filename().string()[0] == '.';
  EXPECT_EQ(strays, 0);
  // A symlink loop is refused with what it is.
  fs::create_symlink("loop2.exr", dir + "/loop1.exr");
  fs::create_symlink("loop1.exr", dir + "/loop2.exr");
  const CliRun loop = mfrt("render -q " + dir + "/scene.json -o " + dir + "/loop1.exr");
  EXPECT_EQ(loop.code, 1) << loop.output;
  EXPECT_CONTAINS(loop.output, "symlink loop");
}

TEST(HostileInput, ConvertRefusesToOverwriteItsInput) {
  const std::string dir = tempDir("i19_self");
  const std::string bytes = raw(std::vector<float>(8, 2.0f));
  writeFile(dir + "/victim.raw", bytes);
  fs::create_symlink("victim.raw", dir + "/alias.vdb");
  for (const std::string& out : {dir + "/victim.raw", dir + "/alias.vdb"}) {
    const CliRun r = mfrt("convert -q --dims 2x2x2 --type float32 -o " + out + " d=" + dir + "/victim.raw");
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_CONTAINS(r.output, "the output is the input");
    EXPECT_EQ(readFile(dir + "/victim.raw"), bytes);
  }
}

TEST(HostileInput, FailedStatisticsAndStdoutWritesAreErrors) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const std::string dir = tempDir("i19_full");
  writeFile(dir + "/scene.json", kSphereScene);
  const CliRun stats = mfrt("render -q " + dir + "/scene.json -o " + dir + "/a.png --stats /dev/full");
  EXPECT_EQ(stats.code, 1) << stats.output;
  EXPECT_CONTAINS(stats.output, "/dev/full: cannot write statistics: No space left on device");
  CliRun out;
  out.code = hardcases::run("/bin/sh -c '" + kBinary + " render -q " + dir + "/scene.json -o " + dir +
                                "/b.png > /dev/full'", out.output);
  EXPECT_EQ(out.code, 1) << out.output;
  EXPECT_CONTAINS(out.output, "cannot write to standard output");
  const CliRun image = mfrt("render -q " + dir + "/scene.json -o /dev/full/x.png");
  EXPECT_NE(image.code, 0) << image.output;
}

TEST(HostileInput, SignalsRemoveTemporaryFilesAndStaleOnesAreCleaned) {
  const std::string dir = tempDir("i19_signal");
  const std::string target = dir + "/out.exr";
  // A child with a registered temporary file is ended by SIGTERM: the file is gone, and the
  // child died by that signal (the handler re-raises).
  const std::string tmp = core::temporaryPathFor(target);  // parent's pid: the child's differs
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    core::installTempFileCleanup();
    core::TemporaryOutput t(core::resolveOutputTarget(target));
    writeFile(t.path(), "partial");
    if (!fs::exists(t.path())) ::_exit(3);
    ::raise(SIGTERM);
    ::_exit(4);  // not reached
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << status;
  const std::string childTmp = dir + "/.out.exr.tmp" + std::to_string(child);
  EXPECT_FALSE(fs::exists(childTmp));
  (void)tmp;

  // Stale files of dead processes (this child's pid is reaped: no such process) are removed
  // by the next write; a live process's (pid 1) and other names are kept.
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  ::waitpid(dead, &status, 0);
  writeFile(dir + "/.out.exr.tmp" + std::to_string(dead), "stale");
  writeFile(dir + "/.out.exr.tmp1", "live");
  writeFile(dir + "/.out.exr.tmpx", "not ours");
  writeFile(dir + "/scene.json", kSphereScene);
  const CliRun r = mfrt("render -q " + dir + "/scene.json -o " + target);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/.out.exr.tmp" + std::to_string(dead)));
  EXPECT_TRUE(fs::exists(dir + "/.out.exr.tmp1"));
  EXPECT_TRUE(fs::exists(dir + "/.out.exr.tmpx"));
}

// ---------------------------------------------------------------------------------------
// NIfTI headers, NaN/Inf voxels

TEST(HostileInput, NiftiWithZeroOrNaNSformIsALocatedError) {
  const std::string dir = tempDir("i19_sform");
  const std::vector<float> v(8, 1.0f);
  const float zero[12] = {};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float nans[12] = {nan, 0, 0, 0, 0, nan, 0, 0, 0, 0, nan, 0};
  writeFile(dir + "/zero.nii", nifti(2, 2, 2, v, 1.0f, zero));
  writeFile(dir + "/nan.nii", nifti(2, 2, 2, v, 1.0f, nans));
  const CliRun z = mfrt("convert -q -o " + dir + "/z.vdb d=" + dir + "/zero.nii");
  EXPECT_EQ(z.code, 1) << z.output;
  EXPECT_CONTAINS(z.output, "zero.nii: the sform index-to-world matrix");
  EXPECT_CONTAINS(z.output, "is singular");
  const CliRun n = mfrt("convert -q -o " + dir + "/n.vdb d=" + dir + "/nan.nii");
  EXPECT_EQ(n.code, 1) << n.output;
  EXPECT_CONTAINS(n.output, "is not finite");
}

TEST(HostileInput, NonFiniteVoxelsAreCountedAtConversion) {
  const std::string dir = tempDir("i19_nan");
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const std::vector<float> v = {1, nan, 2, inf, -inf, 3, 0, 1};
  writeFile(dir + "/v.raw", raw(v));
  writeFile(dir + "/v.nii", nifti(2, 2, 2, v));
  const CliRun r = mfrt("convert --dims 2x2x2 --type float32 -o " + dir + "/r.vdb d=" + dir + "/v.raw");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_CONTAINS(r.output, "warning: d (" + dir + "/v.raw): 3 NaN/Inf voxel values (1 NaN, 2 Inf, "
                            "0 beyond the float range) written as the background 0");
  EXPECT_CONTAINS(r.output, "values 0..3");
  // NIfTI float NaN/Inf stored in the file: counted the same way, plain and gzipped (nifti2's
  // nifti_image_load used to turn them into 0 before mfrt saw them).
  const CliRun n = mfrt("convert -o " + dir + "/n.vdb d=" + dir + "/v.nii");
  EXPECT_EQ(n.code, 0) << n.output;
  EXPECT_CONTAINS(n.output, "warning: d (" + dir + "/v.nii): 3 NaN/Inf voxel values (1 NaN, 2 Inf, "
                            "0 beyond the float range) written as the background 0");
  EXPECT_CONTAINS(n.output, "4 active voxels (50.0%), values 0..3");
  std::string gzOut;
  ASSERT_EQ(hardcases::run("gzip -c " + dir + "/v.nii > " + dir + "/g.nii.gz", gzOut), 0) << gzOut;
  const CliRun g = mfrt("convert -q -o " + dir + "/g.vdb d=" + dir + "/g.nii.gz");
  EXPECT_EQ(g.code, 0) << g.output;
  EXPECT_CONTAINS(g.output, "3 NaN/Inf voxel values (1 NaN, 2 Inf, 0 beyond the float range)");
  // scl_slope 1e38: finite in double, beyond float: counted, written as the background, and
  // out of the printed range, as an Inf from a raw file would be.
  writeFile(dir + "/s.nii", nifti(2, 2, 2, {10, 10, 10, 10, 10, 10, 0, 2e-38f}, 1.0f, nullptr, 1e38f));
  const CliRun s = mfrt("convert -o " + dir + "/s.vdb d=" + dir + "/s.nii");
  EXPECT_EQ(s.code, 0) << s.output;
  EXPECT_CONTAINS(s.output, "6 NaN/Inf voxel values (0 NaN, 0 Inf, 6 beyond the float range) "
                            "written as the background 0");
  EXPECT_CONTAINS(s.output, "1 active voxels (12.5%), values 0..2");
}

TEST(HostileInput, NiftiZeroPixdimIsALocatedErrorAndNegativeIsItsAbsoluteValue) {
  const std::string dir = tempDir("i19_pixdim");
  const std::vector<float> v(8, 1.0f);
  auto withPixdim = [&](float x, float y, float z, std::int16_t qformCode) {
    std::string bytes = nifti(2, 2, 2, v);
    const float p[3] = {x, y, z};
    std::memcpy(&bytes[80], p, sizeof p);  // pixdim[1..3]
    std::memcpy(&bytes[252], &qformCode, 2);
    return bytes;
  };
  writeFile(dir + "/zero.nii", withPixdim(1, 0, 3, 0));
  const CliRun z = mfrt("convert -q -o " + dir + "/z.vdb d=" + dir + "/zero.nii");
  EXPECT_EQ(z.code, 1) << z.output;
  EXPECT_CONTAINS(z.output, dir + "/zero.nii: pixdim[2] = 0: a voxel size must be a finite non-zero "
                            "number (pixdim[1..3] = 1, 0, 3; the pixdim transform uses them); fix the "
                            "header, or give an sform (sform_code > 0)");
  EXPECT_FALSE(fs::exists(dir + "/z.vdb"));
  writeFile(dir + "/zeroq.nii", withPixdim(0, 1, 1, 1));
  const CliRun zq = mfrt("convert -q -o " + dir + "/z.vdb d=" + dir + "/zeroq.nii");
  EXPECT_EQ(zq.code, 1) << zq.output;
  EXPECT_CONTAINS(zq.output, "pixdim[1] = 0: a voxel size must be a finite non-zero number (pixdim[1..3] "
                             "= 0, 1, 1; the qform transform uses them)");
  // Negative: the absolute value with a warning (nibabel's repair), in the qform and in pixdim
  // scaling alike; nifti2 alone gave 1 in the qform and -2 in nim->dx.
  for (std::int16_t code : {std::int16_t(0), std::int16_t(1)}) {
    writeFile(dir + "/neg.nii", withPixdim(-2, 1, 3, code));
    const CliRun n = mfrt("convert -o " + dir + "/n.vdb d=" + dir + "/neg.nii");
    EXPECT_EQ(n.code, 0) << n.output;
    EXPECT_CONTAINS(n.output, "warning: " + dir + "/neg.nii: pixdim[1] = -2 is negative; using its "
                              "absolute value 2 as the voxel size (pixdim[1..3] = -2, 1, 3)");
    EXPECT_CONTAINS(n.output, std::string("voxel 2 x 1 x 3 (") + (code ? "qform" : "pixdim") + ")");
  }
  // A big-endian file: the stored pixdim and voxels are byte-swapped like the rest.
  {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::string le = withPixdim(-2, 1, 3, 1);
    std::memcpy(&le[352], &nan, 4);  // voxel 0
    std::string be = le;
    auto swap = [&](int off, int n) { std::reverse(be.begin() + off, be.begin() + off + n); };
    swap(0, 4);
    for (int i = 0; i < 8; ++i) swap(40 + 2 * i, 2);
    swap(70, 2);
    swap(72, 2);
    for (int i = 0; i < 8; ++i) swap(76 + 4 * i, 4);
    swap(108, 4);
    swap(112, 4);
    swap(252, 2);
    swap(254, 2);
    for (int i = 0; i < 8; ++i) swap(352 + 4 * i, 4);
    writeFile(dir + "/be.nii", be);
    const CliRun b = mfrt("convert -o " + dir + "/b.vdb d=" + dir + "/be.nii");
    EXPECT_EQ(b.code, 0) << b.output;
    EXPECT_CONTAINS(b.output, "pixdim[1] = -2 is negative; using its absolute value 2");
    EXPECT_CONTAINS(b.output, "1 NaN/Inf voxel values (1 NaN, 0 Inf, 0 beyond the float range)");
    EXPECT_CONTAINS(b.output, "voxel 2 x 1 x 3 (qform), float, 7 active voxels (87.5%), values 1..1");
  }
  // With an sform, pixdim is not used and not checked.
  const float srow[12] = {2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0};
  std::string s = nifti(2, 2, 2, v, 0.0f, srow);
  writeFile(dir + "/sform.nii", s);
  const CliRun sf = mfrt("convert -o " + dir + "/s.vdb d=" + dir + "/sform.nii");
  EXPECT_EQ(sf.code, 0) << sf.output;
  EXPECT_CONTAINS(sf.output, "voxel 2 x 2 x 2 (sform)");
}

// ---------------------------------------------------------------------------------------
// Scene files

TEST(HostileInput, DuplicateJsonKeysAreALocatedError) {
  const std::string dir = tempDir("i19_dup");
  writeFile(dir + "/dup.json", R"({ "camera": { "position": [0, 0, 3], "resolution": [8, 8],
    "position": [0, 0, 1e9] }, "meshes": [ { "procedural": { "type": "sphere" } },
    { "procedural": { "type": "sphere", "type": "torus" } } ] })");
  const CliRun r = mfrt("render -q " + dir + "/dup.json -o " + dir + "/d.png");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, "dup.json: /camera/position: duplicate key 'position'");
  writeFile(dir + "/dup2.json", R"({ "camera": { "position": [0, 0, 3] }, "meshes": [
    { "procedural": { "type": "sphere" } }, { "procedural": { "type": "sphere", "type": "torus" } } ] })");
  const CliRun r2 = mfrt("render -q " + dir + "/dup2.json -o " + dir + "/d.png");
  EXPECT_EQ(r2.code, 1) << r2.output;
  EXPECT_CONTAINS(r2.output, "dup2.json: /meshes/1/procedural/type: duplicate key 'type'");
}

TEST(HostileInput, FilesThatAreNotRegularFilesSayWhatTheyAre) {
  const std::string dir = tempDir("i19_kinds");
  fs::create_directories(dir + "/folder.json");
  ::mkfifo((dir + "/fifo.json").c_str(), 0600);
  fs::create_symlink("l2.json", dir + "/l1.json");
  fs::create_symlink("l1.json", dir + "/l2.json");
  struct Case {
    std::string scene, says;
  };
  for (const Case& c : {Case{dir + "/folder.json", "scene file is a directory"},
                        Case{dir + "/fifo.json", "scene file is a FIFO"},
                        Case{"/dev/zero", "scene file is a character device"},
                        Case{dir + "/l1.json", "scene file is a symlink loop"},
                        Case{dir + "/missing.json", "scene file not found"}}) {
    const CliRun r = mfrt("render -q " + c.scene + " -o " + dir + "/x.png");
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_CONTAINS(r.output, c.says);
  }
  writeFile(dir + "/mesh.json", R"({ "camera": { "position": [0, 0, 3] }, "meshes": [ { "file": "/dev/zero" } ] })");
  const CliRun m = mfrt("render -q " + dir + "/mesh.json -o " + dir + "/x.png");
  EXPECT_EQ(m.code, 1) << m.output;
  EXPECT_CONTAINS(m.output, "/dev/zero: mesh file is a character device");
  writeFile(dir + "/vol.json", R"({ "camera": { "position": [0, 0, 3] }, "volume": { "file": "folder.json",
    "transferFunction": { "range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.5]] } } })");
  const CliRun v = mfrt("render -q " + dir + "/vol.json -o " + dir + "/x.png");
  EXPECT_EQ(v.code, 1) << v.output;
  EXPECT_CONTAINS(v.output, "/volume/file: " + dir + "/folder.json: volume file is a directory");
  const CliRun conv = mfrt("convert -q --dims 1x1x1 --type uint8 -o " + dir + "/c.vdb d=" + dir + "/folder.json");
  EXPECT_EQ(conv.code, 1) << conv.output;
  EXPECT_CONTAINS(conv.output, "input is a directory");
}

TEST(HostileInput, OversizedSceneAndNonMeshFilesFailFast) {
  const std::string dir = tempDir("i19_big");
  {  // sparse: takes no disk space
    const std::string big = dir + "/big.json";
    writeFile(big, "{");
    fs::resize_file(big, (std::uintmax_t(64) << 20) + 1);
  }
  const CliRun s = mfrt("render -q " + dir + "/big.json -o " + dir + "/x.png");
  EXPECT_EQ(s.code, 1) << s.output;
  EXPECT_CONTAINS(s.output, "a scene file may be at most 64 MiB");
  writeFile(dir + "/zeros.obj", "");
  fs::resize_file(dir + "/zeros.obj", std::uintmax_t(256) << 20);
  writeFile(dir + "/m.json", R"({ "camera": { "position": [0, 0, 3] }, "meshes": [ { "file": "zeros.obj" } ] })");
  const CliRun m = mfrt("render -q " + dir + "/m.json -o " + dir + "/x.png");
  EXPECT_EQ(m.code, 1) << m.output;
  EXPECT_CONTAINS(m.output, "zeros.obj: not a mesh: its first 65536 bytes are all zero");
  writeFile(dir + "/text.ply", "solid nothing\n");
  writeFile(dir + "/p.json", R"({ "camera": { "position": [0, 0, 3] }, "meshes": [ { "file": "text.ply" } ] })");
  const CliRun p = mfrt("render -q " + dir + "/p.json -o " + dir + "/x.png");
  EXPECT_EQ(p.code, 1) << p.output;
  EXPECT_CONTAINS(p.output, "text.ply: not a PLY mesh");
}

// ---------------------------------------------------------------------------------------
// Geometry: open clip meshes

/// A scene with a small procedural volume clipped by `clipMesh` (a mesh object).
std::string clippedScene(const std::string& clipMesh) {
  return R"({ "camera": { "position": [0, 0, 3], "resolution": [8, 8] },
    "volume": { "procedural": { "type": "box", "voxelSize": 0.1 },
      "transferFunction": { "range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.2]] } },
    "clip": [ { "mesh": )" + clipMesh + R"(, "keep": "inside" } ] })";
}

TEST(HostileInput, OpenClipMeshIsALocatedErrorWithItsBoundaryEdges) {
  const std::string dir = tempDir("i19_clip");
  writeFile(dir + "/quad.json", clippedScene(R"({ "procedural": { "type": "quad" } })"));
  const CliRun q = mfrt("render -q " + dir + "/quad.json -o " + dir + "/x.exr");
  EXPECT_EQ(q.code, 1) << q.output;
  EXPECT_CONTAINS(q.output, dir + "/quad.json: /clip/0/mesh: clip mesh procedural:quad is not closed: 4 "
                            "boundary edges (used by an odd number of triangles), e.g. from (-0.5, -0.5, 0) "
                            "to (0.5, -0.5, 0); a clip mesh must be closed (every edge shared by two triangles)");
  EXPECT_FALSE(fs::exists(dir + "/x.exr"));
  // A box with its top face (two triangles) missing: the face's four edges.
  std::string obj;
  for (int i = 0; i < 8; ++i)
    obj += std::string("v ") + ((i & 1) ? "1" : "-1") + ((i & 2) ? " 1" : " -1") + ((i & 4) ? " 1\n" : " -1\n");
  const std::string faces = "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 1 5 7 3\nf 2 4 8 6\n";  // no "f 3 7 8 4" (y = 1)
  writeFile(dir + "/open.obj", obj + faces);
  writeFile(dir + "/open.json", clippedScene(R"({ "file": "open.obj" })"));
  const CliRun o = mfrt("render -q " + dir + "/open.json -o " + dir + "/x.exr");
  EXPECT_EQ(o.code, 1) << o.output;
  EXPECT_CONTAINS(o.output, "/clip/0/mesh: clip mesh " + dir + "/open.obj is not closed: 4 boundary edges");
  // Closed meshes pass: the box with all six faces, and the UV sphere and torus whose seams
  // and poles repeat vertices (welded, and the pole triangles that collapse dropped).
  writeFile(dir + "/closed.obj", obj + faces + "f 3 7 8 4\n");
  for (const std::string& mesh : {std::string(R"({ "file": "closed.obj" })"),
                                  std::string(R"({ "procedural": { "type": "sphere", "segments": 7 } })"),
                                  std::string(R"({ "procedural": { "type": "torus" }, "transform": { "scale": 0.5 } })")}) {
    writeFile(dir + "/ok.json", clippedScene(mesh));
    const CliRun ok = mfrt("render -q " + dir + "/ok.json -o " + dir + "/ok.exr");
    EXPECT_EQ(ok.code, 0) << mesh << "\n" << ok.output;
  }
}

// ---------------------------------------------------------------------------------------
// Geometry: huge coordinates

/// A lit unit sphere scaled by `scale`, seen from 3 x scale.
std::string scaledSphere(const std::string& scale, const std::string& cameraZ) {
  return R"({ "camera": { "position": [0, 0, )" + cameraZ + R"(], "resolution": [32, 32] },
    "lights": [ { "type": "directional", "direction": [-1, -1, -1] } ],
    "meshes": [ { "procedural": { "type": "sphere" }, "transform": { "scale": )" + scale + R"( } } ] })";
}

TEST(HostileInput, HugeMeshCoordinatesRenderAsAtTheOriginOrAreRefused) {
  const std::string dir = tempDir("i19_huge");
  // Within 2^40 (1.1e12): the same image as at scale 1 (Embree's float rounding only).
  writeFile(dir + "/one.json", scaledSphere("1", "3"));
  writeFile(dir + "/e12.json", scaledSphere("1e12", "3e12"));
  ASSERT_EQ(mfrt("render -q " + dir + "/one.json -o " + dir + "/one.exr").code, 0);
  const CliRun e12 = mfrt("render -q " + dir + "/e12.json -o " + dir + "/e12.exr");
  ASSERT_EQ(e12.code, 0) << e12.output;
  const core::ImageData a = core::readImage(dir + "/one.exr"), b = core::readImage(dir + "/e12.exr");
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  double maxDiff = 0.0, lit = 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    maxDiff = std::max(maxDiff, double(std::abs(a.pixels[i] - b.pixels[i])));
    lit = std::max(lit, double(a.pixels[i]));
  }
  EXPECT_GT(lit, 0.5);          // a lit sphere, not ambient only
  EXPECT_LE(maxDiff, 2e-3);     // 1e13 differed by 0.8 (missed hits), 1e15 had none
  // Beyond: refused, naming the mesh, its reach and the range that works.
  for (const std::string& scale : {std::string("1e13"), std::string("1e19")}) {
    writeFile(dir + "/big.json", scaledSphere(scale, "1e9"));
    const CliRun r = mfrt("render -q " + dir + "/big.json -o " + dir + "/big.exr");
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_CONTAINS(r.output, dir + "/big.json: /meshes/0: mesh procedural:sphere reaches " +
                                  (scale == "1e13" ? "1e+13" : "1e+19") + " world units from the origin");
    EXPECT_CONTAINS(r.output, "meshes must lie within +-1.1e+12 (2^40) world units");
    EXPECT_FALSE(fs::exists(dir + "/big.exr"));
  }
  // A camera beyond 2^60 made Embree abort the process (ray.valid() assertion), with meshes
  // and with a volume alone (its region boxes are Embree geometry too).
  writeFile(dir + "/far.json", scaledSphere("1", "3e18"));
  const CliRun far = mfrt("render -q " + dir + "/far.json -o " + dir + "/far.exr");
  EXPECT_EQ(far.code, 1) << far.output;
  EXPECT_CONTAINS(far.output, "far.json: /camera/position/2: component 3e+18 is beyond +-1.15e+18 (2^60) "
                              "world units");
  writeFile(dir + "/farvol.json", R"({ "camera": { "position": [0, 0, 1e19], "fovY": 1e-15, "resolution": [4, 4] },
    "volume": { "procedural": { "type": "box", "voxelSize": 0.1 },
      "transferFunction": { "range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.2]] } } })");
  const CliRun farVol = mfrt("render -q " + dir + "/farvol.json -o " + dir + "/far.exr");
  EXPECT_EQ(farVol.code, 1) << farVol.output;
  EXPECT_CONTAINS(farVol.output, "/camera/position/2: component 1e+19 is beyond");
}

// ---------------------------------------------------------------------------------------
// Memory and time bounds

TEST(HostileInput, MemoryIsEstimatedBeforeBigAllocations) {
  const std::string dir = tempDir("i19_memory");
  writeFile(dir + "/scene.json", kSphereScene);
  const CliRun frame = mfrt("render -q " + dir + "/scene.json --resolution 16384x16384 --max-memory 1G -o " + dir + "/x.exr");
  EXPECT_EQ(frame.code, 1) << frame.output;
  EXPECT_CONTAINS(frame.output, "a 16384x16384 frame (film 5.0 GiB, image writer 5.0 GiB) needs about 10.0 GiB, "
                                "more than the limit of 1.0 GiB (--max-memory)");
  writeFile(dir + "/lit.json", R"({ "camera": { "position": [0, 0, 3], "resolution": [8, 8] },
    "volume": { "procedural": { "type": "box", "voxelSize": 0.1 },
      "transferFunction": { "range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.2]] } },
    "lights": [ { "type": "directional", "direction": [0, -1, 0] }, { "type": "directional", "direction": [1, 0, 0] } ],
    "shadows": { "method": "field", "fieldResolution": 1024 } })");
  const CliRun shadow = mfrt("render -q " + dir + "/lit.json --max-memory 2G -o " + dir + "/x.exr");
  EXPECT_EQ(shadow.code, 1) << shadow.output;
  EXPECT_CONTAINS(shadow.output, "shadow fields of 2 light(s) at fieldResolution 1024 8.0 GiB");
  const CliRun bad = mfrt("render -q " + dir + "/scene.json --max-memory lots -o " + dir + "/x.exr");
  EXPECT_EQ(bad.code, 1) << bad.output;
  EXPECT_CONTAINS(bad.output, "--max-memory 'lots': expected a positive size");

  // A sparse conversion holds the file's bytes and the sparse grid, not a dense double copy:
  // 128^3 zero bytes (2 MiB; 16 MiB as doubles) fit in 4 MiB.
  writeFile(dir + "/zeros.raw", std::string(std::size_t(128) * 128 * 128, '\0'));
  const CliRun sparse = mfrt("convert -q --max-memory 4M --dims 128x128x128 --type uint8 -o " + dir +
                          "/z.vdb d=" + dir + "/zeros.raw");
  EXPECT_EQ(sparse.code, 0) << sparse.output;
  const CliRun refused = mfrt("convert -q --max-memory 1M --dims 128x128x128 --type uint8 -o " + dir +
                           "/z.vdb d=" + dir + "/zeros.raw");
  EXPECT_EQ(refused.code, 1) << refused.output;
  EXPECT_CONTAINS(refused.output, "zeros.raw: the raw voxel data (2097152 bytes) needs about 2 MiB, "
                                  "more than the limit of 1 MiB (--max-memory)");
}

TEST(HostileInput, VolumeRenderCopiesAreEstimatedBeforeTheyAreBuilt) {
  // The estimate bounds what build() allocates: the NanoVDB copy within 4 KiB + 5% above it,
  // the bricks at most 8 per leaf (here within 2x).
  volume::ProceduralDesc box;
  box.kind = volume::ProceduralDesc::Kind::Box;
  box.voxelSize = 0.1;  // [-1, 1]^3: 21^3 voxels
  volume::FieldDesc desc;
  desc.name = "density";
  desc.procedural = box;
  volume::VolumeBuilder builder;
  builder.add(desc);
  const auto m = volume::VolumeBuilderAccess::estimateBuildMemory(builder);
  const auto vol = builder.build();
  const volume::FieldStorage& f = vol->impl().fields.at(0);
  ASSERT_TRUE(f.nanoGrid && f.bricks);
  const double nano = double(f.nanoGrid->size()), bricks = double(f.bricks->bytes());
  EXPECT_GE(m.nanoVdb, nano);
  EXPECT_LE(m.nanoVdb, 1.05 * nano + 4096.0);
  EXPECT_GE(m.bricks, bricks);
  EXPECT_LE(m.bricks, 2.0 * bricks + 4096.0);
  EXPECT_GT(m.blockRanges, 0.0);

  // Through the CLI: refused with the parts, the estimate and the limit, before allocating.
  const std::string dir = tempDir("i19_copies");
  writeFile(dir + "/vol.json", R"({ "camera": { "position": [0, 0, 3], "resolution": [8, 8] },
    "volume": { "procedural": { "type": "box", "voxelSize": 0.1 },
      "transferFunction": { "range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.2]] } } })");
  const CliRun r = mfrt("render -q " + dir + "/vol.json --max-memory 64K -o " + dir + "/x.exr");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_CONTAINS(r.output, dir + "/vol.json: /volume: the volume's render copies of 1 field(s) ('density'): NanoVDB " +
                                core::formatBytes(m.nanoVdb) + ", bricks " + core::formatBytes(m.bricks) +
                                ", block ranges " + core::formatBytes(m.blockRanges) + " needs about " +
                                core::formatBytes(m.total()) + ", more than the limit of 64 KiB (--max-memory)");
  EXPECT_FALSE(fs::exists(dir + "/x.exr"));
  const CliRun ok = mfrt("render -q " + dir + "/vol.json --max-memory 64M -o " + dir + "/x.exr");
  EXPECT_EQ(ok.code, 0) << ok.output;
}

TEST(HostileInput, StepsBeyondTheSampleCapAreWarnedAtLoad) {
  const std::string dir = tempDir("i19_step");
  writeFile(dir + "/fine.json", R"({ "camera": { "position": [0, 0, 3], "resolution": [1, 1] },
    "volume": { "procedural": { "type": "box", "voxelSize": 0.1 },
      "transferFunction": { "range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.0001]] } },
    "integrator": { "step": 1e-6, "maxSamplesPerRay": 1000 } })");
  const CliRun r = mfrt("render -q " + dir + "/fine.json -o " + dir + "/x.exr");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_CONTAINS(r.output, "warning: integrator.step");
  EXPECT_CONTAINS(r.output, "beyond integrator.maxSamplesPerRay 1000");
  writeFile(dir + "/ok.json", R"({ "camera": { "position": [0, 0, 3], "resolution": [1, 1] },
    "volume": { "procedural": { "type": "box", "voxelSize": 0.1 },
      "transferFunction": { "range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.0001]] } } })");
  const CliRun ok = mfrt("render -q " + dir + "/ok.json -o " + dir + "/y.exr");
  EXPECT_EQ(ok.code, 0) << ok.output;
  EXPECT_EQ(ok.output.find("maxSamplesPerRay"), std::string::npos) << ok.output;
}

}  // namespace
}  // namespace mfrt
