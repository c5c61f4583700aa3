add_executable(pbm_tests size_grid_test.cpp breakage_test.cpp solver_test.cpp)
target_link_libraries(pbm_tests PRIVATE millpbm_core GTest::gtest_main millpbm_warnings)
gtest_discover_tests(pbm_tests PROPERTIES LABELS sanitize DISCOVERY_TIMEOUT 60)
