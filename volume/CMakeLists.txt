# mfrt::volume — multi-field voxels on OpenVDB, the cascaded decoder, and the
# integrator of one ray interval. OpenVDB is private: module headers speak mfrt types.
add_library(mfrt_volume
  block_ranges.cpp
  brick_grid.cpp
  cascaded_decoder.cpp
  channel_operator.cpp
  dense_grids.cpp
  level_set_surface.cpp
  lookup_table.cpp
  nanovdb_file.cpp
  opacity_bound.cpp
  packet_march.cpp
  extinction_bounds.cpp
  openvdb_interop.cpp
  procedural_volume.cpp
  tensor_accumulator.cpp
  vdb_file.cpp
  volume.cpp
  volume_classifier.cpp
  volume_info.cpp
  volume_layout.cpp
  volume_partition.cpp
  shadow_field.cpp
  volume_integrator.cpp
)
add_library(mfrt::volume ALIAS mfrt_volume)
target_link_libraries(mfrt_volume
  PUBLIC mfrt::core
  PRIVATE mfrt_warnings OpenVDB::openvdb hwy::hwy)
# The packet kernel is compiled once per x86 instruction set Highway targets and dispatched
# at run time (volume/packet_march.cpp).

# mfrt::convert — scanner volumes (NIfTI, raw) to .vdb for `mfrt convert`: a tool's library,
# not part of the renderer, so embedding mfrt::volume needs no libnifti (static: the mfrt
# executable carries it). NIfTI is Debian's libnifti2; see cmake/FindNIfTI.cmake.
find_package(NIfTI REQUIRED)
find_package(ZLIB REQUIRED)  # .mgz, NRRD gzip, MetaImage and VTI zlib data (image_formats.cpp)
add_library(mfrt_convert STATIC volume_convert.cpp image_formats.cpp)
add_library(mfrt::convert ALIAS mfrt_convert)
target_link_libraries(mfrt_convert
  PUBLIC mfrt::core
  PRIVATE mfrt_warnings OpenVDB::openvdb NIfTI::nifti2 ZLIB::ZLIB)
