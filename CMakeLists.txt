# mfrt: multi-field, multi-resolution volume ray tracer (Gasparakis, MERL TR99-15).
# One library target per module, dependency direction core <- {volume, accel} <- scenes <- tools.
cmake_minimum_required(VERSION 3.20)
project(mfrt VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MFRT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MFRT_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" ON)
# libFuzzer harnesses (tests/fuzz, tools/fuzz.sh): clang only, in a build dir of their own,
# since every project library is instrumented for coverage, ASan and UBSan.
option(MFRT_FUZZ "Build the libFuzzer harnesses (clang; own build dir)" OFF)
if(MFRT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MFRT_FUZZ needs clang (CXX=clang++-14)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_program(MFRT_CCACHE ccache)
if(MFRT_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${MFRT_CCACHE})
endif()

# OpenVDB ships a Find module (Debian puts it under the library's cmake folder).
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

find_package(glm CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(embree 3 CONFIG REQUIRED)
find_package(OpenImageIO CONFIG REQUIRED)
find_package(OpenVDB REQUIRED COMPONENTS openvdb)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(assimp CONFIG REQUIRED)
find_package(hwy CONFIG REQUIRED)  # Google Highway: the packet kernel's SIMD (volume/packet_march.cpp)
# Optional: `mpirun -np N mfrt render` (tools/mpi_render.*, docs/distributed.md). Found
# automatically; without it (or with -DCMAKE_DISABLE_FIND_PACKAGE_MPI=ON) mfrt is one process.
find_package(MPI COMPONENTS CXX)

# Warnings live in an INTERFACE target so that every module opts in the same way.
add_library(mfrt_warnings INTERFACE)
target_compile_options(mfrt_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
# Shared libraries: without this, GCC treats every exported function as interposable and calls
# even small inline template code (NanoVDB accessors, the compositor) through the PLT.
target_compile_options(mfrt_warnings INTERFACE -fno-semantic-interposition)

add_subdirectory(core)
add_subdirectory(volume)
add_subdirectory(accel)
add_subdirectory(scenes)
add_subdirectory(tools)
include(cmake/mfrtPackage.cmake)  # install rules and the exported package (docs/embedding.md)
if(MFRT_BUILD_BENCHMARKS)
  add_subdirectory(tools/bench)
endif()

if(MFRT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MFRT_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
