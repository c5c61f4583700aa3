# Each module's tests live in their own folder with their own CMakeLists.txt.
# Label fast tests "sanitize" so scripts/test.sh reruns them under ASan/UBSan.
include(GoogleTest)
add_subdirectory(common)
add_subdirectory(pbm)
add_subdirectory(dem)
add_subdirectory(estimation)
add_subdirectory(cli)

# The folder include graph points down only (src/common <- dem <- src/rates <- src/pbm <- estimation <- src/cli).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(layering PROPERTIES LABELS sanitize)
