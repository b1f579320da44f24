# GoogleTest suite, mirroring the modules. Labels: `fast` (unit tests, seconds) and
# `render` (whole-frame tests). `ctest -L fast` runs the quick subset.
find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

function(mfrt_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main mfrt_warnings)
  target_compile_definitions(${name} PRIVATE
    MFRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MFRT_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} DISCOVERY_TIMEOUT 60)
endfunction()
