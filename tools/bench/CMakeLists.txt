# Google Benchmark micro-benchmarks (not tests): `build/tools/bench/mfrt_decoder_bench`.
find_package(benchmark CONFIG REQUIRED)
add_executable(mfrt_decoder_bench decoder_bench.cpp)
target_link_libraries(mfrt_decoder_bench PRIVATE mfrt::volume benchmark::benchmark mfrt_warnings)

add_executable(mfrt_micro_bench micro_bench.cpp)
target_link_libraries(mfrt_micro_bench PRIVATE mfrt::scenes mfrt::volume mfrt::accel OpenVDB::openvdb
                      benchmark::benchmark mfrt_warnings)
