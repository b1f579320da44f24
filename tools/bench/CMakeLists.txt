# Google Benchmark micro-benchmarks (not tests): `build/tools/bench/mfrt_decoder_bench`.
find_package(benchmark CONFIG REQUIRED)
add_executable(mfrt_decoder_bench decoder_bench.cpp)
target_link_libraries(mfrt_decoder_bench PRIVATE mfrt::volume benchmark::benchmark mfrt_warnings)
