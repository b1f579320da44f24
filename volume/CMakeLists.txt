# mfrt::volume — multi-field voxels on OpenVDB, the cascaded decoder, and the
# integrator of one ray interval. OpenVDB is private: module headers speak mfrt types.
add_library(mfrt_volume
  cascaded_decoder.cpp
  channel_operator.cpp
  lookup_table.cpp
  volume_grid.cpp
  volume_integrator.cpp
)
add_library(mfrt::volume ALIAS mfrt_volume)
target_link_libraries(mfrt_volume
  PUBLIC mfrt::core
  PRIVATE mfrt_warnings OpenVDB::openvdb)
