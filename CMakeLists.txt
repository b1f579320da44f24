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

# Warnings live in an INTERFACE target so that every module opts in the same way.
add_library(mfrt_warnings INTERFACE)
target_compile_options(mfrt_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)

add_subdirectory(core)
add_subdirectory(volume)
add_subdirectory(accel)
add_subdirectory(scenes)
add_subdirectory(tools)

if(MFRT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
