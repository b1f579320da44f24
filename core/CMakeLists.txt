# mfrt::core — shared types and the paper's compositing mathematics. No Embree, no
# OpenVDB; OpenImageIO and TBB are private to the film writer and parallel helpers.
add_library(mfrt_core
  alpha_correction.cpp
  blackbody.cpp
  camera.cpp
  cell_partition.cpp
  film.cpp
  image_format.cpp
  image_metadata.cpp
  image_metrics.cpp
  kd_decomposition.cpp
  memory_budget.cpp
  mesh_topology.cpp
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
  PRIVATE mfrt_warnings TBB::tbb)

# Image I/O. Shared builds put image_writer.cpp and OpenImageIO in a module that mfrt_core
# opens on first use (core/image_io_impl.h: loading OpenImageIO's dependencies costs a
# process about 0.5 s of CPU); static builds link them into mfrt_core.
get_target_property(_mfrt_core_type mfrt_core TYPE)
if(_mfrt_core_type STREQUAL "SHARED_LIBRARY")
  target_sources(mfrt_core PRIVATE image_io.cpp)
  target_compile_definitions(mfrt_core PRIVATE MFRT_IMAGE_IO_MODULE=1)
  target_link_libraries(mfrt_core PRIVATE ${CMAKE_DL_LIBS})
  add_library(mfrt_image_io MODULE image_writer.cpp image_io_module.cpp)
  target_link_libraries(mfrt_image_io PRIVATE mfrt_core mfrt_warnings OpenImageIO::OpenImageIO)
  # The table must point at the module's own definitions, not at mfrt_core's forwarders.
  target_link_options(mfrt_image_io PRIVATE "LINKER:-Bsymbolic")
  set_target_properties(mfrt_image_io PROPERTIES INSTALL_RPATH "$ORIGIN")
else()
  target_sources(mfrt_core PRIVATE image_writer.cpp image_io.cpp)
  target_link_libraries(mfrt_core PRIVATE OpenImageIO::OpenImageIO)
endif()
