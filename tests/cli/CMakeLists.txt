# Tests of the millpbm executable as a whole: faults (signals, reruns) and start-up.
add_executable(cli_fault_tests fault_test.cpp)
target_link_libraries(cli_fault_tests PRIVATE GTest::gtest_main millpbm_warnings)
target_compile_definitions(cli_fault_tests PRIVATE MILLPBM_EXECUTABLE="$<TARGET_FILE:millpbm>")
add_dependencies(cli_fault_tests millpbm)
gtest_discover_tests(cli_fault_tests PROPERTIES LABELS sanitize DISCOVERY_TIMEOUT 60)
