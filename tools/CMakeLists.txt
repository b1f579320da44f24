# The `mfrt` executable: thin main()s over mfrt::scenes.
add_executable(mfrt mfrt.cpp bench_command.cpp convert_command.cpp info_command.cpp study_command.cpp)
target_link_libraries(mfrt PRIVATE mfrt::scenes mfrt::volume CLI11::CLI11 mfrt_warnings)

# The Python module for studies (pybind11; MFRT_BUILD_PYTHON, on when pybind11 is found).
add_subdirectory(python)

# Image-plane filter benchmark (docs/tensor_filter.md).
add_executable(mfrt_filter_bench filter_bench.cpp)
target_link_libraries(mfrt_filter_bench PRIVATE mfrt::scenes mfrt_warnings)
