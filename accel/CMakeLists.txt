# mfrt::accel — Embree: the device, the embedded meshes and the volume's occupied
# regions as geometry for ray setup. No OpenVDB; Embree types stay in the .cpp files.
add_library(mfrt_accel
  device.cpp
  region_scene.cpp
  surface_scene.cpp
)
add_library(mfrt::accel ALIAS mfrt_accel)
target_link_libraries(mfrt_accel
  PUBLIC mfrt::core
  PRIVATE mfrt_warnings embree)
