# A program that embeds mfrt, built against the installed package only:
#   cmake -S tools/consumer_example -B build-consumer -DCMAKE_PREFIX_PATH=<mfrt prefix>
# tools/check-install.sh builds and runs it in CI. Its main.cpp is docs/embedding.md's example.
cmake_minimum_required(VERSION 3.20)
project(mfrt_consumer_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(mfrt 0.1 CONFIG REQUIRED)

add_executable(consumer_example main.cpp)
# mfrt::openvdb: volume/openvdb_interop.h, volumes from the program's own openvdb grids.
target_link_libraries(consumer_example PRIVATE mfrt::mfrt mfrt::openvdb)
