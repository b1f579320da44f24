# Convergence studies (`mfrt study`): sweeps of scene settings against a reference render.
# A tool's library over the renderer's, not part of it (static: linked into mfrt and tests).
add_library(mfrt_study STATIC study.cpp pareto.cpp error_target.cpp error_budget.cpp)
add_library(mfrt::study ALIAS mfrt_study)
target_link_libraries(mfrt_study PUBLIC mfrt::scenes PRIVATE mfrt_warnings)

# The `mfrt` executable: thin main()s over mfrt::scenes and the tool libraries.
add_executable(mfrt mfrt.cpp bench_command.cpp convert_command.cpp info_command.cpp study_command.cpp)
target_link_libraries(mfrt PRIVATE mfrt::scenes mfrt::volume mfrt::study mfrt::convert CLI11::CLI11 mfrt_warnings)
# Under mpirun the render is spread over ranks: the one MPI unit, only when MPI was found.
if(MPI_CXX_FOUND)
  target_sources(mfrt PRIVATE mpi_render.cpp)
  target_link_libraries(mfrt PRIVATE MPI::MPI_CXX)
  target_compile_definitions(mfrt PRIVATE MFRT_HAVE_MPI=1)
endif()

# The Python module for studies (pybind11; MFRT_BUILD_PYTHON, on when pybind11 is found).
add_subdirectory(python)

# Image-plane filter benchmark (docs/tensor_filter.md).
add_executable(mfrt_filter_bench filter_bench.cpp)
target_link_libraries(mfrt_filter_bench PRIVATE mfrt::scenes mfrt_warnings)
