# mfrt::scenes — the scene model, the JSON scene loader, mesh import (assimp) and the
# renderer: frame (renderer, frame_setup), pixel (pixel_filtering), ray (ray_tracer) and the
# rooms a ray uses (ray_setup, surface_shading, light_visibility); host rays (host_rays: the
# volume along another renderer's rays).
add_library(mfrt_scenes
  json_reader.cpp
  mesh_loader.cpp
  mfrt.cpp
  decoder_reader.cpp
  depth_normal_aovs.cpp
  effects.cpp
  frame_setup.cpp
  host_rays.cpp
  brick_clip.cpp
  light_visibility.cpp
  pixel_filtering.cpp
  ray_setup.cpp
  ray_tracer.cpp
  render_metadata.cpp
  renderer.cpp
  scene.cpp
  scene_loader.cpp
  scene_patch.cpp
  shadow_skipping.cpp
  surface_shading.cpp
  volume_loader.cpp
)
add_library(mfrt::scenes ALIAS mfrt_scenes)
# Whatever links the scenes may write images: build the image I/O module with them.
if(TARGET mfrt_image_io)
  add_dependencies(mfrt_scenes mfrt_image_io)
endif()
target_link_libraries(mfrt_scenes
  PUBLIC mfrt::core mfrt::volume mfrt::accel nlohmann_json::nlohmann_json
  PRIVATE mfrt_warnings assimp::assimp)
set_source_files_properties(mfrt.cpp PROPERTIES COMPILE_DEFINITIONS MFRT_VERSION="${PROJECT_VERSION}")
