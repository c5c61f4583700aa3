# Tests of the millpbm executable as a whole: faults (signals, reruns) and start-up.
add_executable(cli_fault_tests fault_test.cpp)
target_link_libraries(cli_fault_tests PRIVATE GTest::gtest_main millpbm_warnings)
target_compile_definitions(cli_fault_tests PRIVATE MILLPBM_EXECUTABLE="$<TARGET_FILE:millpbm>")
add_dependencies(cli_fault_tests millpbm)
gtest_discover_tests(cli_fault_tests PROPERTIES LABELS sanitize DISCOVERY_TIMEOUT 60)

# Checks of the command line that hold for every command (--out "", PETSc options, messages).
add_executable(cli_command_line_tests command_line_test.cpp)
target_include_directories(cli_command_line_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(cli_command_line_tests PRIVATE GTest::gtest_main millpbm_warnings)
target_compile_definitions(cli_command_line_tests PRIVATE MILLPBM_EXECUTABLE="$<TARGET_FILE:millpbm>"
                           MILLPBM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MILLPBM_TEST_PETSC=$<BOOL:${MILLPBM_WITH_PETSC}>)
add_dependencies(cli_command_line_tests millpbm millpbm_fit)
if(MILLPBM_WITH_PETSC)
  add_dependencies(cli_command_line_tests millpbm_petsc)
endif()
# The --help check runs a DEM, fits and predictions (12 s here): not rerun under the sanitizers.
gtest_discover_tests(cli_command_line_tests TEST_FILTER "-*Help*" PROPERTIES LABELS sanitize DISCOVERY_TIMEOUT 60)
gtest_discover_tests(cli_command_line_tests TEST_FILTER "*Help*" TEST_PREFIX "cli." DISCOVERY_TIMEOUT 60)
# Issue 19, items 1 and 2: every command's output set walked (dem, impacts, rates, predict, fit,
# fit --compare-kinetics, study): each CSV column carries the unit rule of docs/science.md ("Units
# in files"), numbers are the shortest exact text and typed edges print as typed, no two commands
# share a file name, and one refuses another's file unless --force. About 30 s; not under the
# sanitizers (six DEM runs).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME cli.output_vocabulary
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/output_vocabulary_test.py $<TARGET_FILE:millpbm>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/output_vocabulary)
