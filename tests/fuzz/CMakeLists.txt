# libFuzzer harnesses (MFRT_FUZZ=ON, clang only, own build dir; see tools/fuzz.sh). The
# project's libraries are compiled with -fsanitize=fuzzer-no-link,address,undefined by the
# top-level CMakeLists when MFRT_FUZZ is on; only the harnesses link the fuzzer main.
foreach(h scene mesh vdb)
  add_executable(mfrt_fuzz_${h} ${h}_fuzzer.cpp)
  # vdb needs the volume library only, so it rebuilds less when scenes/ changes.
  if(h STREQUAL "vdb")
    target_link_libraries(mfrt_fuzz_${h} PRIVATE mfrt::volume mfrt_warnings)
  else()
    target_link_libraries(mfrt_fuzz_${h} PRIVATE mfrt::scenes mfrt::volume mfrt_warnings)
  endif()
  target_link_options(mfrt_fuzz_${h} PRIVATE -fsanitize=fuzzer)
endforeach()
# `mfrt convert`'s readers (NIfTI through nifti2, raw).
add_executable(mfrt_fuzz_convert convert_fuzzer.cpp)
target_link_libraries(mfrt_fuzz_convert PRIVATE mfrt::convert mfrt::volume mfrt_warnings)
target_link_options(mfrt_fuzz_convert PRIVATE -fsanitize=fuzzer)
