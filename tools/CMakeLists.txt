# The `mfrt` executable: thin main()s over mfrt::scenes.
add_executable(mfrt mfrt.cpp)
target_link_libraries(mfrt PRIVATE mfrt::scenes CLI11::CLI11 mfrt_warnings)
