# mfrt::volume — multi-field voxels on OpenVDB, the cascaded decoder, and the
# integrator of one ray interval. OpenVDB is private: module headers speak mfrt types.
# NIfTI (Debian's libnifti2) for volume_convert.cpp; see cmake/FindNIfTI.cmake.
find_package(NIfTI REQUIRED)

add_library(mfrt_volume
  block_ranges.cpp
  brick_grid.cpp
  cascaded_decoder.cpp
  channel_operator.cpp
  lookup_table.cpp
  nanovdb_file.cpp
  opacity_bound.cpp
  openvdb_interop.cpp
  procedural_volume.cpp
  tensor_accumulator.cpp
  vdb_file.cpp
  volume.cpp
  volume_classifier.cpp
  volume_convert.cpp
  volume_info.cpp
  shadow_field.cpp
  volume_integrator.cpp
)
add_library(mfrt::volume ALIAS mfrt_volume)
target_link_libraries(mfrt_volume
  PUBLIC mfrt::core
  PRIVATE mfrt_warnings OpenVDB::openvdb NIfTI::nifti2)
