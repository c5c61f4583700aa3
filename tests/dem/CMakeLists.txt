# Tests of dem/ and the Vogel–Peukert rates (issue 3). Fast ones carry the label "sanitize"
# (rerun under ASan/UBSan by scripts/test.sh); the whole-engine runs (label "dem") take ~20 s.
# One label per executable: gtest_discover_tests flattens a label list into property names.
add_executable(millpbm_dem_fast_tests contact_model_test.cpp mill_config_test.cpp rates_test.cpp)
target_link_libraries(millpbm_dem_fast_tests PRIVATE millpbm_dem millpbm_rates millpbm_warnings GTest::gtest_main)
target_compile_definitions(millpbm_dem_fast_tests PRIVATE MILLPBM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(millpbm_dem_fast_tests PROPERTIES LABELS sanitize DISCOVERY_TIMEOUT 60)

add_executable(millpbm_dem_engine_tests engine_test.cpp spectra_test.cpp)
target_link_libraries(millpbm_dem_engine_tests PRIVATE millpbm_dem millpbm_rates millpbm_warnings GTest::gtest_main)
target_compile_definitions(millpbm_dem_engine_tests PRIVATE MILLPBM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(millpbm_dem_engine_tests PROPERTIES LABELS "dem" TIMEOUT 600 DISCOVERY_TIMEOUT 60)

# Breakage inside the DEM (issue 9): formula, sampling, mass, restart and key tests, all quick.
add_executable(millpbm_dem_breakage_tests breakage_test.cpp)
target_link_libraries(millpbm_dem_breakage_tests PRIVATE millpbm_dem millpbm_warnings GTest::gtest_main)
target_compile_definitions(millpbm_dem_breakage_tests PRIVATE MILLPBM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(millpbm_dem_breakage_tests PROPERTIES LABELS sanitize DISCOVERY_TIMEOUT 60)

if(TARGET millpbm)
  add_executable(millpbm_dem_cli_tests cli_test.cpp breakage_cli_test.cpp)
  target_link_libraries(millpbm_dem_cli_tests PRIVATE millpbm_warnings GTest::gtest_main)
  target_compile_definitions(millpbm_dem_cli_tests PRIVATE MILLPBM_EXE="$<TARGET_FILE:millpbm>"
                             MILLPBM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(millpbm_dem_cli_tests millpbm)
  gtest_discover_tests(millpbm_dem_cli_tests PROPERTIES LABELS sanitize DISCOVERY_TIMEOUT 60)
endif()
