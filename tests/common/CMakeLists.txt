# Tests of src/common: the TOML reader, the output sets and the size grids, and the vocabulary of
# the outputs (file names, CSV numbers, SHA-256; issue 19).
add_executable(common_tests output_set_test.cpp toml_reader_test.cpp size_grid_test.cpp output_vocabulary_test.cpp)
target_link_libraries(common_tests PRIVATE millpbm_common GTest::gtest_main millpbm_warnings)
gtest_discover_tests(common_tests PROPERTIES LABELS sanitize DISCOVERY_TIMEOUT 60)
