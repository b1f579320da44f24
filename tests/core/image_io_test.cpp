// The image I/O module is opened on first use, not at program start (core/image_io_impl.h):
// this test program links mfrt_core only, so OpenImageIO must be absent from the process
// until an image is written, and present afterwards.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/errors.h"
#include "core/film.h"
#include "core/image_io.h"
#include "core/image_writer.h"

namespace mfrt::core {
namespace {

/// Whether a shared object whose path contains `name` is mapped into this process.
bool mapped(const std::string& name) {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line))
    if (line.find(name) != std::string::npos) return true;
  return false;
}

// Taken before main(), before any test could have written an image.
const bool kOpenImageIoAtStart = mapped("libOpenImageIO");

// Checking an output path before a render needs only its extension and folder
// (core/image_format.h): it must not wait for OpenImageIO, which then loads while the frame
// renders. Run alone (ctest runs every test in its own process), nothing else loaded it.
TEST(ImageIo, CheckingAnOutputPathLoadsNoImageLibrary) {
#ifndef MFRT_TEST_SHARED_CORE
  GTEST_SKIP() << "static build: image I/O is linked into mfrt_core";
#endif
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  checkOutputPath((dir / "mfrt_check_only.exr").string());
  checkOutputPath((dir / "mfrt_check_only.PNG").string());
  EXPECT_THROW(checkOutputPath((dir / "mfrt_check_only.webm").string()), UnsupportedError);
  EXPECT_THROW(checkOutputPath((dir / "no-such-folder" / "a.exr").string()), Error);
  EXPECT_FALSE(imageIoLoaded());
  EXPECT_FALSE(mapped("libOpenImageIO"));
}

TEST(ImageIo, OpenImageIoLoadsOnFirstImageNotAtStart) {
#ifndef MFRT_TEST_SHARED_CORE
  GTEST_SKIP() << "static build: image I/O is linked into mfrt_core";
#endif
  EXPECT_FALSE(kOpenImageIoAtStart) << "OpenImageIO was mapped before any image was written";
  Film film(3, 2);
  film.setPixel(1, 1, Vec3(0.25f, 0.5f, 0.125f), 0.75f, 0.25f);
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("mfrt_image_io_test_" + std::to_string(::getpid()) + ".exr");
  writeImage(film, path.string(), Vec3(0.0f), {});
  EXPECT_TRUE(imageIoLoaded());
  EXPECT_TRUE(mapped("libOpenImageIO"));
  EXPECT_TRUE(mapped("libmfrt_image_io"));
  const ImageData back = readImage(path.string());
  std::filesystem::remove(path);
  ASSERT_EQ(back.width, 3);
  ASSERT_EQ(back.height, 2);
  ASSERT_GE(back.channels.size(), 5u);
  const std::size_t nc = back.channels.size();
  const float* p = &back.pixels[(1 * 3 + 1) * nc];
  EXPECT_EQ(p[0], 0.25f);  // premultiplied RGBA and T as set: EXR keeps float exactly
  EXPECT_EQ(p[1], 0.5f);
  EXPECT_EQ(p[2], 0.125f);
  EXPECT_EQ(p[3], 0.75f);
  EXPECT_EQ(p[4], 0.25f);
}

TEST(ImageIo, ErrorsFromTheModuleKeepTheirType) {
  // An IoError thrown inside the module is caught as one here (the -Bsymbolic module and
  // mfrt_core agree on the exception's type).
  Film film(1, 1);
  EXPECT_THROW(writeImage(film, "/nonexistent-folder/x.exr", Vec3(0.0f), {}), IoError);
  EXPECT_THROW(readImage("/nonexistent-folder/x.exr"), IoError);
}

}  // namespace
}  // namespace mfrt::core
