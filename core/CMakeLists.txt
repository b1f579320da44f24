# mfrt::core — shared types and the paper's compositing mathematics. No Embree, no
# OpenVDB; OpenImageIO and TBB are private to the film writer and parallel helpers.
add_library(mfrt_core
  alpha_correction.cpp
  camera.cpp
  cell_partition.cpp
  film.cpp
  image_metrics.cpp
  image_writer.cpp
  kd_decomposition.cpp
  memory_budget.cpp
  output_file.cpp
  parallel.cpp
  pixel_filter.cpp
  tensor_filter.cpp
  tensor_stencil.cpp
  triangle_mesh.cpp
)
add_library(mfrt::core ALIAS mfrt_core)
target_include_directories(mfrt_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/mfrt>)
target_link_libraries(mfrt_core
  PUBLIC glm::glm
  PRIVATE mfrt_warnings OpenImageIO::OpenImageIO TBB::tbb)
