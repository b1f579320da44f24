# The `mfrt` executable: thin main()s over mfrt::scenes.
add_executable(mfrt mfrt.cpp study_command.cpp)
target_link_libraries(mfrt PRIVATE mfrt::scenes CLI11::CLI11 mfrt_warnings)
