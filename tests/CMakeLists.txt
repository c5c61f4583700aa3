# Each module's tests live in their own folder with their own CMakeLists.txt.
# Label fast tests "sanitize" so scripts/test.sh reruns them under ASan/UBSan.
include(GoogleTest)
add_subdirectory(common)
add_subdirectory(pbm)
add_subdirectory(dem)
add_subdirectory(rates)
add_subdirectory(estimation)
add_subdirectory(study)
add_subdirectory(cli)
add_subdirectory(experiments)
add_subdirectory(python)

# The folder include graph points down only (src/common <- dem <- src/rates <- src/pbm <- estimation <- app/study <- app/cli).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(layering PROPERTIES LABELS sanitize)
# Every repository path named in a comment or a doc exists (tests/repo_paths_test.py).
add_test(NAME repo_paths COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/repo_paths_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(repo_paths PROPERTIES LABELS sanitize)

# The inputs the fuzz targets (tests/fuzz, scripts/fuzz.sh) once failed on, fed to the same readers
# in the ordinary build: each must be accepted or refused with an InputError, never crash.
add_executable(fuzz_regressions fuzz/regression_test.cpp fuzz/fuzz_util.cpp fuzz/case_target.cpp
               fuzz/mill_target.cpp fuzz/material_target.cpp fuzz/psd_target.cpp fuzz/params_target.cpp
               fuzz/spectra_target.cpp fuzz/study_target.cpp fuzz/impacts_target.cpp)
target_link_libraries(fuzz_regressions PRIVATE millpbm_study millpbm_estimation millpbm_dem millpbm_core
                      millpbm_rates millpbm_spectra millpbm_common fmt::fmt-header-only)
add_test(NAME fuzz_regressions COMMAND fuzz_regressions ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions)
set_tests_properties(fuzz_regressions PROPERTIES LABELS sanitize
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/fuzz/lsan.supp:print_suppressions=0;ASAN_OPTIONS=allocator_may_return_null=1:detect_leaks=1")
