# Google Benchmark micro-benchmarks (not tests): `build/tools/bench/mfrt_decoder_bench`.
find_package(benchmark CONFIG REQUIRED)
add_executable(mfrt_decoder_bench decoder_bench.cpp)
target_link_libraries(mfrt_decoder_bench PRIVATE mfrt::volume benchmark::benchmark mfrt_warnings)

add_executable(mfrt_micro_bench micro_bench.cpp)
target_link_libraries(mfrt_micro_bench PRIVATE mfrt::scenes mfrt::volume mfrt::accel OpenVDB::openvdb
                      benchmark::benchmark mfrt_warnings)

# The host-ray API against the same rays inside render() (docs/embedding.md, issue 22).
add_executable(mfrt_host_rays_bench host_rays_bench.cpp)
target_link_libraries(mfrt_host_rays_bench PRIVATE mfrt::scenes benchmark::benchmark mfrt_warnings)
target_include_directories(mfrt_host_rays_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(mfrt_host_rays_bench PRIVATE MFRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Issue 21: the k-d brick decomposition of a real .vdb's layout scaled to ~2048^3 at many ranks
# (load balance and compositing bytes, docs/distributed.md); no rendering, no MPI.
add_executable(mfrt_kd_scaling kd_scaling.cpp)
target_link_libraries(mfrt_kd_scaling PRIVATE mfrt::volume mfrt_warnings)
