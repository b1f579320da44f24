# GoogleTest suite, mirroring the modules. Labels: `fast` (unit tests, seconds) and
# `render` (whole-frame tests). `ctest -L fast` runs the quick subset.
find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

function(mfrt_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main mfrt_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})  # tests/support/*.h
  target_compile_definitions(${name} PRIVATE
    MFRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MFRT_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} DISCOVERY_TIMEOUT 60)
endfunction()

# Helpers shared by the suites (tests/support): film comparisons and scene builders.
add_library(mfrt_test_support STATIC support/films.cpp support/test_scenes.cpp)
target_link_libraries(mfrt_test_support PUBLIC mfrt::scenes GTest::gtest PRIVATE mfrt_warnings)
target_include_directories(mfrt_test_support PUBLIC ${PROJECT_SOURCE_DIR})

mfrt_test(mfrt_core_tests LABEL fast LIBS mfrt::core SOURCES
  core/alpha_correction_test.cpp
  core/blackbody_test.cpp
  core/camera_test.cpp
  core/cell_partition_test.cpp
  core/continuum_reference_test.cpp
  core/error_controlled_march_test.cpp
  core/richardson_accumulator_test.cpp
  core/front_to_back_test.cpp
  core/image_io_test.cpp
  core/image_metrics_test.cpp
  core/kd_decomposition_test.cpp
  core/pixel_filter_test.cpp
  core/ray_box_test.cpp
  core/ray_marcher_test.cpp
  core/render_stats_test.cpp
  core/tensor_filter_test.cpp
  core/tensor_stencil_test.cpp
  core/transmittance_accumulator_test.cpp
)

if(TARGET mfrt_image_io)
  target_compile_definitions(mfrt_core_tests PRIVATE MFRT_TEST_SHARED_CORE=1)
  add_dependencies(mfrt_core_tests mfrt_image_io)
endif()

mfrt_test(mfrt_volume_tests LABEL fast LIBS mfrt::volume OpenVDB::openvdb SOURCES
  volume/block_ranges_test.cpp
  volume/brick_grid_test.cpp
  volume/cascaded_decoder_test.cpp
  volume/channel_operator_test.cpp
  volume/classification_test.cpp
  volume/emission_test.cpp
  volume/grid_files.cpp
  volume/lookup_table_test.cpp
  volume/masked_field_test.cpp
  volume/opacity_bound_test.cpp
  volume/packet_march_test.cpp
  volume/volume_sampling_test.cpp
  volume/volume_test.cpp
)

# mfrt convert / info: NIfTI files are written by the tests through the same library.
find_package(NIfTI REQUIRED)
mfrt_test(mfrt_convert_tests LABEL fast LIBS mfrt::volume mfrt::convert OpenVDB::openvdb NIfTI::nifti2 ZLIB::ZLIB SOURCES
  volume/image_formats_test.cpp
  volume/nanovdb_file_test.cpp
  volume/volume_convert_test.cpp
  volume/volume_info_test.cpp
)

mfrt_test(mfrt_accel_tests LABEL fast LIBS mfrt::accel mfrt::scenes SOURCES
  accel/embree_isa_environment.cpp
  accel/region_scene_test.cpp
  accel/surface_scene_test.cpp
)
target_include_directories(mfrt_accel_tests PRIVATE ${PROJECT_SOURCE_DIR})

mfrt_test(mfrt_scenes_tests LABEL render LIBS mfrt::scenes mfrt_test_support OpenVDB::openvdb SOURCES
  scenes/compositor_scene_test.cpp
  scenes/brick_march_test.cpp
  scenes/effects_test.cpp
  scenes/field_lattices_test.cpp
  scenes/lighting_test.cpp
  scenes/pixel_filtering_test.cpp
  scenes/render_test.cpp
  scenes/sample_scenes_test.cpp
  scenes/scene_format_doc_test.cpp
  scenes/scene_loader_test.cpp
  scenes/scene_patch_test.cpp
  scenes/shadow_field_test.cpp
  scenes/skipping_test.cpp
  scenes/test_vdb.cpp
  scenes/volume_loader_test.cpp
  volume/grid_files.cpp
)

# Studies (tools/study.h), a tool's library.
mfrt_test(mfrt_study_tests LABEL render LIBS mfrt::study SOURCES tools/study_test.cpp tools/error_target_test.cpp tools/error_budget_test.cpp)

mfrt_test(mfrt_cli_tests LABEL render LIBS mfrt::scenes nlohmann_json::nlohmann_json SOURCES
  tools/cli_test.cpp tools/convert_info_cli_test.cpp tools/progress_test.cpp tools/stats_keys_test.cpp)
target_compile_definitions(mfrt_cli_tests PRIVATE MFRT_BINARY="$<TARGET_FILE:mfrt>")
target_include_directories(mfrt_cli_tests PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(mfrt_cli_tests mfrt)

# The embedding API (scenes/mfrt.h) and volumes from in-memory OpenVDB grids.
mfrt_test(mfrt_embedding_tests LABEL fast LIBS mfrt::scenes mfrt_test_support mfrt::openvdb SOURCES
  scenes/host_rays_test.cpp
  scenes/mfrt_test.cpp
  scenes/error_controlled_render_test.cpp
  volume/openvdb_interop_test.cpp
)

# docs/embedding.md's example is tools/consumer_example/main.cpp, verbatim.
add_test(NAME EmbeddingDoc.ExampleIsTheConsumerMain
  COMMAND ${CMAKE_COMMAND} -DDOC=${PROJECT_SOURCE_DIR}/docs/embedding.md
          -DSOURCE=${PROJECT_SOURCE_DIR}/tools/consumer_example/main.cpp
          -P ${PROJECT_SOURCE_DIR}/cmake/check_doc_example.cmake)
set_tests_properties(EmbeddingDoc.ExampleIsTheConsumerMain PROPERTIES LABELS fast)

# Issue 22's host renderers (tools/host_embedding, built against the installed package by
# tools/check-install.sh): the same sources in-tree, each comparing its image with mfrt's own
# render of the same scene within its stated tolerance; and docs/embedding.md quotes both.
foreach(host rasteriser path_tracer)
  add_executable(mfrt_host_${host} ${PROJECT_SOURCE_DIR}/tools/host_embedding/${host}.cpp)
  target_link_libraries(mfrt_host_${host} PRIVATE mfrt::mfrt mfrt_warnings)
  target_include_directories(mfrt_host_${host} PRIVATE ${PROJECT_SOURCE_DIR})
endforeach()
add_test(NAME HostEmbedding.Rasteriser
  COMMAND mfrt_host_rasteriser ${PROJECT_SOURCE_DIR}/scenes/default.json)
add_test(NAME HostEmbedding.PathTracer
  COMMAND mfrt_host_path_tracer ${PROJECT_SOURCE_DIR}/scenes/default.json)
add_test(NAME HostEmbedding.DocQuotesTheRasteriser
  COMMAND ${CMAKE_COMMAND} -DDOC=${PROJECT_SOURCE_DIR}/docs/embedding.md
          -DSOURCE=${PROJECT_SOURCE_DIR}/tools/host_embedding/rasteriser.cpp
          "-DAFTER=This is `tools/host_embedding/rasteriser.cpp`"
          -P ${PROJECT_SOURCE_DIR}/cmake/check_doc_example.cmake)
add_test(NAME HostEmbedding.DocQuotesThePathTracer
  COMMAND ${CMAKE_COMMAND} -DDOC=${PROJECT_SOURCE_DIR}/docs/embedding.md
          -DSOURCE=${PROJECT_SOURCE_DIR}/tools/host_embedding/path_tracer.cpp
          "-DAFTER=This is `tools/host_embedding/path_tracer.cpp`"
          -P ${PROJECT_SOURCE_DIR}/cmake/check_doc_example.cmake)
set_tests_properties(HostEmbedding.Rasteriser HostEmbedding.PathTracer PROPERTIES LABELS render)
set_tests_properties(HostEmbedding.DocQuotesTheRasteriser HostEmbedding.DocQuotesThePathTracer
  PROPERTIES LABELS fast)
# tools/fetch-data.sh's SHA-256 list: FetchData.Checksums checks the files already fetched into
# data/ and the ../shared/data copies (no download; skipped when neither is there),
# FetchData.WrongChecksumFails a corrupted file in a temporary folder.
add_test(NAME FetchData.Checksums COMMAND ${PROJECT_SOURCE_DIR}/tools/fetch-data.sh --verify)
add_test(NAME FetchData.WrongChecksumFails COMMAND bash ${PROJECT_SOURCE_DIR}/tests/tools/fetch_data_checksum_test.sh)
set_tests_properties(FetchData.Checksums FetchData.WrongChecksumFails PROPERTIES LABELS fast)
set_tests_properties(FetchData.Checksums PROPERTIES SKIP_RETURN_CODE 77
  ENVIRONMENT "SHARED_DATA=${PROJECT_SOURCE_DIR}/../shared/data")

# The Python module's pytest suite (tools/python), against the CLI's EXR output.
if(TARGET mfrt_python)
  add_test(NAME Python.pytest
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(Python.pytest PROPERTIES LABELS python
    ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:mfrt_python>;MFRT_BINARY=$<TARGET_FILE:mfrt>;MFRT_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()

# Issue 9's hard cases (tests/hardcases/README.md): numerics, rays, hostile input,
# determinism and the FP environment. Label `hardcases`; runs in CI with the rest.
mfrt_test(mfrt_hardcase_tests LABEL hardcases
  LIBS mfrt::scenes mfrt::volume mfrt::accel mfrt_test_support OpenVDB::openvdb SOURCES
  hardcases/data_input_test.cpp
  hardcases/geometry_rays_test.cpp
  hardcases/hardcase_util.cpp
  hardcases/hostile_input_test.cpp
  hardcases/numerics_test.cpp
  hardcases/suite_test.cpp
  accel/embree_isa_environment.cpp
)
target_compile_definitions(mfrt_hardcase_tests PRIVATE MFRT_BINARY="$<TARGET_FILE:mfrt>")
add_dependencies(mfrt_hardcase_tests mfrt)

# The Embree ISA matrix (accel/device.h, MFRT_EMBREE_ISA): Embree picks SSE4.2, AVX, AVX2 or
# AVX-512 kernels per CPU and they round differently, so the accel and hard-case geometry
# tests run once more per ISA cap. An ISA this CPU lacks is skipped with its name
# (tests/accel/embree_isa_environment.cpp). Tests are named isa-ISA.Suite.Test; label embree-isa.
foreach(isa sse4.2 avx avx2 avx512)
  gtest_discover_tests(mfrt_accel_tests TEST_PREFIX "isa-${isa}." DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS embree-isa ENVIRONMENT "MFRT_EMBREE_ISA=${isa}")
  gtest_discover_tests(mfrt_hardcase_tests TEST_PREFIX "isa-${isa}." TEST_FILTER "HardGeometry.*"
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS embree-isa ENVIRONMENT "MFRT_EMBREE_ISA=${isa}")
endforeach()

# Inputs users bring (issue 18): blackbody emission through the loader and renderer,
# level-set grids drawn as surfaces.
mfrt_test(mfrt_inputs_tests LABEL render LIBS mfrt::scenes mfrt_test_support OpenVDB::openvdb SOURCES
  scenes/blackbody_scene_test.cpp
  scenes/level_set_test.cpp
)
target_include_directories(mfrt_inputs_tests PRIVATE ${PROJECT_SOURCE_DIR})
# Issue 21: `mpirun -np N mfrt render` (tools/mpi_render.*) against one process; skipped (77)
# with the reason when CMake found no MPI. Small images, seconds each.
foreach(case image-parallel:default image-parallel:two_scans image-parallel:smoke_bunny_lit
             data-parallel:default data-parallel:two_scans data-parallel:smoke
             data-parallel:bunny_in_fog data-parallel:smoke_bunny_lit data-parallel:thin_shell
             data-parallel:smoke_bunny_lit_field data-parallel:default_lit_field data-parallel:shadow_field
             data-parallel-termination:default data-parallel-termination:smoke
             data-parallel-termination:bunny_in_fog data-parallel-termination:smoke_bunny_lit_field
             data-parallel-termination:default_lit_field data-parallel-termination:shadow_field
             failing-rank killed-rank refused study)
  add_test(NAME MpiRender.${case}
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/tools/mpi_render_test.sh $<TARGET_FILE:mfrt>
            "${MPI_CXX_FOUND}" "${MPIEXEC_EXECUTABLE}" ${case})
  set_tests_properties(MpiRender.${case} PROPERTIES LABELS render SKIP_RETURN_CODE 77)
endforeach()
# Issue 18's outputs: straight-alpha 8-bit images, the depth and normal AOVs, EXR metadata;
# smooth normals on anisotropic voxels (item 3).
mfrt_test(mfrt_output_tests LABEL render LIBS mfrt::scenes mfrt_test_support mfrt::openvdb SOURCES
  core/depth_normal_accumulator_test.cpp
  scenes/depth_normal_aov_test.cpp
  scenes/error_aov_test.cpp
  scenes/render_metadata_test.cpp
  scenes/smooth_normals_test.cpp
)
