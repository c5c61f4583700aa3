# Each module's tests live in their own folder with their own CMakeLists.txt.
# Label fast tests "sanitize" so scripts/test.sh reruns them under ASan/UBSan.
include(GoogleTest)
add_subdirectory(pbm)
add_subdirectory(dem)
add_subdirectory(estimation)
